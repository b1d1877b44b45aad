"""Coverage's option ranges (trial 73): a checkpoint has a documented range (0 to 1e6 s),
refused alike by every command and every API function that takes checkpoints; a time past
the float range never reaches the step-count rounding (it raised OverflowError, a
traceback, in both engines and in the forked worker); a --vary range whose values
overflow is refused as the range written; a room inside the documented range runs with
coverage on (the default cell coarsened to fit)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import roombactl
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.sim.api import prepare, run
from roombactl.sim.coverage import tracker_for
from roombactl.sim.coverage_worker import BackgroundCoverage

FSM = "behaviors/fsm.yaml"
CHECKPOINT_RANGE = "must be from 0 to 1e+06 s"


def invoke(*args: str):
    return CliRunner().invoke(main, list(args))


def error_line(result) -> str:
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    (line,) = [line for line in result.output.splitlines() if line.startswith("Error: ")]
    return line.removeprefix("Error: ")


@pytest.mark.parametrize(
    "command",
    [
        ["run", FSM],
        ["plot", FSM, "--kind", "coverage", "-o", "never.png"],
        ["compare", FSM, "--seeds", "0"],
        ["sweep", FSM, "--vary", "GO_BACK_TIME=1,2", "--seeds", "0"],
    ],
)
@pytest.mark.parametrize("value", ["1e308", "1000001", "-1"])
def test_coverage_at_out_of_range_is_a_usage_error(command, value, tmp_path, monkeypatch):
    """1e308 crashed (OverflowError) in run and plot; compare and sweep took it."""
    monkeypatch.chdir(tmp_path)  # plot -o must write nothing anywhere else
    args = [str(Path(__file__).parents[1] / FSM) if a == FSM else a for a in command]
    result = invoke(*args, "--duration", "5", "--coverage-at", f"10,{value}")
    assert error_line(result) == (
        f"Invalid value for --coverage-at: checkpoint '{value}' {CHECKPOINT_RANGE}, got {value}"
        if value != "1e308"
        else f"Invalid value for --coverage-at: checkpoint '1e308' {CHECKPOINT_RANGE}, got 1e+308"
    )
    assert not (tmp_path / "never.png").exists()


def test_a_checkpoint_after_the_end_keeps_its_warning():
    result = invoke("run", FSM, "--duration", "5", "--coverage-at", "1e6", "--json")
    assert result.exit_code == 0, result.output
    assert "warning: --coverage-at 1e+06: after the run's end (5 s), no figure" in result.output


@pytest.mark.parametrize(
    "at", [1e308, 10**400, 1e6 + 1, float("inf")], ids=["1e308", "10**400", "1e6+1", "inf"]
)
@pytest.mark.parametrize("call", ["run", "plot", "compare", "sweep"])
def test_checkpoints_out_of_range_are_a_usage_error_in_the_api(call, at, tmp_path):
    options = {"duration": 5, "checkpoints": [10, at]}
    if call == "run":
        options["coverage"] = True
    if call == "plot":
        options.update(kind="coverage", output=str(tmp_path / "never.png"))
    if call in ("compare", "sweep"):
        options["seeds"] = "0"
    if call == "sweep":
        options["vary"] = {"GO_BACK_TIME": [1, 2]}
    with pytest.raises(roombactl.UsageError) as raised:
        getattr(roombactl, call)(FSM, **options)
    message = str(raised.value)
    assert message.startswith("checkpoints[1]=")
    assert message.endswith(
        {1e308: "got 1e+308", 10**400: "got inf", 1e6 + 1: "got 1000001", float("inf"): "got inf"}[
            at
        ]
    )
    assert f": {CHECKPOINT_RANGE}, got " in message
    assert not (tmp_path / "never.png").exists()


def test_a_checkpoint_past_the_float_range_is_never_reached_by_either_tracker():
    """The trackers themselves (specs and plots make them without the option's check):
    round(1e308 / dt) raised OverflowError; in the forked worker it printed the traceback."""
    prepared = prepare(FSM)
    for tracker in (
        tracker_for(prepared, cell=0.01, checkpoints=[2, 1e308]),
        BackgroundCoverage(prepared, cell=0.01, checkpoints=[2, 1e308]),
    ):
        result = run(prepared, duration=5, seed=1, hook=tracker, record_poses=True)
        summary = tracker.attach(result)
        assert summary["checkpoints"]["1e+308"] is None
        assert summary["checkpoints"]["2"] > 0


def test_the_compiled_loop_never_reaches_a_checkpoint_past_the_float_range():
    pytest.importorskip("numba")
    from roombactl.sim.fastpath import engine as fast

    prepared = prepare(FSM)
    (result,) = fast.run_chunk(prepared, [1], duration=5, cell=0.01, checkpoints=[2, 1e308])
    expected = tracker_for(prepared, cell=0.01, checkpoints=[2, 1e308])
    run(prepared, duration=5, seed=1, hook=expected, record_poses=True)
    assert result.extras["coverage"]["checkpoints"] == expected.finish()["checkpoints"]


def test_the_worker_answers_with_its_error_and_prints_no_traceback(capfd):
    """An error in the forked worker printed multiprocessing's traceback and left the
    parent with a bare EOFError: now the parent raises the worker's error."""
    prepared = prepare(FSM)
    worker = BackgroundCoverage(prepared, cell=0.0, checkpoints=[2])  # a cell of 0: refused
    result = run(prepared, duration=30, seed=1, hook=worker, record_poses=True)
    with pytest.raises(ValueError, match="cell size must be a positive number of metres"):
        worker.attach(result)
    captured = capfd.readouterr()
    assert "Traceback" not in captured.err + captured.out


# -- --vary ------------------------------------------------------------------------------


def test_a_vary_range_whose_values_overflow_is_refused_as_written():
    """-1e308:1e308:3 said '--set X=nan: nan is not a number' (LAST - FIRST overflowed)."""
    result = invoke(
        "sweep", FSM, "--vary", "GO_BACK_TIME=-1e308:1e308:3", "--seeds", "0", "--duration", "1"
    )
    assert error_line(result) == (
        "Invalid value for --vary: GO_BACK_TIME: the 3 values of '-1e308:1e308:3' are not all "
        "finite numbers: LAST - FIRST is too large"
    )
    with pytest.raises(roombactl.UsageError) as raised:
        roombactl.sweep(FSM, vary={"GO_BACK_TIME": "-1e308:1e308:3"}, seeds="0", duration=1)
    assert str(raised.value) == (
        "vary['GO_BACK_TIME']='-1e308:1e308:3': the 3 values of '-1e308:1e308:3' are not all "
        "finite numbers: LAST - FIRST is too large"
    )


# -- rooms too large for 1 cm cells ------------------------------------------------------

HALL = "kind: world\nname: hall\nroom: {width: 100, height: 100}\n"


def hall(tmp_path, width: float = 100) -> str:
    path = tmp_path / "hall.yaml"
    path.write_text(HALL.replace("100", f"{width:g}"), encoding="utf-8")
    return str(path)


def test_the_default_cell_is_fitted_to_the_room():
    """1 cm wherever it fits (every shipped world), else the finest round size that fits:
    a 100 m hall in 1 cm cells is 10^8 cells, more than MAX_CELLS."""
    from roombactl.sim.coverage_options import MAX_CELLS, fitted_cell, grid_shape
    from roombactl.sim.world import load_world, shipped_worlds

    for name in shipped_worlds():
        world = load_world(name)
        assert fitted_cell(world.width, world.height, 1.0) == 0.01, name
    assert fitted_cell(100, 100, 0.17) == 0.02
    assert fitted_cell(100, 100, 0.17, 0.05) == 0.05  # coarser than needed: kept
    assert fitted_cell(10_000, 10_000, 0.17) == 2.0  # the largest room: 1 m is 10^8 cells
    assert fitted_cell(10_000, 10_000, 1.0, 1.0) == 2.0
    assert fitted_cell(20_000, 20_000, 1.0) == 5.0
    assert grid_shape(10_000, 10_000, 0.17, 2.0)[2] <= MAX_CELLS


@pytest.mark.parametrize("engine", ["python", "fast"])
def test_a_room_too_large_for_1_cm_cells_runs_with_coverage(tmp_path, engine):
    """run, plot and compare exited 2 with 'Invalid value for --cell: ... too many to keep'
    though no --cell was given, and no --cell in its range fixed a 10000 m room."""
    if engine == "fast":
        pytest.importorskip("numba")
    world = hall(tmp_path)
    common = ["--world", world, "--duration", "2", "--engine", engine]
    result = invoke("run", FSM, *common)
    assert result.exit_code == 0, result.output
    assert "(2 cm cells)" in result.output
    as_json = invoke("run", FSM, *common, "--json")
    assert json.loads(as_json.output)["coverage"]["cell"] == 0.02
    compared = invoke("compare", FSM, "--seeds", "0", *common, "--json")
    assert compared.exit_code == 0, compared.output
    assert json.loads(compared.output)["cell"] == 0.02
    plotted = invoke("plot", FSM, *common[:4], "--kind", "coverage", "-o", str(tmp_path / "c.png"))
    assert plotted.exit_code == 0, plotted.output
    assert (tmp_path / "c.png").stat().st_size > 0
    largest = invoke("run", FSM, "--world", hall(tmp_path, 10_000), *common[2:], "--json")
    assert largest.exit_code == 0, largest.output
    assert json.loads(largest.output)["coverage"]["cell"] == 2.0


def test_the_api_fits_the_cell_as_the_command_does(tmp_path):
    world = hall(tmp_path)
    result = run(FSM, world=world, duration=2, seed=1, coverage=True)
    assert result.extras["coverage"]["cell"] == 0.02
    compared = roombactl.compare([FSM], world=world, seeds="0", duration=2, engine="python")
    assert compared.to_json()["cell"] == 0.02
    swept = roombactl.sweep(
        FSM, vary={"GO_BACK_TIME": [1, 2]}, world=world, seeds="0", duration=2, engine="python"
    )
    assert swept.to_json()["cell"] == 0.02


def test_both_engines_sweep_the_same_cells_of_a_fitted_grid(tmp_path):
    pytest.importorskip("numba")
    from roombactl.sim.fastpath import engine as fast

    prepared = prepare(FSM, world=hall(tmp_path))
    (compiled,) = fast.run_chunk(prepared, [3], duration=30, cell=0.01, checkpoints=[10])
    tracker = tracker_for(prepared, cell=0.01, checkpoints=[10])
    run(prepared, duration=30, seed=3, hook=tracker, record_poses=True)
    expected = tracker.finish()
    assert expected["cell"] == 0.02
    assert compiled.extras["coverage"] == expected
    assert expected["cleaned_cells"] > 0
