"""Run a compiled behavior against any robot, not just the simulator.

The robot is anything with the sensor attributes the behavior reads (``bumper``, ``x``,
``y``, ``theta``, ..., and any sensor an installed extension registered) and one
actuator, ``set_velocity(linear, angular)``. The tick is hosted in a generator, so the
behavior's state lives in fast locals between ticks; what
it reads and writes is ``compile.contract``'s, as in the simulator's loop.

Nothing of the robot's runs inside the generator: an exception escaping a generator ends
it for good (every later ``next`` is a bare StopIteration). So ``tick`` checks the time,
then reads and checks the sensors (a generated ``read``: one attribute read and one type
test per sensor when the values are right) and gets ``set_velocity`` *before* the tick
changes any state, and commands the robot after it. A bad input is a UsageError, and
the controller is as it was: the tick can be retried. A failure inside the behavior's
own code (``sqrt(-1)``, an extension function's) is a SimulationError located at the
expression, as in the simulator; it ends the generator, so every later tick raises
ControllerFailed.
"""

from __future__ import annotations

import math
import numbers
import random
from collections.abc import Callable, Mapping
from typing import NoReturn, Protocol

from .compile import CompiledBehavior, compile_behavior, contract
from .compile.base import bind_functions, compile_source
from .errors import UsageError
from .inputs import api_names
from .ir import Behavior
from .library import BOOL, EXTENSION_SENSORS, SENSORS
from .options import is_bool

__all__ = ["Controller", "ControllerFailed", "Robot"]


class Robot(Protocol):
    """The small interface a behavior sees: sensors as attributes, one velocity actuator."""

    def set_velocity(self, linear: float, angular: float) -> None: ...


STATUS_NAMES = ("RUNNING", "SUCCESS", "FAILURE")


class ControllerFailed(UsageError):
    """A tick of a Controller whose behavior failed in an earlier tick (a SimulationError,
    or an interrupt in the middle of a tick): its state cannot be trusted, so it refuses
    every later tick. ``time`` is when it failed; make a new Controller to go on."""

    def __init__(self, time: float, cause: str) -> None:
        self.time = time
        super().__init__(f"this controller failed at t = {time!r} s ({cause}); make a new one")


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
        lines = _read_lines(self.sensors)
        lines += ["def controller(box):"]
        lines += [f"    {name} = {value}" for name, value in contract.SENSOR_DEFAULTS.items()]
        # Extension sensors have no neutral value: the first tick's reading is read before
        # the initial state's on_enter, which may use it.
        lines += [f"    {name} = box[1][{self.sensors.index(name)}]" for name in extension]
        lines += ["    " + line for line in contract.setup_lines(compiled)]
        lines += ["    while True:", f"        {contract.TIME} = box[0]"]
        lines += [f"        {', '.join(self.sensors)}, = box[1]"] if self.sensors else []
        lines += ["        " + line for line in compiled.tick]
        lines += [f"        yield {active}, {status}, {', '.join(contract.COMMAND)}"]
        namespace: dict[str, object] = bind_functions(compiled, random.Random(seed))
        namespace.update(fn_inf=math.inf, as_bool=_as_bool, as_number=_as_number)
        self._filename = f"<controller:{compiled.name}>"
        source = "\n".join(lines) + "\n"
        contract.register_source(self._filename, source)
        exec(compile_source(source, self._filename, compiled.behavior), namespace)
        self._read: Callable = namespace["read"]  # type: ignore[assignment]
        self._box: list = [0.0, ()]
        self._active = compiled.initial_active
        self._last = -math.inf  # the previous tick's time
        self._failed: tuple[float, str] | None = None  # when and why a tick failed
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
        """Read the robot's sensors, run one tick, command the robot; returns what is active.

        A bad time or sensor value, or a missing sensor or ``set_velocity``, is a
        UsageError before anything changes (the tick can be retried); an error the
        robot raises while being read or commanded is passed on as it is, the controller
        unchanged. A failure in the behavior's code is a SimulationError, and every later
        tick a ControllerFailed."""
        if self._failed is not None:
            raise ControllerFailed(*self._failed)
        if time.__class__ is not float or not self._last <= time < math.inf:
            time = self._checked_time(time)
        try:
            command, values = self._read(robot)
        except AttributeError as exc:
            self._missing(robot, exc)
        box = self._box
        box[0], box[1] = time, values
        try:
            active, status, linear, angular = next(self._gen)
        except BaseException as exc:  # (an interrupt, too, in the middle of the tick)
            self._failed = (time, str(exc) or type(exc).__name__)
            if not isinstance(exc, ArithmeticError | ValueError):
                raise
            error = contract.runtime_error(self.compiled, self._filename, time, self._active, exc)
            raise error from None
        self._last, self._active = time, active
        self.status = STATUS_NAMES[status]
        command(linear, angular)
        return self.names[active] if active >= 0 else ""

    def _checked_time(self, time: object) -> float:
        """``time`` as a float, or a UsageError: a finite number of seconds, not before the
        previous tick's (the slow path of ``tick``'s one comparison)."""
        if isinstance(time, bool) or not isinstance(time, numbers.Real):
            _refuse("time", "a finite number of seconds", time)
        seconds = float(time)
        if not math.isfinite(seconds):
            _refuse("time", "a finite number of seconds", time)
        if seconds < self._last:
            raise UsageError(
                f"time: {seconds!r} s is before the previous tick's {self._last!r} s:"
                " time must not go backwards"
            )
        return seconds

    def _missing(self, robot: object, exc: AttributeError) -> NoReturn:
        """The UsageError naming the sensor or actuator the robot lacks (``exc`` itself if
        it has them all: an AttributeError raised inside one of its properties)."""
        present = set(dir(robot))  # (hasattr is False for a property that raised it)
        for name in self.sensors:
            if name not in present and not hasattr(robot, name):
                raise UsageError(
                    f"robot.{name}: missing: the behavior reads this sensor, so the robot"
                    f" needs a {name!r} attribute"
                ) from None
        if "set_velocity" not in present and not hasattr(robot, "set_velocity"):
            raise UsageError(
                "robot.set_velocity: missing: a robot needs a set_velocity(linear, angular) method"
            ) from None
        raise exc


