"""Controller: one clock and the host's access to the behavior.

Every timer counts ticks × sim.dt, whatever the host's ``time`` says (``cooldown`` and
``time`` followed the host's clock while ``timeout``, ``delay`` and ``t`` counted ticks);
the host's clock running at another rate (two windows of 25 ticks off sim.dt by more than
5 %, the same way) is a ClockWarning, once; a late tick is not. The
host reads and sets the file's variables between ticks (typed, an unknown name a
UsageError with did-you-mean) and resets the controller."""

from __future__ import annotations

import dataclasses
import math
import warnings

import pytest
from roombactl.engine.compile import compile_behavior
from roombactl.engine.errors import SimulationError, UsageError
from roombactl.engine.runtime import ClockWarning, Controller, ControllerFailed
from roombactl.engine.validate import validate_file


class Robot:
    def __init__(self) -> None:
        self.bumper = False
        self.commands: list[tuple[float, float]] = []

    def set_velocity(self, linear: float, angular: float) -> None:
        self.commands.append((linear, angular))


def test_time_and_cooldown_count_ticks_like_timeout_and_warn_of_another_host_rate(write):
    # sim.dt is 1 s; the host ticks at 2 Hz. `time` is ticks × dt (0, 1, 2, ...), not
    # the host's 0, 0.5, 1, ...; the cooldown (3 s) rests 3 ticks, as a timeout's 3 s.
    path = write(
        "kind: bt\nname: z\nsim: {dt: 1}\n"
        "leaves:\n  A: {on_enter: {drive: {angular: time}}, success: 'true'}\n"
        "tree: {type: cooldown, seconds: 3, child: A}\n"
    )
    controller, robot = Controller.from_file(path), Robot()
    statuses = []
    with pytest.warns(ClockWarning) as caught:
        for k in range(60):
            controller.tick(robot, k * 0.5)
            statuses.append(controller.status)
            # The rate is judged over two windows of 25 ticks (25 intervals each).
            assert len(caught) == (k >= 50), k
    commands = [w for _, w in robot.commands[:9]]
    assert commands == [0.0] * 3 + [3.0] * 3 + [6.0] * 3  # kept when resting
    assert statuses[:9] == ["SUCCESS", *["FAILURE"] * 2] * 3
    assert controller.time == 60.0
    assert [str(w.message) for w in caught] == [
        "time: over the last 50 ticks the host's clock advanced 25 s, the behavior's 50 ticks"
        " × sim.dt = 50 s: the host ticks every 0.5 s on average, the file's sim.dt is 1 s;"
        " every timer (t, time, timeout, delay, cooldown) counts ticks × sim.dt, so set"
        " sim.dt to the host's period"
    ]


def test_a_host_at_the_files_rate_or_without_a_clock_is_not_warned(write):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        controller, robot = Controller.from_file("behaviors/fsm.yaml"), Robot()
        start = 1000.0  # a host's clock need not start at 0 (time.monotonic())
        for k in range(600):
            controller.tick(robot, start + k / 60 + (0.005 if k % 2 else 0.0))  # jitter
        for _ in range(10):
            controller.tick(robot)


@pytest.mark.parametrize("catches_up", [False, True])
def test_a_late_tick_is_not_warned_of(catches_up):
    # A pause of the host's process (a GC) delays one tick by 0.05 s, three dt: the host
    # then goes on from there, or catches up with its schedule at the next tick. One tick's
    # offset was warned of as another rate ("the host ticks every 0.0175 s on average").
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        controller, robot = Controller.from_file("behaviors/fsm.yaml"), Robot()
        time = 0.0
        for k in range(300):
            late = 0.05 if k == 40 or (k > 40 and not catches_up) else 0.0
            # (Catching up, the ticks whose time has passed come at once, 1 ms apart.)
            time = max(k / 60 + late, time + 0.001) if k else 0.0
            controller.tick(robot, time)


def test_a_host_time_that_stands_still_is_warned_of_as_such():
    # It said "the host ticks every 0 s on average ... set sim.dt to the host's period".
    controller, robot = Controller.from_file("behaviors/fsm.yaml"), Robot()
    with pytest.warns(ClockWarning) as caught:
        for _ in range(60):
            controller.tick(robot, 5.0)
    assert [str(w.message) for w in caught] == [
        "time: the host's clock stood still over the last 50 ticks (the behavior's: 50 ticks"
        " × sim.dt = 0.833333 s): pass tick() the host's time now, or no time"
    ]


VARIABLES = """\
kind: fsm
name: goals
variables: {goal: 1.0, armed: false, count: 0, away: 2 * pi}
initial: Wait
states:
  Wait:
    on_enter: {count: count + 1, drive: {linear: goal}}
    transitions: [{when: armed, to: Go}]
  Go:
    on_enter: {count: count + 10}
    drive: {linear: goal}
"""


