"""Controller.tick checks what it is given and survives the robot's errors: a bad time or
sensor value, or a missing sensor, is a UsageError naming it, before the tick changes
anything (the tick can be retried); an error the robot raises is passed on with the
controller unchanged; a failure in the behavior's own code is a SimulationError, and then
every later tick a ControllerFailed (it was a bare StopIteration: the tick is hosted in a
generator, which one exception ends for good)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from roombactl.engine.errors import RoombactlError, SimulationError, UsageError
from roombactl.engine.runtime import Controller, ControllerFailed
from roombactl.sim.api import run

FSM = "behaviors/fsm.yaml"  # reads bumper


class Robot:
    def __init__(self, **sensors):
        self.bumper = False
        self.commands: list[tuple[float, float]] = []
        self.__dict__.update(sensors)

    def set_velocity(self, linear: float, angular: float) -> None:
        self.commands.append((linear, angular))


def drive(controller: Controller, robot: Robot, ticks: int, start: int = 0) -> list[str]:
    return [controller.tick(robot, k / 60) for k in range(start, start + ticks)]


def reference(ticks: int) -> tuple[list[str], list[tuple[float, float]]]:
    robot = Robot()
    return drive(Controller.from_file(FSM), robot, ticks), robot.commands


class NoBumper:
    def set_velocity(self, linear: float, angular: float) -> None:
        pass


def test_a_missing_sensor_is_named_and_the_controller_goes_on():
    controller = Controller.from_file(FSM)
    with pytest.raises(UsageError) as info:
        controller.tick(NoBumper(), 0.0)
    assert str(info.value) == (
        "robot.bumper: missing: the behavior reads this sensor, so the robot needs a"
        " 'bumper' attribute"
    )
    robot = Robot()
    assert (drive(controller, robot, 240), robot.commands) == reference(240)


def test_a_robot_without_set_velocity_is_named():
    class Sensors:
        bumper = False

    controller = Controller.from_file(FSM)
    with pytest.raises(UsageError, match=r"^robot\.set_velocity: missing: a robot needs a "):
        controller.tick(Sensors(), 0.0)
    robot = Robot()
    assert (drive(controller, robot, 240), robot.commands) == reference(240)


def test_the_robots_own_errors_pass_and_the_controller_goes_on():
    class Flaky(Robot):
        fail_read = fail_command = False

        @property
        def bumper(self):
            if self.fail_read:
                raise TimeoutError("bumper driver timed out")
            return False

        @bumper.setter
        def bumper(self, value):
            pass

        def set_velocity(self, linear, angular):
            if self.fail_command:
                raise OSError("motor bus down")
            super().set_velocity(linear, angular)

    controller, robot = Controller.from_file(FSM), Flaky()
    active = drive(controller, robot, 100)
    robot.fail_read = True
    with pytest.raises(TimeoutError, match="timed out"):
        controller.tick(robot, 100 / 60)  # read before the tick: nothing happened
    robot.fail_read = False
    active += drive(controller, robot, 100, start=100)
    assert (active, robot.commands) == reference(200)
    # A command that fails comes after the tick: it ran, and the next goes on from it.
    robot.fail_command = True
    with pytest.raises(OSError, match="motor bus down"):
        controller.tick(robot, 200 / 60)
    robot.fail_command = False
    active += [controller.tick(robot, k / 60) for k in range(201, 240)]
    names, commands = reference(240)
    assert active == names[:200] + names[201:] and robot.commands == commands[:200] + commands[201:]


def test_a_property_raising_attribute_error_is_passed_on():
    class Odd(Robot):
        @property
        def bumper(self):
            raise AttributeError("driver lost its handle")

        @bumper.setter
        def bumper(self, value):
            pass

    with pytest.raises(AttributeError, match="driver lost its handle"):
        Controller.from_file(FSM).tick(Odd(), 0.0)


def test_after_a_failure_in_the_behavior_every_tick_says_the_controller_failed(write):
    path = write("kind: bt\nname: z\nleaves:\n  Go: {drive: {angular: 'sqrt(t - 1)'}}\ntree: Go\n")
    controller = Controller.from_file(path)
    with pytest.raises(SimulationError, match=r"sqrt\(-1.0\): the argument must not be negative"):
        controller.tick(Robot(), 0.5)
    # The time is the behavior's clock, ticks × sim.dt: its first tick is t = 0, whatever
    # the host's clock says (it said the host's 0.5 s when the clocks were mixed).
    for time in (0.5, 1.0):
        with pytest.raises(ControllerFailed) as info:
            controller.tick(Robot(), time)
        assert isinstance(info.value, RoombactlError)
        assert str(info.value) == (
            "this controller failed at t = 0.000 s (sqrt(-1.0): the argument must not be negative);"
            " reset() it or make a new one"
        )
        assert info.value.time == 0.0


def test_controller_failed_shows_the_time_as_the_simulation_error_did(write):
    # At the second tick of a 60 Hz file: t = 1/60 s, which the SimulationError shows as
    # 0.017 s; ControllerFailed showed its repr, 0.016666666666666666.
    path = write("kind: bt\nname: z\nleaves:\n  Go: {drive: {angular: 'sqrt(-t)'}}\ntree: Go\n")
    controller = Controller.from_file(path)
    controller.tick(Robot(), 0.0)  # sqrt(-0.0) is 0
    with pytest.raises(SimulationError, match=r"at t = 0\.017 s,"):
        controller.tick(Robot(), 1 / 60)
    with pytest.raises(ControllerFailed) as info:
        controller.tick(Robot(), 2 / 60)
    assert str(info.value).startswith("this controller failed at t = 0.017 s (sqrt(")
    assert info.value.time == 1 / 60


@pytest.mark.parametrize(
    ("value", "got"),
    [("no", "str 'no'"), (None, "None"), (2, "int 2"), (0.5, "float 0.5"), ([], "list []")],
)
def test_a_bool_sensor_must_be_true_or_false(value, got):
    controller = Controller.from_file(FSM)
    with pytest.raises(UsageError) as info:
        controller.tick(Robot(bumper=value), 0.0)
    assert str(info.value) == f"robot.bumper: expected true or false, got {got}"
    robot = Robot()
    assert (drive(controller, robot, 240), robot.commands) == reference(240)


@pytest.mark.parametrize("value", [np.True_, 1, True])
def test_what_stands_for_true_is_a_press(value):
    robot = Robot(bumper=value)
    assert Controller.from_file(FSM).tick(robot, 0.0) == "GoBack"
    assert robot.commands == [(-0.1, 0.0)]


@pytest.mark.parametrize(
    ("value", "got"),
    [("1", "str '1'"), (math.nan, "float nan"), (None, "None"), (True, "bool True")],
)
def test_a_number_sensor_must_be_a_number(value, got):
    controller = Controller.from_file("behaviors/roomba-bt.yaml")
    sensors = dict(bumper_left=False, bumper_right=False, wall_distance=value)
    with pytest.raises(UsageError) as info:
        controller.tick(Robot(**sensors))
    assert str(info.value) == f"robot.wall_distance: expected a number, got {got}"
    for good in (math.inf, 3, np.float64(0.5)):  # inf: no wall in range
        sensors["wall_distance"] = good
        controller.tick(Robot(**sensors))


@pytest.mark.parametrize(
    ("time", "got"),
    [("0", "str '0'"), (math.nan, "float nan"), (math.inf, "float inf"), (True, "bool True")],
)
def test_the_time_must_be_a_finite_number_of_seconds(time, got):
    controller = Controller.from_file(FSM)
    with pytest.raises(UsageError) as info:
        controller.tick(Robot(), time)
    assert str(info.value) == f"time: expected a finite number of seconds, got {got}"
    robot = Robot()
    assert (drive(controller, robot, 240), robot.commands) == reference(240)


def test_the_time_must_not_go_backwards():
    controller, robot = Controller.from_file(FSM), Robot()
    controller.tick(robot, 1.0)
    controller.tick(robot, 1.0)  # the same time again is allowed (and once, not warned of)
    with pytest.raises(UsageError) as info:
        controller.tick(robot, 0.5)
    assert str(info.value) == (
        "time: 0.5 s is before the previous tick's 1.0 s: time must not go backwards"
    )
    assert controller.tick(robot, 2) == "MoveForward"  # an int, numpy's: as floats
    assert controller.tick(robot, np.float64(2.5)) == "MoveForward"


def test_numpys_bools_are_bools_to_the_apis_switches_too():
    from roombactl.engine import options

    # numpy 2 calls its type numpy.bool (numpy 1: numpy.bool_): both were refused by
    # flag(), which looked for the name "bool_" only.
    assert options.flag("strict", np.True_) is True and options.flag("full", np.False_) is False
    with pytest.raises(UsageError, match="expected True or False, got str"):
        options.flag("strict", "no")


# Drive → Boom after 1 s; Boom's on_enter fails (the trial's boom.yaml).
BOOM = """\
kind: fsm
name: boom
sim: {dt: 0.1}
variables: {count: 0}
initial: Drive
states:
  Drive:
    drive: {linear: 0.1}
    transitions: [{when: t > 1, to: Boom}]
  Boom:
    on_enter: {count: sqrt(-1 + 0 * count)}
    transitions: [{when: t > 1, to: Drive}]
