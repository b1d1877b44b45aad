"""docs/format.md's composition examples run as written: every `<!-- file: NAME -->` block
is written to a folder beside a copy of behaviors/, each `$ roombactl ...` command runs
there, and its output and exit code (`# exit N`, default 0) must be the ones the page shows.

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
PAGE = (ROOT / "docs" / "format.md").read_text(encoding="utf-8")
FILES = re.findall(r"<!-- file: (\S+) -->\n```yaml\n(.*?)```", PAGE, re.S)
COMMANDS = re.findall(r"```console\n\$ (.*?)\n(.*?)```", PAGE, re.S)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    where = tmp_path_factory.mktemp("format")
    shutil.copytree(ROOT / "behaviors", where / "behaviors")
    for name, text in FILES:
        (where / name).write_text(text, encoding="utf-8")
    return where


def run(folder: Path, command: str, monkeypatch) -> tuple[int, str]:
    line, _, _comment = command.partition("  #")
    argv = shlex.split(line)
    assert argv[0] == "roombactl"
    monkeypatch.chdir(folder)
    result = CliRunner().invoke(main, argv[1:])
    return result.exit_code, "\n".join(t.rstrip() for t in result.output.rstrip("\n").splitlines())


def test_the_page_has_examples():
    assert len(FILES) >= 5 and len(COMMANDS) >= 4


@pytest.mark.parametrize(("command", "expected"), COMMANDS, ids=[c for c, _ in COMMANDS])
def test_example(folder, monkeypatch, command, expected):
    _, _, comment = command.partition("  #")
    code = int(comment.split("exit")[1]) if "exit" in comment else 0
    assert run(folder, command, monkeypatch) == (code, expected.rstrip("\n"))


@pytest.mark.parametrize(("name", "text"), FILES, ids=[n for n, _ in FILES])
def test_every_example_file_but_the_broken_ones_validates(folder, monkeypatch, name, text):
    code, output = run(folder, f"roombactl validate {name}", monkeypatch)
    broken = name in ("broken.yaml", "typo.yaml")
    assert (code != 0) == broken, output
