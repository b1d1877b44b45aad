"""A spec's expression that fails at run time (trial 73 #3): its expectation's error,
located in the spec at that expression, in every output; the other expectations are still
reported. A failure in the behavior itself is still the behavior's, located in its file."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.sim.api import run
from roombactl.sim.specs.temporal import Always, Eventually, Response, run_on_trace
from test_runtime_messages import ENTERED_LATER  # tests/ is on sys.path

pytest_plugins = ["pytester"]

FSM = Path(__file__).resolve().parent.parent / "behaviors" / "fsm.yaml"

# The trial's w3.spec.yaml: the first expectation divides by zero on its first row.
W3 = (
    "behavior: fsm.yaml\nseeds: [0]\nduration: 2\nexpect:\n"
    "  - name: one\n    always: 1 / (time - time) > 0\n"
    "  - name: two\n    always: v >= 0\n"
)
W3_ERROR = "w3.spec.yaml:6:13: expect[0].always: at t = 0.000 s (seed 0, step 0): "

# A behavior whose own expression fails at t = 0.517 s (the trial's rt_domain.yaml).
FAILING_BEHAVIOR = ENTERED_LATER.replace("EXPR", "acos(2 + t)")


@pytest.fixture
def lab(tmp_path, monkeypatch):
    """A folder holding the lab FSM as fsm.yaml, as the current folder; ``write(name,
    text)`` adds a file to it."""
    (tmp_path / "fsm.yaml").write_text(FSM.read_text(encoding="utf-8"), encoding="utf-8")
    monkeypatch.chdir(tmp_path)

    def write(name: str, text: str) -> str:
        (tmp_path / name).write_text(text, encoding="utf-8")
        return name

    return write


def invoke(*args: str):
    return CliRunner().invoke(main, ["test", *args, "-j", "1"])


def behavior_message(lab, expression: str) -> str:
    """What a behavior's run-time error says of ``expression`` (in t, failing at once)."""
    path = lab("b.yaml", FAILING_BEHAVIOR.replace("acos(2 + t)", expression).replace("0.5", "0"))
    with pytest.raises(Exception) as info:
        run(path, duration=1)
    return str(info.value).split(", in T: ", 1)[1]


def test_the_error_is_located_in_the_spec_and_the_report_goes_on(lab):
    result = invoke(lab("w3.spec.yaml", W3))
    assert result.exit_code == 1, result.output
    assert result.stderr == ""  # (it said fsm.yaml:22:45: ...drive.angular, and no report)
    lines = result.stdout.splitlines()
    assert "  ✘ one: error on 1/1 seeds (first error: seed 0 at t = 0.000 s)" in lines
    assert "  ✔ two: held on 1/1 seeds" in lines
    assert "  " + W3_ERROR + behavior_message(lab, "1 / (t - t)") in lines
    assert lines[-1] == "1 passed, 1 failed (1 errored)"
    assert "fsm.yaml:" not in result.stdout


@pytest.mark.parametrize(
    "expression, behavior",
    [
        ("sqrt(-1 - time) > 0", "sqrt(-1 - t)"),
        ("(2 + time) ** 100000 > 0", "(2 + t) ** 100000"),
        ("floor(inf * (time + 1)) > 0", "floor(inf * (t + 1))"),
    ],
)
def test_each_failure_in_the_words_a_behaviors_run_time_error_uses(lab, expression, behavior):
    spec = lab("w3.spec.yaml", W3.replace("1 / (time - time) > 0", f'"{expression}"'))
    result = invoke(spec)
    assert result.exit_code == 1, result.output
    error = W3_ERROR + behavior_message(lab, behavior)
    assert f"  {error}" in result.stdout.splitlines()
    assert "  ✔ two: held on 1/1 seeds" in result.stdout.splitlines()


