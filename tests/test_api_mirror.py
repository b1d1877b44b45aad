"""The Python API mirrors the command line (trial 67): what an option does, a parameter
does (engine=, coverage=False, every=, zoom=, checkpoints=, RunResult.to_json); its
errors are RoombactlErrors (an unwritable output, a missing file) named by the
parameter; a Prepared is taken where a path is, and said in a few words."""

from __future__ import annotations

import pytest
import roombactl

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
