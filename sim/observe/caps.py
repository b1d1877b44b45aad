"""How much of a big behavior a terminal table lists: at most ROWS states or leaves (the
busiest) and NAMES names on one line, the rest folded into "… N more". One pair of limits
for run's summary, trace, the notebook's HTML and compare's table: a 5,000-state FSM once
printed 9,000 lines, and a compare cell of 120,000 characters. --json, --csv and --out
keep everything."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TypeVar

T = TypeVar("T")

# As many as the largest shipped behavior has (boustrophedon: 16 leaves), and more, so
# that every shipped behavior's tables and lines are whole.
ROWS = 20
NAMES = 16


def busiest(
    items: Sequence[T], weight: Callable[[T], float], limit: int = ROWS, *, in_order: bool = True
) -> tuple[list[T], list[T]]:
    """(shown, rest): every item when there are at most ``limit``, else the ``limit``
    heaviest (of equal weights, the earlier), listed in the items' order (``in_order``)
    or heaviest first; ``rest`` holds the others, in the items' order."""
    if len(items) <= limit:
        return list(items), []
    ranked = sorted(range(len(items)), key=lambda i: -weight(items[i]))[:limit]
    keep = set(ranked)
    shown = [items[i] for i in (sorted(ranked) if in_order else ranked)]
    return shown, [item for i, item in enumerate(items) if i not in keep]


def names_line(names: Sequence[str]) -> str:
    """The first NAMES names joined, then "and N more" for the others."""
    shown = ", ".join(names[:NAMES])
    return f"{shown} and {len(names) - NAMES:,} more" if len(names) > NAMES else shown
