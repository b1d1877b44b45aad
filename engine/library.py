"""The one library of names every expression may use, shared by FSMs and behavior trees.

Each function has an arity, a result type and the Python callable the compiled code
binds it to. Draw functions take their numbers from the run's single ``random.Random``.

Installed packages extend the library through two entry point groups (see
docs/extensions.md): ``roombactl.functions`` (each entry point names a :class:`Function`)
and ``roombactl.sensors`` (each names a :class:`Sensor`). They are loaded once, on first
use of ``FUNCTIONS`` or the sensor tables, and checked like the built-ins: a bad
registration is an :class:`ExtensionError` naming the distribution and the entry point.
A behavior file can only name what is registered; it never imports anything itself.

Extension code also fails at run time like a built-in, never with a traceback: each
registered function is bound through ``_guarded`` (and each sensor's per-run reader
through the same rules, in roombactl.sim.extension_sensors), so that whatever it raises,
or a result that is not a number, becomes an :class:`ExtensionFailure` naming the
extension and its package: a ValueError, which a run reports located at the expression
that called it, like ``sqrt(-1)``.
"""

from __future__ import annotations

import keyword
import math
import numbers
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field, replace
from typing import Any, Generic, TypeVar

from .errors import RoombactlError

__all__ = [
    "BOOL",
    "FUNCTIONS",
    "NUMBER",
    "SENSORS",
    "ExtensionError",
    "ExtensionFailure",
    "Function",
    "Sensor",
    "reload_extensions",
]

NUMBER = "number"
BOOL = "bool"
# A value's type as messages name it (a condition's value is written true/false).
KIND_TEXT = {NUMBER: "a number", BOOL: "true/false"}


def clamp(value: float, low: float, high: float) -> float:
    return low if value < low else high if value > high else value


def sign(value: float) -> float:
    return 1.0 if value > 0 else -1.0 if value < 0 else 0.0


def wrap_angle(angle: float) -> float:
    """Map an angle to [-pi, pi)."""
    return (angle + math.pi) % math.tau - math.pi


def lerp(a: float, b: float, fraction: float) -> float:
    return a + (b - a) * fraction


def real_pow(base: float, exponent: float) -> float:
    """``base ** exponent`` for the generated code (bound as ``fn_pow``): Python gives a
    complex number for a negative base and a fractional exponent, which would flow on
    silently (``c == 0`` is just false); this makes it a run-time error, located like a
    division by zero. Otherwise exactly ``**``, so results stay bit-identical; its errors
    in the product's words (its try costs nothing until it raises)."""
    try:
        result = base**exponent
    except OverflowError:
        raise ValueError(f"({base!r}) ** {exponent!r}: {TOO_LARGE}") from None
    except ZeroDivisionError:
        raise ValueError(
            f"({base!r}) ** {exponent!r}: zero cannot be raised to a negative power"
        ) from None
    if type(result) is complex:
        raise ValueError(f"({base!r}) ** {exponent!r} is not a real number")
    return result


# -- the library's failures in the product's words -----------------------------------------
# math's own messages name no function and no value ("math domain error", "math range
# error", "float division by zero" from log(x, 1)), and change between Python versions.
# CHECKED_FUNCTIONS wraps each function that can fail so that it says which call failed
# and why: a ValueError, located at its expression like any run-time failure. A wrapper
# costs a Python call (some 50 ns, a tenth of a simple behavior's step), so the
# simulator's loop binds the bare functions and, should a run fail, runs it again with
# these for the message (sim.runner); the Controller and constant folding bind these.
TOO_LARGE = "the result is too large"
FINITE = "the argument must be finite"
UNIT = "the argument must be from -1 to 1"


def _checked(name: str, impl: Callable | None, rule: str) -> Callable[[float], float]:
    """``impl`` (of one argument) failing as ``name(value): rule``."""
    assert impl is not None

    def checked(value: float) -> float:
        try:
            return impl(value)
        except (ArithmeticError, ValueError):
            raise ValueError(f"{name}({value!r}): {rule}") from None

    checked.__name__ = checked.__qualname__ = name
    return checked


_NATURAL = object()  # log() without a base