def test_the_host_reads_and_sets_variables_between_ticks(write):
    controller, robot = Controller.from_file(write(VARIABLES)), Robot()
    assert controller.get("goal") == 1.0 and controller.get("armed") is False
    assert controller.variables == {"goal": 1.0, "armed": False, "count": 0, "away": 2 * math.pi}
    controller.set("goal", 0.25)  # before the first tick: before Wait's on_enter
    assert controller.tick(robot, 0.0) == "Wait" and robot.commands == [(0.25, 0.0)]
    values = controller.variables
    assert (values["goal"], values["armed"], values["count"]) == (0.25, False, 1)
    assert list(values) == ["goal", "armed", "count", "away"]
    controller.set("armed", True)
    controller.set("goal", 2)  # a number variable takes an int, as a float
    assert controller.get("goal") == 2.0 and controller.get("goal").__class__ is float
    assert controller.tick(robot, 1 / 60) == "Go" and robot.commands[-1] == (2.0, 0.0)
    assert controller.get("count") == 11


def test_the_host_values_go_after_the_variables_init_checked_not_counted(write):
    # The Controller puts the values the host set before the first tick right after the
    # variables' initial values; it found that place by counting variables_init's lines,
    # so an init that did not start with them was split in the wrong place, unseen.
    compiled = compile_behavior(validate_file(write(VARIABLES)))
    controller = Controller(compiled)
    controller.set("goal", 0.25)
    assert controller.tick(Robot(), 0.0) == "Wait" and controller.get("goal") == 0.25
    shifted = dataclasses.replace(compiled, init=["pass", *compiled.init])
    with pytest.raises(AssertionError, match="init does not start with its variables"):
        Controller(shifted)


def test_a_variable_is_named_and_typed(write):
    controller = Controller.from_file(write(VARIABLES))
    with pytest.raises(UsageError) as info:
        controller.set("gaol", 1.0)
    assert str(info.value) == (
        "variables.gaol: unknown variable (did you mean 'goal'?);"
        " the behavior's: goal, armed, count, away"
    )
    with pytest.raises(UsageError) as info:
        controller.get("nope")
    assert str(info.value).startswith("variables.nope: unknown variable; the behavior's: goal")
    with pytest.raises(UsageError) as info:
        controller.set("armed", "yes")
    assert str(info.value) == "variables.armed: expected true or false, got str 'yes'"
    with pytest.raises(UsageError) as info:
        controller.set("goal", True)
    assert str(info.value) == "variables.goal: expected a number, got bool True"
    with pytest.raises(UsageError, match="the behavior has no variables"):
        Controller.from_file("behaviors/fsm.yaml").get("x")


def test_reset_starts_over_as_a_new_controller(write):
    def run(controller: Controller) -> list[tuple[str, float]]:
        robot = Robot()
        names = [controller.tick(robot, k / 60) for k in range(300)]
        return list(zip(names, [v for v, _ in robot.commands], strict=True))

    controller = Controller.from_file("behaviors/fsm.yaml", seed=3)
    first = run(controller)
    controller.reset()
    assert controller.time == 0.0 and controller.status == "RUNNING"
    assert run(controller) == first  # its draws too; the host's clock starts over
    goals = Controller.from_file(write(VARIABLES))
    goals.tick(Robot(), 0.0)
    goals.set("armed", True)
    goals.reset()
    assert goals.get("armed") is False and goals.tick(Robot(), 0.0) == "Wait"


def test_reset_recovers_a_failed_controller(write):
    path = write(
        "kind: bt\nname: z\nleaves:\n  Go: {drive: {angular: 'sqrt(time - 1)'}}\ntree: Go\n"
    )
    controller, robot = Controller.from_file(path), Robot()
    with pytest.raises(SimulationError):
        controller.tick(robot)
    with pytest.raises(ControllerFailed):
        controller.tick(robot)
    controller.reset()
    with pytest.raises(SimulationError):  # t = 0 again: the same failure, not a dead one
        controller.tick(robot)


def test_the_controller_says_its_dt_and_a_constant_dt_takes_the_hosts_rate(tmp_path):
    """A host reads the rate to tick at (trial 101 #2), and gives its own through a
    constant, as the README says: every timer then counts ticks of that dt."""
    path = tmp_path / "d.yaml"
    path.write_text(
        "kind: fsm\nname: d\nconstants: {DT: 0.1}\nsim: {dt: DT}\ninitial: A\n"
        "states:\n  A:\n    drive: {linear: 0.1}\n    transitions: [{when: t > 0.5, to: B}]\n"
        "  B:\n    drive: {linear: 0}\n"
    )
    assert Controller.from_file(str(path)).dt == 0.1
    fast = Controller.from_file(str(path), overrides={"DT": 0.05})
    assert fast.dt == 0.05

    robot = Robot()
    ticks = 0
    while fast.tick(robot) == "A":
        ticks += 1
    assert ticks == 11  # t > 0.5 at 0.05 s a tick: the 12th tick leaves A
