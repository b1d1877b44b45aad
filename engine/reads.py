"""The files a command reads, so that none of its outputs overwrites one.

``roombactl trace fsm.yaml -o fsm.yaml`` replaced the behavior file it read, and ``-o
parts/escape.yaml`` a file it includes. Which files a command reads (its includes, a world
file, the behaviors of a spec) is known only once they are read, so the check runs both
ways: every reader of an input file (``loader.load_file``, the trace reader) ``note``s
it, and the command (its output options, or an API function's output parameters)
``claim``s each output path before the run starts; an output
that is an input, whichever comes first, gets the claim's ``refuse`` called (it raises a
usage error). A file is known by its device and inode: a symbolic or hard link to an
input, or the input under another spelling, is that input.

State is per command (``command()``): the command line runs one command per process, but
tests run many in one.

``recording()`` also lists the files read inside a block, whether or not a command is
watching: engine.filecache keys what it caches by them (an include or a world file
rewritten on disk is seen).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterator
from pathlib import Path

FileId = tuple[int, int]  # (st_dev, st_ino)
# (real path, device, inode, size, modification and change times in ns); None: not there.
Stamp = tuple[str, int, int, int, int, int] | None

_read: dict[FileId, str] = {}  # the inputs read so far, as their reader named them
_claims: dict[FileId, Callable[[str], None]] = {}  # outputs: refuse(the input's name)
_watching = [False]  # inside command(); outside (most of the Python API), nothing is kept
_recording: list[dict[str, Stamp]] = []  # the open recording() blocks' files


def _identity(path: str | Path) -> FileId | None:
    try:
        found = os.stat(path)
    except (OSError, ValueError):
        return None  # not there (an output yet to be made is no input)
    return found.st_dev, found.st_ino


def note(path: str | Path) -> None:
    """``path`` is read as an input: a claimed output that is the same file is refused."""
    for files in _recording:
        files.setdefault(str(path), stamp(path))
    key = _identity(path) if _watching[0] else None
    if key is None:
        return
    _read.setdefault(key, str(path))
    refuse = _claims.get(key)
    if refuse is not None:
        refuse(str(path))


def stamp(path: str | Path) -> Stamp:
    """What tells a rewritten file apart (saved in place: size or time; saved by renaming
    a new file over it: the inode; a link pointed elsewhere: the real path). The change
    time too: a write that keeps the size and puts the modification time back (os.utime,
    a tool preserving times) still moves it."""
    try:
        found = os.stat(path)
    except (OSError, ValueError):
        return None
    return (
        os.path.realpath(path),
        found.st_dev,
        found.st_ino,
        found.st_size,
        found.st_mtime_ns,
        found.st_ctime_ns,
    )


def claim(path: str | Path, refuse: Callable[[str], None]) -> None:
    """``path`` is to be written: ``refuse(input)`` is called, now or when it is read, if
    it is a file this command reads."""
    key = _identity(path)
    if key is None:
        return
    _claims[key] = refuse
    if key in _read:
        refuse(_read[key])


@contextlib.contextmanager
def command() -> Iterator[None]:
    """One command's reads and claims, forgotten when it ends. A command inside another
    (the API function a command line command calls) is part of it."""
    if _watching[0]:
        yield
        return
    _read.clear()
    _claims.clear()
    _watching[0] = True
    try:
        yield
    finally:
        _watching[0] = False
        _read.clear()
        _claims.clear()


@contextlib.contextmanager
def recording() -> Iterator[dict[str, Stamp]]:
    """The files ``note``d inside the block, in reading order, each stamped as it was
    noted (before it is read: a file changed while it is read looks changed later)."""
    files: dict[str, Stamp] = {}
    _recording.append(files)
    try:
        yield files
    finally:
        # By identity: a nested block that noted the same files holds an equal dict, and
        # list.remove (by equality) would take the outer block's, whose exit then fails.
        del _recording[next(i for i, f in enumerate(_recording) if f is files)]
