"""Floor coverage on the second core: the simulation loop only ships its poses.

Coverage costs about as much per step as the simulation itself (it marks a robot-sized
disc of 1 cm cells per step). On a machine with a spare core, a forked worker process runs
the very same CoverageTracker while the loop goes on; the result is identical, the loop
pays only for buffering poses and one pipe write every few simulated seconds.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from array import array
from collections.abc import Sequence
from typing import TYPE_CHECKING

from .lifetime import die_with_parent

if TYPE_CHECKING:
    from .coverage import CoverageTracker

BATCH_STEPS = 1200  # poses per message: 20 s of simulated time at the lab's dt


def background_available() -> bool:
    """A spare core and fork() (which shares the prepared run without pickling it)."""
    return (os.cpu_count() or 1) > 1 and "fork" in multiprocessing.get_all_start_methods()


def _serve(conn, prepared, cell: float, checkpoints: Sequence[float], parent: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    # Never outlive the run it serves, nor hold the run's output pipes open, however the
    # parent dies (even SIGKILL); the pipe's end of file is the other way out (below).
    die_with_parent(parent)
    try:
        guarded = _Guarded(prepared, cell, checkpoints)
        while True:
            xs = conn.recv_bytes()
            if not xs:
                break
            guarded.feed(xs, conn.recv_bytes())
        reply = guarded.finish(conn.recv())
        try:
            conn.send(reply)
        except Exception as exc:  # (an error that does not pickle: its text, then)
            conn.send(RuntimeError(f"{type(exc).__name__}: {exc}"))
        conn.close()
    except (EOFError, OSError):
        # The parent is gone (its end of the pipe closed): leave quietly, at once.
        os._exit(0)
    except BaseException:  # never multiprocessing's traceback on the run's terminal
        os._exit(1)


class _Guarded:
    """The worker's tracker, holding its first error instead of raising it: the worker
    keeps reading the parent's poses (a worker that stopped would leave the parent
    blocked on a full pipe) and answers with the error, which the parent raises as the
    in-process tracker would have (no traceback printed by the worker)."""

    def __init__(self, prepared, cell: float, checkpoints: Sequence[float]) -> None:
        self.tracker: CoverageTracker | None = None
        self.error: Exception | None = None
        try:
            from .coverage import tracker_for  # numpy: imported here, in the worker only

            self.tracker = tracker_for(prepared, cell=cell, checkpoints=checkpoints)
        except Exception as exc:
            self.error = exc

    def feed(self, xs: bytes, ys: bytes) -> None:
        if self.tracker is None or self.error is not None:
            return
        a, b = array("d"), array("d")
        a.frombytes(xs)
        b.frombytes(ys)
        try:
            self.tracker.feed(a, b)
        except Exception as exc:
            self.error = exc

    def finish(self, steps: int | None) -> dict | Exception:
        if self.tracker is not None and self.error is None:
            try:
                return self.tracker.finish(steps)
            except Exception as exc:
                self.error = exc
        assert self.error is not None
        return self.error


class BackgroundCoverage:
    """Drop-in for CoverageTracker as a block hook (``__call__``, ``finish``, ``attach``)."""

    def __init__(self, prepared, *, cell: float, checkpoints: Sequence[float] = ()) -> None:
        context = multiprocessing.get_context("fork")
        self._conn, child = context.Pipe()
        self._process = context.Process(
            target=_serve,
            args=(child, prepared, cell, list(checkpoints), os.getpid()),
            daemon=True,
        )
        self._process.start()
        child.close()
        self._xs, self._ys = array("d"), array("d")
        self._summary: dict | None = None

    def __call__(self, state) -> None:
        self._xs.extend(state.px)
        self._ys.extend(state.py)
        if len(self._xs) >= BATCH_STEPS:
            self._ship()

    def _ship(self) -> None:
        if self._xs:
            self._conn.send_bytes(self._xs.tobytes())
            self._conn.send_bytes(self._ys.tobytes())
            self._xs, self._ys = array("d"), array("d")

    def finish(self, steps: int | None = None) -> dict:
        if self._summary is None:
            self._ship()
            self._conn.send_bytes(b"")
            self._conn.send(steps)
            reply = self._conn.recv()
            self._conn.close()
            self._process.join()
            if isinstance(reply, BaseException):
                raise reply  # the worker's error, as the tracker in this process raises it
            self._summary = reply
        return self._summary

    def attach(self, result) -> dict:
        summary = self.finish(result.steps)
        result.extras["coverage"] = summary
        return summary


def coverage_hook(
    prepared, *, cell: float, checkpoints: Sequence[float] = (), background: bool | None = None
) -> CoverageTracker | BackgroundCoverage:
    """The coverage hook for a run: in a worker process when one can help (``None``: when
    there is a spare core), else in the simulation's own process."""
    if background is None:
        background = background_available()
    if background:
        return BackgroundCoverage(prepared, cell=cell, checkpoints=checkpoints)
    from .coverage import tracker_for

    return tracker_for(prepared, cell=cell, checkpoints=checkpoints)
