"""Names in compare's and sweep's tables stay on one line. A behavior or file name with
spaces, wrapped at a space, read as two rows of the table; so a name that is too wide for
its column is cut with "…" instead, as the trace table's state column is never wrapped.
A path loses its start, not its end, which names the file: two same-named behaviors are
told apart by their files, in a column never narrower than the part where those files
differ (``apart``). A title's line can keep its end (sweep's ` in WORLD`) and cut its head."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from rich.cells import cell_len
from rich.console import Console, ConsoleOptions, Group, RenderResult
from rich.measure import Measurement
from rich.table import Table
from rich.text import Text
from roombactl.engine.errors import printable

ELLIPSIS = "…"


def line(text: str, style: str = "") -> Text:
    """``text`` as a cell line that never wraps: too wide, it ends in "…"."""
    return Text(text, style=style, no_wrap=True, overflow="ellipsis")


class PathLine:
    """A path as a cell line that never wraps: too wide, it starts with "…". Its control
    and invisible characters are escaped as diagnostics escape them (``\\x1b``)."""

    def __init__(self, text: str, style: str = "") -> None:
        self.text, self.style = printable(text), style

    def __rich_measure__(self, console: Console, options: ConsoleOptions) -> Measurement:
        return Measurement(1, cell_len(self.text)).with_maximum(options.max_width)

    def __rich_console__(self, console: Console, options: ConsoleOptions) -> RenderResult:
        yield line(tail(self.text, options.max_width), self.style)


def tail(text: str, width: int) -> str:
    """``text`` if it fits in ``width`` cells, else "…" and as much of its end as fits."""
    if cell_len(text) <= width:
        return text
    kept = ""
    for char in reversed(text):
        if cell_len(char + kept) + len(ELLIPSIS) > width:
            break
        kept = char + kept
    return ELLIPSIS + kept if width > 0 else ""


class KeptEnd:
    """A cell line that never wraps and keeps its ``end``: too wide, its head ends in "…"
    (a sweep's title: the behavior's name is cut, never ` in WORLD`)."""

    def __init__(self, head: str, end: str, style: str = "") -> None:
        self.head, self.end, self.style = head, end, style

    def __rich_console__(self, console: Console, options: ConsoleOptions) -> RenderResult:
        room = options.max_width - cell_len(self.end)
        if room < 1:  # not even "…" of the head fits: the end alone, cut as any line
            yield line(self.end, self.style)
            return
        head = Text(self.head)
        head.truncate(room, overflow="ellipsis")
        yield line(head.plain + self.end, self.style)


class FloorTable(Table):
    """A rich Table whose columns with a ``min_width`` keep it on a narrow terminal, the
    others giving up the cells: first a folding column still wider than its header (the
    faults: folded, nothing is lost), then the widest. Rich shrinks the wrapping columns
    alike and only then widens one back to its min_width, past the terminal, which crops
    the last columns (compare's faults vanished at COLUMNS=50); narrower still, it dropped
    the column (the behaviors at 40)."""

    def _calculate_column_widths(self, console: Console, options: ConsoleOptions) -> list[int]:
        widths = super()._calculate_column_widths(console, options)
        pads = [self._get_padding_width(i) for i in range(len(self.columns))]
        floors = [
            0 if c.min_width is None else c.min_width + pads[i] for i, c in enumerate(self.columns)
        ]
        widths = [max(w, floor) for w, floor in zip(widths, floors, strict=True)]
        free = [i for i, floor in enumerate(floors) if not floor]
        folds = {
            i: max(map(cell_len, str(c.header).split("\n"))) + pads[i]
            for i, c in enumerate(self.columns)
            if i in free and c.overflow == "fold"
        }
        for _ in range(sum(widths) - options.max_width):
            folding = [i for i, keep in folds.items() if widths[i] > keep]
            shrinkable = folding or [i for i in free if widths[i] > 1]
            if not shrinkable:
                break
            widths[max(shrinkable, key=widths.__getitem__)] -= 1
        return widths


def apart(texts: Iterable[str]) -> int:
    """The fewest cells at which ``tail`` still shows distinct texts as distinct: a column
    of them never narrower keeps two files apart (long.yaml, sub/long.yaml: 9, where
    both would read "…ng.yaml" at 8). 0 for no texts."""
    distinct = set(texts)
    widest = max((cell_len(t) for t in distinct), default=0)
    for width in range(1, widest):
        if len({tail(t, width) for t in distinct}) == len(distinct):
            return width
    return widest  # every text whole: distinct as they are


def title(text: str, keep: str = "") -> dict[str, Any]:
    """A rich Table's ``title`` and ``min_width`` for a title whose lines never wrap: the
    table is as wide as its longest line where the terminal allows (rich sets a title
    in the table's width), and a line wider than the terminal ends in "…"; where the first
    line ends with ``keep``, that end stays and the line's head is cut instead."""
    if not text:
        return {"title": None}
    widest = max(cell_len(part) for part in text.split("\n"))
    first, newline, rest = text.partition("\n")
    if not keep or not first.endswith(keep):
        return {"title": line(text), "min_width": widest}
    kept = KeptEnd(first.removesuffix(keep), keep)
    return {"title": Group(kept, line(rest)) if newline else kept, "min_width": widest}
