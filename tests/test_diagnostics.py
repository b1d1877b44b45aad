"""Run diagnostics: stuck, chattering, restart loop, never entered; each on small crafted
behaviors with a firing and a non-firing case, plus the acceptance runs."""

from __future__ import annotations

import glob
import importlib.util
import json
import re
from pathlib import Path

import pytest
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.sim.api import run
from roombactl.sim.diagnostics import Thresholds

ROOT = Path(__file__).resolve().parent.parent
ALL_SEQUENCES = str(ROOT / "tests" / "fixtures" / "bt_all_sequences.yaml")
SHIPPED = sorted(glob.glob(str(ROOT / "behaviors" / "*.yaml")))
DT = 1 / 60


def diagnose(path, duration=20.0, seed=0, thresholds=None):
    result = run(path, duration=duration, seed=seed, diagnostics=thresholds or True)
    return result.extras["diagnostics"]


def checks(found, name):
    return [d for d in found if d["check"] == name]


def one_state(drive: str) -> str:
    return f"""\
kind: fsm
name: one
initial: Go
states:
  Go:
    drive: {drive}
    final: true
"""


def ping_pong(delay: float) -> str:
    return f"""\
kind: fsm
name: ping-pong
initial: A
states:
  A:
    drive: {{linear: 0}}
    transitions: [{{when: t > {delay}, to: B}}]
  B:
    drive: {{linear: 0}}
    transitions: [{{when: t > {delay}, to: A}}]
"""


def leaf_root(success: str) -> str:
    return f"""\
kind: bt
name: leaf
leaves:
  Once: {{drive: {{angular: 1}}, success: '{success}'}}
tree: Once
"""


# -- acceptance -----------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(5))
def test_all_sequence_tree_is_reported_stuck(seed):
    found = diagnose(ALL_SEQUENCES, duration=600, seed=seed)
    stuck = checks(found, "stuck")
    assert stuck, found
    assert any("bumper pressed" in d["message"] for d in stuck)
    assert checks(found, "restart-loop")
    assert all(0 <= d["start"] <= d["end"] <= 600 for d in found)


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("path", SHIPPED, ids=[Path(p).name for p in SHIPPED])
def test_shipped_behaviors_run_600_s_without_a_stuck_report(path, seed):
    found = diagnose(path, duration=600, seed=seed)
    assert checks(found, "stuck") == []
    assert checks(found, "restart-loop") == []
    if Path(path).name in ("fsm.yaml", "bt.yaml"):  # the lab's: every state and leaf runs
        assert checks(found, "never-entered") == []


# -- stuck ----------------------------------------------------------------------------------


def test_stuck_against_the_wall(write):
    found = diagnose(write(one_state("{linear: 0.5}")), duration=20)
    pressed = [d for d in checks(found, "stuck") if "bumper pressed" in d["message"]]
    assert len(pressed) == 1
    # x + r reaches the 6.4 m wall after (6.4 - 0.17 - 3.2) / 0.5 = 6.06 s.
    assert pressed[0]["start"] == pytest.approx(6.06, abs=2 * DT)
    assert pressed[0]["end"] == pytest.approx(20)
    assert "still at the end of the run" in pressed[0]["message"]
    assert "t = 6.07–20.00 s" in pressed[0]["message"]
    motion = [d for d in checks(found, "stuck") if "stayed within 1 cm" in d["message"]]
    assert motion and motion[0]["start"] >= pressed[0]["start"] - 0.25


def test_stuck_without_bumper_when_commanded_but_not_moving(write):
    found = diagnose(write(one_state("{linear: 0.0015}")), duration=20)
    stuck = checks(found, "stuck")
    assert len(stuck) == 1 and "stayed within 1 cm for 5 s" in stuck[0]["message"]
    assert stuck[0]["start"] == pytest.approx(0.25) and stuck[0]["end"] == pytest.approx(20)


@pytest.mark.parametrize("drive", ["{linear: 0.01}", "{linear: 0, angular: 1}", "{linear: 0}"])
def test_not_stuck_when_moving_or_not_commanded(write, drive):
    assert checks(diagnose(write(one_state(drive)), duration=20), "stuck") == []


