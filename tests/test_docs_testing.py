"""docs/testing.md runs as written: its files are written to a folder beside copies of
behaviors/ and tests/fixtures/, each `$ roombactl ...` command runs there, and its output
and exit code (`# exit N`, default 0) must be the ones the page shows.

After a change of semantics moves a figure, re-run the command and paste its output."""

from __future__ import annotations

import re
import shlex
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner
from roombactl.cli import main

ROOT = Path(__file__).resolve().parent.parent
PAGE = (ROOT / "docs" / "testing.md").read_text(encoding="utf-8")
FILES = re.findall(r"<!-- file: (\S+) -->\n```yaml\n(.*?)```", PAGE, re.S)
COMMANDS = re.findall(r"```console\n\$ (.*?)\n(.*?)```", PAGE, re.S)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    where = tmp_path_factory.mktemp("docs")
    shutil.copytree(ROOT / "behaviors", where / "behaviors")
    shutil.copytree(ROOT / "tests" / "fixtures", where / "tests" / "fixtures")
    for name, text in FILES:
        (where / name).write_text(text, encoding="utf-8")
    return where


def test_the_page_has_examples():
    assert len(FILES) >= 4 and len(COMMANDS) >= 5


@pytest.mark.parametrize(("command", "expected"), COMMANDS, ids=[c for c, _ in COMMANDS])
def test_example(folder, monkeypatch, command, expected):
    line, _, comment = command.partition("  #")
    code = int(comment.split("exit")[1]) if "exit" in comment else 0
    argv = shlex.split(line)
    assert argv[0] == "roombactl"
    monkeypatch.chdir(folder)
    result = CliRunner().invoke(main, argv[1:])
    got = "\n".join(text.rstrip() for text in result.output.rstrip("\n").splitlines())
    assert (result.exit_code, got) == (code, expected.rstrip("\n"))
