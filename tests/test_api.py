"""The top-level API: ``import roombactl`` mirrors the command line."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest
import roombactl
from click.testing import CliRunner
from roombactl.cli import main

FSM = "behaviors/fsm.yaml"
BT = "behaviors/bt.yaml"


def test_the_public_names_are_declared_and_all_resolve():
    assert sorted(roombactl.__all__) == sorted(["__version__", *roombactl._LAZY])
    for name in roombactl.__all__:
        assert getattr(roombactl, name) is not None
    assert callable(roombactl.Controller.from_file)
    with pytest.raises(AttributeError, match="no attribute 'nothing_here'"):
        _ = roombactl.nothing_here  # type: ignore[attr-defined]


@pytest.mark.parametrize(
    "module",
    [
        "roombactl.sim.api",
        "roombactl.sim.trace_rows",
        "roombactl.sim.api_commands",
        "roombactl.engine.options",
        "roombactl.engine.runtime",
        "roombactl.engine.library",
        "roombactl.engine.errors",
        "roombactl.sim.extension_sensors",
        "roombactl.sim.observe.notebook",
    ],
)
def test_public_modules_declare_all(module):
    import importlib

    mod = importlib.import_module(module)
    assert mod.__all__ and all(hasattr(mod, name) for name in mod.__all__)


def test_importing_roombactl_loads_nothing_heavy():
    code = (
        "import sys, roombactl; "
        "print(sorted(m for m in ('pydantic', 'numpy', 'rich', 'click', 'roombactl.sim.api') "
        "if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_validate_returns_every_diagnostic():
    found = roombactl.validate(["tests/fixtures/broken_fsm.yaml", FSM])
    assert found and all(d.file == "tests/fixtures/broken_fsm.yaml" for d in found)
    assert found[0].render() == (
        "tests/fixtures/broken_fsm.yaml:5:6: constants.B: constants form a cycle: B -> C -> B"
    )
    with pytest.raises(roombactl.BehaviorFileError):
        roombactl.prepare("tests/fixtures/broken_fsm.yaml")


def test_one_path_is_one_file_as_text_or_a_path_object():
    """validate("a.yaml") once checked "a", ".", "y", ... one letter at a time."""
    from pathlib import Path

    broken = "tests/fixtures/broken_fsm.yaml"
    listed = roombactl.validate([broken])
    assert roombactl.validate(broken) == listed == roombactl.validate(Path(broken))
    assert roombactl.validate([Path(broken), FSM]) == listed
    by_path = roombactl.run(Path(FSM), duration=2)
    assert by_path.final_pose == roombactl.run(FSM, duration=2).final_pose
    one = roombactl.compare(FSM, seeds="0-1", duration=2)
    assert one.to_json() == roombactl.compare([Path(FSM)], seeds="0-1", duration=2).to_json()


def test_overrides_may_be_numbers():
    as_text = roombactl.run(FSM, duration=5, overrides={"FORWARD_SPEED": "0.3"})
    as_number = roombactl.run(FSM, duration=5, overrides={"FORWARD_SPEED": 0.3})
    assert as_number.final_pose == as_text.final_pose
    assert as_number.final_pose != roombactl.run(FSM, duration=5).final_pose


def test_numpy_numbers_are_numbers_to_the_api():
    """np.float64(0.3) became the text `np.float64(0.3)` (repr), an expression refused."""
    np = pytest.importorskip("numpy")
    as_text = roombactl.run(FSM, duration=5, seed=3, overrides={"FORWARD_SPEED": "0.3"})
    as_numpy = roombactl.run(FSM, duration=5, seed=np.int64(3),
                             overrides={"FORWARD_SPEED": np.float64(0.3)})  # fmt: skip
    assert as_numpy.final_pose == as_text.final_pose
    listed = roombactl.compare(FSM, seeds=[0, 1], duration=2).to_json()
    assert roombactl.compare(FSM, seeds=np.arange(2), duration=2).to_json() == listed


def test_the_apis_plot_window_end_is_checked_as_a_duration():
    with pytest.raises(roombactl.UsageError) as raised:
        roombactl.plot(FSM, window=(0, 1e-4))
    assert str(raised.value) == (
        "window=(0, 0.0001): END 0.0001 s is shorter than one step (dt = 0.0166667 s)"
    )


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"duration": -5}, "duration=-5: must be greater than 0 and at most 1e+06 s, got -5"),
        ({"duration": 0}, "duration=0: must be greater than 0 and at most 1e+06 s, got 0"),
        ({"duration": math.nan}, "duration=nan: must be a finite number of seconds, got nan"),
        ({"duration": 2e6}, "duration=2000000.0: must be greater than 0 and at most 1e+06 s, "
                            "got 2e+06"),
        ({"duration": 0.001}, "duration=0.001: 0.001 s is shorter than one step "
                              "(dt = 0.0166667 s)"),
        ({"seed": -1}, "seed=-1: must be from 0 to 9223372036854775807, got -1"),
        ({"seed": 2**63}, "seed=9223372036854775808: must be from 0 to 9223372036854775807, "
                          "got 9223372036854775808"),
        ({"seed": 1.5}, "seed=1.5: must be a whole number"),
    ],
)  # fmt: skip
@pytest.mark.parametrize("call", ["run", "trace", "compare"])
def test_the_api_refuses_the_durations_and_seeds_the_cli_refuses(call, options, message):
    """A negative duration once ran for 0 s, NaN raised a bare ValueError, seed -1 ran."""
    if call == "compare":
        if "seed" in options:
            options = {"seeds": [options["seed"]]}
        elif options["duration"] == 0.001:
            pytest.skip("compare checks each file's dt as it runs it")
    with pytest.raises(roombactl.UsageError) as raised:
        getattr(roombactl, call)(FSM if call != "compare" else [FSM], **options)
    assert str(raised.value) == message


def test_trace_rows_are_the_csv_trace():
    rows = roombactl.trace(FSM, duration=2, seed=3)
    csv = CliRunner().invoke(
        main, ["trace", FSM, "--duration", "2", "--seed", "3", "--format", "csv"]
    )
    lines = csv.stdout.splitlines()
    assert lines[0].split(",") == list(roombactl.TraceRow._fields)
    assert len(lines) - 1 == len(rows)
    for line, row in zip(lines[1:], rows, strict=True):
        cells = line.split(",")
        assert int(cells[0]) == row.step and cells[8] == row.active
        assert [float(c) for c in cells[1:7]] == [row.t, row.x, row.y, row.theta, row.v, row.w]
        assert (cells[7] == "true") == row.bumper


COUNTS = """\
kind: fsm
name: counts
sim: {dt: 0.5}
variables: {seq: 0, step: 0, _n: 0}
initial: A
states:
  A:
    on_enter: {seq: seq + 1, step: step + 2, _n: _n + 3}
    drive: {linear: 0.1}
    transitions: [{when: t > 0.7, to: A}]
