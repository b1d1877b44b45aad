"""The pytest plugin grades one spec against many behaviors, as ``roombactl test
--behavior`` does: ``pytest --roombactl-behavior a.yaml --roombactl-behavior b.yaml``,
one item per expectation and behavior, and an invalid submission one failing item of its
own that stops none of the others."""

from __future__ import annotations

from pathlib import Path

# Imported here, not first inside a run: pytester's in-process runs put back the modules
# that were loaded before them, and a package loaded anew in each run meets PyYAML's
# registry of the first copy (a spec then fails with "no constructor for the tag None").
from roombactl.sim.specs import pytest_plugin, session  # noqa: F401

pytest_plugins = ["pytester"]

FSM = Path("behaviors/fsm.yaml").resolve()
PLUGIN = ("-p", "roombactl.sim.specs.pytest_plugin")
SPEC = (
    "behavior: fsm.yaml\nduration: 10\nexpect:\n"
    "  - name: spirals\n    eventually: in_state('MoveInSpiral')\n"
    "  - name: never backs up\n    never: v < 0\n"
)


def _class(pytester) -> None:
    lab = FSM.read_text(encoding="utf-8")
    (pytester.path / "fsm.yaml").write_text(lab, encoding="utf-8")
    # A student who reverses at once: backs up, never spirals.
    backwards = lab.replace("drive: {linear: FORWARD_SPEED, angular: 0}", "drive: {linear: -0.1}")
    assert backwards != lab
    (pytester.path / "alice.yaml").write_text(lab, encoding="utf-8")
    (pytester.path / "bob.yaml").write_text(backwards, encoding="utf-8")
    (pytester.path / "carol.yaml").write_text("kind: fsm\nname: carol\n", encoding="utf-8")
    pytester.makefile(".spec.yaml", lab=SPEC)


def test_each_expectation_is_an_item_per_given_behavior(pytester):
    _class(pytester)
    result = pytester.runpytest(
        *PLUGIN, "-v", "--roombactl-behavior", "alice.yaml", "--roombactl-behavior", "./bob.yaml"
    )
    result.assert_outcomes(passed=3, failed=1)
    result.stdout.fnmatch_lines(
        [
            "*lab.spec.yaml::spirals?alice.yaml? PASSED*",
            "*lab.spec.yaml::never backs up?alice.yaml? PASSED*",
            "*lab.spec.yaml::spirals?bob.yaml? PASSED*",
            "*lab.spec.yaml::never backs up?bob.yaml? FAILED*",
        ]
    )


def test_an_invalid_submission_fails_alone_with_its_diagnostics(pytester):
    _class(pytester)
    result = pytester.runpytest(
        *PLUGIN, "-v", "--roombactl-behavior", "carol.yaml", "--roombactl-behavior", "alice.yaml"
    )
    result.assert_outcomes(passed=2, failed=1)
    result.stdout.fnmatch_lines(["*lab.spec.yaml::?carol.yaml? FAILED*"])
    out = result.stdout.str()
    assert "carol.yaml:" in out and "initial" in out  # its located mistakes
    assert "--roombactl-behavior" in out  # named as this option, not the CLI's
    assert "Traceback" not in out


def test_without_the_option_a_spec_checks_its_own_behavior(pytester):
    _class(pytester)
    result = pytester.runpytest(*PLUGIN, "-v")
    result.assert_outcomes(passed=2)
    result.stdout.fnmatch_lines(["*lab.spec.yaml::spirals PASSED*"])
