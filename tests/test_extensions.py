"""Extension points: functions and sensors registered by installed packages.

In-process tests replace the installed entry points (``library._entry_points``) with
EntryPoint objects naming the example extension (docs/examples/roombactl-cliff, put on
sys.path) or bad registrations defined here; test_example_extension.py installs the
example package for real.
"""

from __future__ import annotations

import math
import sys
from importlib.metadata import EntryPoint
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.engine import library
from roombactl.engine.errors import BehaviorFileError, SimulationError
from roombactl.engine.library import ExtensionError, Function, Sensor
from roombactl.engine.runtime import Controller
from roombactl.engine.validate import validate_file
from roombactl.sim.api import run, trace

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "docs" / "examples" / "roombactl-cliff"
F, S = library.FUNCTION_GROUP, library.SENSOR_GROUP

# Bad registrations, named by the entry points below (this module is importable as
# `test_extensions`: pytest puts tests/ on sys.path).
NOT_A_FUNCTION = len
DRAW = Function("jitter", 0, 0, "a draw", draw="random")
BAD_ARITY = Function("bad_arity", 2, 1, "max < min", abs)
NO_IMPL = Function("no_impl", 1, 1, "nothing to call")
SIN_AGAIN = Function("sin", 1, 1, "shadows the built-in", math.sin)
WRONG_NAME = Function("other", 1, 1, "differs from its entry point", abs)
BAD_TYPE = Sensor("sonar", "string", "not a type", lambda world, radius: None)
NO_SIMULATE = Sensor("lidar", "number", "the simulator cannot compute it")
RETURNS_TEXT = Function("text", 1, 1, "returns a string", lambda v: "seven")


def _boom(v: float) -> float:
    raise RuntimeError("the extension broke")


RAISES = Function("boom", 1, 1, "raises", _boom)


def _reader_failing_at(reading: int, value=False, error=None):
    """simulate() for a sensor whose reader gives ``value`` until its ``reading``-th call
    (1: the start pose), where it raises ``error``."""

    def simulate(world, radius):
        calls = [0]

        def read(x, y, theta):
            calls[0] += 1
            if error is not None and calls[0] >= reading:
                raise error
            return value

        return read

    return simulate


def _simulate_fails(world, radius):
    raise LookupError(f"no floor map for {world.name}")


# Readings 1, 2, ...: the start pose, then after each move (step k's move is reading k + 2).
FLAKY = Sensor(
    "flaky",
    "bool",
    "fails at its 31st reading",
    _reader_failing_at(31, error=KeyError("floor map")),
)
AT_START = Sensor(
    "at_start", "bool", "fails at once", _reader_failing_at(1, error=TypeError("bad"))
)
WORDY = Sensor("wordy", "number", "a word, not a number", _reader_failing_at(0, value="far"))
MAYBE = Sensor("maybe", "bool", "neither a bool nor a number", _reader_failing_at(0, value=None))
NP_BOOL = Sensor("np_flag", "bool", "numpy's bool", _reader_failing_at(0, value=np.bool_(True)))
NP_NUMBER = Sensor(
    "np_range", "number", "numpy's float32", _reader_failing_at(0, value=np.float32(2))
)
NP_INT = Function("np_int", 1, 1, "numpy's int64", lambda v: np.int64(3))
NO_MAP = Sensor("no_map", "bool", "cannot be simulated", _simulate_fails)


def ep(name: str, value: str, group: str) -> EntryPoint:
    return EntryPoint(name, value, group)


EXAMPLE_EPS = {
    F: [ep("smoothstep", "roombactl_cliff:smoothstep", F)],
    S: [
        ep("cliff", "roombactl_cliff:cliff", S),
        ep("front_distance", "roombactl_cliff:front_distance", S),
    ],
}


@pytest.fixture
def registered(monkeypatch, extensions):
    """Register entry points for one test: ``registered({group: [EntryPoint, ...]})``, the
    example package importable (conftest's ``extensions``)."""
    monkeypatch.syspath_prepend(str(EXAMPLE))
    return extensions


@pytest.fixture
def example(registered):
    registered(EXAMPLE_EPS)


def smoothstep(e0: float, e1: float, x: float) -> float:
    u = min(max((x - e0) / (e1 - e0), 0.0), 1.0)
    return u * u * (3 - 2 * u)


