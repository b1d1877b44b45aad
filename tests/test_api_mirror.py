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