def _read_lines(sensors: tuple[str, ...]) -> list[str]:
    """``read(robot)``: the actuator and the sensors' values, each checked by one type
    test (and a NaN test for numbers) on the way of right values; anything else goes to
    ``as_bool``/``as_number``, which take what stands for one (numpy's, 0/1) or refuse."""
    lines = ["def read(robot):"]
    for name in sensors:
        lines.append(f"    {name} = robot.{name}")
        if SENSORS[name].type == BOOL:
            lines.append(f"    if {name}.__class__ is not bool: {name} = as_bool({name!r}, {name})")
        else:
            test = f"{name}.__class__ is not float or {name} != {name}"
            lines.append(f"    if {test}: {name} = as_number({name!r}, {name})")
    lines.append(f"    return robot.set_velocity, ({''.join(n + ', ' for n in sensors)})")
    return lines


def _as_bool(name: str, value: object) -> bool:
    """A bool sensor's value: True or False (numpy's too), or the whole numbers 0 and 1."""
    if is_bool(value):
        return bool(value)
    if isinstance(value, numbers.Integral) and value in (0, 1):
        return bool(value)
    _refuse(f"robot.{name}", "true or false", value)


def _as_number(name: str, value: object) -> float:
    """A number sensor's value: a real number (numpy's too), not NaN; inf is a reading
    (no wall in range)."""
    if not is_bool(value) and isinstance(value, numbers.Real) and not math.isnan(value):
        return float(value)
    _refuse(f"robot.{name}", "a number", value)


def _refuse(what: str, wanted: str, value: object) -> NoReturn:
    shown = repr(value)
    shown = shown if len(shown) <= 40 else shown[:39] + "…"
    got = "None" if value is None else f"{type(value).__name__} {shown}"
    raise UsageError(f"{what}: expected {wanted}, got {got}")