def test_stuck_thresholds_are_configurable(write):
    path = write(one_state("{linear: 0.5}"))
    found = diagnose(path, duration=20, thresholds=Thresholds(stuck_press=100, stuck_window=100))
    assert checks(found, "stuck") == []
    found = diagnose(path, duration=20, thresholds=Thresholds(stuck_press=13.5))
    pressed = [d for d in checks(found, "stuck") if "bumper" in d["message"]]
    assert len(pressed) == 1


# -- chattering -----------------------------------------------------------------------------


def test_chattering(write):
    found = diagnose(write(ping_pong(0.1)), duration=10)  # a transition every 7 ticks
    hot = checks(found, "chattering")
    assert len(hot) == 1
    assert hot[0]["start"] == pytest.approx(0.0) and hot[0]["end"] == pytest.approx(10)
    peak = float(re.search(r"up to ([0-9.]+)/s", hot[0]["message"]).group(1))
    assert 8 <= peak <= 9.5  # 60 / 7 = 8.6 per second, measured on 0.25 s blocks


def test_no_chattering_at_a_slow_rate(write):
    assert checks(diagnose(write(ping_pong(0.3)), duration=10), "chattering") == []


def test_chattering_must_be_sustained(write):
    slow = Thresholds(chatter_sustain=20)
    assert checks(diagnose(write(ping_pong(0.1)), duration=10, thresholds=slow), "chattering") == []


def test_bt_leaf_changes_count_as_transitions(write):
    text = """\
kind: bt
name: flip
leaves:
  A: {drive: {linear: 0}, success: t > 0.05}
  B: {drive: {linear: 0}, success: t > 0.05}
tree: {type: sequence, name: root, children: [A, B]}
"""
    assert checks(diagnose(write(text), duration=5), "chattering")


# -- restart loop ---------------------------------------------------------------------------


def test_restart_loop(write):
    found = diagnose(write(leaf_root("t >= 0")), duration=5)
    loop = checks(found, "restart-loop")
    assert len(loop) == 1
    assert loop[0]["start"] == 0.0 and loop[0]["end"] == pytest.approx(5)


def test_no_restart_loop_when_the_root_keeps_running(write):
    assert checks(diagnose(write(leaf_root("t > 0.5")), duration=5), "restart-loop") == []


def test_restart_loop_threshold(write):
    long = Thresholds(restart_loop=10)
    assert (
        checks(diagnose(write(leaf_root("t >= 0")), duration=5, thresholds=long), "restart-loop")
        == []
    )


ENGINES = ["python"] + (["fast"] if importlib.util.find_spec("numba") else [])


def coarse_root(success: str) -> str:
    """A one-leaf root ticked once a second, for 10 s."""
    return f"""\
kind: bt
name: coarse
sim: {{dt: 1, duration: 10}}
tree: {{type: action, name: Go, drive: {{linear: 0.1}}, success: '{success}'}}
"""


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize(
    ("success", "loops"),
    [
        ("t >= 3", []),  # a finish on one tick in four: each a 1 s window of one tick
        ("t >= 0", [(0.0, 10.0)]),  # every tick
        ("t >= 1 or time < 2", [(0.0, 2.0)]),  # ticks 0 and 1, then every other tick
    ],
)
def test_a_restart_loop_is_two_finishes_or_more_on_consecutive_ticks(write, engine, success, loops):
    result = run(write(coarse_root(success)), seed=0, diagnostics=True, engine=engine)
    found = checks(result.extras["diagnostics"], "restart-loop")
    assert [(d["start"], d["end"]) for d in found] == loops


# -- never entered --------------------------------------------------------------------------


def test_never_entered(write):
    text = """\
kind: fsm
name: orphan
initial: A
states:
  A:
    drive: {angular: 1}
    transitions: [{when: t > 1, to: A}]
  Lonely:
    drive: {angular: 1}
    transitions: [{when: t > 1, to: A}]
"""
    found = diagnose(write(text), duration=5)
    assert [d["message"] for d in checks(found, "never-entered")] == [
        "never entered: state Lonely (in 5 s)"
    ]
    assert checks(diagnose(write(ping_pong(0.3)), duration=5), "never-entered") == []


def test_never_entered_leaves_by_tree_path():
    found = diagnose(str(ROOT / "behaviors" / "bt.yaml"), duration=2)
    assert [d["message"] for d in checks(found, "never-entered")] == [
        "never entered: leaf root/node1/MoveInSpiral (in 2 s)",
        "never entered: leaf root/node2/GoBack (in 2 s)",
        "never entered: leaf root/node2/Rotate (in 2 s)",
    ]


