"""Grading a class with `roombactl test`: an invalid spec or behavior does not stop the
valid ones (trial 83 #1); one spec grades many behaviors with --behavior (#6); a failed
always/never shows what it read (#10), 't' points to the alternatives; the plot window of a
missed deadline covers the deadline (#11); --json figures carry no float noise (#12)."""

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
TYPO = "kind: fsm\nname: typo\ninitial: Go\nstates:\n  Go:\n    drive: {linear: SPEDD}\n"


@pytest.fixture
def grading(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    shutil.copy(FSM, tmp_path / "alice.yaml")
    shutil.copy(FSM, tmp_path / "bob.yaml")
    (tmp_path / "frank.yaml").write_text(TYPO, encoding="utf-8")
    (tmp_path / "class").mkdir()
    for name in ("alice", "bob", "frank"):
        text = f"behavior: ../{name}.yaml\n" + RUBRIC
        (tmp_path / "class" / f"{name}.spec.yaml").write_text(text, encoding="utf-8")
    (tmp_path / "rubric").mkdir()
    (tmp_path / "rubric" / "lab.spec.yaml").write_text(RUBRIC, encoding="utf-8")
    return tmp_path


def invoke(*args: str):
    return CliRunner().invoke(main, ["test", "-j", "1", *args])


def test_an_invalid_spec_does_not_stop_the_valid_ones(grading):
    result = invoke("class", "--junit", "class.xml")
    assert result.exit_code == 2  # (an invalid spec is still a usage error)
    assert "frank.yaml:6:21: states.Go.drive.linear: unknown name 'SPEDD'" in result.stderr
    assert "class/alice.spec.yaml · roomba-lab-fsm (alice.yaml)" in result.stdout
    assert "class/bob.spec.yaml · roomba-lab-fsm (bob.yaml)" in result.stdout
    assert "0 passed, 2 failed, 1 invalid spec (not run: see the errors above)" in result.stdout
    root = ET.parse(grading / "class.xml").getroot()
    assert (root.get("tests"), root.get("failures"), root.get("errors")) == ("3", "2", "1")
    names = [s.get("name") for s in root.findall("testsuite")]
    assert names == ["class/alice.spec.yaml", "class/bob.spec.yaml", "class/frank.spec.yaml"]
    data = json.loads(invoke("class", "--json").stdout)
    specs = [e["spec"] for e in data["expectations"]]
    assert specs == ["class/alice.spec.yaml", "class/bob.spec.yaml"]
    assert {e["file"] for e in data["errors"]} == {"class/frank.spec.yaml", "frank.yaml"}


def test_the_api_runs_the_valid_specs_then_raises(grading):
    import roombactl

    with pytest.raises(roombactl.BehaviorFileError) as raised:
        roombactl.test("class", jobs=1, junit="api.xml")
    report = raised.value.report
    specs = [v.spec.file for v in report.verdicts]
    assert specs == ["class/alice.spec.yaml", "class/bob.spec.yaml"]
    assert list(report.invalid) == ["class/frank.spec.yaml"]
    assert ET.parse(grading / "api.xml").getroot().get("tests") == "3"


def test_one_spec_grades_several_behaviors(grading):
    result = invoke(
        "rubric/lab.spec.yaml", "--behavior", "alice.yaml", "--behavior", "frank.yaml",
        "--behavior", "bob.yaml", "--junit", "r.xml",
    )  # fmt: skip
    assert result.exit_code == 2  # (frank's is invalid; the others ran)
    assert "the behavior file frank.yaml (given with --behavior) is invalid" in result.stderr
    out = result.stdout
    assert "rubric/lab.spec.yaml · roomba-lab-fsm (alice.yaml)" in out
    assert "rubric/lab.spec.yaml · roomba-lab-fsm (bob.yaml)" in out
    assert "✘ no backing up · rubric/lab.spec.yaml [bob.yaml] · seed 0" in out
    assert "replay: roombactl trace bob.yaml --seed 0" in out
    root = ET.parse(grading / "r.xml").getroot()
    names = [s.get("name") for s in root.findall("testsuite")]
    assert names == [
        "rubric/lab.spec.yaml [alice.yaml]",
        "rubric/lab.spec.yaml [bob.yaml]",
        "rubric/lab.spec.yaml [frank.yaml]",
    ]
    data = json.loads(invoke("rubric/lab.spec.yaml", "--behavior", "bob.yaml", "--json").stdout)
    (item,) = data["expectations"]
    assert (item["spec"], item["behavior"], item["passed"]) == (
        "rubric/lab.spec.yaml", "bob.yaml", False
    )  # fmt: skip


def test_the_apis_behavior_is_the_clis(grading):
    import roombactl

    report = roombactl.test("rubric/lab.spec.yaml", behavior=["alice.yaml", "bob.yaml"], jobs=1)
    assert [v.spec.label for v in report.verdicts] == [
        "rubric/lab.spec.yaml [alice.yaml]",
        "rubric/lab.spec.yaml [bob.yaml]",
    ]
    with pytest.raises(roombactl.UsageError):
        roombactl.test("rubric/lab.spec.yaml", behavior="nothere.yaml")


def test_a_failed_always_shows_the_values_it_read(grading):
    spec = "behavior: bob.yaml\nseeds: 0\nduration: 60\nexpect:\n  - always: turn_time == 0 or not in_state('Rotate')\n"
    (grading / "t.spec.yaml").write_text(spec, encoding="utf-8")
    result = invoke("t.spec.yaml")
    (line,) = [x for x in result.stdout.splitlines() if "is false at" in x]
    assert line.split(" in ")[-1].startswith("Rotate, with turn_time = ")
    value = float(line.split("turn_time = ")[1])
    assert value != 0  # (the value the condition read, at that row)


def test_t_in_a_spec_points_to_time_and_the_after_form(grading):
    (grading / "u.spec.yaml").write_text("behavior: bob.yaml\nexpect:\n  - never: t > 3\n")
    result = invoke("u.spec.yaml")
    assert result.exit_code == 2
    assert "'t' is not available in a spec: `t` is a state's own time; use `time`" in (
        result.stderr
    )
    assert "after: entered('S')" in result.stderr


def test_the_plot_of_a_missed_deadline_covers_the_deadline(grading):
    spec = (
        "behavior: bob.yaml\nseeds: 0\nduration: 60\nexpect:\n"
        "  - after: entered('Rotate')\n    then: left('Rotate')\n    within: 4\n"
    )
    (grading / "d.spec.yaml").write_text(spec, encoding="utf-8")
    (item,) = json.loads(invoke("d.spec.yaml", "--json").stdout)["expectations"]
    (cx,) = item["counterexamples"]
    window = cx["plot"].split("--window ")[1].split()[0]
    lo, hi = (float(x) for x in window.split(":"))
    assert lo <= cx["time"] and hi >= cx["time"] + 4  # (the deadline is in it)


def test_json_figures_have_no_float_noise(grading):
    spec = "behavior: bob.yaml\nseeds: 0-2\nduration: 20\nexpect:\n"
    spec += "  - at: 20\n    expect: coverage >= 0.9\n    for: mean\n"
    (grading / "c.spec.yaml").write_text(spec, encoding="utf-8")
    (item,) = json.loads(invoke("c.spec.yaml", "--json").stdout)["expectations"]
    for value in [s["value"] for s in item["seeds"]] + [item["mean"]]:
        assert len(repr(value)) <= 17, value  # (0.1728335, not 0.17283349999999997)
        assert round(value, 9) == value
