"""Progress bars for long runs and for compare, shown only on a terminal.

A single run is usually over in a fraction of a second, so its bar appears only once the
run has taken ``delay`` seconds of wall time; a pipe or a file never sees a bar.
"""

from __future__ import annotations

import sys
import time


def on_terminal(stream=None) -> bool:
    """True when ``stream`` (default: standard error) is an interactive terminal."""
    stream = sys.stderr if stream is None else stream
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def make_progress(stream=None, *, transient: bool = True):
    """A rich Progress writing to ``stream`` (default: standard error). Standard output
    is left alone: it holds the command's data (a report, --json), which rich's default
    would send to the bar's console while the bar is live (``test --json > f`` on a
    terminal left ``f`` empty)."""
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    console = Console(file=stream if stream is not None else sys.stderr, highlight=False)
    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=console,
        transient=transient,
        redirect_stdout=False,
    )


class RunProgress:
    """Block hook: a progress bar over the run's steps, once it has lasted ``delay`` s.

    Silent unless ``stream`` is a terminal. Call ``close()`` when the run is over."""

    def __init__(self, steps: int, *, delay: float = 2.0, stream=None, label: str = "simulating"):
        self.steps, self.delay, self.label = steps, delay, label
        self.stream = stream
        self.enabled = on_terminal(stream)
        self.started = time.perf_counter()
        self._next_check = 0  # step count at which to look at the clock again
        self._progress = None
        self._task = None

    def __call__(self, state) -> None:
        if not self.enabled or state.done < self._next_check:
            return
        self._next_check = state.done + 600  # look at the clock every 10 s simulated
        if self._progress is None:
            if time.perf_counter() - self.started < self.delay:
                return
            self._progress = make_progress(self.stream)
            self._progress.start()
            self._task = self._progress.add_task(self.label, total=self.steps)
        self._progress.update(self._task, completed=state.done)

    def close(self) -> None:
        if self._progress is not None:
            self._progress.stop()
            self._progress = None