def test_json_gives_the_seeds_error_and_every_expectation(lab):
    result = invoke(lab("w3.spec.yaml", W3), "--json")
    assert result.exit_code == 1, result.output
    payload = json.loads(result.stdout)
    assert (payload["passed"], payload["failed"], payload["errored"]) == (1, 1, 1)
    one, two = payload["expectations"]
    assert one["passed"] is False and two["passed"] is True
    (seed,) = one["seeds"]
    error = seed.pop("error")
    message = error.pop("message")
    assert error == {
        "file": "w3.spec.yaml",
        "line": 6,
        "col": 13,
        "path": "expect[0].always",
        "severity": "error",
        "check": "",
    }
    assert message.startswith("at t = 0.000 s (seed 0, step 0): ")
    assert (seed["held"], seed["step"]) == (False, 0)
    assert one["counterexamples"][0]["message"].startswith(W3_ERROR)
    assert two["seeds"][0]["error"] is None


def test_junit_gives_an_error_not_a_failure(lab, tmp_path):
    result = invoke(lab("w3.spec.yaml", W3), "--junit", "report.xml")
    assert result.exit_code == 1, result.output
    root = ET.parse(tmp_path / "report.xml").getroot()
    assert (root.get("tests"), root.get("failures"), root.get("errors")) == ("2", "0", "1")
    suite = root.find("testsuite")
    assert (suite.get("failures"), suite.get("errors")) == ("0", "1")
    one, two = suite.findall("testcase")
    assert one.find("failure") is None and two.find("error") is None
    error = one.find("error")
    assert error.get("message") == "one: error on 1/1 seeds (first error: seed 0 at t = 0.000 s)"
    assert f"seed 0: {W3_ERROR}" in error.text


def test_a_response_says_which_of_its_expressions_failed(lab):
    spec = lab(
        "r.spec.yaml",
        "behavior: fsm.yaml\nduration: 2\nexpect:\n"
        "  - {after: 1 / (time - time) > 0, then: v >= 0, within: 1}\n"
        "  - {after: time >= 0.5, then: sqrt(-1 - time) > 0, within: 1}\n"
        "  - {eventually: 1 / (time - time) > 0}\n"
        "  - {at: 1, expect: coverage / (coverage - coverage) > 0}\n",
    )
    result = invoke(spec)
    assert result.exit_code == 1, result.output
    found = [line.strip().split(": at t = ")[0] for line in result.stdout.splitlines()]
    assert "r.spec.yaml:4:13: expect[0].after" in found
    assert "r.spec.yaml:5:32: expect[1].then" in found
    assert "r.spec.yaml:6:18: expect[2].eventually" in found
    assert "r.spec.yaml:7:21: expect[3].expect" in found
    # The row each failed on: the trigger's first row, the first trigger's, the instant T.
    assert "r.spec.yaml:5:32: expect[1].then: at t = 0.500 s (seed 0, step 30): " in (result.stdout)
    assert "r.spec.yaml:7:21: expect[3].expect: at t = 1.000 s (seed 0, step 60): " in (
        result.stdout
    )
    assert result.stdout.splitlines()[-1] == "0 passed, 4 failed (4 errored)"


def test_a_failure_before_the_error_stays_a_failure_with_or_without_full(lab):
    """Fails at t = 0.5 s, raises from t > 1 s on: the outcome is the failure whether or
    not the run goes on past it (a run stops early once its expectations are decided)."""
    spec = lab(
        "f.spec.yaml",
        "behavior: fsm.yaml\nduration: 2\nexpect:\n"
        "  - name: early\n    always: time < 0.5 or (time > 1 and 1 / (time - time) > 0)\n",
    )
    reports = [invoke(spec, *full).stdout for full in ((), ("--full",))]
    for report in reports:
        assert "  ✘ early: held on 0/1 seeds (first failure: seed 0 at t = 0.500 s)" in report
        assert "error" not in report
    assert reports[0] == reports[1]