def checked_log(value: float, base: float = _NATURAL) -> float:  # type: ignore[assignment]
    """``math.log`` (natural, or to a base) failing in the product's words."""
    try:
        return math.log(value) if base is _NATURAL else math.log(value, base)
    except (ArithmeticError, ValueError):
        call = f"log({value!r})" if base is _NATURAL else f"log({value!r}, {base!r})"
        if not value > 0:  # math.log takes the value's log first
            raise ValueError(f"{call}: the argument must be positive") from None
        raise ValueError(f"{call}: the base must be positive and not 1") from None


# Operators the generated code calls as functions (bound like the library's functions).
OPERATOR_FUNCTIONS: dict[str, Callable] = {"pow": real_pow}


@dataclass(frozen=True)
class Function:
    """A function of the expression language. Extensions register instances of it: a
    pure function of numbers returning a number, with its arity (``max_args`` None: at
    least ``min_args``)."""

    name: str
    min_args: int
    max_args: int | None  # None: variadic
    doc: str
    impl: Callable | None = None  # None for draws: bound to the run's RNG at run time
    draw: str = ""  # name of the random.Random method a draw calls

    def arity_text(self) -> str:
        """How many arguments it takes, with the noun: "1 argument", "at least 2 arguments"."""
        if self.max_args is None:
            count = f"at least {self.min_args}"
        elif self.min_args == self.max_args:
            count = str(self.min_args)
        else:
            return f"{self.min_args} to {self.max_args} arguments"
        return f"{count} argument{'' if self.min_args == 1 else 's'}"


BUILTIN_FUNCTIONS: dict[str, Function] = {
    f.name: f
    for f in [
        Function("min", 2, None, "smallest argument", min),
        Function("max", 2, None, "largest argument", max),
        Function("abs", 1, 1, "absolute value", abs),
        Function("sqrt", 1, 1, "square root", math.sqrt),
        Function("hypot", 2, 2, "sqrt(a*a + b*b)", math.hypot),
        Function("sin", 1, 1, "sine (radians)", math.sin),
        Function("cos", 1, 1, "cosine (radians)", math.cos),
        Function("tan", 1, 1, "tangent (radians)", math.tan),
        Function("asin", 1, 1, "arc sine", math.asin),
        Function("acos", 1, 1, "arc cosine", math.acos),
        Function("atan", 1, 1, "arc tangent", math.atan),
        Function("atan2", 2, 2, "atan2(y, x), in (-pi, pi]", math.atan2),
        Function("exp", 1, 1, "e to the power", math.exp),
        Function("log", 1, 2, "natural log, or log to a base", math.log),
        Function("floor", 1, 1, "round down", lambda v: float(math.floor(v))),
        Function("ceil", 1, 1, "round up", lambda v: float(math.ceil(v))),
        Function("clamp", 3, 3, "clamp(value, low, high)", clamp),
        Function("sign", 1, 1, "-1, 0 or 1", sign),
        Function("wrap_angle", 1, 1, "angle mapped to [-pi, pi)", wrap_angle),
        Function("lerp", 3, 3, "lerp(a, b, fraction) = a + (b - a) * fraction", lerp),
        Function("uniform", 2, 2, "random number in [a, b] (one draw)", draw="uniform"),
        Function("normal", 2, 2, "normal(mean, sigma): Gaussian draw", draw="gauss"),
    ]
}


# The built-ins that can fail, as they are bound where a failure is to be told: each fails
# as "name(value): why" (see ``_checked``), with the bare one's value, bit for bit.
CHECKED_FUNCTIONS: dict[str, Callable] = {
    "sqrt": _checked("sqrt", math.sqrt, "the argument must not be negative"),
    **{n: _checked(n, BUILTIN_FUNCTIONS[n].impl, FINITE) for n in ("sin", "cos", "tan")},
    **{n: _checked(n, BUILTIN_FUNCTIONS[n].impl, UNIT) for n in ("asin", "acos")},
    "exp": _checked("exp", math.exp, TOO_LARGE),
    "log": checked_log,
    **{n: _checked(n, BUILTIN_FUNCTIONS[n].impl, FINITE) for n in ("floor", "ceil")},
}


