"""The choices and number ranges of the options the command line and the Python API share,
defined once: the CLI builds its ``click.Choice`` and ``IntRange`` from them, the API
checks its parameters against them (``choice``, ``number``), so that the two accept the
same values. A refusal is an ``engine.inputs.InputError``, named as its caller names it
(``engine='turbo': ...`` from the API).

The API's other parameters are checked for their type here too, once (``path``,
``flag``, ``items``, ``text``, ``duration``, ``seed``, ``override_texts``): click does it
for the CLI, and a Python caller's wrong type otherwise failed deep inside, as a bare
TypeError or AttributeError. Each refusal is a UsageError naming the parameter as given.

Pure Python and light: cli.py imports it at start-up, before any command runs (so
engine.inputs is imported only to refuse something).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from typing import NoReturn

from .limits import Range, number_text

ENGINES = ("python", "fast", "auto")
EXECUTORS = ("local", "dask")
PLOT_KINDS = ("path", "coverage", "timeline")
GRAPH_FORMATS = ("mermaid", "dot", "text", "btcpp")

# -j at most: each worker is a process with the engine loaded, so -j 100000 ran a machine
# out of memory; this is well above the cores of one machine, the most that can help.
MAX_JOBS = 256
JOBS = Range(1, MAX_JOBS, "", whole=True)
CHUNK = Range(1, 100_000, "", whole=True)  # seeds per task
CELL = Range(0.001, 1.0, "m")  # a coverage cell's side
SPEED = Range(0.01, 1e6, "times real time")  # --live's playback speed


def choice(input: str, value: object, choices: Sequence[str]) -> str:
    """``value`` if it is one of ``choices``; else an InputError naming ``input`` (a key
    of engine.inputs.PARAMETERS) and the value given."""
    if isinstance(value, str) and value in choices:
        return value
    from . import inputs

    # (the input's name is the thing's: "unknown engine", "unknown kind")
    raise inputs.problem(
        input, f"unknown {input}; choose from {', '.join(choices)}", value=_given(value)
    )


def number(input: str, value: object, allowed: Range) -> None:
    """Refuse (InputError naming ``input``) what is not a number in ``allowed``: a bool, a
    string, NaN, or a fraction where a whole number is wanted."""
    from . import inputs

    kind = numbers.Integral if allowed.whole else numbers.Real
    if isinstance(value, bool) or not isinstance(value, kind):
        wanted = "a whole number" if allowed.whole else "a number"
        raise inputs.problem(input, f"must be {wanted}", value=_given(value))
    if not math.isfinite(float(value)):
        got = number_text(float(value))
        raise inputs.problem(input, f"must be {allowed.text()}, got {got}", value=_given(value))
    problem = allowed.problem(value)  # type: ignore[arg-type]  # (a numbers.Real)
    if problem:
        raise inputs.problem(input, problem, value=_given(value))


def path(parameter: str, value: object) -> str:
    """A file parameter of the API (``path``, ``paths[0]``) as text: a str or a path
    object (os.PathLike), else a UsageError naming it (``os.fspath`` raised a bare
    TypeError for ``trace(42)``)."""
    import os

    if isinstance(value, str | os.PathLike):
        text = os.fspath(value)
        if isinstance(text, str):
            return text
    _wrong(parameter, value, "a path (str or pathlib.Path)")


def flag(parameter: str, value: object) -> bool:
    """A switch (``strict=``, ``full=``): True or False (numpy's too), not any value that
    is merely truthy (``full='no'`` ran the full runs)."""
    if is_bool(value):
        return bool(value)
    _wrong(parameter, value, "True or False")


def is_bool(value: object) -> bool:
    """Whether ``value`` is True or False: a bool, or numpy's (numpy.bool, numpy.bool_
    before numpy 2; numpy is not imported)."""
    kind = type(value)
    return kind is bool or (kind.__module__ == "numpy" and kind.__name__ in ("bool", "bool_"))


def items(parameter: str, value: object, what: str) -> Sequence:
    """A list parameter (``checkpoints=``, ``ignore=``, ``variables=``): a list or a tuple
    (any Sequence), not one text (a sequence of letters) nor a mapping (its keys)."""
    if isinstance(value, Sequence) and not isinstance(value, str | bytes):
        return value
    _wrong(parameter, value, f"a list of {what}")


def text(parameter: str, value: object) -> str:
    """A text parameter (``address=``)."""
    if isinstance(value, str):
        return value
    _wrong(parameter, value, "text (a str)")


def duration(value: object, dt: float | None = None, *, parameter: str = "duration") -> float:
    """A run's length as ``--duration`` takes it (limits.run_length_problem; with the
    behavior's ``dt``, at least one step), as a float, as click's FloatRange gives it: so
    that ``duration=60`` is said ``60.0`` in JSON, as the command says it."""
    from .limits import run_length_problem

    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        _wrong(parameter, value, "a number of seconds")
    try:
        seconds = float(value)
    except OverflowError:  # (an int beyond any float: out of range too)
        seconds = math.inf
    problem = run_length_problem(seconds, dt)
    if problem:
        from .errors import UsageError

        raise UsageError(f"{parameter}={_given(value)!r}: {problem}")
    return seconds


def seed(value: object, *, parameter: str = "seed") -> int:
    """A seed as ``--seed`` takes it (sim.seed's range), as an int (numpy's too: random
    takes int, and Random('x') took any text)."""
    from .errors import UsageError
    from .limits import seed_problem

    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise UsageError(f"{parameter}={value!r}: must be a whole number")
    problem = seed_problem(int(value))
    if problem:
        raise UsageError(f"{parameter}={_given(value)!r}: {problem}")
    return int(value)


def override_texts(overrides: object) -> dict[str, str] | None:
    """``overrides=`` (constant name -> value) as the texts ``--set`` would give: numbers
    (int, float, numpy's) by their exact decimal (validate.override_text)."""
    from collections.abc import Mapping

    from .validate import override_text

    if overrides is None:
        return None
    if not isinstance(overrides, Mapping):
        _wrong("overrides", overrides, "a mapping of constant names to values, e.g. {'NAME': 1.5}")
    for name in overrides:
        if not isinstance(name, str):
            from . import inputs

            raise inputs.problem("set", "a constant's name must be text", key=name)
    return {name: override_text(value) for name, value in overrides.items()}


def _wrong(parameter: str, value: object, wanted: str) -> NoReturn:
    from .errors import UsageError

    raise UsageError(f"{parameter}={value!r}: expected {wanted}, got {type(value).__name__}")


def _given(value: object) -> object:
    """What was given, for ``NAME=VALUE``: numpy's numbers as the Python number they are."""
    if isinstance(value, numbers.Integral) and not isinstance(value, bool):
        return int(value)
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return float(value)
    return value


__all__ = [
    "CELL",
    "CHUNK",
    "ENGINES",
    "EXECUTORS",
    "GRAPH_FORMATS",
    "JOBS",
    "MAX_JOBS",
    "PLOT_KINDS",
    "SPEED",
    "choice",
    "duration",
    "flag",
    "is_bool",
    "items",
    "number",
    "override_texts",
    "path",
    "seed",
    "text",
]
