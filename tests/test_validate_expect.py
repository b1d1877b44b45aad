"""`roombactl validate` checks `expect:` blocks and spec files as `roombactl test` does,
located, one line each, and without running anything (issue 11's leftover).

docs/testing.md's `validate typos.spec.yaml` example is checked by test_docs_testing.py.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.sim import api, runner

ROOT = Path(__file__).resolve().parent.parent

SQUARE = """\
kind: fsm
name: square
initial: Forward
states:
  Forward:
    drive: {linear: 0.3}
    transitions: [{when: t > 2, to: Turn}]
  Turn:
    drive: {angular: 1.0}
    transitions: [{when: t > pi / 2, to: Forward}]
expect:
  - name: it turns left, never right
    never: w < 0
  - name: each side takes 2 s
    after: entered('Forward')
    then: left('Forward')
    within: 2 + 2 * dt
"""
# The same file with three mistakes in its expect: block, and none in the behavior.
TYPOS = (
    SQUARE.replace("never: w < 0", "never: w < O")
    .replace("then: left('Forward')", "then: left('Foward')")
    .replace("within: 2 + 2 * dt", "within: -1")
)
# Where the two expression mistakes are: the unknown name, the unknown state's name.
O_COLUMN = TYPOS.splitlines()[12].index("w < O") + len("w < ") + 1
FOWARD_COLUMN = TYPOS.splitlines()[15].index("'Foward'") + 1


@pytest.fixture(autouse=True)
def nothing_runs(monkeypatch):
    """Validation must not simulate: any run fails the test."""

    def refuse(*args, **kwargs):
        raise AssertionError("validate ran a simulation")

    monkeypatch.setattr(runner, "simulate", refuse)
    monkeypatch.setattr(api, "simulate", refuse)


def validate(*args: str):
    return CliRunner().invoke(main, ["validate", *args])


def test_an_expect_block_with_mistakes_fails_validation_located(tmp_path):
    path = tmp_path / "square.yaml"
    path.write_text(TYPOS)
    result = validate(str(path))
    assert result.exit_code == 1
    assert result.stderr.splitlines() == [
        f"{path}:13:{O_COLUMN}: expect[0].never: unknown name 'O'",
        f"{path}:16:{FOWARD_COLUMN}: expect[1].then: unknown state 'Foward' "
        "(did you mean 'Forward'?)",
        f"{path}:17:13: expect[1].within: must be between 0 and 60, got -1",
    ]
    assert result.stdout == ""  # no "ok"


def test_a_good_expect_block_validates(tmp_path):
    path = tmp_path / "square.yaml"
    path.write_text(SQUARE)
    result = validate(str(path))
    assert (result.exit_code, result.stdout, result.stderr) == (0, f"{path}: ok\n", "")


def test_the_api_and_json_report_the_same_diagnostics(tmp_path):
    path = tmp_path / "square.yaml"
    path.write_text(TYPOS)
    found = api.validate([str(path)])
    assert [(d.line, d.col, d.path) for d in found] == [
        (13, O_COLUMN, "expect[0].never"),
        (16, FOWARD_COLUMN, "expect[1].then"),
        (17, 13, "expect[1].within"),
    ]
    result = validate("--json", str(path))
    assert result.exit_code == 1
    assert [d["path"] for d in json.loads(result.stdout)] == [d.path for d in found]


def test_a_behavior_error_is_reported_once_not_again_for_its_expect_block(tmp_path):
    path = tmp_path / "square.yaml"
    path.write_text(TYPOS.replace("to: Turn", "to: Tunr"))
    result = validate(str(path))
    assert result.exit_code == 1
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and "unknown state 'Tunr'" in lines[0]  # the file's own error


def test_spec_files_are_validated_as_specs(tmp_path):
    spec = tmp_path / "fsm.spec.yaml"
    spec.write_text(f"behavior: {ROOT / 'behaviors' / 'fsm.yaml'}\nexpect:\n  - never: bumpr\n")
    result = validate(str(spec))
    assert result.exit_code == 1
    assert result.stderr == (
        f"{spec}:3:12: expect[0].never: unknown name 'bumpr' (did you mean 'bumper'?)\n"
    )
    shipped = sorted(str(p) for p in (ROOT / "behaviors" / "specs").glob("*.spec.yaml"))
    result = validate(*shipped)
    assert result.exit_code == 0, result.output
    assert result.stdout.splitlines() == [f"{p}: ok" for p in shipped]


def test_a_spec_about_a_missing_behavior_is_located(tmp_path):
    spec = tmp_path / "gone.spec.yaml"
    spec.write_text("behavior: nowhere.yaml\nexpect:\n  - never: bumper\n")
    result = validate(str(spec))
    assert result.exit_code == 1
    (line,) = result.stderr.splitlines()
    assert line.startswith(f"{spec}:1:11: behavior: no such behavior file: ")


def test_an_expect_block_read_from_standard_input_is_checked_too(tmp_path):
    """`validate -` reads the pipe once, and checks the expect: block of what it read,
    located at <stdin>, as for a file (a subprocess: the real standard input)."""
    import os
    import subprocess
    import sys

    path = tmp_path / "typos.yaml"
    path.write_text(TYPOS)
    with open(path) as stdin:
        piped = subprocess.run(
            [sys.executable, "-m", "roombactl", "validate", "-"],
            stdin=stdin,
            capture_output=True,
            text=True,
            timeout=120,
            env=os.environ,
        )
    from_file = validate(str(path))
    assert piped.returncode == from_file.exit_code == 1
    piped_lines = piped.stderr.splitlines()
    file_lines = [line for line in from_file.output.splitlines() if line.startswith(str(path))]
    assert len(piped_lines) == len(file_lines) == 3
    assert piped_lines == [line.replace(str(path), "<stdin>", 1) for line in file_lines]
    assert [line.split(": ")[1] for line in piped_lines] == [
        "expect[0].never",
        "expect[1].then",
        "expect[1].within",
    ]


def test_an_expectation_name_with_control_characters_is_refused_located(tmp_path):
    """`test` prints expectation names as they are: no escape sequences in them."""
    path = tmp_path / "named.yaml"
    path.write_text(SQUARE.replace("it turns left, never right", '"left\\x1b[2J"'))
    result = validate(str(path))
    assert result.exit_code == 1
    line = next(x for x in result.output.splitlines() if "expect[0].name" in x)
    assert line.startswith(f"{path}:12:11: expect[0].name: a name is printed as it is")
    assert line.endswith("(found \\x1b)")


def test_a_world_name_with_control_characters_is_refused_located(tmp_path):
    world = tmp_path / "w.yaml"
    world.write_text('kind: world\nname: "room\\x07"\nroom: {width: 3, height: 3}\n')
    result = validate(str(world))
    assert result.exit_code == 1
    assert f"{world}:2:7: name: a name is printed as it is" in result.output


def test_roombactl_test_says_standard_input_is_not_for_it():
    result = CliRunner().invoke(main, ["test", "-"])
    assert result.exit_code == 2
    assert "test reads spec and behavior files, not standard input: give a path" in result.output
    assert "-:0:0" not in result.output


def test_a_bad_form_does_not_hide_the_same_expectations_other_mistakes(tmp_path):
    """`at` past the run and a misspelt `for` in one expectation: both reported, and the
    message does not repeat its key (`expect[0].for: expected ...`)."""
    path = tmp_path / "two.yaml"
    path.write_text(
        SQUARE.split("expect:")[0]
        + "expect:\n  - at: 300\n    expect: coverage >= 0.1\n    for: median\n    name: 5\n"
    )
    lines = [x for x in validate(str(path)).output.splitlines() if x.startswith(str(path))]
    assert [line.split(": ")[1] for line in lines] == [
        "expect[0].at", "expect[0].for", "expect[0].name"
    ]  # fmt: skip
    assert lines[1].endswith("expect[0].for: expected all, mean or {fraction: F}, got 'median'"
                             " (did you mean 'mean'?)")  # fmt: skip
    assert lines[2].endswith("expect[0].name: expected text")


def test_a_syntax_error_in_a_spec_is_located_at_its_character(tmp_path):
    spec = tmp_path / "fsm.spec.yaml"
    spec.write_text(
        f"behavior: {ROOT / 'behaviors' / 'fsm.yaml'}\n"
        "expect:\n"
        '  - {at: 2, expect: "x = 1"}\n'
        "  - never: x >\n"
    )
    result = validate(str(spec))
    assert result.output == (
        f"{spec}:3:24: expect[0].expect: invalid expression: '=' is assignment; "
        "did you mean '=='?\n"
        f"{spec}:4:15: expect[1].never: invalid expression: invalid syntax\n"
    )
