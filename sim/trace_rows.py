"""The rows ``roombactl.trace`` returns: a TraceRow, the columns of ``trace --format
csv``; with ``variables=``, a TraceRow with the variables as extra named fields.

The row type with variables is a namedtuple built for the names asked for, and a
subclass of TraceRow, so ``row.active`` and ``isinstance(row, TraceRow)`` hold either
way. A variable whose name repeats a column or an earlier variable gets the positional
name ``_N`` (N: its index in the row), as ``namedtuple(..., rename=True)`` names it; its
value is still ``row[N]``.
"""

from __future__ import annotations

import functools
from collections import namedtuple
from typing import NamedTuple

__all__ = ["TraceRow", "row_type"]


class TraceRow(NamedTuple):
    """One step of a trace: the columns of ``roombactl trace --format csv``."""

    step: int
    t: float
    x: float
    y: float
    theta: float
    v: float
    w: float
    bumper: bool
    active: str


@functools.lru_cache(maxsize=64)
def row_type(variables: tuple[str, ...]) -> type[TraceRow]:
    """TraceRow itself without variables; else its subclass with them as fields after
    the nine (cached: a trace's rows, and a repeated call's, share one class)."""
    if not variables:
        return TraceRow
    names = (*TraceRow._fields, *variables)
    fields = namedtuple("TraceRow", names, rename=True)  # type: ignore[misc]  # (not literal)
    namespace: dict[str, object] = {"__slots__": (), "__module__": __name__}
    namespace.update(_variables=variables, __reduce__=_reduce)
    return type("TraceRow", (fields, TraceRow), namespace)


def _reduce(row: TraceRow) -> tuple[object, tuple[object, ...]]:
    # The class is made at run time, so pickle finds it again by its variables' names.
    return _rebuild, (type(row)._variables, tuple(row))  # type: ignore[attr-defined]


def _rebuild(variables: tuple[str, ...], values: tuple[object, ...]) -> TraceRow:
    return row_type(variables)._make(values)
