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

One clock: the behavior's time is the tick count times the file's ``sim.dt``, as in the
simulator, so ``t``, ``time``, ``timeout``, ``delay`` and ``cooldown`` all count ticks.
The host's ``time`` is only checked (finite, not going backwards) and its rate compared
with that clock's: when the host's mean period over CLOCK_WINDOW ticks is off ``sim.dt``
by more than CLOCK_TOLERANCE, the same way in two windows in a row (the host ticks at
another rate than ``sim.dt``, or its time stands still), a ClockWarning says so, once. A
tick that comes late (a pause of the host's process) is not warned of: it puts one window
off, and the tick that catches up, if any, puts one off the other way.

The host reads and sets the file's own ``variables:`` between ticks (``get``/``set``,
the blackboard of py_trees and BT.CPP): the generator answers a ``send`` at a second
``yield`` after the tick's, so a tick costs one ``is not None`` test for it.
"""

from __future__ import annotations

import math
import numbers
import random
import warnings
from collections.abc import Callable, Mapping
from typing import NoReturn, Protocol

from .compile import CompiledBehavior, compile_behavior, contract
from .compile.base import bind_functions, compile_source, variables_end
from .errors import UsageError
from .expressions import suggest
from .inputs import api_names
from .ir import Behavior
from .library import BOOL, EXTENSION_SENSORS, SENSORS
from .options import is_bool

__all__ = ["ClockWarning", "Controller", "ControllerFailed", "Robot"]


class Robot(Protocol):
    """The small interface a behavior sees: sensors as attributes, one velocity actuator."""

    def set_velocity(self, linear: float, angular: float) -> None: ...


STATUS_NAMES = ("RUNNING", "SUCCESS", "FAILURE")


class ControllerFailed(UsageError):
    """A tick of a Controller whose behavior failed in an earlier tick (a SimulationError,
    or an interrupt in the middle of a tick): its state cannot be trusted, so it refuses
    every later tick. ``time`` is when it failed, on the behavior's clock (ticks × ``sim.dt``),
    shown as the SimulationError before it showed it (milliseconds); ``reset()`` it, or make
    a new Controller, to go on."""

    def __init__(self, time: float, cause: str) -> None:
        self.time = time
        super().__init__(
            f"this controller failed at t = {time:.3f} s ({cause}); reset() it or make a new one"
        )


class ClockWarning(UserWarning):
    """The host's clock runs at another rate than the behavior's (ticks × ``sim.dt``): its
    mean period was off ``sim.dt`` by more than CLOCK_TOLERANCE, the same way, over two
    windows of CLOCK_WINDOW ticks in a row (or its time stood still)."""


# The host's rate is measured over windows of this many ticks (at 60 Hz, 0.4 s: a loop's
# jitter of a few ms is about 1 % of a window), and is another rate than sim.dt's when two
# windows in a row are off by more than this fraction of sim.dt, the same way (sim.dt
# rounded, 0.0167 for 1/60, is 0.2 % off).
CLOCK_WINDOW = 25
CLOCK_TOLERANCE = 0.05


# The generated code's names for what the host sends between ticks (no behavior's local
# ends in "host_").
_SENT, _NAME, _VALUE = "sent_host_", "n_host_", "x_host_"


class Controller:
    """Tick a behavior against a robot: ``controller.tick(robot, time)`` once per step.

    >>> controller = Controller.from_file("behaviors/fsm.yaml", seed=0)
    >>> active_name = controller.tick(robot, sim_time)
    >>> controller.status  # a tree's root status after that tick: RUNNING, SUCCESS, ...

    Each tick reads the sensors the behavior uses from the robot's attributes, runs the
    behavior once and calls ``robot.set_velocity(linear, angular)`` with the unclamped
    command. Every timer counts ticks: the behavior's time is ``ticks × sim.dt`` (as in
    the simulator), whatever ``time`` the host passes. ``get``/``set``/``variables``
    reach the file's ``variables:`` between ticks; ``reset`` starts over.
    """

    def __init__(self, behavior: Behavior | CompiledBehavior, seed: int = 0) -> None:
        compiled = (
            behavior if isinstance(behavior, CompiledBehavior) else compile_behavior(behavior)
        )
        self.compiled = compiled
        self.names: list[str] = compiled.names
        # The robot attributes each tick reads.
        self.sensors: tuple[str, ...] = tuple(s for s in SENSORS if s in compiled.sensors_read)
        # The file's own variables (an included file's are its own, reached by remap).
        public = [a for a in compiled.behavior.variables if a.local == f"var_{a.name}"]
        self._variables: dict[str, int] = {a.name: i for i, a in enumerate(public)}
        self._kinds = tuple(compiled.behavior.local_kinds.get(a.local) for a in public)
        self._dt = compiled.behavior.dt
        self._seed = seed
        self._filename = f"<controller:{compiled.name}>"
        source = _controller_source(compiled, self.sensors, [a.local for a in public])
        contract.register_source(self._filename, source)
        self._rng = random.Random(seed)
        namespace: dict[str, object] = bind_functions(compiled, self._rng)
        namespace.update(fn_inf=math.inf, as_bool=_as_bool, as_number=_as_number)
        exec(compile_source(source, self._filename, compiled.behavior), namespace)
        self._initial: tuple = ()  # the variables' initial values: the generator's first yield
        self._read: Callable = namespace["read"]  # type: ignore[assignment]
        self._controller: Callable = namespace["controller"]  # type: ignore[assignment]
        self.reset()

    def reset(self) -> None:
        """Start over, as a new Controller of the same behavior and seed would (a failed
        one too): the initial state, the variables at their initial values, no ticks
        yet, draws from the seed again. No ``on_exit`` or ``on_halt`` runs, and the robot
        is not commanded: stop it yourself. The next tick is the behavior's t = 0."""
        self.status = "RUNNING"
        self._rng.seed(self._seed)
        self._ticks = 0
        self._box: list = [0.0, (), []]  # time, sensor values, variables set before a tick
        self._active = self.compiled.initial_active
        self._last = -math.inf  # the host's previous time
        # The host's clock: the tick count at which it is next looked at (inf once warned
        # of), the (ticks, host time) its window began at, and the last window's (ticks,
        # host seconds).
        self._check: float = 1
        self._mark: tuple[int, float] | None = None
        self._window: tuple[int, float] = (0, 0.0)
        self._failed: tuple[float, str] | None = None  # when and why a tick failed
        self._gen = self._controller(self._box)
        self._initial = next(self._gen)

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

    @property
    def dt(self) -> float:
        """The file's ``sim.dt``: the period to tick at, which every timer counts."""
        return self._dt

    @property
    def time(self) -> float:
        """The behavior's clock: ticks so far × ``sim.dt`` (the next tick's ``time``)."""
        return self._ticks * self._dt

    def tick(self, robot: Robot, time: float | None = None) -> str:
        """Read the robot's sensors, run one tick, command the robot; returns what is active.

        The tick is the behavior's ``ticks × sim.dt`` seconds. ``time``, the host's
        clock, is checked: a finite number of seconds, not before the previous tick's;
        when its rate is another than ``sim.dt``'s (module doc) a ClockWarning says so,
        once. A bad time or sensor value, or a missing sensor or
        ``set_velocity``, is a UsageError before anything changes (the tick can be
        retried); an error the robot raises while being read or commanded is passed on as
        it is, the controller unchanged. A failure in the behavior's code is a
        SimulationError, and every later tick a ControllerFailed."""
        if self._failed is not None:
            raise ControllerFailed(*self._failed)
        if time is not None and (time.__class__ is not float or not self._last <= time < math.inf):
            time = self._checked_time(time)
        try:
            command, values = self._read(robot)
        except AttributeError as exc:
            self._missing(robot, exc)
        box, now = self._box, self._ticks * self._dt
        box[0], box[1] = now, values
        try:
            active, status, linear, angular = next(self._gen)
        except BaseException as exc:  # (an interrupt, too, in the middle of the tick)
            self._failed = (now, str(exc) or type(exc).__name__)
            if not isinstance(exc, ArithmeticError | ValueError):
                raise
            active = self._active_at(exc)
            error = contract.runtime_error(self.compiled, self._filename, now, active, exc)
            raise error from None
        self._ticks += 1
        self._active = active
        self.status = STATUS_NAMES[status]
        if time is not None:
            self._last = time
            if self._ticks >= self._check:
                self._clock(time)
        command(linear, angular)
        return self.names[active] if active >= 0 else ""

    def _active_at(self, exc: BaseException) -> int:
        """What was active when the tick failed: the generator's own ``active`` local, as
        the simulator's loop returns it (an entry's hooks run after the transition set it,
        so a failing ``on_enter`` is in the state entered); else the last tick's."""
        tb = exc.__traceback__
        while tb is not None:
            code = tb.tb_frame.f_code
            if code.co_filename == self._filename and code.co_name == "controller":
                active = tb.tb_frame.f_locals.get(self.compiled.active_local)
                return active if isinstance(active, int) else self._active
            tb = tb.tb_next
        return self._active

    def _clock(self, time: float) -> None:
        """At a window's end, the host's time over it against ``sim.dt``'s; the ClockWarning,
        once, when this window and the one before are both off by more than the
        tolerance, the same way (a late tick and the one that catches up are off
        opposite ways, in one window or two)."""
        ticks, mark = self._ticks, self._mark
        self._mark, self._check = (ticks, time), ticks + CLOCK_WINDOW
        if mark is None:  # the first tick the host gave a time: the first window starts
            return
        window = (ticks - mark[0], time - mark[1])
        before, self._window = self._window, window
        off, off_before = self._off(window), self._off(before)
        if min(abs(off), abs(off_before)) > CLOCK_TOLERANCE and (off > 0) == (off_before > 0):
            self._check = math.inf
            self._warn_clock(window[0] + before[0], window[1] + before[1])

    def _off(self, window: tuple[int, float]) -> float:
        """How far the host's mean period over ``window`` is off ``sim.dt``, as a fraction."""
        ticks, seconds = window
        return seconds / (ticks * self._dt) - 1 if ticks else 0.0

    def _warn_clock(self, ticks: int, seconds: float) -> None:
        """The ClockWarning: the host's rate and the file's over the last ``ticks`` ticks."""
        behavior = f"{ticks} ticks × sim.dt = {ticks * self._dt:.6g} s"
        if seconds == 0:
            message = (
                f"time: the host's clock stood still over the last {ticks} ticks (the"
                f" behavior's: {behavior}): pass tick() the host's time now, or no time"
            )
        else:
            message = (
                f"time: over the last {ticks} ticks the host's clock advanced {seconds:.6g} s,"
                f" the behavior's {behavior}: the host ticks every {seconds / ticks:.6g} s"
                f" on average, the file's sim.dt is {self._dt:.6g} s; every timer (t, time,"
                " timeout, delay, cooldown) counts ticks × sim.dt, so set sim.dt to the"
                " host's period"
            )
        warnings.warn(message, ClockWarning, stacklevel=4)

    @property
    def variables(self) -> dict[str, object]:
        """The file's variables and their values now (a new dict at each read)."""
        return dict(zip(self._variables, self._values(), strict=True))

    def get(self, name: str) -> object:
        """The value of the file's variable ``name`` now."""
        return self._values()[self._index(name)]

    def set(self, name: str, value: object) -> None:
        """Set the file's variable ``name`` between ticks (before the first tick: before
        the initial state's ``on_enter``). The value must be of the variable's type (a
        number, or true/false), else a UsageError and nothing changes."""
        index = self._index(name)
        what = f"variables.{name}"
        value = _as_bool(what, value) if self._kinds[index] == BOOL else _as_number(what, value)
        if self._ticks == 0:
            self._box[2].append((index, value))
        else:
            self._gen.send(((index, value),))

    def _index(self, name: object) -> int:
        if self._failed is not None:
            raise ControllerFailed(*self._failed)
        index = self._variables.get(name) if isinstance(name, str) else None
        if index is None:
            if not self._variables:
                raise UsageError(f"variables.{name}: unknown: the behavior has no variables")
            known = ", ".join(self._variables)
            raise UsageError(
                f"variables.{name}: unknown variable{suggest(str(name), self._variables)};"
                f" the behavior's: {known}"
            )
        return index

    def _values(self) -> tuple:
        """The variables' values: asked of the generator after a tick; before the first,
        what ``set`` gave, else the initial value."""
        if self._failed is not None:
            raise ControllerFailed(*self._failed)
        if self._ticks:
            return self._gen.send(())
        values = list(self._initial)
        for index, value in self._box[2]:
            values[index] = value
        return tuple(values)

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