def checked_function(name: str) -> Callable | None:
    """The callable a library function is bound to where its failure is to be told in the
    product's words: its checked form, else its own impl (None for a draw)."""
    return CHECKED_FUNCTIONS.get(name) or FUNCTIONS[name].impl


CONSTANTS: dict[str, float] = {"pi": math.pi, "tau": math.tau, "e": math.e, "inf": math.inf}


@dataclass(frozen=True)
class Sensor:
    """A sensor a behavior can read by name once ``robot.sensors`` lists it.

    ``type`` is ``"bool"`` (a condition) or ``"number"``. ``simulate(world, radius)`` says
    how the simulator computes it: called once per run with the ``roombactl.sim.world.World``
    and the robot's radius, it returns a function of the pose ``(x, y, theta)`` that the
    simulation loop calls after every move. Under ``Controller`` the sensor is read as the
    attribute of the same name of the user's robot object instead.
    """

    name: str
    type: str
    doc: str
    simulate: Callable[[Any, float], Callable[[float, float, float], Any]] | None = None


# The robot interface, as compiled code sees it: each sensor is read from a local of the
# same name, and the behavior writes its command to the locals `v` and `w`.
ODOMETRY: tuple[str, ...] = ("x", "y", "theta")
BUILTIN_SENSORS: dict[str, Sensor] = {
    s.name: s
    for s in [
        Sensor("x", NUMBER, "odometry: x in metres"),
        Sensor("y", NUMBER, "odometry: y in metres"),
        Sensor("theta", NUMBER, "odometry: heading in radians"),
        Sensor("bumper", BOOL, "true while the front bumper is pressed (set by the last move)"),
        Sensor("bumper_left", BOOL, "true while the left half of the bumper is pressed"),
        Sensor("bumper_right", BOOL, "true while the right half of the bumper is pressed"),
        Sensor(
            "wall_distance",
            NUMBER,
            "distance from the right side to the nearest wall or obstacle, "
            "up to 0.3 m; inf when nothing is in range",
        ),
    ]
}
SIM_TIME_LOCAL = "time_"

TIMER = "t"  # time in the current state or leaf
SIM_TIME = "time"  # simulated time since the start of the run
# Names an expression means something else by: never a function, sensor or variable.
_KEYWORDS = frozenset({TIMER, SIM_TIME, SIM_TIME_LOCAL, "v", "w", "true", "false"})


# -- extensions ---------------------------------------------------------------------------

FUNCTION_GROUP = "roombactl.functions"
SENSOR_GROUP = "roombactl.sensors"


class ExtensionError(RoombactlError):
    """An installed package registered a function or sensor roombactl cannot use. The
    message names the distribution and the entry point (one line); the CLI exits 2."""


class ExtensionFailure(ValueError):
    """Extension code failed while used (raised, or returned what its declaration
    forbids). A ValueError, so that a run reports it located like a built-in's failure
    (exit 1); the message names the extension and its package (one line)."""


def describe_failure(exc: BaseException) -> str:
    """``RuntimeError: message`` on one line (the message's whitespace collapsed)."""
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _guarded(fn: Function, owner: str) -> Function:
    """``fn`` with its impl wrapped (see module doc). Extensions only: built-ins stay
    bare, so a behavior that uses no extension pays nothing."""
    impl = fn.impl
    label = f"extension function {fn.name}() from {owner}"

    def call(*args: float) -> float:
        try:
            value = impl(*args)  # type: ignore[misc]
        except Exception as exc:
            raise ExtensionFailure(f"{label} raised {describe_failure(exc)}") from exc
        if type(value) is float or type(value) is int:  # the usual case, checked first
            return value
        if isinstance(value, int | float):  # bool, numpy.float64 (subclasses)
            return value
        if isinstance(value, numbers.Real):  # e.g. numpy.int64
            return float(value)
        raise ExtensionFailure(f"{label} returned {type(value).__name__}, not a number")

    call.__name__ = call.__qualname__ = fn.name
    call.__doc__ = fn.doc
    return replace(fn, impl=call)


@dataclass
class _Extensions:
    functions: dict[str, Function]
    sensors: dict[str, Sensor]
    owners: dict[str, str] = field(default_factory=dict)  # name -> "package version"


_loaded: _Extensions | None = None


