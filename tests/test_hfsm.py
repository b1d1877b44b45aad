"""Hierarchical states (docs/format.md, "Hierarchical states"): each rule by hand, with the
reference interpreter where a whole run is compared (tests/test_hfsm_reference.py)."""

from __future__ import annotations

import importlib.util
import json
import re
from pathlib import Path

import pytest
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.engine.analysis import analyze
from roombactl.engine.errors import BehaviorFileError
from roombactl.engine.graph import render
from roombactl.engine.runtime import Controller
from roombactl.engine.validate import validate_file, validate_text
from roombactl.sim.api import prepare, run, trace

ROOT = Path(__file__).resolve().parent.parent
DOCK = str(ROOT / "tests" / "fixtures" / "clean-then-dock.yaml")


class Robot:
    def __init__(self) -> None:
        self.bumper = False
        self.x = self.y = self.theta = 0.0
        self.command = (0.0, 0.0)

    def set_velocity(self, linear: float, angular: float) -> None:
        self.command = (linear, angular)


def ticks(text: str, n: int, bumper=lambda k: False) -> list[tuple[str, float, float]]:
    """(active, linear, angular) after each of ``n`` ticks."""
    controller = Controller(validate_text(text, "m.yaml"))
    robot, out = Robot(), []
    for k in range(n):
        robot.bumper = bumper(k)
        out.append((controller.tick(robot), *robot.command))
    return out


HEAD = "kind: fsm\nname: m\nsim: {dt: 0.25}\n"


def test_a_compound_state_transition_goes_before_its_childs():
    text = (
        HEAD
        + """variables: {trail: 0}
initial: P
states:
  P:
    transitions: [{when: t > 0.6, to: Out}]
    initial: A
    states:
      A:
        transitions: [{when: t > 0.6, to: B}]   # holds on the same tick as P's
      B: {}
  Out: {final: true}
"""
    )
    # P and A were entered together: both see t = 0.75 on tick 3; P's fires.
    assert [a for a, *_ in ticks(text, 5)] == ["P/A", "P/A", "P/A", "Out", "Out"]


def test_on_exit_runs_innermost_first_then_do_then_on_enter_outermost_first():
    text = (
        HEAD
        + """variables: {trail: 0}
initial: P
states:
  P:
    on_exit: {trail: trail * 10 + 1}
    transitions: [{when: t > 0.3, to: Q, do: {trail: trail * 10 + 5}}]
    initial: Mid
    states:
      Mid:
        on_exit: {trail: trail * 10 + 2}
        initial: Leaf
        states:
          Leaf:
            on_exit: {trail: trail * 10 + 3}
  Q:
    on_enter: {trail: trail * 10 + 7}
    initial: R
    states:
      R:
        on_enter: {trail: trail * 10 + 8}
        drive: {linear: 0, angular: trail}
"""
    )
    assert ticks(text, 3)[-1] == ("Q/R", 0.0, 321578.0)


def test_each_level_has_its_own_timer():
    # The children switch every tick after two; P's timer runs on across them, and each
    # child's starts at 0 when it is entered (not advanced on its entry tick).
    text = (
        HEAD
        + """initial: P
states:
  P:
    drive: {linear: 100 + t, angular: 0}
    transitions: [{when: t > 2, to: Done}]
    initial: A
    states:
      A:
        drive: {linear: t, angular: 1}
        transitions: [{when: t > 0.4, to: B}]
      B:
        transitions: [{when: t > 0.4, to: A}]
  Done: {final: true}
"""
    )
    got = ticks(text, 11)
    # A drives with its own t; B has no drive, so P's runs, with P's t.
    assert got[:4] == [("P/A", 0.25, 1), ("P/A", 0.5, 1), ("P/B", 100.75, 0), ("P/B", 101.0, 0)]
    assert got[5][0] == "P/A" and got[5][1] == 0.0  # A again: its timer restarted
    assert [a for a, *_ in got].index("Done") == 9  # P: checks see 0, .25, ... 2.25 > 2


