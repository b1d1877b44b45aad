"""A mistake in an input names what the caller gave: the API's parameter (``overrides=``,
``world=``, ...), the CLI's option (``--set``, ``--world``, ...), or a spec's key. The API
once said ``--set NOPE: ...``, to a Python user who never typed ``--set``."""

from __future__ import annotations

import json
import pickle

import pytest
import roombactl
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.engine.inputs import InputError

FSM = "behaviors/fsm.yaml"
WITH_VARIABLES = "behaviors/boustrophedon.yaml"
CONSTANTS = (
    "(constants: MOVE_FORWARD_TIME, MOVE_IN_SPIRAL_TIME, GO_BACK_TIME, FORWARD_SPEED, "
    "BACKWARD_SPEED, INITIAL_RADIUS_SPIRAL, SPIRAL_FACTOR, ANGULAR_SPEED)"
)
SHIPPED = "shipped worlds: apartment, furnished-lab, lab"
CHECKS = (
    "checks: unreachable-state, trap-state, final-has-exit, shadowed-transition, never-true, "
    "timer-equality, command-beyond-limit, unused-constant, unused-variable, "
    "unreachable-child, never-finishes, repeat-never-done, unused-leaf, unused-subtree, "
    "unhandled-failure"
)


def api_error(call, *args, **options) -> str:
    with pytest.raises(roombactl.UsageError) as raised:
        call(*args, **options)
    return str(raised.value)


def cli_error(*args: str) -> str:
    result = CliRunner().invoke(main, list(args))
    assert result.exit_code == 2, result.output
    (line,) = [line for line in result.output.splitlines() if line.startswith("Error: ")]
    return line.removeprefix("Error: ")


# -- overrides= / --set ---------------------------------------------------------------------


@pytest.mark.parametrize("call", ["run", "trace", "prepare", "plot"])
def test_an_unknown_override_names_its_key_in_overrides(call):
    message = api_error(getattr(roombactl, call), FSM, overrides={"NOPE": 1})
    assert message == f"overrides['NOPE']: unknown constant {CONSTANTS}"


def test_every_bad_override_is_named_by_its_key_and_the_value_given():
    message = api_error(
        roombactl.run, FSM, overrides={"NOPE": 1, "FORWARD_SPEED": "1/0", "GO_BACK_TIME": "1e400"}
    )
    assert message == (
        f"overrides['NOPE']: unknown constant {CONSTANTS}; "
        "overrides['FORWARD_SPEED']='1/0': division by zero; "
        "overrides['GO_BACK_TIME']='1e400': must be a finite number, got inf"
    )


def test_compare_and_the_controller_name_overrides_too():
    expected = f"overrides['NOPE']: unknown constant {CONSTANTS}"
    assert api_error(roombactl.compare, [FSM], seeds=[0], duration=1, overrides={"NOPE": 1}) == (
        expected
    )
    assert api_error(roombactl.Controller.from_file, FSM, overrides={"NOPE": 1}) == expected


def test_the_cli_still_names_set():
    assert cli_error("run", FSM, "--set", "NOPE=1", "--set", "FORWARD_SPEED=1/0") == (
        f"--set NOPE: unknown constant {CONSTANTS}; --set FORWARD_SPEED=1/0: division by zero"
    )
    assert cli_error("compare", FSM, "--set", "NOPE=1", "--seeds", "0", "--duration", "1") == (
        f"{FSM}: --set NOPE: unknown constant {CONSTANTS}"
    )


# -- world= / --world -----------------------------------------------------------------------


@pytest.mark.parametrize("call", ["run", "trace", "prepare", "plot"])
def test_a_world_that_names_nothing_is_named_as_world(call):
    message = api_error(getattr(roombactl, call), FSM, world="nowhere")
    assert message == f"world='nowhere': unknown world 'nowhere'; {SHIPPED}"


def test_a_missing_world_file_is_named_as_world_in_compare():
    message = api_error(roombactl.compare, [FSM], seeds=[0], duration=1, world="no/such.yaml")
    assert message == "world='no/such.yaml': world file 'no/such.yaml' not found (looked in no)"


def test_the_cli_still_names_world():
    assert cli_error("run", FSM, "--world", "nowhere") == (
        f"--world: unknown world 'nowhere'; {SHIPPED}"
    )


