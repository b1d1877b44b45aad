"""roombactl test's outputs (trial 72): --junit - alone on standard output, --coverage over
whole runs and with each item's true kind, an `at: T` after the run has ended, invalid
specs in --json and --junit, and the pytest plugin's paths."""

from __future__ import annotations

import json
import textwrap
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from click.testing import CliRunner
from roombactl.cli import main

pytest_plugins = ["pytester"]

ROOT = Path(__file__).resolve().parent.parent
FSM = str(ROOT / "behaviors" / "fsm.yaml")

# A machine whose state runs a tree, whose tree runs a machine leaf; it ends (the final
# state Rest) on its row 121, t = 2.017 s: Go runs 1 s, Spin 1 s, then tree_status moves
# it on (`roombactl trace mixed.yaml --format csv` ends there).
MIXED = """\
kind: fsm
name: mixed
initial: Work
states:
  Work:
    tree:
      type: sequence
      name: root
      children:
        - {type: action, name: Go, drive: {linear: 0.2}, success: t > 1}
        - type: fsm
          name: spot
          fsm:
            initial: Spin
            states:
              Spin:
                drive: {angular: 1}
                transitions: [{when: t > 1, to: Done}]
              Done: {final: success}
    transitions: [{when: tree_status == success, to: Rest}]
  Rest: {final: success}
"""


def write(folder: Path, name: str, text: str) -> str:
    path = folder / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return str(path)


@pytest.fixture
def mixed(tmp_path, monkeypatch):
    """A folder holding mixed.yaml, made the current one (the report names files from it)."""
    write(tmp_path, "mixed.yaml", MIXED)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def invoke(*args: str):
    return CliRunner().invoke(main, ["test", *args])


# -- #2: --junit - ---------------------------------------------------------------------------
def test_junit_to_standard_output_holds_the_xml_alone(mixed):
    write(mixed, "ok.spec.yaml", "behavior: mixed.yaml\nduration: 1\nexpect:\n  - always: v >= 0\n")
    result = invoke("ok.spec.yaml", "--junit", "-")
    assert result.exit_code == 0
    root = ET.fromstring(result.stdout.split("\n", 1)[1])  # (after the XML declaration)
    assert (root.tag, root.get("tests"), root.get("failures")) == ("testsuites", "1", "0")
    assert "1 passed" in result.stderr and "1 passed" not in result.stdout


def test_junit_and_json_both_on_standard_output_is_a_usage_error(mixed):
    write(mixed, "ok.spec.yaml", "behavior: mixed.yaml\nduration: 1\nexpect:\n  - always: v >= 0\n")
    result = invoke("ok.spec.yaml", "--junit", "-", "--json")
    assert result.exit_code == 2 and result.stdout == ""
    assert "--junit - writes the XML to standard output, where --json would go too" in (
        result.stderr
    )


def test_help_says_junit_takes_dash_for_standard_output():
    text = " ".join(CliRunner().invoke(main, ["test", "--help"]).output.split())
    assert "--junit FILE Also write JUnit XML to FILE (- is standard output" in text


# -- #4: --coverage runs whole runs --------------------------------------------------------
def test_coverage_runs_every_run_to_its_end(tmp_path):
    """An eventually that holds at 3 s decides its run; coverage must still see all 30 s
    (the lab spirals at 3 s, then moves forward again at 23 s: docs/format.md's trace)."""
    spec = write(
        tmp_path,
        "s.spec.yaml",
        f"behavior: {FSM}\nduration: 30\nexpect:\n"
        "  - eventually: in_state('MoveInSpiral')\n    within: 4\n",
    )
    data = json.loads(invoke(spec, "--coverage", "--json").stdout)
    (seed,) = data["expectations"][0]["seeds"]
    assert (seed["steps"], seed["stopped_early"]) == (1800, False)
    (cov,) = data["coverage"]
    counts = {i["name"]: i["count"] for i in cov["items"]}
    assert counts["MoveInSpiral → MoveForward (t > MOVE_IN_SPIRAL_TIME)"] == 1
    assert counts["MoveForward"] == 2
    early = json.loads(invoke(spec, "--json").stdout)  # (without --coverage: it stops)
    assert early["expectations"][0]["seeds"][0]["stopped_early"] is True


