"""Defects left from user trials: the API's too-fine cell, an unlocated SimulationError,
validate's behavior whose world is invalid, a start pose inside an obstacle."""

from __future__ import annotations

from pathlib import Path

import pytest
import roombactl
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.engine.errors import SimulationError
from roombactl.engine.library import Function

FSM = "behaviors/fsm.yaml"
HALL = "kind: world\nname: hall\nroom: {width: 100, height: 100}\n"
TOO_FINE = (
    "a 100 m x 100 m room in 0.01 m cells is 10000 x 10000 cells, too many to keep: the "
    "finest that fits is 0.02 m, which a run gets with the cell left out"
)


def invoke(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


@pytest.fixture
def hall(tmp_path) -> str:
    path = tmp_path / "hall.yaml"
    path.write_text(HALL, encoding="utf-8")
    return str(path)


def api_error(call, *args, **kwargs) -> str:
    with pytest.raises(roombactl.UsageError) as raised:
        call(*args, **kwargs)
    return str(raised.value)


# -- 1. a cell given too fine for the room: refused by the API as by --cell ---------------


def test_the_api_refuses_a_cell_too_fine_for_the_room_as_the_cli(hall, tmp_path):
    """run(coverage=0.01) in a 100 m hall ran in 2 cm cells without a word, where
    run --cell 0.01 is a usage error."""
    from roombactl.engine.inputs import InputError

    cli = invoke("run", FSM, "--world", hall, "--duration", "1", "--cell", "0.01")
    assert cli.exit_code == 2 and f"Invalid value for --cell: {TOO_FINE}" in cli.output
    common = {"world": hall, "duration": 1}
    assert api_error(roombactl.run, FSM, coverage=0.01, **common) == f"coverage=0.01: {TOO_FINE}"
    assert api_error(roombactl.compare, [FSM], seeds="0", cell=0.01, **common) == (
        f"cell=0.01: {TOO_FINE}"
    )
    png = str(tmp_path / "x.png")
    assert api_error(roombactl.plot, FSM, output=png, cell=0.01, **common) == (
        f"cell=0.01: {TOO_FINE}"
    )
    vary = {"GO_BACK_TIME": [1, 2]}
    assert api_error(roombactl.sweep, FSM, vary=vary, seeds="0", cell=0.01, **common) == (
        f"cell=0.01: {TOO_FINE}"
    )
    with pytest.raises(InputError):  # (the product's input error, as every parameter's)
        roombactl.run(FSM, coverage=0.01, **common)


def test_a_cell_left_out_or_coarse_enough_still_runs(hall):
    """Only the cell given is checked: left out, a large room's grid is fitted."""
    fitted = roombactl.run(FSM, world=hall, duration=1, coverage=True)
    assert fitted.extras["coverage"]["cell"] == 0.02
    coarse = roombactl.run(FSM, world=hall, duration=1, coverage=0.05)
    assert coarse.extras["coverage"]["cell"] == 0.05
    compared = roombactl.compare([FSM], world=hall, seeds="0", duration=1, engine="python")
    assert compared.to_json()["cell"] == 0.02
    figure = roombactl.plot(FSM, world=hall, duration=1, kind="coverage")
    assert figure is not None


def test_plot_refuses_a_cell_too_fine_for_a_traces_room(hall, tmp_path):
    trace = str(tmp_path / "t.jsonl")
    made = invoke("run", FSM, "--world", hall, "--duration", "1", "--trace-out", trace)
    assert made.exit_code == 0, made.output
    assert api_error(roombactl.plot, trace, kind="coverage", cell=0.01) == f"cell=0.01: {TOO_FINE}"
    assert roombactl.plot(trace, kind="coverage") is not None  # (left out: fitted)
    # The CLI too, once the trace's room is read (it coarsened a given --cell quietly).
    png = str(tmp_path / "c.png")
    refused = invoke("plot", trace, "--kind", "coverage", "--cell", "0.01", "-o", png)
    assert refused.exit_code == 2 and "--cell" in refused.stderr, refused.output
    assert "Traceback" not in refused.output and not Path(png).exists()
    assert invoke("plot", trace, "--kind", "coverage", "-o", png).exit_code == 0


# -- 2. a SimulationError without a place ------------------------------------------------


def _offline(v: float) -> float:
    raise SimulationError("the sensor\nis offline")


# An extension function (the entry point test_h104_fixes:OFFLINE) raising a plain one.
OFFLINE = Function("offline", 1, 1, "raises a SimulationError of its own", _offline)


def test_a_simulation_error_without_a_place_is_its_message_alone():
    """SimulationError('boom') printed ':0:0: (file): boom', a place that is none."""
    import pickle

    from roombactl.sim.compare import RunFailed

    error = SimulationError("boom")
    assert str(error) == "boom" and error.args == ("boom",)
    assert str(SimulationError("a\nb\x1b")) == "a\\nb\\x1b"  # (one line, printable)
    assert str(pickle.loads(pickle.dumps(error))) == "boom"
    failed = RunFailed.of(error, 3)
    assert failed.line() == "boom (seed 3)"
    assert error.to_json()["message"] == "boom"


def test_an_extension_raising_a_plain_simulation_error_is_located_once(extensions, write):
    """Raised inside a run, it is located at the expression, its message without ':0:0:'."""
    from importlib.metadata import EntryPoint

    from roombactl.engine import library

    group = library.FUNCTION_GROUP
    extensions({group: [EntryPoint("offline", "test_h104_fixes:OFFLINE", group)]})
    path = write(
        """\
        kind: fsm
        name: ext
        initial: A
        states:
          A:
            drive: {linear: "offline(t)", angular: 0}
        """
    )
    result = invoke("run", path, "--duration", "1")
    assert result.exit_code == 1
    assert result.stderr == (
        f"{path}:6:21: states.A.drive.linear: at t = 0.000 s (step 0), in A: extension "
        "function offline() from an installed package raised SimulationError: the "
        "sensor\\nis offline\n"
    )
    with pytest.raises(SimulationError):
        roombactl.run(path, duration=1)


# -- 3. validate: a behavior whose world file is invalid ---------------------------------

BAD_WORLD = """\
kind: world
name: bad
room: {width: 4, height: 3}
obstacles:
  - {type: polgon, name: typo, points: [[1, 1], [2, 1], [1, 2]]}
colour: red
"""
USES_IT = """\
kind: fsm
name: uses-bad
world: bad-world.yaml
initial: A
states:
  A:
    drive: {linear: 0.1, angular: 0}
"""


def test_a_behavior_whose_world_is_invalid_gets_a_line_of_its_own(tmp_path, monkeypatch):
    """validate BAD_WORLD BEHAVIOR printed the world's errors, and for the behavior
    nothing: no line said it could not be checked."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad-world.yaml").write_text(BAD_WORLD, encoding="utf-8")
    (tmp_path / "uses.yaml").write_text(USES_IT, encoding="utf-8")
    world_errors = [
        "bad-world.yaml:5:12: obstacles[0].type: unknown obstacle type 'polgon' (did you mean "
        "'polygon'?); types: circle, rectangle, polygon",
        "bad-world.yaml:6:1: colour: unknown key 'colour' (valid keys here: kind, name, "
        "description, room, obstacles, labels, starts)",
    ]
    own = (
        "uses.yaml:3:1: world: world file 'bad-world.yaml' is invalid (2 errors in it): this "
        "behavior cannot be checked"
    )
    both = invoke("validate", "bad-world.yaml", "uses.yaml")
    assert both.exit_code == 1
    assert both.stderr.splitlines() == [*world_errors, own]  # (the world's errors once)
    assert both.stdout == ""  # (no 'ok' for either)
    alone = invoke("validate", "uses.yaml")
    assert alone.exit_code == 1 and alone.stderr.splitlines() == [*world_errors, own]
    assert [d.render() for d in roombactl.validate("uses.yaml")] == [*world_errors, own]


# -- 4. a start pose inside an obstacle --------------------------------------------------

DEN = """\
kind: world
name: den
room: {width: 4, height: 3}
obstacles:
  - {type: rectangle, name: sofa, center: [2, 1.5], size: [1, 1]}
  - {type: circle, center: [3.3, 0.7], radius: 0.3}
starts:
  default: {x: 2, y: 1.5}
  couch: {x: 3.3, y: 0.7}
  edge: {x: 2.5, y: 1.5}
"""
IN_THE_BIN = """\
kind: fsm
name: in-the-bin
world: {name: bins, room: {width: 4, height: 3}, obstacles: [{type: circle, name: bin, center: [1, 1], radius: 0.4}]}
robot: {start: {x: 1.1, y: 1}}
initial: A
states:
  A:
    drive: {linear: 0.1, angular: 0}
"""


def test_a_start_inside_an_obstacle_says_so_where_the_start_is(tmp_path):
    """It said 'would overlap obstacle 'sofa' (clearance 0.000 m)', as if it were beside it."""
    den, bin_ = tmp_path / "den.yaml", tmp_path / "bin.yaml"
    den.write_text(DEN, encoding="utf-8")
    bin_.write_text(IN_THE_BIN, encoding="utf-8")
    result = invoke("validate", str(den), str(bin_))
    assert result.exit_code == 1
    assert result.stderr.splitlines() == [
        f"{den}:8:12: starts.default: the start (2, 1.5) lies inside obstacle 'sofa'",
        f"{den}:9:10: starts.couch: the start (3.3, 0.7) lies inside obstacle 1",  # (unnamed)
        # On its edge, the start is not inside: the robot overlaps it.
        f"{den}:10:9: starts.edge: the robot (radius 0.17 m) at (2.5, 1.5) would overlap "
        "obstacle 'sofa' (clearance 0.000 m)",
        f"{bin_}:4:16: robot.start: in world 'bins': the start (1.1, 1) lies inside obstacle 'bin'",
    ]