# -- variables= / --vars --------------------------------------------------------------------


def test_an_unknown_variable_is_named_by_its_place_in_variables():
    message = api_error(roombactl.trace, WITH_VARIABLES, variables=["heading", "nope"])
    assert message.startswith(
        f"variables[1]='nope': {WITH_VARIABLES} has no variable or sensor 'nope'; variables: "
        "heading,"
    )


def test_the_cli_still_names_vars():
    message = cli_error("trace", FSM, "--vars", "nope", "--duration", "1")
    assert message == (
        f"--vars nope: {FSM} has no variable or sensor 'nope'; state variables: turn_time"
    )


# -- engine= / --engine ---------------------------------------------------------------------


def test_variables_on_the_fast_engine_name_engine_and_variables():
    pytest.importorskip("numba")
    message = api_error(
        roombactl.run, WITH_VARIABLES, duration=1, engine="fast", variables=["heading"]
    )
    assert message == "engine='fast': variables needs the Python engine (use engine='python')"


def test_the_cli_still_names_engine_and_vars(tmp_path):
    pytest.importorskip("numba")
    out = str(tmp_path / "t.jsonl")
    message = cli_error("run", WITH_VARIABLES, "--vars", "heading", "--trace-out", out,
                        "--engine", "fast", "--duration", "1")  # fmt: skip
    assert message == "--engine fast: --vars needs the Python engine (use --engine python)"


def test_fast_without_numba_names_engine(monkeypatch):
    from roombactl.sim import fastpath

    monkeypatch.setattr(fastpath, "available", lambda: False)
    assert api_error(roombactl.run, FSM, duration=1, engine="fast") == (
        "engine='fast' needs numba: pip install 'roombactl[fast]' (or use engine='python')"
    )
    assert cli_error("run", FSM, "--duration", "1", "--engine", "fast") == (
        "--engine fast needs numba: pip install 'roombactl[fast]' (or use --engine python)"
    )


# -- ignore= / --ignore ---------------------------------------------------------------------


@pytest.mark.parametrize("call", ["validate", "analyze"])
def test_an_unknown_check_is_named_by_its_place_in_ignore(call):
    message = api_error(getattr(roombactl, call), FSM, ignore=["trap-state", "nope"])
    assert message == f"ignore[1]='nope': unknown check; {CHECKS}"


def test_the_cli_still_names_ignore():
    assert cli_error("validate", FSM, "--ignore", "nope") == (
        f"--ignore nope: unknown check; {CHECKS}"
    )


# -- a saved trace's world ------------------------------------------------------------------


@pytest.fixture
def lost_world(tmp_path):
    """A trace whose header names a world that is not there."""
    trace = tmp_path / "run.jsonl"
    ran = CliRunner().invoke(main, ["run", FSM, "--duration", "1", "--trace-out", str(trace)])
    assert ran.exit_code == 0, ran.output
    head, *rows = trace.read_text(encoding="utf-8").splitlines(keepends=True)
    header = json.loads(head)
    header["world"] = header["world_ref"] = "gone"
    trace.write_text(json.dumps(header) + "\n" + "".join(rows), encoding="utf-8")
    return trace


def test_a_traces_lost_world_says_to_give_it_with_world_and_not_that_world_was_given(lost_world):
    """The trace's own world was blamed on --world (the user gave none), in both."""
    from roombactl.sim.observe.files import TraceError

    why = f"cannot load the trace's world 'gone' (unknown world 'gone'; {SHIPPED})"
    with pytest.raises(TraceError) as raised:
        roombactl.plot(str(lost_world))
    assert str(raised.value) == f"{lost_world}:1:1: (file): {why}; give it with world="
    result = CliRunner().invoke(main, ["plot", str(lost_world), "-o", str(lost_world) + ".png"])
    assert result.exit_code == 1
    assert result.output.strip() == f"{lost_world}:1:1: (file): {why}; give it with --world"


# -- the error itself -----------------------------------------------------------------------


def test_an_input_error_pickles_with_its_naming():
    with pytest.raises(InputError) as raised:
        roombactl.run(FSM, overrides={"NOPE": 1})
    again = pickle.loads(pickle.dumps(raised.value))
    assert str(again) == str(raised.value) and again.bads == raised.value.bads


