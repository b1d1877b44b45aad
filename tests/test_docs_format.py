"""docs/format.md's composition examples run as written: every `<!-- file: NAME -->` block
is written to a folder beside a copy of behaviors/, each `$ roombactl ...` command runs
there, and its output and exit code (`# exit N`, default 0) must be the ones the page shows.

After a change of semantics moves a figure, re-run the command and paste its output."""

from __future__ import annotations

import pytest
from docs_pages import examples, expected_code, run, scratch  # tests/ is on sys.path

FILES, COMMANDS = examples("format.md")


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return scratch(tmp_path_factory.mktemp("format"), FILES, ("behaviors",))


def test_the_page_has_examples():
    assert len(FILES) >= 5 and len(COMMANDS) >= 4


@pytest.mark.parametrize(("command", "expected"), COMMANDS, ids=[c for c, _ in COMMANDS])
def test_example(folder, monkeypatch, command, expected):
    assert run(folder, command, monkeypatch) == (expected_code(command), expected.rstrip("\n"))


@pytest.mark.parametrize(("name", "text"), FILES, ids=[n for n, _ in FILES])
def test_every_example_file_but_the_broken_ones_validates(folder, monkeypatch, name, text):
    code, output = run(folder, f"roombactl validate {name}", monkeypatch)
    broken = name in ("broken.yaml", "typo.yaml")
    assert (code != 0) == broken, output