HISTORY = (
    HEAD
    + """initial: Work
states:
  Work:
    history: HISTORY
    transitions: [{when: bumper, to: Pause}]
    initial: One
    states:
      One:
        transitions: [{when: t > 0.2, to: Two}]
      Two:
        transitions: [{when: t > 5, to: One}]
  Pause:
    transitions: [{when: t > 0.2, to: Work}]
"""
)


@pytest.mark.parametrize(("history", "back_in"), [("true", "Work/Two"), ("false", "Work/One")])
def test_history_re_enters_the_child_that_was_active(history, back_in):
    got = [a for a, *_ in ticks(HISTORY.replace("HISTORY", history), 8, lambda k: k == 3)]
    assert got[:6] == ["Work/One", "Work/Two", "Work/Two", "Pause", "Pause", back_in]


OUTCOME = (
    HEAD
    + """initial: Try
states:
  Try:
    transitions:
      - {when: done and outcome == success, to: Won}
      - {when: outcome == failure, to: Lost}
    initial: Go
    states:
      Go:
        transitions: [{when: bumper, to: Fail}, {when: t > 0.6, to: Ok}]
      Ok: {final: success}
      Fail: {final: failure}
  Won: {final: true}
  Lost: {final: true}
"""
)


def test_a_final_child_ends_its_compound_state_with_its_outcome():
    won = [a for a, *_ in ticks(OUTCOME, 6)]
    assert won == ["Try/Go", "Try/Go", "Try/Go", "Try/Ok", "Won", "Won"]
    lost = [a for a, *_ in ticks(OUTCOME, 4, lambda k: k == 1)]
    assert lost == ["Try/Go", "Try/Fail", "Lost", "Lost"]


def test_a_top_level_final_state_ends_the_run_in_both_engines():
    prepared = prepare(DOCK)
    a = run(prepared, duration=300, coverage=True, diagnostics=True)
    assert (a.finished, a.outcome) == ("Dock", "success")
    assert a.steps < 300 * 60 and not a.interrupted
    if importlib.util.find_spec("numba") is not None:  # the fast engine (the [fast] extra)
        b = run(prepared, duration=300, coverage=True, diagnostics=True, engine="fast")
        assert (b.finished, b.outcome, b.steps) == (a.finished, a.outcome, a.steps)
        for name in ("entries", "occupancy", "final_pose", "distance", "extras", "bumps"):
            assert getattr(a, name) == getattr(b, name), name
    rows = trace(DOCK, duration=300)
    assert len(rows) == a.steps and rows[-1].active == "Dock" and rows[-2].active != "Dock"
    assert a.finished_time == pytest.approx(rows[-1].t)
    # --duration is a limit: shorter, the run stops before docking.
    short = run(prepared, duration=10)
    assert short.finished is None and short.steps == 600


def test_the_summary_says_where_and_when_the_run_finished():
    runner = CliRunner()
    text = runner.invoke(main, ["run", DOCK, "--duration", "300"])
    assert text.exit_code == 0
    found = re.search(r"finished  in Dock at t = (\d+\.\d\d) s \(success\)", text.output)
    assert found is not None
    as_json = runner.invoke(main, ["run", DOCK, "--duration", "300", "--json"])
    summary = json.loads(as_json.stdout)
    assert summary["finished"]["state"] == "Dock" and summary["finished"]["outcome"] == "success"
    assert f"{summary['finished']['time']:.2f}" == found.group(1)
    assert summary["steps"] == round(summary["finished"]["time"] * 60) + 1
    names = [s["name"] for s in summary["states"]]
    assert "Clean/MoveInSpiral" in names and "GoHome/Approach" in names
    unfinished = json.loads(runner.invoke(main, ["run", DOCK, "--duration", "5", "--json"]).stdout)
    assert "finished" not in unfinished


def test_a_flat_machine_compiles_as_before():
    """No hierarchy, no new code: the lab's tick is the flat if/elif chain it was."""
    out = CliRunner().invoke(main, ["compile", str(ROOT / "behaviors" / "fsm.yaml")])
    assert not re.search(r"\b(T1|fin|d_0|o_0|h_0)\b", out.output)