# -- choices: engine=, kind=, format=, executor= ------------------------------------------


@pytest.mark.parametrize(
    ("call", "options", "message"),
    [
        (roombactl.run, {"engine": "turbo"},
         "engine='turbo': unknown engine; choose from python, fast, auto"),
        (roombactl.run, {"engine": 3}, "engine=3: unknown engine; choose from python, fast, auto"),
        (roombactl.plot, {"kind": "pie"},
         "kind='pie': unknown kind; choose from path, coverage, timeline"),
    ],
)  # fmt: skip
def test_an_unknown_choice_is_a_usage_error_naming_the_parameter(call, options, message):
    """engine='turbo' and kind='pie' raised a bare ValueError, kind only after the run."""
    assert api_error(call, FSM, duration=1, **options) == message


def test_the_cli_offers_the_same_choices():
    assert cli_error("run", FSM, "--engine", "turbo") == (
        "Invalid value for '--engine': 'turbo' is not one of 'python', 'fast', 'auto'."
    )
    assert cli_error("plot", FSM, "--kind", "pie") == (
        "Invalid value for '--kind': 'pie' is not one of 'path', 'coverage', 'timeline'."
    )


# -- numbers: jobs=, cell=, coverage=, checkpoints=, seeds= ---------------------------------


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"jobs": 10**6}, "jobs=1000000: must be from 1 to 256, got 1000000"),
        ({"jobs": -3}, "jobs=-3: must be from 1 to 256, got -3"),
        ({"jobs": 0}, "jobs=0: must be from 1 to 256, got 0"),
        ({"jobs": 1.5}, "jobs=1.5: must be a whole number"),
        ({"jobs": "2"}, "jobs='2': must be a whole number"),
        ({"cell": 5}, "cell=5: must be from 0.001 to 1 m, got 5"),
        ({"checkpoints": [10, -1]}, "checkpoints[1]=-1: must be from 0 to 1e+06 s, got -1"),
        ({"seeds": []}, "seeds=[]: no seeds given"),
        ({"seeds": 5}, "seeds=5: expected seeds as text ('0-9') or a list of them"),
    ],
)
def test_compare_refuses_what_its_options_refuse(options, message):
    """jobs=10**6 and jobs=-3 were accepted (the CLI: 1<=x<=256)."""
    assert api_error(roombactl.compare, [FSM], **{"seeds": "0", "duration": 1, **options}) == (
        message
    )


def test_compare_needs_a_file():
    """compare([]) gave an empty comparison (the CLI: Missing argument 'FILES...')."""
    assert api_error(roombactl.compare, [], seeds="0", duration=1) == "paths=[]: no files given"
    assert api_error(roombactl.validate, []) == "paths=[]: no files given"


def test_the_cli_has_the_same_ranges():
    assert cli_error("compare", FSM, "-j", "300") == (
        "Invalid value for '-j' / '--jobs': 300 is not in the range 1<=x<=256."
    )
    assert cli_error("compare", FSM, "--chunk", "0") == (
        "Invalid value for '--chunk': 0 is not in the range 1<=x<=100000."
    )
    assert cli_error("compare", FSM, "--cell", "5") == (
        "Invalid value for '--cell': 5.0 is not in the range 0.001<=x<=1.0."
    )


def test_runs_cell_sizes_and_checkpoints_are_checked_as_the_clis():
    assert api_error(roombactl.run, FSM, duration=1, coverage=2.0) == (
        "coverage=2.0: must be from 0.001 to 1 m, got 2"
    )
    assert api_error(roombactl.run, FSM, duration=1, coverage=True, checkpoints=["a"]) == (
        "checkpoints[0]='a': must be a number of seconds"
    )
    assert api_error(roombactl.plot, FSM, duration=1, cell=0) == (
        "cell=0: must be from 0.001 to 1 m, got 0"
    )


# -- files: a path parameter given something else -------------------------------------------