FSM = """\
kind: fsm
name: ext
robot: {{sensors: [{sensors}]}}
initial: A
states:
  A:
    drive:
      linear: "{linear}"
      angular: 0
    transitions:
      - when: "{when}"
        to: B
  B:
    drive: {{linear: 0, angular: 1}}
"""


def test_a_registered_function_is_used_like_a_built_in(example, write):
    path = write(FSM.format(sensors="bumper", linear="smoothstep(0, 10, time)", when="bumper"))
    rows = trace(path, duration=1)
    # The command of step k is smoothstep(0, 10, k*dt), computed here plainly.
    assert [r.v for r in rows] == [smoothstep(0, 10, r.t) for r in rows]


def test_a_registered_function_is_checked_like_a_built_in(example, write):
    wrong = write(FSM.format(sensors="bumper", linear="smoothstep(0, 1)", when="bumper"))
    with pytest.raises(BehaviorFileError) as err:
        validate_file(wrong)
    assert str(err.value).endswith("states.A.drive.linear: smoothstep() takes 3 arguments, got 2")
    cond = write(FSM.format(sensors="bumper", linear="smoothstep(0, 1, bumper)", when="bumper"))
    with pytest.raises(BehaviorFileError, match="argument of smoothstep\\(\\) must be a number"):
        validate_file(cond)


def test_constant_arguments_are_folded_through_the_extension(example, write):
    path = write(FSM.format(sensors="bumper", linear="smoothstep(0, 4, 1)", when="bumper"))
    behavior = validate_file(path)
    assert behavior.fsm.states[0].drive.linear.source == repr(smoothstep(0, 4, 1))


def test_without_the_extension_its_names_are_unknown(registered, write):
    registered({})
    path = write(FSM.format(sensors="cliff", linear="smoothstep(0, 1, 0.5)", when="cliff"))
    with pytest.raises(BehaviorFileError) as err:
        validate_file(path)
    text = str(err.value)
    assert "robot.sensors[0]: unknown sensor 'cliff'" in text
    assert "unknown function 'smoothstep'" in text


def test_extension_sensors_must_be_declared_and_are_listed(example, write):
    path = write(FSM.format(sensors="bumper", linear="0.3", when="cliff"))
    with pytest.raises(BehaviorFileError, match="the robot has no sensor 'cliff'"):
        validate_file(path)
    typo = write(FSM.format(sensors="clif", linear="0.3", when="bumper"))
    with pytest.raises(BehaviorFileError) as err:
        validate_file(typo)
    assert "unknown sensor 'clif' (did you mean 'cliff'?); available:" in str(err.value)
    assert "cliff, front_distance" in str(err.value)
    # A bool sensor is a condition, a number sensor a number, like the built-ins.
    bad = write(FSM.format(sensors="cliff", linear="cliff * 2", when="cliff"))
    with pytest.raises(BehaviorFileError, match="operand of arithmetic must be a number"):
        validate_file(bad)


def test_an_extension_name_cannot_be_a_constant_or_variable(example, write):
    path = write("kind: fsm\nname: a\nvariables: {cliff: 1}\ninitial: A\nstates:\n  A: {}\n")
    with pytest.raises(BehaviorFileError) as info:
        validate_file(path)
    assert [d.message for d in info.value.diagnostics] == [
        "'cliff' is a sensor (true when the floor ends just ahead of the robot), registered "
        "by an installed package: a variable needs another name"
    ]


def _front_distance(x: float, y: float, theta: float, radius=0.17, reach=1.0) -> float:
    """The lab box (6.4 m x 4.8 m), plainly: distance along the heading from the front of
    the body to the first wall, inf beyond ``reach``."""
    dx, dy = math.cos(theta), math.sin(theta)
    ox, oy = x + radius * dx, y + radius * dy
    hits = []
    if dx > 0:
        hits.append((6.4 - ox) / dx)
    if dx < 0:
        hits.append(-ox / dx)
    if dy > 0:
        hits.append((4.8 - oy) / dy)
    if dy < 0:
        hits.append(-oy / dy)
    best = min(hits)
    return best if best <= reach else math.inf