# -- #9: coverage kinds and counts ------------------------------------------------------------
def test_coverage_labels_each_item_by_what_it_is(mixed):
    write(mixed, "c.spec.yaml", "behavior: mixed.yaml\nduration: 10\nexpect:\n  - always: true\n")
    (cov,) = json.loads(invoke("c.spec.yaml", "--coverage", "--json").stdout)["coverage"]
    assert [(i["kind"], i["name"], i["count"]) for i in cov["items"]] == [
        ("state", "Rest", 1),
        ("leaf", "Work/root/Go", 1),
        ("state", "Work/root/spot/Spin", 1),
        ("state", "Work/root/spot/Done", 1),
        ("transition", "Work → Rest (tree_status == success)", 1),
        ("outcome", "Work/root/Go: SUCCESS (t > 1)", 1),
        ("transition", "Work/root/spot/Spin → Work/root/spot/Done (t > 1)", 1),
        ("outcome", "Work/root/spot: SUCCESS (final state)", 1),
    ]
    text = invoke("c.spec.yaml", "--coverage").stdout
    assert "exercised over 1 run\n" in text
    assert "entered 1 time\n" in text and "fired 1 time\n" in text
    assert "1 times" not in text


# -- #5: at: T after the run's end -----------------------------------------------------------
LATE = (
    "behavior: mixed.yaml\nduration: 10\nexpect:\n  - name: late\n    at: 5\n    expect: v >= 0\n"
)
ENDED = "`v >= 0` cannot be read at t = 5 s: the run ended at t = 2.017 s (step 121) in Rest"
FIGURE = "held on 0/1 seeds (first failure: seed 0: the run ended at t = 2.017 s, before t = 5 s)"


def test_at_after_the_run_ended_says_so(mixed):
    write(mixed, "late.spec.yaml", LATE)
    result = invoke("late.spec.yaml")
    assert result.exit_code == 1
    lines = result.stdout.splitlines()
    assert f"  ✘ late: {FIGURE}" in lines
    assert f"  {ENDED}" in lines
    assert "is false" not in result.stdout
    assert "  replay: roombactl trace mixed.yaml --seed 0 --duration 2.083333" in lines


def test_at_after_the_run_ended_in_json_and_junit(mixed, tmp_path):
    write(mixed, "late.spec.yaml", LATE)
    (item,) = json.loads(invoke("late.spec.yaml", "--json").stdout)["expectations"]
    (seed,) = item["seeds"]
    assert (seed["held"], seed["ended_before_at"], seed["step"], seed["steps"]) == (
        False,
        True,
        121,
        122,
    )
    (cx,) = item["counterexamples"]
    assert (cx["ended_before_at"], cx["step"], cx["active"], cx["message"]) == (
        True,
        121,
        "Rest",
        ENDED,
    )
    assert cx["rows"][-1][0] == 121 and cx["rows"][-1][8] == "Rest"  # the run's last row
    assert item["figure"] == FIGURE
    report = tmp_path / "late.xml"
    assert invoke("late.spec.yaml", "--junit", str(report)).exit_code == 1
    failure = ET.parse(report).getroot().find(".//failure")
    assert failure.get("message") == f"late: {FIGURE}"
    assert f"seed 0: {ENDED}" in failure.text


def test_at_after_the_run_ended_fails_a_mean(tmp_path):
    """A seed with nothing to read at T leaves no mean over the seeds to compare: the
    mean of the others held (3.2 ≥ -100 over seeds 0-5, half of which end before 2 s)."""
    write(
        tmp_path,
        "dice.yaml",
        """\
        kind: fsm
        name: dice
        variables: {d: 0}
        initial: Wait
        states:
          Wait:
            on_enter: {d: "uniform(0, 4)"}
            transitions: [{when: t > d, to: End}]
          End: {final: success}
        """,
    )
    spec = write(
        tmp_path,
        "m.spec.yaml",
        "behavior: dice.yaml\nseeds: 0-5\nduration: 5\nexpect:\n"
        "  - {at: 2, expect: x >= -100, for: mean}\n",
    )
    result = invoke(spec, "--json")
    (item,) = json.loads(result.stdout)["expectations"]
    ended = [s["seed"] for s in item["seeds"] if s["ended_before_at"]]
    assert ended and len(ended) < 6  # (some runs end before 2 s, some do not)
    assert (result.exit_code, item["passed"], item["mean"]) == (1, False, None)


def test_pytest_shows_an_at_after_the_run_ended(pytester):
    (pytester.path / "mixed.yaml").write_text(MIXED, encoding="utf-8")
    (pytester.path / "late.spec.yaml").write_text(LATE, encoding="utf-8")
    result = pytester.runpytest("-p", "roombactl.sim.specs.pytest_plugin", "late.spec.yaml")
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines([f"late: {FIGURE}", f"seed 0: {ENDED}"])


# -- #8: invalid specs in --json and --junit ---------------------------------------------------
BAD = "behavior: mixed.yaml\nexpect:\n  - always: in_state('Rst')\n  - eventually: vv > 0\n"