"""


def controller_failure(path: str) -> str:
    controller = Controller.from_file(path)
    with pytest.raises(SimulationError) as info:
        for k in range(100):
            controller.tick(Robot(), k / 10)
    return str(info.value)


def test_a_failing_on_enter_names_the_state_entered_as_run_does(write):
    # The transition sets what is active before the entry's hooks run: `run` says "in
    # Boom"; the Controller said "in Drive", what was active at the tick before.
    path = write(BOOM)
    assert controller_failure(path) == (
        f"{path}:11:23: states.Boom.on_enter.count: at t = 1.100 s, in Boom:"
        " sqrt(-1.0): the argument must not be negative"
    )


def test_a_machine_leafs_failing_on_enter_is_named_as_run_names_it(write):
    # A machine leaf's state is the tree's shared `active`, which the leaf's code sets
    # as it goes: the Controller reads it where the simulator's loop does, so both hosts
    # name the same state (run's message has the step besides).
    part = write(BOOM.replace("name: boom", "name: part"), "part.yaml")
    path = write(
        "kind: bt\nname: b\nsim: {dt: 0.1}\ntree:\n  type: sequence\n"
        "  children:\n    - {fsm: part.yaml}\n"
    )
    with pytest.raises(SimulationError) as info:
        run(path, duration=2)
    assert controller_failure(path) == str(info.value).replace(" (step 11)", "")
    assert controller_failure(path).startswith(
        f"{part}:11:23: states.Boom.on_enter.count: at t = 1.100 s, in sequence0/part/"
    )


def test_controller_failed_shows_a_long_running_sum_in_milliseconds(write):
    # After 1001 ticks of 0.1 s the behavior's clock is 100.10000000000001 (the trial's):
    # ControllerFailed says 100.100 s, as the SimulationError did.
    path = write(BOOM.replace("t > 1, to: Boom", "t > 100, to: Boom"))
    controller = Controller.from_file(path)
    with pytest.raises(SimulationError, match=r"at t = 100\.100 s, in Boom:"):
        for k in range(2000):
            controller.tick(Robot(), k / 10)
    with pytest.raises(ControllerFailed) as info:
        controller.tick(Robot(), 1000.0)
    assert str(info.value).startswith("this controller failed at t = 100.100 s (sqrt(")
