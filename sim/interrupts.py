"""Ctrl-C, the same way for every command and engine: exit code 130, never a traceback.

While the command line starts (``starting()``, called by ``python -m roombactl`` and the
``roombactl`` script before anything else is imported), a Ctrl-C exits 130 at once: nothing
has been written yet, and a KeyboardInterrupt raised inside the import machinery is not
reliably a KeyboardInterrupt by the time it reaches us (CPython 3.11 turns one raised inside
a descriptor's ``__set_name__`` into a RuntimeError; one raised inside ``exec`` of a string,
as dataclasses and namedtuples do, makes the interpreter kill itself by SIGINT at exit
whatever exit code was chosen).

Once everything it needs is imported, the command line calls ``install()``. From then on
the first Ctrl-C raises KeyboardInterrupt as usual, so that code can stop cleanly (a run
keeps its summary so far, an output file is discarded or kept when it is a valid stream);
the command line takes any exception ``caused_by_interrupt`` for one, and leaves through
``hard_exit`` so that the code is exactly 130. A second Ctrl-C means "stop now": the process
removes the temporary files it registered and exits 130 at once, whatever it was doing
(cleanup code, a pool shutting down, interpreter exit), so it can never hang or print a
traceback from a half-finished cleanup.

While a simulation streams rows to a file, an exception raised in the middle of a write
could leave half a row. So the CLI runs simulations inside ``deferred()``: there the first
Ctrl-C only sets a flag, and ``stop_hook`` (a block hook) stops the run between two blocks
of steps, every row whole. Outside ``deferred()``, and when ``install()`` was never called
(the Python API, a notebook), Ctrl-C raises KeyboardInterrupt as usual.

Long-running engines (``compare``, ``sweep``) use ``register_cleanup`` for what must not be
left behind, ``deferred``/``requested`` to stop between tasks, and ``EXIT_INTERRUPTED`` as
their exit code.
"""

from __future__ import annotations

import contextlib
import itertools
import os
import signal
import sys
import threading
from collections.abc import Callable

EXIT_INTERRUPTED = 130  # the shell's code for SIGINT (128 + 2)

_cleanups: dict[int, Callable[[], None]] = {}
_tokens = itertools.count()
_deferring = 0  # depth of deferred() blocks
_requested = False  # the first Ctrl-C arrived (install()ed policy)


def starting() -> None:
    """Until ``install()``: a Ctrl-C exits 130 at once (see module doc)."""
    if hasattr(signal, "SIGINT"):
        signal.signal(signal.SIGINT, _hard_interrupt)


def install() -> None:
    """First Ctrl-C: KeyboardInterrupt; any later one: exit 130 at once (see module doc)."""
    if hasattr(signal, "SIGINT"):
        signal.signal(signal.SIGINT, _first_interrupt)
        if sys.unraisablehook is not _unraisable:
            global _previous_unraisable
            _previous_unraisable = sys.unraisablehook
            sys.unraisablehook = _unraisable


def _first_interrupt(signum, frame) -> None:
    global _requested
    signal.signal(signal.SIGINT, _hard_interrupt)
    # Recorded even when it raises: a KeyboardInterrupt raised where Python cannot
    # propagate it (a weakref callback such as the import system's, a __del__) is only
    # reported as "Exception ignored" and lost. The flag still stops the next run between
    # two blocks (stop_hook), and the command line exits 130 when it sees it.
    _requested = True
    if _deferring:
        return
    raise KeyboardInterrupt


_previous_unraisable = sys.unraisablehook


def _unraisable(info) -> None:
    """A lost KeyboardInterrupt is recorded in ``requested()``: print nothing about it."""
    if isinstance(info.exc_value, KeyboardInterrupt):
        return
    _previous_unraisable(info)


@contextlib.contextmanager
def deferred():
    """Within the block, the first Ctrl-C sets ``requested()`` instead of raising."""
    global _deferring
    _deferring += 1
    try:
        yield
    finally:
        _deferring -= 1


@contextlib.contextmanager
def whole():
    """A block that a Ctrl-C never cuts in two: the interrupt is held back while it runs,
    then raised as KeyboardInterrupt once it ends (a comparison's chunk of runs is written
    and folded in whole, so its run count always matches its figures). Under ``install()``
    this is ``deferred()``, which keeps ``requested()`` set; with Python's own handler (the
    API, a notebook) a handler of our own holds it back for the block. Any other handler, or
    a thread other than the main one (where no signal arrives), is left as it is."""
    if not hasattr(signal, "SIGINT") or threading.current_thread() is not threading.main_thread():
        yield
        return
    handler = signal.getsignal(signal.SIGINT)
    if handler is _first_interrupt:
        with deferred():
            yield
        if _requested:
            raise KeyboardInterrupt
        return
    if handler is not signal.default_int_handler:
        yield
        return
    held: list[int] = []
    signal.signal(signal.SIGINT, lambda signum, frame: held.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, handler)
    if held:
        raise KeyboardInterrupt


def requested() -> bool:
    """Whether a Ctrl-C arrived since ``install()`` (inside ``deferred()`` or not)."""
    return _requested


def stop_hook(state=None) -> bool:
    """A block hook: stop the run once Ctrl-C was pressed (see ``deferred``)."""
    return _requested


def _hard_interrupt(signum, frame) -> None:
    hard_exit(EXIT_INTERRUPTED)


def finishing() -> None:
    """The exit code is decided: from now on Ctrl-C only makes the exit quicker (no
    KeyboardInterrupt inside interpreter shutdown, where it would print a traceback)."""
    if hasattr(signal, "SIGINT") and signal.getsignal(signal.SIGINT) in (
        _first_interrupt,
        _hard_interrupt,
    ):
        signal.signal(signal.SIGINT, _hard_interrupt)


def hard_exit(code: int) -> None:
    """Remove registered temporary files and leave now, flushing nothing more. (Also how
    an interrupted command leaves with exactly 130: see ``starting``, the exec case.)"""
    for cleanup in list(_cleanups.values()):
        with contextlib.suppress(Exception):
            cleanup()
    with contextlib.suppress(Exception):
        sys.stderr.flush()
    os._exit(code)


def register_cleanup(cleanup: Callable[[], None]) -> int:
    """Run ``cleanup`` if the process is forced out; returns a token for ``unregister``."""
    token = next(_tokens)
    _cleanups[token] = cleanup
    return token


def unregister(token: int) -> None:
    _cleanups.pop(token, None)


def caused_by_interrupt(exc: BaseException | None) -> bool:
    """Whether an exception is, or was raised while handling, a KeyboardInterrupt (click
    turns Ctrl-C into ``Abort``)."""
    seen = 0
    while exc is not None and seen < 20:
        if isinstance(exc, KeyboardInterrupt):
            return True
        exc = exc.__cause__ or exc.__context__
        seen += 1
    return False