def _controller_source(
    compiled: CompiledBehavior, sensors: tuple[str, ...], variables: list[str]
) -> str:
    """``read(robot)`` and the generator ``controller(box)``: the set-up up to the
    variables' initial values, which it yields (at ``reset``: the values before the first
    tick come from the code that sets them); at the first tick's ``next``, the rest of the
    set-up (the variables the host set before it applied before the initial state's
    entry), then per tick the tick and a ``yield`` of its outputs; a ``send`` after it sets
    variables and gets their values, at a second ``yield``, until the next tick's ``next``."""
    extension = [s for s in sensors if s in EXTENSION_SENSORS]
    active, status = contract.outputs(compiled)
    values = f"({''.join(v + ', ' for v in variables)})"
    lines = _read_lines(sensors)
    lines += ["def controller(box):"]
    lines += [f"    {name} = {value}" for name, value in contract.SENSOR_DEFAULTS.items()]
    setup = contract.setup_lines(compiled)
    split = len(setup) - len(compiled.init) + variables_end(compiled)
    lines += ["    " + line for line in setup[:split]]
    lines += [f"    yield {values}"]
    # Extension sensors have no neutral value: the first tick's reading is read before
    # the initial state's on_enter, which may use it.
    lines += [f"    {name} = box[1][{sensors.index(name)}]" for name in extension]
    lines += ["    " + line for line in _set_lines("box[2]", variables)]
    lines += ["    " + line for line in setup[split:]]
    lines += ["    while True:", f"        {contract.TIME} = box[0]"]
    lines += [f"        {', '.join(sensors)}, = box[1]"] if sensors else []
    lines += ["        " + line for line in compiled.tick]
    lines += [f"        {_SENT} = yield {active}, {status}, {', '.join(contract.COMMAND)}"]
    lines += [f"        while {_SENT} is not None:"]
    lines += ["            " + line for line in _set_lines(_SENT, variables)]
    lines += [f"            {_SENT} = yield {values}"]
    return "\n".join(lines) + "\n"