@pytest.mark.parametrize(
    ("call", "given", "message"),
    [
        ("trace", 42, "path=42: expected a path (str or pathlib.Path), got int"),
        ("run", None, "path=None: expected a path (str or pathlib.Path), got NoneType"),
        ("prepare", 1.5, "path=1.5: expected a path (str or pathlib.Path), got float"),
        ("analyze", b"x.yaml", "path=b'x.yaml': expected a path (str or pathlib.Path), got bytes"),
        ("plot", 42, "path=42: expected a path (str or pathlib.Path), got int"),
        ("validate", 42, "paths=42: expected a path (str or pathlib.Path), got int"),
        ("compare", [FSM, 3], "paths[1]=3: expected a path (str or pathlib.Path), got int"),
    ],
)
def test_a_path_parameter_given_no_path_is_a_usage_error_naming_it(call, given, message):
    """roombactl.trace(42) raised os.fspath's bare TypeError."""
    assert api_error(getattr(roombactl, call), given) == message


def test_the_controller_names_its_path_too():
    assert api_error(roombactl.Controller.from_file, 42) == (
        "path=42: expected a path (str or pathlib.Path), got int"
    )


# -- every parameter of the API, given a value of the wrong type ----------------------------

SPEC = "behaviors/specs/fsm.spec.yaml"
ONE_RUN = {"duration": 1}
ONE_SWEEP = {"vary": {"GO_BACK_TIME": "1:2:2"}, "seeds": "0", "duration": 1}
ONE_COMPARE = {"seeds": "0", "duration": 1}
NOT_A_PATH = "expected a path (str or pathlib.Path), got"
NOT_OVERRIDES = "expected a mapping of constant names to values, e.g. {'NAME': 1.5}, got"
FROM = roombactl.Controller.from_file

