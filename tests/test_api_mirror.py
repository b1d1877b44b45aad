"""The Python API mirrors the command line (trial 67): what an option does, a parameter
does (engine=, coverage=False, every=, zoom=, checkpoints=, RunResult.to_json); its
errors are RoombactlErrors (an unwritable output, a missing file) named by the
parameter; a Prepared is taken where a path is, and said in a few words."""

from __future__ import annotations

import importlib.util
import json

import pytest
import roombactl
from click.testing import CliRunner
from roombactl.cli import main

FSM = "behaviors/fsm.yaml"
BT = "behaviors/bt.yaml"


def api_error(call, *args, **options) -> str:
    with pytest.raises(roombactl.UsageError) as raised:
        call(*args, **options)
    return str(raised.value)


# -- #8: outputs ---------------------------------------------------------------------------


def test_plot_to_a_missing_folder_is_a_usage_error_before_the_run():
    message = api_error(roombactl.plot, FSM, duration=1, output="/nonexist/x.png")
    assert message == "output='/nonexist/x.png': cannot write: no such folder"


def test_plot_writes_its_picture(tmp_path):
    out = tmp_path / "p.png"
    roombactl.plot(FSM, duration=1, output=out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["p.png"]  # no temporary file left


def test_output_error_is_exported_and_a_roombactl_error():
    assert "OutputError" in roombactl.__all__
    assert issubclass(roombactl.OutputError, roombactl.RoombactlError)


def test_test_junit_to_a_missing_folder_is_a_usage_error_before_the_runs():
    message = api_error(roombactl.test, "behaviors/specs/fsm.spec.yaml", junit="/nonexist/j.xml")
    assert message == "junit='/nonexist/j.xml': cannot write: no such folder"


# -- #15: a missing file is a usage error naming the parameter, as the CLI's ----------------


@pytest.mark.parametrize(
    ("call", "args", "extra", "named"),
    [
        ("run", ("nope.yaml",), {}, "path='nope.yaml'"),
        ("trace", ("nope.yaml",), {}, "path='nope.yaml'"),
        ("plot", ("nope.yaml",), {}, "path='nope.yaml'"),
        ("plot", ("nope.jsonl",), {}, "path='nope.jsonl'"),
        ("prepare", ("nope.yaml",), {}, "path='nope.yaml'"),
        ("compile", ("nope.yaml",), {}, "path='nope.yaml'"),
        ("graph", ("nope.yaml",), {}, "path='nope.yaml'"),
        ("sweep", ("nope.yaml",), {"vary": {"X": "1,2"}}, "path='nope.yaml'"),
        ("validate", (["nope.yaml"],), {}, "paths[0]='nope.yaml'"),
        ("validate", ("nope.yaml",), {}, "paths='nope.yaml'"),
        ("compare", ([FSM, "nope.yaml"],), {}, "paths[1]='nope.yaml'"),
    ],
)
def test_a_missing_file_is_a_usage_error_naming_the_parameter(call, args, extra, named):
    assert api_error(getattr(roombactl, call), *args, **extra) == f"{named}: no such file"


def test_test_takes_folders_and_says_a_missing_path_is_neither():
    assert api_error(roombactl.test, "nope") == "paths='nope': no such file or folder"
    assert api_error(roombactl.test, ["behaviors", "nope"]) == (
        "paths[1]='nope': no such file or folder"
    )


def test_a_folder_given_for_a_file_is_a_usage_error(tmp_path):
    message = api_error(roombactl.validate, [tmp_path])
    assert message == f"paths[0]={tmp_path!r}: is a directory, not a file"


# -- #16: a Prepared is taken where it makes sense, and said in a few words ----------------

PREPARED = "<Prepared 'roomba-lab-fsm' (behaviors/fsm.yaml) in 'lab'>"


def test_a_prepared_says_its_name_file_and_world_in_a_few_words():
    assert repr(roombactl.prepare(FSM)) == PREPARED


def test_compare_takes_prepared_behaviors_among_paths_with_their_own_constants():
    fast = roombactl.prepare(FSM, overrides={"FORWARD_SPEED": 0.2})
    found = roombactl.compare([fast, BT], seeds="0-1", duration=5, engine="python")
    rows = found.to_json()["behaviors"]
    assert [(r["file"], r["set"], r["runs"]) for r in rows] == [
        ("behaviors/fsm.yaml", {"FORWARD_SPEED": "0.2"}, 2),
        ("behaviors/bt.yaml", {}, 2),
    ]
    again = roombactl.compare([FSM, BT], seeds="0-1", duration=5, engine="python",
                              overrides={"FORWARD_SPEED": 0.2})  # fmt: skip
    assert again.to_json()["behaviors"][0] == rows[0]


def test_a_prepared_with_overrides_or_world_is_refused_not_ignored():
    prepared = roombactl.prepare(FSM)
    assert api_error(roombactl.compare, [BT, prepared], world="apartment") == (
        f"paths[1]={PREPARED}: a Prepared has its constants and world already; "
        "give world= to prepare() instead"
    )
    assert api_error(roombactl.run, prepared, overrides={"FORWARD_SPEED": 1}) == (
        f"path={PREPARED}: a Prepared has its constants and world already; "
        "give overrides= to prepare() instead"
    )


def test_graph_and_compile_take_a_prepared():
    prepared = roombactl.prepare(BT, world="apartment")
    assert roombactl.graph(prepared, format="text").text == roombactl.graph(BT, format="text").text
    assert roombactl.compile(prepared) == roombactl.compile(BT, world="apartment")


def test_sweep_refuses_a_prepared_in_a_few_words():
    message = api_error(roombactl.sweep, roombactl.prepare(FSM), vary={"FORWARD_SPEED": "0.1,0.2"})
    assert message == (
        f"path={PREPARED}: a sweep prepares every grid point from the file itself: give its "
        "path, and the constants it fixes as overrides="
    )


# -- #7: what the CLI's options do, the API's parameters do --------------------------------

NUMBA = importlib.util.find_spec("numba") is not None


def _without_timings(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in WALL}


WALL = {"wall_time", "real_time_factor", "steps_per_second"}


def test_run_result_to_json_is_what_run_json_prints():
    cli = CliRunner().invoke(main, ["run", FSM, "--duration", "20", "--seed", "3", "--json",
                                    "--engine", "python"])  # fmt: skip
    assert cli.exit_code == 0, cli.output
    result = roombactl.run(FSM, duration=20, seed=3, coverage=True, diagnostics=True)
    printed = json.loads(json.dumps(result.to_json(), indent=2))
    assert _without_timings(printed) == _without_timings(json.loads(cli.output))
    assert printed["bumps"] == result.bumps and "coverage" in printed


@pytest.mark.skipif(not NUMBA, reason="needs the [fast] extra")
def test_compare_on_the_fast_engine_gives_the_python_engine_s_figures():
    python = roombactl.compare([FSM, BT], seeds="0-2", duration=30, engine="python")
    fast = roombactl.compare([FSM, BT], seeds="0-2", duration=30, engine="fast")
    assert (python.settings.engine, fast.settings.engine) == ("python", "fast")
    assert fast.to_json() == python.to_json()


@pytest.mark.skipif(not NUMBA, reason="needs the [fast] extra")
def test_sweep_on_the_fast_engine_gives_the_python_engine_s_figures():
    vary = {"MOVE_FORWARD_TIME": "1,3"}
    python = roombactl.sweep(FSM, vary=vary, seeds="0-1", duration=20, engine="python")
    fast = roombactl.sweep(FSM, vary=vary, seeds="0-1", duration=20, engine="fast")
    assert fast.to_json() == python.to_json()


def test_compare_and_sweep_default_to_auto_as_the_cli():
    import inspect

    for call in (roombactl.compare, roombactl.sweep):
        assert inspect.signature(call).parameters["engine"].default == "auto"
    assert inspect.signature(roombactl.run).parameters["engine"].default == "python"


def test_fast_without_numba_is_named_as_the_api_names_it(monkeypatch):
    from roombactl.sim import fastpath

    monkeypatch.setattr(fastpath, "available", lambda: False)
    assert api_error(roombactl.compare, [FSM], seeds="0", duration=1, engine="fast") == (
        "engine='fast' needs numba: pip install 'roombactl[fast]' (or use engine='python')"
    )
    found = roombactl.compare([FSM], seeds="0", duration=1)  # auto: CPython, quietly
    assert found.settings.engine == "python"


def test_compare_without_coverage_as_no_coverage():
    found = roombactl.compare([FSM], seeds="0-1", duration=10, coverage=False, engine="python")
    payload = found.to_json()
    assert (payload["coverage"], payload["cell"], payload["checkpoints"]) == (False, None, [])
    assert payload["behaviors"][0]["coverage"] == {}
    assert api_error(roombactl.compare, [FSM], coverage=False, checkpoints=[5]) == (
        "checkpoints=[5]: reports coverage: it needs coverage=True"
    )
    assert api_error(roombactl.compare, [FSM], coverage=False, cell=0.05) == (
        "cell=0.05: sizes coverage's cells: it needs coverage=True"
    )


def test_trace_every_keeps_one_row_every_s_seconds():
    rows = roombactl.trace(FSM, duration=3, every=0.5)
    assert [row.t for row in rows] == pytest.approx([0.0, 0.5, 1.0, 1.5, 2.0, 2.5])
    every_step = roombactl.trace(FSM, duration=3)
    assert rows == every_step[::30]  # (dt = 1/60 s: a row every 30 steps)


def test_plot_checkpoints_mark_the_coverage_curve_only():
    roombactl.plot(FSM, duration=5, kind="coverage", checkpoints=[2])
    assert api_error(roombactl.plot, FSM, duration=5, checkpoints=[2]) == (
        "checkpoints=[2]: marks checkpoints on the coverage curve: it applies to "
        "kind='coverage' only"
    )


def test_plot_zoom_frames_the_path_or_the_room():
    def x_span(figure) -> float:
        low, high = figure.axes[0].get_xlim()
        return high - low

    room = roombactl.plot(FSM, duration=5, window=(1, 3), zoom=False)
    zoomed = roombactl.plot(FSM, duration=5, window=(1, 3), zoom=True)
    default = roombactl.plot(FSM, duration=5, window=(1, 3))
    assert x_span(zoomed) < x_span(room)
    assert x_span(default) == x_span(zoomed)  # (a window zooms unless told not to)


# -- #17: window= takes --window's text ----------------------------------------------------


def test_plot_window_takes_the_cli_s_start_end_text():
    def x_span(figure) -> float:
        low, high = figure.axes[0].get_xlim()
        return high - low

    text = roombactl.plot(FSM, duration=5, window="1:3")
    assert x_span(text) == x_span(roombactl.plot(FSM, duration=5, window=(1, 3)))
    open_ended = roombactl.plot(FSM, duration=5, window="1:")
    assert x_span(open_ended) == x_span(roombactl.plot(FSM, duration=5, window=(1, 5)))
    assert api_error(roombactl.plot, FSM, window="5:1") == (
        "window='5:1': the window needs 0 <= START < END"
    )
    assert api_error(roombactl.plot, FSM, window="0-5") == (
        "window='0-5': expected START:END in seconds, e.g. 3:25"
    )


# -- a saved trace is drawn as it was -------------------------------------------------------


@pytest.mark.parametrize("option", [{"duration": 5}, {"seed": 3}, {"overrides": {"X": "1"}}])
def test_plot_of_a_saved_trace_refuses_what_only_a_behavior_takes(tmp_path, option):
    """As `plot trace.jsonl --duration/--seed/--set` is a usage error, never ignored (the
    API drew the trace as it was, silently)."""
    trace = tmp_path / "t.jsonl"
    result = CliRunner().invoke(main, ["trace", FSM, "--duration", "2", "--format", "jsonl",
                                       "-o", str(trace)])  # fmt: skip
    assert result.exit_code == 0
    ((name, value),) = option.items()
    assert api_error(roombactl.plot, str(trace), **option) == (
        f"{name}={value!r}: a saved trace is drawn as it was: duration=, seed= and overrides= "
        "apply to behavior files only"
    )
    assert type(roombactl.plot(str(trace))).__name__ == "Figure"


def test_plot_refuses_a_window_after_the_runs_end_as_the_cli_does():
    """--window 20:30 on a 10 s run is a usage error; window=(20, 30) drew an empty
    picture (helper-71's note). One rule for both: PlotData.late_window."""
    result = CliRunner().invoke(main, ["plot", FSM, "--duration", "10", "--window", "20:30",
                                       "-o", "x.png"])  # fmt: skip
    assert result.exit_code == 2
    said = "starts at 20 s, after the run's end (10 s)"
    assert result.output.splitlines()[-1] == f"Error: Invalid value for --window: {said}"
    assert api_error(roombactl.plot, FSM, duration=10, window=(20, 30)) == (
        f"window=(20, 30): {said}"
    )
    assert api_error(roombactl.plot, FSM, duration=10, window="20:30") == f"window='20:30': {said}"