def test_extension_sensors_are_computed_by_the_simulator(example, write):
    path = write(
        FSM.format(
            sensors="cliff, front_distance",
            linear="0.1 + 0.4 * smoothstep(0.05, 0.6, min(front_distance, 1.0))",
            when="cliff",
        )
    )
    rows = trace(path, duration=20)
    cruise = [r for r in rows if r.active == "A"]
    turn = [r for r in rows if r.active == "B"]
    assert cruise and turn
    for r in cruise:  # the sensor saw the pose at the start of the step
        expected = 0.1 + 0.4 * smoothstep(0.05, 0.6, min(_front_distance(r.x, r.y, r.theta), 1))
        assert math.isclose(r.v, expected, rel_tol=1e-9, abs_tol=1e-12)

    # It turned when one of the three cliff sensors (ahead, and 60 degrees to either
    # side, 3 cm beyond the body) left the floor, and not a step before.
    def off_floor(r) -> bool:
        reach = 0.17 + 0.03
        for a in (0.0, math.radians(60), -math.radians(60)):
            fx, fy = r.x + reach * math.cos(r.theta + a), r.y + reach * math.sin(r.theta + a)
            if not (0 < fx < 6.4 and 0 < fy < 4.8):
                return True
        return False

    first = turn[0]
    assert off_floor(first) and not off_floor(rows[first.step - 1])
    assert not any(r.bumper for r in rows[: first.step + 1])
    assert run(path, duration=20).bumps == 0


def test_under_controller_extension_sensors_are_read_from_the_robot(example, write):
    path = write(
        FSM.format(sensors="cliff, front_distance", linear="front_distance / 2", when="cliff")
    )

    class MyRobot:
        x = y = theta = 0.0
        cliff, front_distance = False, 0.8

        def set_velocity(self, linear: float, angular: float) -> None:
            self.command = (linear, angular)

    robot = MyRobot()
    controller = Controller.from_file(path)
    assert set(controller.sensors) == {"cliff", "front_distance"}
    assert controller.tick(robot, 0.0) == "A" and robot.command == (0.4, 0.0)
    robot.front_distance = 0.5
    assert controller.tick(robot, 1 / 60) == "A" and robot.command == (0.25, 0.0)
    robot.cliff = True
    assert controller.tick(robot, 2 / 60) == "B" and robot.command == (0, 1)


def test_a_sensor_read_by_the_initial_on_enter_is_read_from_the_robot(example, write):
    path = write(
        "kind: fsm\nname: a\nrobot: {sensors: [front_distance]}\ninitial: A\nstates:\n"
        "  A:\n    on_enter: {d0: front_distance}\n    drive: {linear: d0, angular: 0}\n"
    )

    class MyRobot:
        x = y = theta = 0.0
        front_distance = 0.7

        def set_velocity(self, linear: float, angular: float) -> None:
            self.command = (linear, angular)

    robot = MyRobot()
    Controller.from_file(path).tick(robot)
    assert robot.command == (0.7, 0.0)


@pytest.mark.parametrize(
    ("group", "name", "value", "problem"),
    [
        (F, "len", "builtins:len", "must name a roombactl Function, not builtin_function"),
        (F, "jitter", "test_extensions:DRAW", "random draws cannot be registered"),
        (F, "bad_arity", "test_extensions:BAD_ARITY", "max_args must be None or a whole"),
        (F, "no_impl", "test_extensions:NO_IMPL", "its impl is not callable"),
        (F, "sin", "test_extensions:SIN_AGAIN", "'sin' is already a built-in function"),
        (F, "other2", "test_extensions:WRONG_NAME", "the entry point's name differs"),
        (F, "bumper", "test_extensions:WRONG_NAME", "'bumper' is already a built-in sensor"),
        (F, "pi", "test_extensions:WRONG_NAME", "'pi' is a reserved name"),
        (F, "t", "test_extensions:WRONG_NAME", "'t' is a reserved name"),
        (F, "no-dash", "test_extensions:WRONG_NAME", "'no-dash' is not a valid name"),
        (F, "_hidden", "test_extensions:WRONG_NAME", "starts with '_'"),
        (F, "gone", "no_such_module_here:thing", "cannot load it: No module named"),
        (S, "sonar", "test_extensions:BAD_TYPE", "type must be 'bool' or 'number'"),
        (S, "lidar", "test_extensions:NO_SIMULATE", "simulate must be a function"),
        (S, "wall_distance", "test_extensions:NO_SIMULATE", "already a built-in sensor"),
    ],
)
def test_bad_registrations_are_located_errors(registered, group, name, value, problem):
    registered({group: [ep(name, value, group)]})
    with pytest.raises(ExtensionError) as err:
        library.FUNCTIONS.get("sin")
    message = str(err.value)
    assert message.startswith(f"an installed package: entry point {group}: {name} = {value}: ")
    assert problem in message and "\n" not in message