"""


def test_trace_rows_with_variables_are_trace_rows_with_named_fields(write):
    """With variables= the rows were plain tuples: row.active raised AttributeError."""
    import pickle

    path = write(COUNTS)
    rows = roombactl.trace(path, duration=2, variables=["seq"])
    plain = roombactl.trace(path, duration=2)
    assert type(plain[0]) is roombactl.TraceRow
    row = rows[2]  # A re-entered at t = 1 (its timer passed 0.7 on step 2)
    assert isinstance(row, roombactl.TraceRow)
    assert row._fields == (*roombactl.TraceRow._fields, "seq")
    assert (row.step, row.t, row.active, row.seq) == (2, 1.0, "A", 2)
    assert tuple(row[:9]) == tuple(plain[2])
    assert repr(row).startswith("TraceRow(step=2, t=1.0, ") and repr(row).endswith("seq=2.0)")
    assert pickle.loads(pickle.dumps(row)) == row
    # A name that repeats a column or an earlier variable, or begins with _, gets
    # namedtuple's positional name: its value stays row[N].
    row = roombactl.trace(path, duration=2, variables=["step", "seq", "_n", "seq"])[2]
    assert row._fields[9:] == ("_9", "seq", "_11", "_12")
    assert (row.step, row._9, row.seq, row._11, row._12) == (2, 4, 2, 6, 2)


def test_run_result_repr_is_one_short_line_and_html_is_the_summary():
    result = roombactl.run(FSM, seed=1, duration=600, coverage=True, diagnostics=True)
    text = repr(result)
    assert text == (
        f"<RunResult roomba-lab-fsm (fsm), world lab, seed 1, 600 s, {result.bumps} bumps, "
        f"{result.distance:.2f} m, coverage {result.extras['coverage']['percent']:.1f} %>"
    )
    html = result._repr_html_()
    total = result.steps
    for i, name in enumerate(result.names):
        share = f"{100 * result.occupancy[i] / total:.1f} %"
        assert f"<tr><td>{name}</td><td style='text-align:right'>{result.entries[i]}</td>" in html
        assert share in html
    assert f"<td>{result.bumps}</td>" in html


def test_compare_gives_the_figures_of_the_cli():
    """to_json() is compare --json as text: it held seeds, duration and the figures only,
    and as a dict its "duration": 30 equalled the command's 30.0 (the numbers are ints)."""
    got = roombactl.compare([FSM, BT], seeds="0-1", duration=30, cell=1, checkpoints=[10])
    args = ["compare", FSM, BT, "--seeds", "0-1", "--duration", "30", "--cell", "1",
            "--coverage-at", "10", "--json", "-j", "1"]  # fmt: skip
    cli = CliRunner().invoke(main, args)
    assert cli.exit_code == 0, cli.output
    assert json.dumps(got.to_json(), indent=2) + "\n" == cli.stdout
    assert '"duration": 30.0,' in cli.stdout and '"cell": 1.0,' in cli.stdout
    want = json.loads(cli.stdout)["behaviors"]
    assert [row.to_json() for row in got.rows] == want
    assert repr(got) == "<Comparison of roomba-lab-fsm, roomba-lab-bt over 2 seeds, 30 s each>"
    assert "roomba-lab-bt" in got._repr_html_()
    with pytest.raises(roombactl.BehaviorFileError):
        roombactl.compare(["tests/fixtures/broken_fsm.yaml"], seeds=[0])


