"""docs/testing.md runs as written: its files are written to a folder beside copies of
behaviors/ and tests/fixtures/, each `$ roombactl ...` command runs there, and its output
and exit code (`# exit N`, default 0) must be the ones the page shows.

After a change of semantics moves a figure, re-run the command and paste its output."""

from __future__ import annotations

import pytest
from docs_pages import examples, expected_code, run, scratch  # tests/ is on sys.path

FILES, COMMANDS = examples("testing.md")


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return scratch(tmp_path_factory.mktemp("docs"), FILES, ("behaviors", "tests/fixtures"))


def test_the_page_has_examples():
    assert len(FILES) >= 4 and len(COMMANDS) >= 5


@pytest.mark.parametrize(("command", "expected"), COMMANDS, ids=[c for c, _ in COMMANDS])
def test_example(folder, monkeypatch, command, expected):
    assert run(folder, command, monkeypatch) == (expected_code(command), expected.rstrip("\n"))