def test_two_packages_cannot_register_one_name(registered):
    registered(EXAMPLE_EPS | {S: [*EXAMPLE_EPS[S], ep("smoothstep", "roombactl_cliff:cliff", S)]})
    with pytest.raises(ExtensionError, match="'smoothstep' is already registered by"):
        len(library.SENSORS)


def test_a_function_returning_junk_is_an_expression_error(registered, write):
    registered({F: [ep("text", "test_extensions:RETURNS_TEXT", F)]})
    path = write(FSM.format(sensors="bumper", linear="text(1)", when="bumper"))
    with pytest.raises(
        BehaviorFileError, match="text\\(\\) from an installed package returned str, not"
    ):
        validate_file(path)


def test_a_function_raising_while_folded_is_an_expression_error(registered, write):
    registered({F: [ep("boom", "test_extensions:RAISES", F)]})
    path = write(FSM.format(sensors="bumper", linear="boom(1)", when="bumper"))
    with pytest.raises(BehaviorFileError) as err:
        validate_file(path)
    assert str(err.value).endswith(
        "states.A.drive.linear: cannot be evaluated: extension function boom() from an "
        "installed package raised RuntimeError: the extension broke"
    )
    with pytest.raises(BehaviorFileError, match="RuntimeError: the extension broke"):
        validate_file(path)


def test_the_cli_reports_a_bad_registration_on_one_line_exit_2(registered, monkeypatch, capsys):
    from roombactl.cli import entry

    registered({F: [ep("gone", "no_such_module_here:thing", F)]})
    monkeypatch.setattr(sys, "argv", ["roombactl", "validate", str(ROOT / "behaviors/fsm.yaml")])
    with pytest.raises(SystemExit) as exit_info:
        entry()
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("roombactl: an installed package: entry point roombactl.functions: ")
    assert err.count("\n") == 1 and "Traceback" not in err


def test_extensions_are_loaded_once_and_only_when_used(registered, monkeypatch):
    calls = []

    def entry_points(group):
        calls.append(group)
        return EXAMPLE_EPS.get(group, [])

    monkeypatch.setattr(library, "_entry_points", entry_points)
    library.reload_extensions()
    assert calls == []
    assert "smoothstep" in library.FUNCTIONS and "cliff" in library.BOOL_SENSORS
    assert "front_distance" in library.SENSORS and "front_distance" not in library.BOOL_SENSORS
    assert list(library.FUNCTIONS)[: len(library.BUILTIN_FUNCTIONS)] == list(
        library.BUILTIN_FUNCTIONS
    )
    assert calls == [F, S]


# -- extension code failing during a run: located, one line, never a traceback -----------