# (function, its other arguments, the parameter given, the wrong value, the error expected and
# its message). Each once failed deep inside, as a bare TypeError or AttributeError, or was
# taken as it was (full='x' is truthy, Random('x') takes text), or named None as nothing.
WRONG_TYPES = [
    ("validate", (), {}, "paths", 42, roombactl.UsageError, f"paths=42: {NOT_A_PATH} int"),
    ("validate", (FSM,), {}, "warnings", "x", roombactl.UsageError,
     "warnings='x': expected True or False, got str"),
    ("validate", (FSM,), {}, "strict", "x", roombactl.UsageError,
     "strict='x': expected True or False, got str"),
    ("validate", (FSM,), {}, "ignore", 5, roombactl.UsageError,
     "ignore=5: expected a list of check names, got int"),
    ("validate", (FSM,), {}, "ignore", {"trap-state": 1}, roombactl.UsageError,
     "ignore={'trap-state': 1}: expected a list of check names, got dict"),
    ("analyze", (), {}, "path", 42, roombactl.UsageError, f"path=42: {NOT_A_PATH} int"),
    ("analyze", (FSM,), {}, "ignore", None, roombactl.UsageError,
     "ignore=None: expected a list of check names, got NoneType"),
    ("analyze", (FSM,), {}, "strict", "x", roombactl.UsageError,
     "strict='x': expected True or False, got str"),
    ("prepare", (), {}, "path", 42, roombactl.UsageError, f"path=42: {NOT_A_PATH} int"),
    ("prepare", (), {}, "path", SPEC, roombactl.BehaviorFileError,  # (a file's content)
     f"{SPEC}:4:1: kind: missing required key 'kind' (fsm or bt); this is a spec: run it with "
     f"roombactl test {SPEC}"),
    ("prepare", (FSM,), {}, "overrides", [1], roombactl.UsageError,
     f"overrides=[1]: {NOT_OVERRIDES} list"),
    ("prepare", (FSM,), {}, "overrides", {5: 1}, roombactl.UsageError,
     "overrides[5]: a constant's name must be text"),
    ("prepare", (FSM,), {}, "world", 5, roombactl.UsageError,
     f"world='5': unknown world '5'; {SHIPPED}"),
    ("run", (), ONE_RUN, "path", None, roombactl.UsageError, f"path=None: {NOT_A_PATH} NoneType"),
    ("run", (FSM,), {}, "duration", "x", roombactl.UsageError,
     "duration='x': expected a number of seconds, got str"),
    ("run", (FSM,), ONE_RUN, "seed", "x", roombactl.UsageError, "seed='x': must be a whole number"),
    ("run", (FSM,), ONE_RUN, "overrides", 5, roombactl.UsageError,
     f"overrides=5: {NOT_OVERRIDES} int"),
    ("run", (FSM,), ONE_RUN, "world", 5, roombactl.UsageError,
     f"world='5': unknown world '5'; {SHIPPED}"),
    ("run", (FSM,), ONE_RUN, "sinks", 5, roombactl.UsageError,
     "sinks=5: expected a list of sinks (roombactl.sim.observe.records.Sink), got int"),
    ("run", (FSM,), ONE_RUN, "hook", 5, roombactl.UsageError,
     "hook=5: expected a function (a BlockHook) or None"),
    ("run", (FSM,), ONE_RUN, "record_poses", "x", roombactl.UsageError,
     "record_poses='x': expected True or False, got str"),
    ("run", (FSM,), ONE_RUN, "diagnostics", "x", roombactl.UsageError,
     "diagnostics='x': expected True, False or a Thresholds"),
    ("run", (FSM,), ONE_RUN, "coverage", "x", roombactl.UsageError,
     "coverage='x': must be a number"),
    ("run", (FSM,), ONE_RUN, "checkpoints", 5, roombactl.UsageError,
     "checkpoints=5: expected a list of seconds, got int"),
    ("run", (FSM,), ONE_RUN, "engine", None, roombactl.UsageError,
     "engine=None: unknown engine; choose from python, fast, auto"),
    ("run", (FSM,), ONE_RUN, "variables", "heading", roombactl.UsageError,
     "variables='heading': expected a list of variable names, got str"),
    ("trace", (), {}, "path", 42, roombactl.UsageError, f"path=42: {NOT_A_PATH} int"),
    ("trace", (FSM,), {}, "duration", "x", roombactl.UsageError,
     "duration='x': expected a number of seconds, got str"),
    ("trace", (FSM,), ONE_RUN, "seed", 1.5, roombactl.UsageError,
     "seed=1.5: must be a whole number"),
    ("trace", (FSM,), ONE_RUN, "overrides", [1], roombactl.UsageError,
     f"overrides=[1]: {NOT_OVERRIDES} list"),
    ("trace", (FSM,), ONE_RUN, "world", 5, roombactl.UsageError,
     f"world='5': unknown world '5'; {SHIPPED}"),
    ("trace", (FSM,), ONE_RUN, "variables", {"heading": 1}, roombactl.UsageError,
     "variables={'heading': 1}: expected a list of variable names, got dict"),
    ("compare", (), ONE_COMPARE, "paths", 42, roombactl.UsageError, f"paths=42: {NOT_A_PATH} int"),
    ("compare", ([FSM],), ONE_COMPARE, "seeds", {"a": 1}, roombactl.UsageError,
     "seed='a': must be a whole number"),
    ("compare", ([FSM],), {"seeds": "0"}, "duration", "x", roombactl.UsageError,
     "duration='x': expected a number of seconds, got str"),
    ("compare", ([FSM],), ONE_COMPARE, "overrides", [1], roombactl.UsageError,
     f"overrides=[1]: {NOT_OVERRIDES} list"),
    ("compare", ([FSM],), ONE_COMPARE, "world", 5, roombactl.UsageError,
     f"world='5': unknown world '5'; {SHIPPED}"),
    ("compare", ([FSM],), ONE_COMPARE, "jobs", "x", roombactl.UsageError,
     "jobs='x': must be a whole number"),
    ("compare", ([FSM],), ONE_COMPARE, "executor", None, roombactl.UsageError,
     "executor=None: unknown executor; choose from local, dask"),
    ("compare", ([FSM],), {**ONE_COMPARE, "executor": "dask"}, "address", 5,
     roombactl.UsageError, "address=5: expected text (a str), got int"),
    ("compare", ([FSM],), ONE_COMPARE, "chunk", "x", roombactl.UsageError,
     "chunk='x': must be a whole number"),
    ("compare", ([FSM],), ONE_COMPARE, "cell", "x", roombactl.UsageError,
     "cell='x': must be a number"),
    ("compare", ([FSM],), ONE_COMPARE, "checkpoints", 5, roombactl.UsageError,
     "checkpoints=5: expected a list of seconds, got int"),
    ("compare", ([FSM],), ONE_COMPARE, "coverage", "no", roombactl.UsageError,
     "coverage='no': expected True or False, got str"),
    ("compare", ([FSM],), ONE_COMPARE, "engine", None, roombactl.UsageError,
     "engine=None: unknown engine; choose from python, fast, auto"),
    ("plot", (), ONE_RUN, "path", 42, roombactl.UsageError, f"path=42: {NOT_A_PATH} int"),
    ("plot", (FSM,), ONE_RUN, "kind", None, roombactl.UsageError,
     "kind=None: unknown kind; choose from path, coverage, timeline"),
    ("plot", (FSM,), ONE_RUN, "output", 5, roombactl.UsageError, f"output=5: {NOT_A_PATH} int"),
    ("plot", (FSM,), {}, "duration", "x", roombactl.UsageError,
     "duration='x': expected a number of seconds, got str"),
    ("plot", (FSM,), ONE_RUN, "seed", "x", roombactl.UsageError, "seed='x': must be a whole number"),
    ("plot", (FSM,), ONE_RUN, "overrides", [1], roombactl.UsageError,
     f"overrides=[1]: {NOT_OVERRIDES} list"),
    ("plot", (FSM,), ONE_RUN, "world", 5, roombactl.UsageError,
     f"world='5': unknown world '5'; {SHIPPED}"),
    ("plot", (FSM,), ONE_RUN, "window", 5, roombactl.UsageError,
     "window=5: expected (START, END) in seconds"),
    ("plot", (FSM,), ONE_RUN, "window", ("a", "b"), roombactl.UsageError,
     "window=('a', 'b'): START and END must be numbers of seconds"),
    ("plot", (FSM,), ONE_RUN, "cell", "x", roombactl.UsageError, "cell='x': must be a number"),
    ("plot", (FSM,), ONE_RUN, "zoom", "x", roombactl.UsageError,
     "zoom='x': expected True or False, got str"),
    ("plot", (FSM,), {**ONE_RUN, "kind": "coverage"}, "checkpoints", 5, roombactl.UsageError,
     "checkpoints=5: expected a list of seconds, got int"),
    ("trace", (FSM,), ONE_RUN, "every", "1", roombactl.UsageError,
     "every='1': must be a positive number of seconds, below 1e9"),
    ("sweep", (FSM,), ONE_SWEEP, "engine", None, roombactl.UsageError,
     "engine=None: unknown engine; choose from python, fast, auto"),
    ("sweep", (), ONE_SWEEP, "path", 42, roombactl.UsageError, f"path=42: {NOT_A_PATH} int"),
    ("sweep", (FSM,), ONE_SWEEP, "vary", {"GO_BACK_TIME": 5}, roombactl.UsageError,
     "vary['GO_BACK_TIME']=5: expected 'FIRST:LAST:COUNT', 'V1,V2,...' or a list of values"),
    ("sweep", (FSM,), ONE_SWEEP, "vary", [1], roombactl.UsageError,
     "vary=[1]: give the constants to vary, e.g. {'NAME': '1:5:5'}"),
    ("sweep", (FSM,), ONE_SWEEP, "seeds", 5, roombactl.UsageError,
     "seeds=5: expected seeds as text ('0-9') or a list of them"),
    ("sweep", (FSM,), ONE_SWEEP, "duration", "x", roombactl.UsageError,
     "duration='x': expected a number of seconds, got str"),
    ("sweep", (FSM,), ONE_SWEEP, "overrides", [1], roombactl.UsageError,
     f"overrides=[1]: {NOT_OVERRIDES} list"),
    ("sweep", (FSM,), ONE_SWEEP, "world", 5, roombactl.UsageError,
     f"world='5': unknown world '5'; {SHIPPED}"),
    ("sweep", (FSM,), ONE_SWEEP, "jobs", "x", roombactl.UsageError,
     "jobs='x': must be a whole number"),
    ("sweep", (FSM,), ONE_SWEEP, "executor", None, roombactl.UsageError,
     "executor=None: unknown executor; choose from local, dask"),
    ("sweep", (FSM,), {**ONE_SWEEP, "executor": "dask"}, "address", 5, roombactl.UsageError,
     "address=5: expected text (a str), got int"),
    ("sweep", (FSM,), ONE_SWEEP, "chunk", "x", roombactl.UsageError,
     "chunk='x': must be a whole number"),
    ("sweep", (FSM,), ONE_SWEEP, "cell", "x", roombactl.UsageError, "cell='x': must be a number"),
    ("sweep", (FSM,), ONE_SWEEP, "checkpoints", 5, roombactl.UsageError,
     "checkpoints=5: expected a list of seconds, got int"),
    ("graph", (), {}, "path", 42, roombactl.UsageError, f"path=42: {NOT_A_PATH} int"),
    ("graph", (FSM,), {}, "format", None, roombactl.UsageError,
     "format=None: unknown format; choose from mermaid, dot, text, btcpp"),
    ("graph", (FSM,), {}, "output", 5, roombactl.UsageError, f"output=5: {NOT_A_PATH} int"),
    ("test", (), {}, "paths", 42, roombactl.UsageError, f"paths=42: {NOT_A_PATH} int"),
    ("test", (), {}, "paths", {"a": 1}, roombactl.UsageError,
     f"paths={{'a': 1}}: {NOT_A_PATH} dict"),
    ("test", (SPEC,), {}, "jobs", "x", roombactl.UsageError, "jobs='x': must be a whole number"),
    ("test", (SPEC,), {}, "full", "x", roombactl.UsageError,
     "full='x': expected True or False, got str"),
    ("test", (SPEC,), {}, "coverage", "x", roombactl.UsageError,
     "coverage='x': expected True or False, got str"),
    ("test", (SPEC,), {}, "junit", 5, roombactl.UsageError, f"junit=5: {NOT_A_PATH} int"),
    ("test", (SPEC,), {}, "behavior", 42, roombactl.UsageError, f"behavior=42: {NOT_A_PATH} int"),
    ("test", (SPEC,), {}, "behavior", [42], roombactl.UsageError,
     f"behavior[0]=42: {NOT_A_PATH} int"),
    ("compile", (), {}, "path", 42, roombactl.UsageError, f"path=42: {NOT_A_PATH} int"),
    ("compile", (FSM,), {}, "world", 5, roombactl.UsageError,
     f"world='5': unknown world '5'; {SHIPPED}"),
    ("compile", (FSM,), {}, "overrides", [1], roombactl.UsageError,
     f"overrides=[1]: {NOT_OVERRIDES} list"),
    ("Controller.from_file", (), {}, "path", 42, roombactl.UsageError,
     f"path=42: {NOT_A_PATH} int"),
    ("Controller.from_file", (FSM,), {}, "overrides", [1], roombactl.UsageError,
     f"overrides=[1]: {NOT_OVERRIDES} list"),
    ("Controller.from_file", (FSM,), {}, "seed", "x", roombactl.UsageError,
     "seed='x': must be a whole number"),
]  # fmt: skip


