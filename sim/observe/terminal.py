"""Printing rich renderables (summaries, trace tables, comparisons) the one safe way.

* Text taken from files (behavior, state and leaf names, file names, expressions) is data:
  markup (``[/bold]``) and emoji codes (``:smile:``) are never interpreted, so a name can
  neither crash the output nor change it. Renderers pass such text as plain strings or
  ``rich.text.Text``; this console parses no markup at all.
* On a terminal rich fits the output to the window. Off a terminal (a pipe, a file) nothing
  is hard-wrapped, unless ``COLUMNS`` asks for a width, and no line ends in spaces: a
  diagnostic stays one line that ``grep`` finds whole.
"""

from __future__ import annotations

import io
import os
import sys
from typing import IO, Any

from .progress import on_terminal

# Off a terminal, wide enough that no table or message is ever wrapped.
UNWRAPPED = 100_000


def columns() -> int | None:
    """The width ``COLUMNS`` asks for, if it is a sensible number."""
    text = os.environ.get("COLUMNS", "").strip()
    if text.isdigit() and 20 <= int(text) <= UNWRAPPED:
        return int(text)
    return None


def console(file: IO[str] | None = None, *, width: int | None = None):
    """A rich Console that interprets no markup, emoji or highlighting."""
    from rich.console import Console

    return Console(
        file=file, width=width, highlight=False, markup=False, emoji=False, soft_wrap=False
    )


def print_rich(renderable: Any, file: IO[str] | None = None) -> None:
    """Print one renderable to ``file`` (default: standard output); see the module doc."""
    file = sys.stdout if file is None else file
    if on_terminal(file):
        console(file, width=columns()).print(renderable)
        return
    buffer = io.StringIO()
    console(buffer, width=columns() or UNWRAPPED).print(renderable)
    text = buffer.getvalue()
    file.write("\n".join(line.rstrip() for line in text.split("\n")))
    file.flush()


class Printer:
    """``print(renderable)`` through ``print_rich``: for code that takes a console."""

    def __init__(self, file: IO[str] | None = None) -> None:
        self.file = file

    def print(self, renderable: Any = "") -> None:
        print_rich(renderable, self.file)
