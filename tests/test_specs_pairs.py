"""`roombactl test --behavior` (review 93, #2 #3 #4 #22 #23): a behavior is one file
however its path is written; an invalid pair's diagnostics say which pair they are about,
a broken behavior's own said once; an invalid pair's JUnit `file` is the spec's path; the
spec scope itself says why `t` is not there."""

from __future__ import annotations

import json
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from click.testing import CliRunner
from roombactl.cli import main

FSM = Path(__file__).resolve().parents[1] / "behaviors" / "fsm.yaml"
RUBRIC = "seeds: 0\nduration: 40\nexpect:\n  - name: no backing up\n    always: v >= 0\n"
BAD = "seeds: 0\nduration: 5\nexpect:\n  - always: in_state('Nope')\n"
TYPO = "kind: fsm\nname: typo\ninitial: Go\nstates:\n  Go:\n    drive: {linear: SPEDD}\n"
SPEDD = "frank.yaml:6:21: states.Go.drive.linear: unknown name 'SPEDD'"


def blamed(spec: str) -> str:
    return f"{spec}:1:1: behavior: the behavior file frank.yaml (given with --behavior) is invalid (see its errors)"


@pytest.fixture
def folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    shutil.copy(FSM, tmp_path / "alice.yaml")
    (tmp_path / "frank.yaml").write_text(TYPO, encoding="utf-8")
    (tmp_path / "lab.spec.yaml").write_text(RUBRIC, encoding="utf-8")
    (tmp_path / "bad.spec.yaml").write_text(BAD, encoding="utf-8")
    return tmp_path


def invoke(*args: str):
    return CliRunner().invoke(main, ["test", "-j", "1", *args])


def test_a_behavior_written_two_ways_is_one_result(folder):
    result = invoke("lab.spec.yaml", "--behavior", "alice.yaml", "--behavior", "./alice.yaml")
    assert result.exit_code == 1
    assert result.stdout.count("✘ no backing up: held on 0/1 seeds") == 1  # (not 0/2, twice)
    import roombactl

    report = roombactl.test("lab.spec.yaml", behavior=["alice.yaml", "./alice.yaml"], jobs=1)
    assert [(v.spec.label, len(v.outcomes)) for v in report.verdicts] == [
        ("lab.spec.yaml [alice.yaml]", 1)
    ]


def test_an_invalid_pair_is_labelled_as_a_valid_one(folder):
    result = invoke("lab.spec.yaml", "--behavior", "./frank.yaml", "--junit", "r.xml")
    assert result.exit_code == 2
    assert result.stderr.splitlines()[0] == "lab.spec.yaml [frank.yaml]:"
    root = ET.parse(folder / "r.xml").getroot()
    assert [s.get("name") for s in root.findall("testsuite")] == ["lab.spec.yaml [frank.yaml]"]


def test_each_pairs_diagnostics_under_its_label_a_behaviors_own_once(folder):
    args = (
        "lab.spec.yaml",
        "bad.spec.yaml",
        "--behavior",
        "alice.yaml",
        "--behavior",
        "frank.yaml",
    )
    result = invoke(*args)
    assert result.exit_code == 2
    assert result.stderr.splitlines() == [
        "lab.spec.yaml [frank.yaml]:",
        SPEDD,
        blamed("lab.spec.yaml"),
        "bad.spec.yaml [alice.yaml]:",
        "bad.spec.yaml:4:22: expect[0].always: unknown state 'Nope'",
        "bad.spec.yaml [frank.yaml]:",
        blamed("bad.spec.yaml"),
    ]
    errors = json.loads(invoke(*args, "--json").stdout)["errors"]
    assert [(e["spec"], e["behavior"], e["file"], e["line"]) for e in errors] == [
        ("lab.spec.yaml", "frank.yaml", "frank.yaml", 6),
        ("lab.spec.yaml", "frank.yaml", "lab.spec.yaml", 1),
        ("bad.spec.yaml", "alice.yaml", "bad.spec.yaml", 4),
        ("bad.spec.yaml", "frank.yaml", "bad.spec.yaml", 1),
    ]