def _set_lines(pairs: str, variables: list[str]) -> list[str]:
    """Assign each (index, value) of ``pairs`` to the variable of that index."""
    if not variables:
        return []
    lines = [f"for {_NAME}, {_VALUE} in {pairs}:"]
    for i, local in enumerate(variables):
        lines.append(f"    {'if' if i == 0 else 'elif'} {_NAME} == {i}: {local} = {_VALUE}")
    return lines


def _read_lines(sensors: tuple[str, ...]) -> list[str]:
    """``read(robot)``: the actuator and the sensors' values, each checked by one type
    test (and a NaN test for numbers) on the way of right values; anything else goes to
    ``as_bool``/``as_number``, which take what stands for one (numpy's, 0/1) or refuse."""
    lines = ["def read(robot):"]
    for name in sensors:
        lines.append(f"    {name} = robot.{name}")
        if SENSORS[name].type == BOOL:
            check = f"as_bool('robot.{name}', {name})"
            lines.append(f"    if {name}.__class__ is not bool: {name} = {check}")
        else:
            test = f"{name}.__class__ is not float or {name} != {name}"
            lines.append(f"    if {test}: {name} = as_number('robot.{name}', {name})")
    lines.append(f"    return robot.set_velocity, ({''.join(n + ', ' for n in sensors)})")
    return lines


def _as_bool(what: str, value: object) -> bool:
    """A bool sensor's value: True or False (numpy's too), or the whole numbers 0 and 1."""
    if is_bool(value):
        return bool(value)
    if isinstance(value, numbers.Integral) and value in (0, 1):
        return bool(value)
    _refuse(what, "true or false", value)


def _as_number(what: str, value: object) -> float:
    """A number sensor's value: a real number (numpy's too), not NaN; inf is a reading
    (no wall in range)."""
    if not is_bool(value) and isinstance(value, numbers.Real) and not math.isnan(value):
        return float(value)
    _refuse(what, "a number", value)


def _refuse(what: str, wanted: str, value: object) -> NoReturn:
    shown = repr(value)
    shown = shown if len(shown) <= 40 else shown[:39] + "…"
    got = "None" if value is None else f"{type(value).__name__} {shown}"
    raise UsageError(f"{what}: expected {wanted}, got {got}")
