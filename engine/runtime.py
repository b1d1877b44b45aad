"""Run a compiled behavior against any robot, not just the simulator.

The robot is anything with the sensor attributes the behavior reads (``bumper``, ``x``,
``y``, ``theta``, ...) and one actuator, ``set_velocity(linear, angular)``. The tick is
hosted in a generator, so the behavior's state lives in fast locals between ticks.
"""

from __future__ import annotations

import random
from typing import Protocol

from .compile import CompiledBehavior, compile_behavior
from .compile.base import bind_functions, compile_source
from .ir import Behavior
from .library import SENSORS


class Robot(Protocol):
    """The small interface a behavior sees: sensors as attributes, one velocity actuator."""

    def set_velocity(self, linear: float, angular: float) -> None: ...


class Controller:
    """Tick a behavior against a robot: ``controller.tick(robot, time)`` once per step.

    >>> controller = Controller(behavior, seed=0)
    >>> active_name = controller.tick(robot, sim_time)
    """

    def __init__(self, behavior: Behavior | CompiledBehavior, seed: int = 0) -> None:
        compiled = (
            behavior if isinstance(behavior, CompiledBehavior) else compile_behavior(behavior)
        )
        self.compiled = compiled
        self.names = compiled.names
        reads = [s for s in SENSORS if s in compiled.sensors_read]
        lines = ["def controller(robot_box):", "    v = 0.0; w = 0.0; nev = 0; EV = []"]
        lines.append(f"    entries = [0] * {len(compiled.names)}")
        lines.append("    bumper = False; bumper_left = False; bumper_right = False")
        lines.append("    x = y = theta = time_ = 0.0; wall_distance = float('inf')")
        lines += ["    " + line for line in compiled.init]
        if compiled.kind == "fsm":
            lines.append("    active = s")
        lines += ["    while True:", "        robot, time_ = robot_box"]
        lines += [f"        {name} = robot.{name}" for name in reads]
        lines += ["        " + line for line in compiled.tick]
        lines += ["        robot.set_velocity(v, w)", f"        yield {compiled.active_local}"]
        namespace: dict[str, object] = bind_functions(compiled, random.Random(seed))
        code = compile_source("\n".join(lines), f"<controller:{compiled.name}>", compiled.behavior)
        exec(code, namespace)
        self._box: list = [None, 0.0]
        self._gen = namespace["controller"](self._box)  # type: ignore[operator]

    def tick(self, robot: Robot, time: float = 0.0) -> str:
        """Read the robot's sensors, run one tick, command the robot; returns what is active."""
        self._box[0], self._box[1] = robot, time
        active = next(self._gen)
        return self.names[active] if active >= 0 else ""