def test_plot_returns_a_figure_that_pyplot_does_not_keep(tmp_path):
    import matplotlib.pyplot as plt
    from matplotlib.figure import Figure

    before = plt.get_fignums()
    out = tmp_path / "p.png"
    fig = roombactl.plot(FSM, kind="timeline", duration=20, output=str(out))
    assert isinstance(fig, Figure) and plt.get_fignums() == before
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    jpg = str(tmp_path / "p.jpg")
    with pytest.raises(roombactl.UsageError) as raised:
        roombactl.plot(FSM, duration=1, output=jpg)
    assert str(raised.value) == f"output={jpg!r}: must end in .png or .svg"


class MyRobot:
    """A robot of one's own: sensors as attributes, a velocity actuator."""

    def __init__(self) -> None:
        self.x = self.y = self.theta = 0.0
        self.bumper = False
        self.commands: list[tuple[float, float]] = []

    def set_velocity(self, linear: float, angular: float) -> None:
        self.commands.append((linear, angular))


def test_controller_from_file_with_overrides_drives_a_robot():
    robot = MyRobot()
    controller = roombactl.Controller.from_file(FSM, overrides={"MOVE_FORWARD_TIME": 1.0})
    assert controller.sensors == ("bumper",)
    active = [controller.tick(robot, k / 60) for k in range(120)]
    assert robot.commands[0] == (0.5, 0.0)
    switch = active.index("MoveInSpiral")
    assert active[:switch] == ["MoveForward"] * switch
    assert math.isclose(switch / 60, 1.0, abs_tol=2 / 60)  # t > MOVE_FORWARD_TIME, ~1 s
    robot.bumper = True
    assert controller.tick(robot, 2.0) == "GoBack" and robot.commands[-1] == (-0.1, 0.0)