# -- plumbing ---------------------------------------------------------------------------------


def test_off_by_default_and_other_hooks_still_run(write):
    assert "diagnostics" not in run(ALL_SEQUENCES, duration=1).extras
    seen = []

    def stop_after_one_second(state):
        seen.append(state.done)
        return state.done >= 60

    result = run(ALL_SEQUENCES, duration=10, diagnostics=True, hook=stop_after_one_second)
    assert result.steps == 60 and seen == [15, 30, 45, 60]
    assert isinstance(result.extras["diagnostics"], list)


def test_thresholds_parse():
    assert Thresholds.parse(["stuck_press=3", "chatter-rate=2"]) == Thresholds(
        stuck_press=3, chatter_rate=2
    )
    for bad in ["nope=1", "stuck_press=x", "stuck_press=-1", "stuck_press=inf"]:
        with pytest.raises(ValueError):
            Thresholds.parse([bad])


def test_cli_run_and_trace_report_diagnostics():
    runner = CliRunner()
    result = runner.invoke(main, ["run", ALL_SEQUENCES, "--duration", "100", "--json"])
    assert result.exit_code == 0
    summary = json.loads(result.stdout)
    assert {d["check"] for d in summary["diagnostics"]} >= {"stuck", "restart-loop"}
    assert set(summary["diagnostics"][0]) == {"check", "message", "name", "start", "end", "located"}
    text = runner.invoke(main, ["run", ALL_SEQUENCES, "--duration", "100"])
    assert "⚠ stuck in root/node1/MoveForward: bumper pressed" in text.output
    table = runner.invoke(main, ["trace", ALL_SEQUENCES, "--duration", "100"])
    assert table.exit_code == 0 and "⚠ restart loop" in table.stdout
    csv = runner.invoke(main, ["trace", ALL_SEQUENCES, "--duration", "100", "--format", "csv"])
    assert csv.exit_code == 0 and csv.stdout.startswith("step,t,")
    assert "[stuck]" in csv.stderr and "[stuck]" not in csv.stdout
    tuned = runner.invoke(
        main, ["run", ALL_SEQUENCES, "--duration", "100", "--json", "--threshold", "stuck_press=50"]
    )
    messages = [d["message"] for d in json.loads(tuned.stdout)["diagnostics"]]
    assert not any("bumper pressed" in m for m in messages)
    bad = runner.invoke(main, ["run", ALL_SEQUENCES, "--threshold", "stuk=1"])
    assert bad.exit_code == 2 and "unknown threshold" in bad.output


# -- located at the YAML ----------------------------------------------------------------------


def test_a_fault_in_a_leaf_is_located_at_the_leaf_in_the_yaml():
    found = diagnose(ALL_SEQUENCES, duration=600, seed=0)
    stuck = checks(found, "stuck")[0]
    assert stuck["name"] == "root/node1/MoveForward"
    # Line 50 of the fixture is `children: [MoveForward, MoveInSpiral]` under node1, the
    # first child of the root: MoveForward starts at column 48.
    line = Path(ALL_SEQUENCES).read_text().splitlines()[49]
    assert line[47:].startswith("MoveForward")
    assert stuck["located"] == (
        f"{ALL_SEQUENCES}:50:48: warning: tree.children[0].children[0]: {stuck['message']} [stuck]"
    )


def test_trace_prints_run_faults_located_on_stderr_with_the_include_chain():
    result = CliRunner().invoke(
        main,
        ["trace", "behaviors/clean-and-dock.yaml", "--duration", "5", "--format", "csv"],
    )
    assert result.exit_code == 0
    # escape.yaml's GoBack, included by cleaning.yaml (its line 33), which clean-and-dock
    # includes (its line 36), is written at line 31, column 14 of escape.yaml.
    assert (
        "behaviors/parts/escape.yaml:31:14: warning: tree.children[0]: never entered: leaf "
        "Work/Clean/cleaning/escape/GoBack (in 5 s) [never-entered] (included from "
        "behaviors/parts/cleaning.yaml:33:17, from behaviors/clean-and-dock.yaml:36:25)"
    ) in result.stderr.splitlines()
    # A state of the file itself: its own line, no chain.
    assert any(
        line.startswith("behaviors/clean-and-dock.yaml:") and "GoHome/Face" in line
        for line in result.stderr.splitlines()
    )
