"""Shell completion (click's ``_ROOMBACTL_COMPLETE``): behavior files and world names.

    eval "$(_ROOMBACTL_COMPLETE=bash_source roombactl)"   # in ~/.bashrc; zsh_source, fish_source

``roombactl run beh<TAB>`` offers the folders and the ``.yaml``/``.jsonl`` files that start
so; ``--world <TAB>`` offers the shipped worlds, then world files.
"""

from __future__ import annotations

import os
from pathlib import Path

MAX_ITEMS = 200  # a huge folder must not stall the shell


def _items(values: list[tuple[str, str]]):
    from click.shell_completion import CompletionItem

    return [CompletionItem(value, help=help_) for value, help_ in values[:MAX_ITEMS]]


def matching_paths(incomplete: str, suffixes: tuple[str, ...]) -> list[str]:
    """Folders (with a trailing slash) and files ending in ``suffixes`` that start with
    ``incomplete``, sorted; hidden entries only when asked for with a leading dot."""
    folder, _, prefix = incomplete.rpartition("/")
    base = Path(os.path.expanduser(folder)) if folder else Path(".")
    head = folder + "/" if folder else ""
    if incomplete.startswith("/") and not folder:
        base, head = Path("/"), "/"
    try:
        entries = sorted(os.scandir(base), key=lambda e: e.name)
    except OSError:
        return []
    found = []
    for entry in entries:
        name = entry.name
        if not name.startswith(prefix) or (name.startswith(".") and not prefix.startswith(".")):
            continue
        try:
            is_dir = entry.is_dir()
        except OSError:
            continue
        if is_dir:
            found.append(f"{head}{name}/")
        elif name.endswith(suffixes):
            found.append(f"{head}{name}")
        if len(found) >= MAX_ITEMS:
            break
    return found


def complete_files(incomplete: str, suffixes: tuple[str, ...]):
    return _items([(path, "") for path in matching_paths(incomplete, suffixes)])


def complete_worlds(incomplete: str):
    from .world import shipped_worlds

    names = [(n, "shipped world") for n in shipped_worlds() if n.startswith(incomplete)]
    files = [(p, "") for p in matching_paths(incomplete, (".yaml", ".yml"))]
    return _items(names + files)