@pytest.mark.parametrize("also", ["", "  - always: 1 / (time - time) > 0\n"])
def test_a_failure_in_the_behavior_is_still_located_in_the_behavior(lab, also):
    """The behavior fails at t = 0.517 s: the run stops, located in the behavior file, as
    before; also after a spec's expression failed (at t = 0: it said fsm.yaml then)."""
    lab("rt.yaml", FAILING_BEHAVIOR)
    spec = lab(
        "rt.spec.yaml", "behavior: rt.yaml\nduration: 2\nexpect:\n  - always: v >= 0\n" + also
    )
    result = invoke(spec)
    assert result.exit_code == 1, result.output
    assert result.stdout == ""
    assert result.stderr.startswith(
        "rt.yaml:13:10: states.T.on_enter.k: at t = 0.517 s (step 31), in T: "
    )
    assert result.stderr.count("\n") == 1


def test_the_pytest_plugin_fails_the_item_with_the_located_error(pytester):
    (pytester.path / "fsm.yaml").write_text(FSM.read_text(encoding="utf-8"), encoding="utf-8")
    pytester.makefile(".spec.yaml", w3=W3)
    result = pytester.runpytest("-p", "roombactl.sim.specs.pytest_plugin", "-v")
    result.assert_outcomes(passed=1, failed=1)
    result.stdout.fnmatch_lines(
        [
            "*w3.spec.yaml::one FAILED*",
            "*w3.spec.yaml::two PASSED*",
            "*one: error on 1/1 seeds (first error: seed 0 at t = 0.000 s)*",
            "*seed 0: w3.spec.yaml:6:13: expect?0?.always: at t = 0.000 s (seed 0, step 0): *",
        ]
    )


def test_monitors_keep_the_row_and_the_field_that_failed():
    """The generated lines over a hand-made trace: z = 0 on row 2 divides by zero."""
    z = {"z": [1.0, 2.0, 0.0, 1.0]}
    always, eventually = Always("a_", "1 / z > 0"), Eventually("e_", "1 / z < 0")
    trigger = Response("t_", "1 / z > 9", "True", 1)
    answer = Response("r_", "z == 2.0", "1 / z > 1", 1)  # (its window opens on row 1)
    outcomes = run_on_trace([always, eventually, trigger, answer], z)
    assert [(o.held, o.step) for o in outcomes] == [(False, 2)] * 4
    assert [o.error[0] for o in outcomes] == [0, 0, 0, 1]
    assert all(isinstance(o.error[1], ZeroDivisionError) for o in outcomes)
    failed_first = run_on_trace([Always("a_", "z < 2 and 1 / z > 0")], z)[0]
    assert (failed_first.step, failed_first.error) == (1, None)  # (it raises on row 2)


def test_an_error_on_one_seed_fails_the_expectation_whatever_its_for(lab):
    """3 of 4 seeds held (enough for a fraction of 0.75, and for the mean), one errored:
    the expectation fails, and there is no mean."""
    from roombactl.engine.errors import Diagnostic
    from roombactl.sim.specs.runner import RunRecord, RunTask, SeedOutcome, verdicts
    from roombactl.sim.specs.validate import load_spec

    spec = load_spec(
        lab(
            "q.spec.yaml",
            "behavior: fsm.yaml\nseeds: 0-3\nexpect:\n"
            "  - {always: true, for: {fraction: 0.75}}\n"
            "  - {at: 1, expect: x >= 0, for: mean}\n",
        )
    )
    error = Diagnostic("q.spec.yaml", 4, 13, "expect[0].always", "at t = 0.000 s ...")

    def outcome(seed: int) -> SeedOutcome:
        if seed == 3:
            return SeedOutcome(seed, False, 0, error=error)
        return SeedOutcome(seed, True, value=1.0)

    records = []
    for seed in range(4):
        task = RunTask(spec.file, None, seed, (0, 1))
        outcomes = {0: outcome(seed), 1: outcome(seed)}
        records.append(RunRecord(task, 1, False, outcomes, [], [], []))
    fraction, mean = verdicts([spec], records)
    assert (fraction.passed, mean.passed, mean.mean) == (False, False, None)
