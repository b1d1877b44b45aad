"""Names in compare's and sweep's tables stay on one line. A behavior or file name with
spaces, wrapped at a space, read as two rows of the table; so a name that is too wide for
its column is cut with "…" instead, as the trace table's state column is never wrapped.
A path loses its start, not its end, which names the file: two same-named behaviors are
told apart by their files."""

from __future__ import annotations

from typing import Any

from rich.cells import cell_len
from rich.console import Console, ConsoleOptions, RenderResult
from rich.measure import Measurement
from rich.text import Text

ELLIPSIS = "…"


def line(text: str, style: str = "") -> Text:
    """``text`` as a cell line that never wraps: too wide, it ends in "…"."""
    return Text(text, style=style, no_wrap=True, overflow="ellipsis")


class PathLine:
    """A path as a cell line that never wraps: too wide, it starts with "…"."""

    def __init__(self, text: str, style: str = "") -> None:
        self.text, self.style = text, style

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


def title(text: str) -> dict[str, Any]:
    """A rich Table's ``title`` and ``min_width`` for a title whose lines never wrap: the
    table is as wide as its longest line where the terminal allows (rich sets a title
    in the table's width), and a line wider than the terminal ends in "…"."""
    if not text:
        return {"title": None}
    widest = max(cell_len(part) for part in text.split("\n"))
    return {"title": line(text), "min_width": widest}
