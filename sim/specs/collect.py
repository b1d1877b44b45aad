"""Which files are specs: the one rule ``roombactl test`` and the pytest plugin share.
Cheap text scans, nothing loaded: pytest asks this of every file it meets."""

from __future__ import annotations

import fnmatch
import os
import re
from collections.abc import Iterable, Iterator
from pathlib import Path

from . import is_spec_file


def discover(paths: Iterable[str]) -> tuple[list[str], list[str]]:
    """Spec files under the given files and folders: in a folder, those ``collected``
    takes; a file named, whatever it is, so that one not a spec is told why. Returns
    (files, paths that do not exist)."""
    found: list[str] = []
    missing: list[str] = []
    for path in paths:
        p = Path(path)
        if p.is_dir():
            found.extend(str(f) for f in sorted(_yaml_files(p)) if collected(f, named=False))
        elif p.exists():
            found.append(str(p))
        else:
            missing.append(path)
    return list(dict.fromkeys(found)), missing


# pytest's default norecursedirs (its ini option), and the folders it skips whatever that
# says: so that `roombactl test DIR` and `pytest DIR` collect the same files.
NORECURSEDIRS = ("*.egg", ".*", "_darcs", "build", "CVS", "dist", "node_modules", "venv", "{arch}")


def skipped_folder(folder: Path) -> bool:
    """A folder below the one searched that is not searched, as pytest skips it: named by
    a NORECURSEDIRS pattern, ``__pycache__``, or a virtual environment (pyvenv.cfg, or a
    conda one's conda-meta/history)."""
    name = folder.name
    if name == "__pycache__" or any(fnmatch.fnmatch(name, pat) for pat in NORECURSEDIRS):
        return True
    try:
        return (folder / "pyvenv.cfg").is_file() or (folder / "conda-meta" / "history").is_file()
    except OSError:
        return False


def _yaml_files(top: Path) -> Iterator[Path]:
    """The ``*.y*ml`` files under ``top`` as pytest (9) finds them: each folder's entries
    in name order (so a report is the same on every machine), the skipped folders left
    unvisited, a linked folder searched under each of its names (``alink -> zreal``: both
    ``alink/f.spec.yaml`` and ``zreal/f.spec.yaml``). Unlike pytest, a link back to a
    folder it is in is not followed: pytest goes round such a loop until the system
    refuses (40 links deep, each file taken 41 times; twice that per level with two)."""

    def walk(folder: Path, above: frozenset[str]) -> Iterator[Path]:
        try:
            entries = sorted(os.scandir(folder), key=lambda entry: entry.name)
        except OSError:
            return
        for entry in entries:
            path = Path(entry.path)
            try:
                is_dir, is_file = entry.is_dir(), entry.is_file()
            except OSError:
                continue
            if is_dir:
                real = os.path.realpath(path)
                if real not in above and not skipped_folder(path):
                    yield from walk(path, above | {real})
            elif is_file and fnmatch.fnmatch(entry.name, "*.y*ml"):
                yield path

    yield from walk(top, frozenset({os.path.realpath(top)}))


def _head_lines(path: Path) -> list[str]:
    """The lines of a YAML file, up to the size a behavior file may have (none if it
    cannot be read, or is no regular file: reading a FIFO would wait forever): for the
    cheap scans below, which load nothing."""
    if not path.is_file():
        return []
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            return f.read(2_000_000).splitlines()
    except OSError:
        return []


def has_expect_block(path: Path) -> bool:
    """A cheap text scan: a top-level ``expect:`` key in a YAML file."""
    return any(line.startswith("expect:") for line in _head_lines(path))


_BEHAVIOR_KIND = re.compile(r"""kind:\s*(["']?)(fsm|bt)\1\s*(#.*)?$""")


def is_behavior_with_expect(path: Path) -> bool:
    """A cheap text scan: a top-level ``kind: fsm`` or ``kind: bt`` and a top-level
    ``expect:``; a YAML file of another tool with an ``expect:`` key is no behavior."""
    lines = _head_lines(path)
    return any(line.startswith("expect:") for line in lines) and any(
        _BEHAVIOR_KIND.match(line) for line in lines
    )


def collected(path: Path, *, named: bool) -> bool:
    """The one rule of what ``roombactl test`` and the pytest plugin take as a spec: a
    ``*.spec.yaml`` or ``*.spec.yml`` file; else a YAML file with a top-level ``expect:``,
    named on the command line; found in a folder, only a behavior file's (``kind: fsm|bt``),
    so that another tool's YAML with an ``expect:`` key is left alone."""
    if is_spec_file(str(path)):
        return True
    if path.suffix not in (".yaml", ".yml"):
        return False
    return has_expect_block(path) if named else is_behavior_with_expect(path)