_scanned: Any = None  # every installed entry point, read once per load (one metadata scan)


def _entry_points(group: str) -> list[Any]:
    """The installed entry points of a group, in a stable order (tests replace this)."""
    global _scanned
    if _scanned is None:
        from importlib.metadata import entry_points

        _scanned = entry_points()
    return sorted(_scanned.select(group=group), key=lambda ep: (ep.name, ep.value))


def _where(ep: Any, group: str) -> str:
    dist = getattr(ep, "dist", None)
    owner = f"{dist.name} {dist.version}" if dist is not None else "an installed package"
    return f"{owner}: entry point {group}: {ep.name} = {ep.value}"


def _check_name(name: str, taken: Mapping[str, str]) -> str:
    if not name.isidentifier() or keyword.iskeyword(name) or not name.isascii():
        return f"{name!r} is not a valid name (letters, digits and _, not a Python keyword)"
    if name.startswith("_"):
        return f"{name!r} starts with '_': such names are reserved"
    if name in _KEYWORDS or name in CONSTANTS:
        return f"{name!r} is a reserved name of the expression language"
    if name in taken:
        return f"{name!r} is already {taken[name]}"
    return ""


def _check_function(fn: Any) -> str:
    if not isinstance(fn, Function):
        return f"must name a roombactl Function, not {type(fn).__name__}"
    if fn.draw:
        return "extension functions must be pure: random draws cannot be registered"
    if not callable(fn.impl):
        return "its impl is not callable"
    if isinstance(fn.min_args, bool) or not isinstance(fn.min_args, int) or fn.min_args < 0:
        return f"min_args must be a whole number >= 0, got {fn.min_args!r}"
    if fn.max_args is not None and (
        isinstance(fn.max_args, bool)
        or not isinstance(fn.max_args, int)
        or fn.max_args < fn.min_args
    ):
        return f"max_args must be None or a whole number >= min_args, got {fn.max_args!r}"
    return ""


def _check_sensor(sensor: Any) -> str:
    if not isinstance(sensor, Sensor):
        return f"must name a roombactl Sensor, not {type(sensor).__name__}"
    if sensor.type not in (BOOL, NUMBER):
        return f"type must be {BOOL!r} or {NUMBER!r}, got {sensor.type!r}"
    if not callable(sensor.simulate):
        return "simulate must be a function (world, radius) -> (x, y, theta) -> value"
    return ""


def _load() -> _Extensions:
    """Load and check every registered extension (once per process)."""
    global _loaded, _scanned
    if _loaded is not None:
        return _loaded
    taken: dict[str, str] = {n: "a built-in function" for n in BUILTIN_FUNCTIONS}
    taken |= {n: "a built-in sensor" for n in BUILTIN_SENSORS}
    found = _Extensions({}, {})
    for group, check, into in (
        (FUNCTION_GROUP, _check_function, found.functions),
        (SENSOR_GROUP, _check_sensor, found.sensors),
    ):
        for ep in _entry_points(group):
            where = _where(ep, group)
            problem = _check_name(ep.name, taken)
            if problem:
                raise ExtensionError(f"{where}: {problem}")
            try:
                obj = ep.load()
            except Exception as exc:  # an extension that fails to import is reported, located
                text = " ".join(str(exc).split()) or type(exc).__name__
                raise ExtensionError(f"{where}: cannot load it: {text}") from None
            owner = where.split(":")[0]
            problem = check(obj)
            if not problem and obj.name != ep.name:
                problem = f"the entry point's name differs from the object's ({obj.name!r})"
            if problem:
                raise ExtensionError(f"{where}: {problem}")
            entry: Any = _guarded(obj, owner) if group == FUNCTION_GROUP else obj
            into[ep.name] = entry
            found.owners[ep.name] = owner
            taken[ep.name] = f"registered by {owner}"
    _loaded = found
    _scanned = None  # the tables hold what they need
    return found


def reload_extensions() -> None:
    """Forget the loaded extensions: the next use loads them again (for tests)."""
    global _loaded, _scanned
    _loaded = _scanned = None


V = TypeVar("V")


