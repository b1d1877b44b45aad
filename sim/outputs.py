"""Output files written whole or not at all: the one helper behind every ``-o``,
``--trace-out``, ``--out`` and picture.

    with atomic_output("run.csv") as stream:
        ...  # write; an exception (a bad file, Ctrl-C, a full disk) leaves run.csv as it was

The data goes to a temporary file in the target's own folder (``.run.csv.XXXX.part``), which
is renamed over the target only when the block ends normally, so an existing file is never
truncated by a run that fails, and a reader never sees half a picture. A run that stops
early *inside* the block (Ctrl-C caught by the simulation loop) ends the block normally:
the caller decides whether what it wrote is a valid stream (CSV, JSONL) and says so.

``-`` is standard output. A target that exists and is not a regular file (``/dev/null``,
``/dev/full``, a FIFO) is written in place: it cannot be renamed over. Write failures
(``ENOSPC``, a read-only folder) become ``OutputError``: one line, ``PATH: cannot write:
reason``, never a traceback.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import sys
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any, NoReturn

from roombactl.engine import reads
from roombactl.engine.errors import RoombactlError, printable

from .interrupts import register_cleanup, unregister

STDOUT = "-"
# errno values that mean "this output cannot be written" (not "an input is missing").
WRITE_ERRNOS = {
    errno.ENOSPC,
    errno.EROFS,
    errno.EIO,
    errno.EFBIG,
    errno.EACCES,
    errno.EPERM,
    getattr(errno, "EDQUOT", errno.ENOSPC),
}


class OutputError(RoombactlError):
    """An output that cannot be written; ``str()`` is the one-line message."""

    def __init__(self, path: str, reason: str) -> None:
        self.path, self.reason = path, reason
        super().__init__(f"{display_name(path)}: cannot write: {reason}")


def display_name(path: str) -> str:
    """``path`` as messages print it: escaped as diagnostics escape names (engine.errors)."""
    return "standard output" if path == STDOUT else printable(str(path))


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc)


def check_writable(path: str) -> None:
    """Fail before a long run, not after it: the folder must exist and be writable, and the
    target must not be a folder. Raises OutputError."""
    if path == STDOUT:
        return
    target = Path(path)
    if target.is_dir():
        raise OutputError(path, "is a directory")
    if target.exists() and not target.is_file():
        if not os.access(target, os.W_OK):
            raise OutputError(path, "permission denied")
        return
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise OutputError(path, "no such folder")
    if not os.access(folder, os.W_OK):
        try:
            read_only = bool(os.statvfs(folder).f_flag & os.ST_RDONLY)
        except (OSError, AttributeError):  # no statvfs (Windows)
            read_only = False
        raise OutputError(path, "read-only file system" if read_only else "permission denied")


def claim(path: str, refuse: Callable[[str], NoReturn]) -> None:
    """``path`` is an output of the running command (engine.reads.command): ``refuse(why)``
    (which raises) is called, now or when the command reads it, if it is a file the command
    reads. The one rule behind the command line's output options and the API's output
    parameters; ``-`` (standard output) is no file."""
    if path != STDOUT:
        reads.claim(path, lambda source: refuse(overwrites_input(path, source)))


def overwrites_input(output: str, source: str) -> str:
    """Why ``output`` is refused: it is ``source``, read under that name (named too when
    it is spelt otherwise: a link, another path)."""
    same = os.path.abspath(output) == os.path.abspath(source)
    what = "" if same else f" ({printable(source)})"
    return (
        f"{printable(output)} is a file this command reads{what}: writing it would "
        "destroy it; name another file"
    )


def _new_file_mode(target: Path) -> int:
    """The mode ``open()`` would give: the existing file's, else 0o666 minus the umask."""
    with contextlib.suppress(OSError):
        return stat.S_IMODE(target.stat().st_mode)
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


@contextlib.contextmanager
def atomic_output(
    path: str, *, binary: bool = False, newline: str | None = None
) -> Iterator[IO[Any]]:
    """Yield a stream for ``path`` (text, UTF-8, unless ``binary``) that replaces the target
    only if the block ends normally (see the module doc). Raises OutputError."""
    if path == STDOUT:
        stream = sys.stdout.buffer if binary else sys.stdout
        try:
            yield stream
            stream.flush()
        except OSError as exc:
            if exc.errno not in WRITE_ERRNOS:
                raise
            raise OutputError(path, _reason(exc)) from None
        return
    check_writable(path)
    target = Path(path)
    if target.exists() and not target.is_file():  # a device or a FIFO: write in place
        mode = "wb" if binary else "w"
        with _translated(path), open(target, mode, **_text(binary, newline)) as stream:
            yield stream
        return
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=target.parent)
    except OSError as exc:
        raise OutputError(path, _reason(exc)) from None
    token = register_cleanup(lambda: _unlink(tmp))
    committed = False
    try:
        with _translated(path):
            os.fchmod(fd, _new_file_mode(target))
            with os.fdopen(fd, "wb" if binary else "w", **_text(binary, newline)) as stream:
                yield stream
            os.replace(tmp, target)
            committed = True
    finally:
        if not committed:
            _unlink(tmp)
        unregister(token)


def _text(binary: bool, newline: str | None) -> dict:
    return {} if binary else {"encoding": "utf-8", "newline": newline}


@contextlib.contextmanager
def _translated(path: str) -> Iterator[None]:
    try:
        yield
    except OSError as exc:
        if exc.errno not in WRITE_ERRNOS:
            raise
        raise OutputError(path, _reason(exc)) from None


def _unlink(path: str) -> None:
    with contextlib.suppress(OSError):
        os.unlink(path)


def flush_stdout() -> None:
    """Flush standard output at exit; a full disk or a closed pipe becomes OutputError,
    and standard output is pointed at /dev/null so that Python's own final flush is quiet."""
    try:
        sys.stdout.flush()
    except OSError as exc:
        silence_stdout()
        raise OutputError(STDOUT, _reason(exc)) from None


def silence_stdout() -> None:
    """Point standard output at /dev/null (after a failed write: see flush_stdout)."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