def test_compile_output_keeps_its_yaml_comments():
    out = CliRunner().invoke(main, ["compile", DOCK]).output
    assert "# yaml 22:16 states.Clean.transitions[0].when" in out
    assert "states.GoHome.states.Face.drive.angular" in out


# -- errors -----------------------------------------------------------------------------
def errors(write, text: str) -> list[str]:
    path = write(text)
    with pytest.raises(BehaviorFileError) as info:
        validate_file(path)
    return [d.render().removeprefix(path + ":") for d in info.value.diagnostics]


def test_located_errors(write):
    got = errors(
        write,
        """kind: fsm
name: bad
initial: Clean
states:
  Clean:
    initial: Spirl
    transitions:
      - {when: t > 10, to: Dok}
    states:
      Spiral:
        transitions: [{when: done, to: Back}]
      Back:
        final: success
        transitions: [{when: t > 1, to: Spiral}]
  Home:
    initial: Spiral
    states:
      Spiral: {}
      Sit: {final: failure, drive: {linear: 0}}
  Dock: {initial: Home}
""",
    )
    text = "\n".join(got)
    assert "6:14: states.Clean.initial: unknown state 'Spirl' (did you mean 'Spiral'?)" in text
    assert "states.Clean.transitions[0].to: unknown state 'Dok' (did you mean 'Dock'?)" in text
    assert "states.Clean.states.Spiral.transitions[0].when:" in text and "'done'" in text
    assert (
        "states.Clean.states.Back.transitions: a final state (success) has no transitions" in text
    )
    assert (
        "states.Home.states.Spiral: state name 'Spiral' is used twice in the machine (also at 10:7)"
        in text
    )
    assert "states.Home.states.Sit.drive: a final state (failure) has no drive" in text
    assert "states.Dock.initial: only a compound state (one with states:) has initial" in text


def test_more_located_errors(write):
    text = "\n".join(
        errors(
            write,
            """kind: fsm
name: bad
constants: {done: 1}
initial: Stop
states:
  Stop: {final: success}
  Box:
    states:
      In: {}
  Other:
    initial: Stop
    states:
      Mine: {}
""",
        )
    )
    assert "3:13: constants.done: 'done' is taken in a machine with compound states" in text
    assert "4:10: initial: the initial state is a final state" in text
    assert "7:3: states.Box: compound state 'Box' needs an initial: one of its states" in text
    assert (
        "11:14: states.Other.initial: initial must be one of Other's states (Mine), got 'Stop'"
        in text
    )


def test_done_and_outcome_outside_a_compound_state_say_where_they_exist(write):
    """Not "unknown name": `done` and `outcome` exist in compound states' transitions only,
    and the error says so, in a flat machine and in a compound state's child alike."""
    got = errors(
        write,
        """kind: fsm
name: flat
initial: A
states:
  A:
    transitions: [{when: done, to: B}]
  B:
    transitions: [{when: outcome == success, to: A}]
  C:
    initial: In
    states:
      In: {transitions: [{when: done, to: Out}]}
      Out: {final: success}
    transitions: [{when: done and outcome == success, to: A}]
""",
    )
    where = "exists only in the transitions of a compound state (one with `states:`)"
    assert got[0].startswith("6:26: states.A.transitions[0].when: 'done' " + where)
    assert got[1].startswith("8:26: states.B.transitions[0].when: 'outcome' " + where)
    assert "outcome == success or outcome == failure" in got[1]
    assert got[2].startswith("12:33: states.C.states.In.transitions[0].when: 'done' " + where)
    assert len(got) == 3  # C's own transition reads both: no error
    assert not any("unknown name" in line for line in got)


def test_a_childs_on_enter_drive_under_a_driving_parent_is_an_error(write):
    text = "\n".join(
        errors(
            write,
            """kind: fsm
name: bad
initial: P
states:
  P:
    drive: {linear: 1}
    initial: A
    states:
      A:
        on_enter: {drive: {linear: 2}}
""",
        )
    )
    assert (
        "states.P.states.A.on_enter.drive: never takes effect: the drive of its enclosing state P"
        in text
    )