def test_controller_from_file_reports_bad_files_and_overrides(write):
    with pytest.raises(roombactl.BehaviorFileError, match="unknown state 'MoveForwrd'"):
        roombactl.Controller.from_file("tests/fixtures/broken_fsm.yaml")
    with pytest.raises(roombactl.UsageError, match="NO_SUCH"):
        roombactl.Controller.from_file(FSM, overrides={"NO_SUCH": 1})


def test_controller_seed_drives_the_draws():
    def turn_times(seed: int) -> list[str]:
        robot, controller = MyRobot(), roombactl.Controller.from_file(FSM, seed=seed)
        robot.bumper = True
        seen = []
        for k in range(400):
            seen.append(controller.tick(robot, k / 60))
            robot.bumper = False
        return seen

    assert turn_times(1) == turn_times(1)
    assert turn_times(1) != turn_times(2)


def _shipped(prepared):
    """A Prepared as an executor ships it: cloudpickle (Dask's scatter) when installed,
    else a copy (both go through __getstate__)."""
    import copy

    try:
        import cloudpickle
    except ImportError:
        return copy.copy(prepared)
    return cloudpickle.loads(cloudpickle.dumps(prepared))


def test_a_prepared_behavior_is_compiled_once_per_events_flag(monkeypatch):
    """Runs of one Prepared over many seeds compile it once (2-3 ms a call); a pickled
    copy, or one with another behavior (dataclasses.replace), starts without it."""
    import dataclasses

    from roombactl.sim import api

    calls: list[bool] = []
    real = api.compile_behavior

    def counted(behavior, *, events=False):
        calls.append(events)
        return real(behavior, events=events)

    monkeypatch.setattr(api, "compile_behavior", counted)
    prepared = api.prepare("behaviors/fsm.yaml")
    first = [api.run(prepared, seed=s, duration=2, engine="python") for s in range(3)]
    assert calls == [False]
    assert prepared.compiled() is prepared.compiled()
    prepared.compiled(events=True)
    assert calls == [False, True]
    copy = _shipped(prepared)
    assert copy._compiled == {} and copy.behavior.name == prepared.behavior.name
    again = [api.run(copy, seed=s, duration=2, engine="python") for s in range(3)]
    assert [r.final_pose for r in again] == [r.final_pose for r in first]
    other = dataclasses.replace(prepared, behavior=dataclasses.replace(prepared.behavior, dt=0.05))
    assert other._compiled == {} and other.compiled().behavior.dt == 0.05


def test_a_run_results_str_is_the_summary_the_command_prints(tmp_path):
    """A plain script's print(result) shows what `roombactl run` shows (trial 83 #8): the
    same lines but the wall time's; repr stays the one line; one bump is '1 bump'."""
    from click.testing import CliRunner
    from roombactl.cli import main

    result = roombactl.run(FSM, seed=0, duration=60, coverage=True, diagnostics=True)
    cli = CliRunner().invoke(main, ["run", FSM, "--seed", "0", "--duration", "60"])
    assert cli.exit_code == 0, cli.output

    def lines(text: str) -> list[str]:
        return [line for line in text.splitlines() if "wall time" not in line]

    assert lines(str(result)) == lines(cli.stdout.rstrip("\n"))
    assert "MoveInSpiral" in str(result) and "\n" not in repr(result)
    assert result.bumps == 1 and ", 1 bump, " in repr(result)


def test_a_heading_a_hair_below_zero_reads_zero_degrees():
    from roombactl.sim.observe.summary import format_pose

    assert format_pose(1.0, 2.0, -1e-12) == "x = 1.000, y = 2.000, θ = 0.0°"
    assert format_pose(1.0, 2.0, -0.01).endswith("θ = -0.6°")
