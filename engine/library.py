"""The one library of names every expression may use, shared by FSMs and behavior trees.

Each function has an arity, a result type and the Python callable the compiled code
binds it to. Draw functions take their numbers from the run's single ``random.Random``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

NUMBER = "number"
BOOL = "bool"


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
    division by zero. Otherwise exactly ``**``, so results stay bit-identical."""
    result = base**exponent
    if type(result) is complex:
        raise ValueError(f"({base!r}) ** {exponent!r} is not a real number")
    return result


# Operators the generated code calls as functions (bound like the library's functions).
OPERATOR_FUNCTIONS: dict[str, Callable] = {"pow": real_pow}


@dataclass(frozen=True)
class Function:
    name: str
    min_args: int
    max_args: int | None  # None: variadic
    doc: str
    impl: Callable | None = None  # None for draws: bound to the run's RNG at run time
    draw: str = ""  # name of the random.Random method a draw calls

    def arity_text(self) -> str:
        if self.max_args is None:
            return f"at least {self.min_args}"
        if self.min_args == self.max_args:
            return str(self.min_args)
        return f"{self.min_args} to {self.max_args}"


FUNCTIONS: dict[str, Function] = {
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

CONSTANTS: dict[str, float] = {"pi": math.pi, "tau": math.tau, "e": math.e, "inf": math.inf}

# The robot interface, as compiled code sees it: each sensor is read from a local of the
# same name, and the behavior writes its command to the locals `v` and `w`.
ODOMETRY: tuple[str, ...] = ("x", "y", "theta")
OPTIONAL_SENSORS: dict[str, str] = {
    "bumper": "true while the front bumper is pressed (set by the last move)",
    "bumper_left": "true while the left half of the bumper is pressed",
    "bumper_right": "true while the right half of the bumper is pressed",
    "wall_distance": "distance from the right side to the nearest wall or obstacle, "
    "up to 0.3 m; inf when nothing is in range",
}
SENSORS: tuple[str, ...] = (*ODOMETRY, *OPTIONAL_SENSORS)
BOOL_SENSORS: frozenset[str] = frozenset({"bumper", "bumper_left", "bumper_right"})
SIM_TIME_LOCAL = "time_"

TIMER = "t"  # time in the current state or leaf
SIM_TIME = "time"  # simulated time since the start of the run
