"""What the docs tests share: a page's example files (`<!-- file: NAME -->` yaml blocks)
and `$ roombactl ...` console blocks, written and run in a scratch folder beside copies
of the repository's folders, with the exit code a command's `# exit N` comment gives."""

from __future__ import annotations

import re
import shlex
import shutil
from pathlib import Path

from click.testing import CliRunner
from roombactl.cli import main

ROOT = Path(__file__).resolve().parent.parent


def examples(page: str) -> tuple[list[tuple[str, str]], list[tuple[str, str]]]:
    """(files, commands) of a docs page: (name, text) and (command line, output)."""
    text = (ROOT / "docs" / page).read_text(encoding="utf-8")
    files = re.findall(r"<!-- file: (\S+) -->\n```yaml\n(.*?)```", text, re.S)
    commands = re.findall(r"```console\n\$ (.*?)\n(.*?)```", text, re.S)
    return files, commands


def scratch(where: Path, files: list[tuple[str, str]], copies: tuple[str, ...]) -> Path:
    for folder in copies:
        shutil.copytree(ROOT / folder, where / folder)
    for name, text in files:
        (where / name).write_text(text, encoding="utf-8")
    return where


def expected_code(command: str) -> int:
    _, _, comment = command.partition("  #")
    return int(comment.split("exit")[1]) if "exit" in comment else 0


def run(folder: Path, command: str, monkeypatch) -> tuple[int, str]:
    """Exit code and output (trailing spaces stripped) of one `roombactl ...` line."""
    line, _, _comment = command.partition("  #")
    argv = shlex.split(line)
    assert argv[0] == "roombactl"
    monkeypatch.chdir(folder)
    result = CliRunner().invoke(main, argv[1:])
    return result.exit_code, "\n".join(t.rstrip() for t in result.output.rstrip("\n").splitlines())