# -- analysis and pictures ----------------------------------------------------------------
def test_analysis_sees_inside_compound_states(write):
    behavior = validate_file(
        write(
            """kind: fsm
name: an
initial: Clean
states:
  Clean:
    initial: A
    transitions: [{when: done, to: Dock}]
    states:
      A:
        transitions: [{when: bumper, to: B}]
      B:
        transitions: [{when: t > 1, to: A}]
      Lost: {}
  Loop:
    initial: X
    transitions: [{when: outcome == success, to: Dock}]
    states:
      X: {transitions: [{when: t > 1, to: Y}]}
      Y: {transitions: [{when: t > 1, to: X}]}
      Ok: {final: success}
  Dock: {final: success}
"""
        )
    )
    found = {(d.path, d.check) for d in analyze(behavior)}
    assert ("states.Clean.transitions[0].when", "never-true") in found  # no final child
    assert ("states.Clean", "trap-state") in found  # nothing leads out of it
    assert ("states.Clean.states.Lost", "unreachable-state") in found
    assert ("states.Clean.states.Lost", "trap-state") in found
    assert ("states.Loop", "unreachable-state") in found
    assert ("states.Loop.transitions[0].when", "never-true") not in found  # Ok can succeed
    assert ("states.Loop.states.Ok", "unreachable-state") in found
    assert ("states.Clean.states.A", "trap-state") not in found
    assert ("states.Dock", "unreachable-state") in found  # only through `done`
    assert analyze(validate_file(DOCK)) == []


def test_graph_draws_compound_states():
    behavior = validate_file(DOCK)
    mermaid = render(behavior, "mermaid")
    assert (
        '    state s0 {\n        state "MoveForward<br/>drive: (FORWARD_SPEED, 0)" as s1\n'
        in mermaid
    )
    assert "        [*] --> s1\n" in mermaid and "    s5 --> s9: 1. " in mermaid
    assert mermaid.count("{") == mermaid.count("}") == 2
    dot = render(behavior, "dot")
    assert "subgraph cluster_s0 {" in dot and 'label="Clean";' in dot
    assert "ltail=cluster_s0, lhead=cluster_s5" in dot or "ltail=cluster_s0" in dot
    text = render(behavior, "text").splitlines()
    assert text[1] == "▶ Clean  (initial)" and "    ▶ MoveForward  (initial)" in text
    assert "  Dock  (final: success)" in text


# -- docs/format.md, "Hierarchical states": its examples run as shown --------------------
SECTION = (ROOT / "docs" / "format.md").read_text(encoding="utf-8")
SECTION = SECTION[SECTION.index("## Hierarchical states") : SECTION.index("## `kind: bt`")]
DOC_FILES = re.findall(r"<!-- file: (\S+) -->\n```yaml\n(.*?)```", SECTION, re.S)
DOC_COMMANDS = re.findall(r"```console\n\$ (.*?)\n(.*?)```", SECTION, re.S)


@pytest.fixture
def doc_folder(tmp_path, monkeypatch):
    for name, text in DOC_FILES:
        (tmp_path / name).write_text(text, encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_the_section_has_examples():
    assert len(DOC_FILES) >= 1 and len(DOC_COMMANDS) >= 2


@pytest.mark.parametrize(("command", "expected"), DOC_COMMANDS, ids=[c for c, _ in DOC_COMMANDS])
def test_doc_example(doc_folder, command, expected):
    import shlex

    argv = shlex.split(command)
    assert argv[0] == "roombactl"
    result = CliRunner().invoke(main, argv[1:])
    got = "\n".join(line.rstrip() for line in result.stdout.rstrip("\n").splitlines())
    assert (result.exit_code, got) == (0, expected.rstrip("\n"))


def test_doc_summary_lines(doc_folder):
    name = DOC_FILES[0][0]
    line = re.search(r"```text\n(.*?)\n```", SECTION, re.S).group(1).strip()
    assert line in CliRunner().invoke(main, ["run", name]).stdout
    claimed = re.search(r'`"finished": (\{.*?\})`', SECTION).group(1)
    summary = json.loads(CliRunner().invoke(main, ["run", name, "--json"]).stdout)
    assert summary["finished"] == json.loads(claimed)