@pytest.mark.parametrize(
    ("eps", "linear", "when", "where", "message"),
    [
        (
            {F: [ep("boom", "test_extensions:RAISES", F)]},
            "boom(time)", "bumper", "8:15: states.A.drive.linear: at t = 0.000 s (step 0), in A",
            "extension function boom() from an installed package raised RuntimeError: "
            "the extension broke",
        ),
        (
            {F: [ep("text", "test_extensions:RETURNS_TEXT", F)]},
            "text(time)", "bumper", "8:15: states.A.drive.linear: at t = 0.000 s (step 0), in A",
            "extension function text() from an installed package returned str, not a number",
        ),
        (
            {S: [ep("flaky", "test_extensions:FLAKY", S)]},
            "0.1", "flaky", "3:19: robot.sensors[0]: at t = 0.483 s (step 29), in A",
            "extension sensor 'flaky' from an installed package raised KeyError: 'floor map'",
        ),
        (
            {S: [ep("at_start", "test_extensions:AT_START", S)]},
            "0.1", "at_start", "3:19: robot.sensors[0]: at t = 0.000 s (step 0), in the start",
            "extension sensor 'at_start' from an installed package raised TypeError: bad",
        ),
        (
            {S: [ep("wordy", "test_extensions:WORDY", S)]},
            "0.1", "wordy > 1", "3:19: robot.sensors[0]: at t = 0.000 s (step 0), in the start",
            "extension sensor 'wordy' from an installed package returned str, not a number",
        ),
        (
            {S: [ep("maybe", "test_extensions:MAYBE", S)]},
            "0.1", "maybe", "3:19: robot.sensors[0]: at t = 0.000 s (step 0), in the start",
            "extension sensor 'maybe' from an installed package returned NoneType, not a bool "
            "or a number",
        ),
    ],
)  # fmt: skip
def test_extension_code_failing_in_a_run_is_a_located_error(
    registered, write, eps, linear, when, where, message
):
    registered(eps)
    sensor = next((e.name for e in eps.get(S, [])), "bumper")
    path = write(FSM.format(sensors=sensor, linear=linear, when=when))
    with pytest.raises(SimulationError) as err:
        run(path, duration=2)
    assert str(err.value) == f"{path}:{where}: {message}"
    # The command line: that one line on stderr, exit 1, for every command that runs.
    for command in (["run"], ["trace"], ["compare", "-j", "1", "--seeds", "0-1"]):
        result = CliRunner().invoke(main, [*command, path, "--duration", "2"])
        assert result.exit_code == 1, (command, result.output)
        which = " (seed 0)" if command[0] == "compare" else ""  # compare says which run
        assert result.stderr == f"{path}:{where}: {message}{which}\n", command
        assert result.exception is None or isinstance(result.exception, SystemExit)


def test_an_extension_failing_in_an_at_check_is_a_located_error(registered, tmp_path):
    """The expectation's error, located at its expression in the spec; the report goes on
    (tests/test_specs_runtime_errors.py has the rest)."""
    registered({F: [ep("boom", "test_extensions:RAISES", F)]})
    behavior = tmp_path / "b.yaml"
    behavior.write_text(FSM.format(sensors="bumper", linear="0.1", when="bumper"))
    spec = tmp_path / "b.spec.yaml"
    spec.write_text(
        "behavior: b.yaml\nduration: 2\nexpect:\n"
        "  - name: never negative\n    at: 1\n    expect: boom(x) > 0\n"
    )
    result = CliRunner().invoke(main, ["test", str(spec), "-j", "1"])
    assert result.exit_code == 1, result.output
    assert result.stderr == ""
    assert (
        f"\n  {spec}:6:13: expect[0].expect: at t = 1.000 s (seed 0, step 60): extension "
        "function boom() from an installed package raised RuntimeError: the extension broke\n"
    ) in result.stdout


def test_a_sensor_that_cannot_be_simulated_stops_the_command_exit_2(
    registered, write, monkeypatch, capsys
):
    from roombactl.cli import entry

    registered({S: [ep("no_map", "test_extensions:NO_MAP", S)]})
    path = write(FSM.format(sensors="no_map", linear="0.1", when="no_map"))
    assert validate_file(path)  # the registration is fine; the world is what it cannot use
    message = (
        "sensor 'no_map' from an installed package: its simulate(world, radius) failed in "
        "world 'lab': LookupError: no floor map for lab"
    )
    with pytest.raises(ExtensionError) as err:
        run(path, duration=2)
    assert str(err.value) == message
    monkeypatch.setattr(sys, "argv", ["roombactl", "run", path, "--duration", "2"])
    with pytest.raises(SystemExit) as exit_info:
        entry()
    assert exit_info.value.code == 2
    assert capsys.readouterr().err == f"roombactl: {message}\n"


def test_numpy_scalars_are_numbers_and_bools(registered, write):
    registered(
        {
            F: [ep("np_int", "test_extensions:NP_INT", F)],
            S: [
                ep("np_flag", "test_extensions:NP_BOOL", S),
                ep("np_range", "test_extensions:NP_NUMBER", S),
            ],
        }
    )
    path = write(
        FSM.format(
            sensors="np_flag, np_range",
            linear="np_int(time) / 10",
            when="np_flag and np_range > 1 and time > 0.5",
        )
    )
    rows = trace(path, duration=1)
    first_b = next(r for r in rows if r.active == "B")
    assert rows[0].v == 0.3 and rows[0].active == "A" and 0.5 < first_b.t < 0.55
