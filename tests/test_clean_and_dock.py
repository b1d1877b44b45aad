"""behaviors/clean-and-dock.yaml and its parts (issue 10's shipped composed behavior):
the included cleaning tree is the lab's tree, the time limit on the compound state fires
whatever cleaning is doing, the trip home ends docked at the start pose, and specs name
the states of composed machines by path."""

from __future__ import annotations

import math

import pytest
from roombactl.engine.validate import validate_file
from roombactl.sim.api import run, trace
from roombactl.sim.specs.names import state_names

DOCK = "behaviors/clean-and-dock.yaml"
CLEAN_TIME = 300.0


@pytest.mark.parametrize("seed", [0, 3])
def test_the_included_cleaning_tree_is_the_labs_tree(seed):
    """parts/cleaning.yaml is bt.yaml with its escape sequence included from
    parts/escape.yaml: the same trace, bit for bit, but for the names of what runs."""
    lab = trace("behaviors/bt.yaml", duration=120, seed=seed)
    composed = trace("behaviors/parts/cleaning.yaml", duration=120, seed=seed)
    assert [r[:8] for r in composed] == [r[:8] for r in lab]
    short = {r[8].rsplit("/", 1)[-1] for r in composed}
    assert short == {r[8].rsplit("/", 1)[-1] for r in lab} == {
        "MoveForward", "MoveInSpiral", "GoBack", "Rotate"
    }  # fmt: skip


@pytest.mark.parametrize("world", ["lab", "furnished-lab"])
def test_it_cleans_until_the_limit_then_docks_at_its_start_pose(world):
    rows = trace(DOCK, world=world, seed=1, duration=900)
    dt = validate_file(DOCK).dt
    first_home = next(k for k, r in enumerate(rows) if not r[8].startswith("Work/"))
    # Work's timer is a float sum of dt; the limit fires on the tick it exceeds 300 s.
    assert abs(first_home * dt - CLEAN_TIME) <= 2 * dt
    assert all(r[8].startswith("Work/Clean/") for r in rows[:first_home])
    assert rows[first_home][8] == "GoHome/Face"
    assert rows[-1][8] == "Dock" and len(rows) < 900 / dt  # the final state ends the run
    x0, y0, th0 = rows[0][2:5]
    x, y, th = rows[-1][2:5]
    assert math.hypot(x - x0, y - y0) < 0.1 + 0.5 * dt  # HOME_RADIUS, plus one step
    assert abs(math.remainder(th - th0, math.tau)) < 0.05 + 1.5 * dt  # HEADING_TOLERANCE


def test_the_escape_is_two_instances_of_one_file():
    names = run(DOCK, seed=0, duration=1).names
    escapes = [n for n in names if n.endswith("/GoBack")]
    assert escapes == ["Work/Clean/cleaning/escape/GoBack", "GoHome/Escape/escape_home/GoBack"]


def test_specs_name_states_of_a_composed_machine_by_path_and_by_unique_last_name():
    ranges = state_names(validate_file(DOCK)).ranges
    names = run(DOCK, seed=0, duration=1).names
    covered = {n for lo, hi in ranges["GoHome"] for n in names[lo : hi + 1]}
    assert covered == {n for n in names if n == "GoHome" or n.startswith("GoHome/")}
    assert ranges["Face"] == ranges["GoHome/Face"]
    assert "GoBack" not in ranges  # two paths end with it: name one
    assert ranges["Work/Clean/cleaning/escape/GoBack"] != ranges["GoHome/Escape/escape_home/GoBack"]
