"""The choices and number ranges of the options the command line and the Python API share,
defined once: the CLI builds its ``click.Choice`` and ``IntRange`` from them, the API
checks its parameters against them (``choice``, ``number``), so that the two accept the
same values. A refusal is an ``engine.inputs.InputError``, named as its caller names it
(``engine='turbo': ...`` from the API).

Pure Python and light: cli.py imports it at start-up, before any command runs (so
engine.inputs is imported only to refuse something).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence

from .limits import Range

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
    if not math.isfinite(float(value)):  # (Range.problem lets NaN through: NaN < x is False)
        raise inputs.problem(input, f"must be {allowed.text()}, got {value}", value=_given(value))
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
    from .errors import UsageError

    raise UsageError(
        f"{parameter}={value!r}: expected a path (str or pathlib.Path), got {type(value).__name__}"
    )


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
    "choice",
    "number",
    "path",
]