def test_json_of_an_invalid_spec_carries_its_diagnostics_as_validate_does(mixed):
    write(mixed, "bad.spec.yaml", BAD)
    write(mixed, "ok.spec.yaml", "behavior: mixed.yaml\nexpect:\n  - always: true\n")
    result = invoke("bad.spec.yaml", "ok.spec.yaml", "--json")
    assert result.exit_code == 2
    data = json.loads(result.stdout)
    # (the valid spec beside it ran all the same)
    assert (data["passed"], data["failed"]) == (1, 0)
    assert [e["spec"] for e in data["expectations"]] == ["ok.spec.yaml"]
    assert data["errors"] == [
        {
            "file": "bad.spec.yaml",
            "line": 3,
            "col": 22,
            "path": "expect[0].always",
            "message": "unknown state 'Rst' (did you mean 'Rest'?)",
            "severity": "error",
            "check": "",
        },
        {
            "file": "bad.spec.yaml",
            "line": 4,
            "col": 17,
            "path": "expect[1].eventually",
            "message": "unknown name 'vv' (did you mean 'v'?)",
            "severity": "error",
            "check": "",
        },
    ]
    validated = CliRunner().invoke(main, ["validate", "bad.spec.yaml", "--json"])
    assert json.loads(validated.stdout) == data["errors"]  # (the same shape, one code)
    ok = json.loads(invoke("ok.spec.yaml", "--json").stdout)
    assert ok["errors"] == []  # (the key is always there)


def test_junit_of_invalid_specs_holds_an_error_per_spec(mixed):
    write(mixed, "bad.spec.yaml", BAD)
    write(mixed, "worse.spec.yaml", "behavior: nothere.yaml\nexpect:\n  - always: true\n")
    write(mixed, "ok.spec.yaml", "behavior: mixed.yaml\nexpect:\n  - always: true\n")
    result = invoke(".", "--junit", "report.xml")
    assert result.exit_code == 2
    root = ET.parse(mixed / "report.xml").getroot()
    assert (root.get("tests"), root.get("failures"), root.get("errors")) == ("3", "0", "2")
    # The valid spec's results, then an error per invalid spec.
    ok, *suites = root.findall("testsuite")
    assert (ok.get("name"), ok.get("tests"), ok.get("errors")) == ("ok.spec.yaml", "1", "0")
    assert [s.get("name") for s in suites] == ["bad.spec.yaml", "worse.spec.yaml"]
    bad = suites[0].find("testcase/error")
    assert bad.get("message") == "invalid spec: 2 errors"
    assert bad.text.splitlines() == [
        "bad.spec.yaml:3:22: expect[0].always: unknown state 'Rst' (did you mean 'Rest'?)",
        "bad.spec.yaml:4:17: expect[1].eventually: unknown name 'vv' (did you mean 'v'?)",
    ]
    assert suites[1].find("testcase/error").get("message") == "invalid spec: 1 error"
    assert bad.text.splitlines()[0] in result.stderr  # (and on standard error, as before)


def test_the_apis_junit_of_invalid_specs_is_the_clis(mixed, monkeypatch):
    """roombactl.test(junit=) with an invalid spec writes what --junit writes, then raises
    the BehaviorFileError holding the diagnostics."""
    import roombactl

    write(mixed, "bad.spec.yaml", BAD)
    invoke("bad.spec.yaml", "--junit", "cli.xml")
    monkeypatch.chdir(mixed)
    with pytest.raises(roombactl.BehaviorFileError) as raised:
        roombactl.test("bad.spec.yaml", junit="api.xml")
    assert len(raised.value.diagnostics) == 2
    assert (mixed / "api.xml").read_bytes() == (mixed / "cli.xml").read_bytes()


# -- #14: the pytest plugin's paths ------------------------------------------------------------
def test_pytest_collection_error_names_files_as_roombactl_test_does(pytester):
    sub = pytester.mkdir("sub")
    (sub / "top.yaml").write_text(
        "kind: bt\nname: top\ntree: {type: action, name: Go, drive: {linear: SPEDD}}\n",
        encoding="utf-8",
    )
    (sub / "top.spec.yaml").write_text("behavior: top.yaml\nexpect:\n  - always: true\n")
    result = pytester.runpytest("-p", "roombactl.sim.specs.pytest_plugin", "sub/top.spec.yaml")
    own = CliRunner().invoke(main, ["test", "sub/top.spec.yaml"]).stderr.splitlines()
    assert own[0].startswith("sub/top.spec.yaml:1:11: behavior: the behavior file sub/top.yaml")
    result.stdout.fnmatch_lines([own[0], own[1]], consecutive=True)
    assert not [line for line in result.outlines if line.startswith(str(pytester.path))]