def test_without_behavior_no_label_lines_nor_pair_fields(folder):
    (folder / "own.spec.yaml").write_text("behavior: alice.yaml\n" + BAD, encoding="utf-8")
    result = invoke("own.spec.yaml")
    assert result.stderr.splitlines() == [
        "own.spec.yaml:5:22: expect[0].always: unknown state 'Nope'"
    ]
    (error,) = json.loads(invoke("own.spec.yaml", "--json").stdout)["errors"]
    assert "spec" not in error and "behavior" not in error  # (as validate --json gives it)


def test_an_invalid_pairs_junit_file_is_the_spec_path(folder):
    invoke("lab.spec.yaml", "--behavior", "frank.yaml", "--junit", "r.xml")
    (case,) = ET.parse(folder / "r.xml").getroot().iter("testcase")
    assert (case.get("name"), case.get("file")) == ("lab.spec.yaml [frank.yaml]", "lab.spec.yaml")


def test_json_gives_a_behaviors_real_name_however_it_was_written(folder):
    weird = "fr\tank.yaml"
    (folder / weird).write_text(TYPO, encoding="utf-8")
    data = json.loads(invoke("lab.spec.yaml", "--behavior", f"./{weird}", "--json").stdout)
    assert weird in {e["file"] for e in data["errors"]}  # (the real name, not escaped)


def test_the_spec_scope_says_why_t_is_not_there(folder):
    from roombactl.engine.expressions import ExpressionError, compile_expr
    from roombactl.sim.api import prepare
    from roombactl.sim.specs.names import spec_scope

    with pytest.raises(ExpressionError) as raised:
        compile_expr("t > 3", spec_scope(prepare("alice.yaml").behavior), expect="bool")
    assert str(raised.value).startswith(
        "'t' is not available in a spec: `t` is a state's own time; use `time`"
    )


def test_the_diagnostics_come_before_the_results_as_a_terminal_shows_them(folder):
    result = invoke("lab.spec.yaml", "--behavior", "frank.yaml", "--behavior", "alice.yaml")
    lines = result.output.splitlines()  # (standard output and error, in the order written)
    assert lines[:4] == [
        "lab.spec.yaml [frank.yaml]:",
        SPEDD,
        blamed("lab.spec.yaml"),
        "lab.spec.yaml · roomba-lab-fsm (alice.yaml)",
    ]


def test_the_api_names_its_behavior_parameter_not_the_cli_option(folder):
    import roombactl
    from roombactl.sim.specs.command import InvalidSpecs

    with pytest.raises(InvalidSpecs) as raised:
        roombactl.test("lab.spec.yaml", behavior=["frank.yaml"], jobs=1)
    assert [d.render() for d in raised.value.diagnostics] == [
        SPEDD,
        "lab.spec.yaml:1:1: behavior: the behavior file frank.yaml (given with behavior=) is"
        " invalid (see its errors)",
    ]
    # The CLI, in the same process after it (the spec cache keeps no failed load's words).
    assert invoke("lab.spec.yaml", "--behavior", "frank.yaml").stderr.splitlines()[2] == (
        blamed("lab.spec.yaml")
    )


def test_a_given_invalid_behavior_is_not_located_at_the_specs_unused_behavior_key(folder):
    # The spec's own behavior: (alice.yaml, valid) is not read with --behavior: the line
    # saying the given one is invalid is at the spec's start, as for a spec without it.
    (folder / "own.spec.yaml").write_text("behavior: alice.yaml\n" + RUBRIC, encoding="utf-8")
    result = invoke("own.spec.yaml", "--behavior", "frank.yaml")
    assert result.exit_code == 2
    assert result.stderr.splitlines() == [
        "own.spec.yaml [frank.yaml]:",
        SPEDD,
        blamed("own.spec.yaml"),
    ]
    errors = json.loads(invoke("own.spec.yaml", "--behavior", "frank.yaml", "--json").stdout)
    assert [(e["file"], e["line"], e["col"]) for e in errors["errors"]] == [
        ("frank.yaml", 6, 21),
        ("own.spec.yaml", 1, 1),
    ]