def _api_function(name: str):
    return FROM if name == "Controller.from_file" else getattr(roombactl, name)


@pytest.mark.parametrize(
    ("function", "args", "others", "parameter", "value", "error", "message"),
    WRONG_TYPES,
    ids=[f"{case[0]}-{case[3]}={case[4]!r}" for case in WRONG_TYPES],
)
def test_a_parameter_of_the_wrong_type_is_refused_naming_it(
    function, args, others, parameter, value, error, message
):
    """``run(checkpoints=5)``, ``test(42)``, ``sweep(duration='x')``, ``compile(overrides=[1])``
    raised a bare TypeError or AttributeError; ``engine=None`` was said ``engine=:``."""
    call = _api_function(function)
    with pytest.raises(error) as raised:
        call(*args, **{**others, parameter: value})
    assert type(raised.value) is not TypeError
    assert str(raised.value) == message


def test_every_parameter_of_every_api_function_has_a_wrong_type_case():
    """The net above covers every parameter: one added to the API needs a case here."""
    import inspect

    functions = [n for n in roombactl.__all__ if inspect.isfunction(getattr(roombactl, n))]
    covered = {(case[0], case[3]) for case in WRONG_TYPES}
    missing = [
        (name, parameter)
        for name in [*functions, "Controller.from_file"]
        for parameter in inspect.signature(_api_function(name)).parameters
        if (name, parameter) not in covered
    ]
    assert missing == []
