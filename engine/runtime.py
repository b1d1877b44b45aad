"""Run a compiled behavior against any robot, not just the simulator.

The robot is anything with the sensor attributes the behavior reads (``bumper``, ``x``,
``y``, ``theta``, ...) and one actuator, ``set_velocity(linear, angular)``. The tick is
hosted in a generator, so the behavior's state lives in fast locals between ticks; what
it reads and writes is ``compile.contract``'s, as in the simulator's loop.
"""

from __future__ import annotations

import math
import random
from typing import Protocol

from .compile import CompiledBehavior, compile_behavior, contract
from .compile.base import bind_functions
from .ir import Behavior
from .library import SENSORS


class Robot(Protocol):
    """The small interface a behavior sees: sensors as attributes, one velocity actuator."""

    def set_velocity(self, linear: float, angular: float) -> None: ...


STATUS_NAMES = ("RUNNING", "SUCCESS", "FAILURE")


class Controller:
    """Tick a behavior against a robot: ``controller.tick(robot, time)`` once per step.

    >>> controller = Controller(behavior, seed=0)
    >>> active_name = controller.tick(robot, sim_time)
    >>> controller.status  # a tree's root status after that tick: RUNNING, SUCCESS, ...
    """

    def __init__(self, behavior: Behavior | CompiledBehavior, seed: int = 0) -> None:
        compiled = (
            behavior if isinstance(behavior, CompiledBehavior) else compile_behavior(behavior)
        )
        self.compiled = compiled
        self.names = compiled.names
        self.status = "RUNNING"
        reads = [s for s in SENSORS if s in compiled.sensors_read]
        active, status = contract.outputs(compiled)
        lines = ["def controller(robot_box):"]
        lines += [f"    {name} = {value}" for name, value in contract.SENSOR_DEFAULTS.items()]
        lines += ["    " + line for line in contract.setup_lines(compiled)]
        lines += ["    while True:", f"        robot, {contract.TIME} = robot_box"]
        lines += [f"        {name} = robot.{name}" for name in reads]
        lines += ["        " + line for line in compiled.tick]
        lines += [
            f"        robot.set_velocity({contract.COMMAND[0]}, {contract.COMMAND[1]})",
            f"        yield {active}, {status}",
        ]
        namespace: dict[str, object] = bind_functions(compiled, random.Random(seed))
        namespace["fn_inf"] = math.inf
        self._filename = f"<controller:{compiled.name}>"
        source = "\n".join(lines) + "\n"
        contract.register_source(self._filename, source)
        exec(compile(source, self._filename, "exec"), namespace)
        self._box: list = [None, 0.0]
        self._active = compiled.initial_active
        self._gen = namespace["controller"](self._box)  # type: ignore[operator]

    def tick(self, robot: Robot, time: float = 0.0) -> str:
        """Read the robot's sensors, run one tick, command the robot; returns what is active."""
        self._box[0], self._box[1] = robot, time
        try:
            active, status = next(self._gen)
        except (ArithmeticError, ValueError) as exc:
            raise contract.runtime_error(
                self.compiled, self._filename, time, self._active, exc
            ) from None
        self._active = active
        self.status = STATUS_NAMES[status]
        return self.names[active] if active >= 0 else ""
