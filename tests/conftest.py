from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

# Fixtures include a spec that fails on purpose: with roombactl installed, its pytest
# plugin would collect it (tests/test_specs.py checks it fails as it should).
collect_ignore_glob = ["fixtures/*"]


@pytest.fixture
def write(tmp_path):
    """Write a behavior (dedented YAML) to a temp file and return its path as str."""
    counter = iter(range(10_000))

    def _write(text: str, name: str | None = None) -> str:
        path = tmp_path / (name or f"b{next(counter)}.yaml")
        path.write_text(textwrap.dedent(text), encoding="utf-8")
        return str(path)

    return _write


@pytest.fixture
def extensions(monkeypatch):
    """Install entry points for one test, in place of the installed ones:
    ``extensions({group: [EntryPoint, ...]})``; the installed ones are back after it."""
    from roombactl.engine import library

    def _install(eps: dict) -> None:
        monkeypatch.setattr(library, "_entry_points", lambda group: eps.get(group, []))
        library.reload_extensions()

    yield _install
    monkeypatch.undo()
    library.reload_extensions()


def pytest_addoption(parser):
    parser.addoption(
        "--slow",
        action="store_true",
        default=False,
        help="run the long variants: 10,000 fuzzed files instead of a few hundred",
    )