class _LazyTable(Mapping[str, V], Generic[V]):
    """A read-only table whose contents are built on first use (so that importing the
    engine does not scan the installed packages) and rebuilt after reload_extensions()."""

    def __init__(self, build: Callable[[_Extensions], Mapping[str, V]]) -> None:
        self._build = build
        self._for: _Extensions | None = None
        self._data: Mapping[str, V] = {}

    def _table(self) -> Mapping[str, V]:
        ext = _load()
        if self._for is not ext:
            self._data, self._for = dict(self._build(ext)), ext
        return self._data

    def __getitem__(self, key: str) -> V:
        return self._table()[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._table())

    def __len__(self) -> int:
        return len(self._table())

    def __contains__(self, key: object) -> bool:
        return key in self._table()

    def __repr__(self) -> str:
        return f"{type(self).__name__}({dict(self._table())!r})"


# The tables the engine reads: built-ins first, then registered extensions.
FUNCTIONS: Mapping[str, Function] = _LazyTable(lambda ext: {**BUILTIN_FUNCTIONS, **ext.functions})
SENSORS: Mapping[str, Sensor] = _LazyTable(lambda ext: {**BUILTIN_SENSORS, **ext.sensors})
# Sensors a robot must declare in robot.sensors before a behavior reads them (name -> doc).
OPTIONAL_SENSORS: Mapping[str, str] = _LazyTable(
    lambda ext: {
        n: s.doc for n, s in {**BUILTIN_SENSORS, **ext.sensors}.items() if n not in ODOMETRY
    }
)
BOOL_SENSORS: Mapping[str, Sensor] = _LazyTable(
    lambda ext: {n: s for n, s in {**BUILTIN_SENSORS, **ext.sensors}.items() if s.type == BOOL}
)
EXTENSION_SENSORS: Mapping[str, Sensor] = _LazyTable(lambda ext: ext.sensors)
# The package ("name version") that registered each extension function and sensor.
EXTENSION_OWNERS: Mapping[str, str] = _LazyTable(lambda ext: ext.owners)


class _Reserved(_LazyTable[str]):
    """RESERVED: its table, and every name starting with ``__`` (Python's special names,
    ``__import__``, ``__builtins__``: too many to list, and the generated code runs
    beside them)."""

    def __getitem__(self, key: str) -> str:
        if key.startswith("__"):
            return (
                "a name starting with __ (Python keeps those for its own: __import__, __builtins__)"
            )
        return super().__getitem__(key)

    def __contains__(self, key: object) -> bool:
        return (isinstance(key, str) and key.startswith("__")) or super().__contains__(key)


# What an expression reads as a Python keyword (a name expressions cannot hold; True and
# False are truth values there, as true and false). Soft keywords (match, case, _) are
# names like any other.
_PYTHON_KEYWORD = "a Python keyword (expressions are written in Python's syntax)"

# Every name a user may not give a constant, variable or state -> what it already is,
# for the one error at the name's definition ("'log' is a built-in function ...").
RESERVED: Mapping[str, str] = _Reserved(
    lambda ext: {
        **dict.fromkeys(keyword.kwlist, _PYTHON_KEYWORD),
        "True": "a truth value",
        "False": "a truth value",
        TIMER: "the timer of the current state or leaf",
        SIM_TIME: "the simulated time since the start of the run",
        "v": "the linear speed the behavior commands",
        "w": "the angular speed the behavior commands",
        "true": "a truth value",
        "false": "a truth value",
        **{n: f"a built-in constant ({value:.6g})" for n, value in CONSTANTS.items()},
        **{
            n: f"a built-in function of the expression library ({n}(): {f.doc})"
            for n, f in BUILTIN_FUNCTIONS.items()
        },
        **{
            n: f"a function of the expression library ({n}(): {f.doc}), registered by "
            f"{ext.owners[n]}"
            for n, f in ext.functions.items()
        },
        **{n: f"a sensor ({s.doc})" for n, s in BUILTIN_SENSORS.items()},
        **{n: f"a sensor ({s.doc}), registered by {ext.owners[n]}" for n, s in ext.sensors.items()},
    }
)


def safe_functions() -> dict[str, Callable]:
    """The pure functions constant folding may call (no draws), failing in the product's
    words."""
    return {name: fn for name in FUNCTIONS if (fn := checked_function(name)) is not None}
