"""Run a compiled behavior against any robot, not just the simulator.

The robot is anything with the sensor attributes the behavior reads (``bumper``, ``x``,
``y``, ``theta``, ..., and any sensor an installed extension registered) and one
actuator, ``set_velocity(linear, angular)``. The tick is hosted in a generator, so the
behavior's state lives in fast locals between ticks; what
it reads and writes is ``compile.contract``'s, as in the simulator's loop.
"""

from __future__ import annotations

import math
import random
from collections.abc import Mapping
from typing import Protocol

from .compile import CompiledBehavior, compile_behavior, contract
from .compile.base import bind_functions, compile_source
from .inputs import api_names
from .ir import Behavior
from .library import EXTENSION_SENSORS, SENSORS

__all__ = ["Controller", "Robot"]


class Robot(Protocol):
    """The small interface a behavior sees: sensors as attributes, one velocity actuator."""

    def set_velocity(self, linear: float, angular: float) -> None: ...


STATUS_NAMES = ("RUNNING", "SUCCESS", "FAILURE")


class Controller:
    """Tick a behavior against a robot: ``controller.tick(robot, time)`` once per step.

    >>> controller = Controller.from_file("behaviors/fsm.yaml", seed=0)
    >>> active_name = controller.tick(robot, sim_time)
    >>> controller.status  # a tree's root status after that tick: RUNNING, SUCCESS, ...

    Each tick reads the sensors the behavior uses from the robot's attributes, runs the
    behavior once (timers advance by the file's ``sim.dt`` per tick) and calls
    ``robot.set_velocity(linear, angular)`` with the unclamped command.
    """

    def __init__(self, behavior: Behavior | CompiledBehavior, seed: int = 0) -> None:
        compiled = (
            behavior if isinstance(behavior, CompiledBehavior) else compile_behavior(behavior)
        )
        self.compiled = compiled
        self.names: list[str] = compiled.names
        self.status = "RUNNING"
        # The robot attributes each tick reads.
        self.sensors: tuple[str, ...] = tuple(s for s in SENSORS if s in compiled.sensors_read)
        extension = [s for s in self.sensors if s in EXTENSION_SENSORS]
        active, status = contract.outputs(compiled)
        lines = ["def controller(robot_box):"]
        lines += [f"    {name} = {value}" for name, value in contract.SENSOR_DEFAULTS.items()]
        # Extension sensors have no neutral value: the first tick's reading is read before
        # the initial state's on_enter, which may use it.
        lines += ["    robot, time_ = robot_box"] if extension else []
        lines += [f"    {name} = robot.{name}" for name in extension]
        lines += ["    " + line for line in contract.setup_lines(compiled)]
        lines += ["    while True:", f"        robot, {contract.TIME} = robot_box"]
        lines += [f"        {name} = robot.{name}" for name in self.sensors]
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
        exec(compile_source(source, self._filename, compiled.behavior), namespace)
        self._box: list = [None, 0.0]
        self._active = compiled.initial_active
        self._gen = namespace["controller"](self._box)  # type: ignore[operator]

    @classmethod
    @api_names
    def from_file(
        cls,
        path: str,
        *,
        overrides: Mapping[str, str | float] | None = None,
        seed: int | None = None,
    ) -> Controller:
        """Load, validate and compile a behavior file for a real robot. ``overrides``
        replaces constants (as ``roombactl.run``'s do); ``seed`` defaults to the file's
        ``sim.seed``. Raises ``BehaviorFileError`` with every problem, located."""
        from . import options
        from .validate import validate_file

        path = options.path("path", path)
        seed = options.seed(seed) if seed is not None else None
        behavior = validate_file(path, options.override_texts(overrides) or None)
        return cls(behavior, seed=behavior.seed if seed is None else seed)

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
