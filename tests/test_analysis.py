"""Static checks: every check has a firing and a non-firing case; the shipped behaviors
are warning-free; warnings are located, silenced by `ignore`, and promoted by --strict."""

from __future__ import annotations

import ast
import glob
import re
from pathlib import Path

import pytest
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.engine.analysis import CHECKS, analyze, intervals
from roombactl.engine.analysis.outcomes import FAILURE, RUNNING, SUCCESS, infer
from roombactl.engine.validate import validate_file

ROOT = Path(__file__).resolve().parent.parent
ALL_SEQUENCES = str(ROOT / "tests" / "fixtures" / "bt_all_sequences.yaml")


def findings(write, text: str, **options):
    return analyze(validate_file(write(text)), **options)


def names(write, text: str, **options) -> list[str]:
    return [d.check for d in findings(write, text, **options)]


def fsm(*states: str, constants: str = "", extra: str = "") -> str:
    """An FSM file: `states` are YAML blocks (already indented by 2) under `states:`."""
    body = "\n".join(states)
    consts = f"constants:\n{constants}\n" if constants else ""
    return f"kind: fsm\nname: x\n{consts}{extra}initial: A\nstates:\n{body}\n"


def state(name: str, *transitions: str, drive: str = "{linear: 0.5}", more: str = "") -> str:
    lines = [f"  {name}:", f"    drive: {drive}"]
    if more:
        lines.append(more)
    if transitions:
        lines.append("    transitions:")
        lines += [f"      - {t}" for t in transitions]
    return "\n".join(lines)


BASE = fsm(
    state("A", "{when: bumper, to: B}", "{when: t > 3, to: A}"),
    state("B", "{when: t > 0.5, to: A}", drive="{linear: -0.1}"),
)


def bt(tree: str, leaves: str, extra: str = "") -> str:
    return f"kind: bt\nname: x\n{extra}leaves:\n{leaves}\ntree: {tree}\n"


LEAVES = """\
  Go: {drive: {linear: 0.5}, failure: bumper, success: t > 3}
  Back: {drive: {linear: -0.1}, success: t > 0.5}
  Spin: {drive: {angular: 1}}
"""


# -- the shipped files and the acceptance fixture ------------------------------------------


@pytest.mark.parametrize("path", sorted(glob.glob(str(ROOT / "behaviors" / "*.yaml"))))
def test_shipped_behaviors_are_warning_free(path):
    assert [d.render() for d in analyze(validate_file(path))] == []


def test_all_sequence_tree_is_flagged():
    found = analyze(validate_file(ALL_SEQUENCES))
    checks = {d.check for d in found}
    assert "unhandled-failure" in checks
    flagged = {d.path for d in found if d.check == "unhandled-failure"}
    assert flagged == {"leaves.MoveForward.failure", "leaves.MoveInSpiral.failure"}
    assert all(d.severity == "warning" and d.line > 0 for d in found)
    # The report's MoveForward commands on entry: every restart re-commands forward.
    for d in found:
        assert "each restart enters MoveForward, whose on_enter drive commands " in d.message
        assert "(FORWARD_SPEED, 0) on every tick" in d.message


def test_a_clean_behavior_stays_silent(write):
    assert names(write, BASE) == []


# -- FSM --------------------------------------------------------------------------------------


def test_unreachable_state(write):
    text = fsm(
        state("A", "{when: t > 1, to: A}"),
        state("C", "{when: t > 1, to: A}"),
    )
    found = findings(write, text)
    assert [d.check for d in found] == ["unreachable-state"]
    assert found[0].path == "states.C" and found[0].line == 9
    assert names(write, BASE) == []


def test_state_reached_only_through_dead_transitions_is_unreachable(write):
    text = fsm(
        state("A", "{when: t > 1, to: A}", "{when: t > 2, to: C}"),
        state("C", "{when: t > 1, to: A}"),
    )
    found = findings(write, text)
    assert sorted(d.check for d in found) == ["shadowed-transition", "unreachable-state"]
    assert "only through transitions that can never fire" in found[-1].message


def test_trap_state(write):
    text = fsm(state("A", "{when: bumper, to: B}"), state("B"))
    found = findings(write, text)
    assert [d.check for d in found] == ["trap-state"]
    assert found[0].path == "states.B"
    final = fsm(state("A", "{when: bumper, to: B}"), state("B", more="    final: true"))
    assert names(write, final) == []


def test_a_final_true_state_with_a_transition_that_can_leave_it(write):
    """trial 59: `final: true` with transitions was silent while its transitions fired.
    Said at each transition that can fire and leave it; not at one to itself, nor at one
    that never fires (never-true says so)."""
    red = state(
        "B",
        "{when: t > 2, to: A}",
        "{when: t > 1, to: B}",
        "{when: t < 0, to: A}",
        more="    final: true",
    )
    text = fsm(state("A", "{when: bumper, to: B}"), red)
    found = findings(write, text)
    assert [(d.check, d.path, d.line, d.col) for d in found] == [
        ("final-has-exit", "states.B.transitions[0].to", 13, 27),
        ("never-true", "states.B.transitions[2].when", 15, 16),
    ]
    assert found[0].message == (
        "state B is declared `final: true` (meant to have no way out), but this transition "
        "(`t > 2` → A) can fire and leave it: drop `final: true` or the transition (to end "
        "the run there, `final: success` or `final: failure`, which take no transitions)"
    )


def test_a_final_true_compound_state_left_from_inside(write):
    """A transition of a state inside it to one outside it leaves it; one between its own
    children does not, nor does an enclosing state's (that state's way out)."""
    text = """\
kind: fsm
name: x
initial: Outer
states:
  Outer:
    initial: C
    transitions: [{when: bumper, to: Out}]
    states:
      C:
        final: true
        initial: D
        states:
          D: {transitions: [{when: t > 1, to: E}]}
          E: {transitions: [{when: t > 1, to: Out}, {when: t > 0.5, to: D}]}
  Out: {final: true}
"""
    found = [(d.check, d.path) for d in findings(write, text)]
    assert found == [("final-has-exit", "states.Outer.states.C.states.E.transitions[0].to")]


def test_state_whose_only_transition_never_fires_is_a_trap(write):
    text = fsm(state("A", "{when: bumper, to: B}"), state("B", "{when: t < 0, to: A}"))
    assert sorted(names(write, text)) == ["never-true", "trap-state"]


@pytest.mark.parametrize(
    "first, second",
    [
        ("t > 3", "t > 5"),  # the timer always crosses 3 first
        ("t >= 3", "t > 3"),
        ("t > 3", "t > 3 and bumper"),
        ("bumper", "bumper and t > 1"),
        ("bumper", "bumper"),
        ("true", "t > 1"),
        ("t >= 0", "bumper"),
        ("t > 2 and t < 2.5", "t > 3"),  # the window is wider than a step: always hit
        ("bumper or t > 1", "t > 2"),
        ("not (t <= 3)", "3 < t - 1"),
        ("x > 1 and bumper", "bumper and 1 < x and y > 2"),
        ("x <= 1", "not (x > 1) and t > 1"),
        # Narrower than a step, but the first check after entry sees t = 0 exactly.
        ("t < 0.01", "bumper"),
        ("t == 0", "t > 1"),
        ("t <= 0 or t > 5", "bumper"),
    ],
)
def test_shadowed_transition(write, first, second):
    text = fsm(
        state("A", f"{{when: '{first}', to: A}}", f"{{when: '{second}', to: B}}"),
        state("B", "{when: t > 1, to: A}"),
    )
    found = [d for d in findings(write, text) if d.check == "shadowed-transition"]
    assert len(found) == 1, [d.render() for d in findings(write, text)]
    assert found[0].path == "states.A.transitions[1].when"
    # Numbered from 1, as graph numbers them (trial 59: "transition 0 always fires first").
    assert found[0].message.startswith(f"transition 2 (`{second}` → B) never fires: transition 1 (")


@pytest.mark.parametrize(
    "first, second",
    [
        ("t > 5", "t > 3"),
        ("bumper", "t > 1"),
        ("t > 3 and bumper", "t > 5"),
        ("t > 3", "t >= 3"),  # the timer may land exactly on 3
        ("t > 2 and t < 2.001", "t > 3"),  # narrower than a step: may be skipped
        ("bumper and t > 1", "bumper"),
        ("x > 1", "x > 2"),  # not modelled: no finding
        ("t > 1", "t < 0.5"),
        ("t == 3", "t > 3"),
        ("t > 0 and t < 0.01", "bumper"),  # misses t = 0, then skipped by the first step
    ],
)
def test_not_shadowed(write, first, second):
    text = fsm(
        state("A", f"{{when: '{first}', to: A}}", f"{{when: '{second}', to: A}}"),
    )
    assert "shadowed-transition" not in names(write, text)


def test_a_condition_true_at_t_zero_fires_at_the_first_check(write):
    """Static and dynamic agree: B is entered by a transition; its first check sees t = 0,
    so `t < 0.01` always fires there and `bumper` never does, even against a wall."""
    text = fsm(
        state("A", "{when: bumper, to: B}", drive="{linear: 1}"),
        state("B", "{when: t < 0.01, to: A}", "{when: bumper, to: C}", drive="{linear: 1}"),
        state("C", "{when: t > 1, to: A}"),
    )
    path = write(text)
    found = analyze(validate_file(path))
    assert {d.check for d in found} == {"shadowed-transition", "unreachable-state"}
    shadow = next(d for d in found if d.check == "shadowed-transition")
    assert "holds at t = 0, so it fires at the first check" in shadow.message
    from roombactl.sim.api import trace_records

    rows = trace_records(path, duration=10)
    assert sum(1 for r in rows if r[8] == "B") > 50  # B is entered, on every bump
    assert all(r[7] for r in rows if r[8] == "B")  # ...with the bumper pressed
    assert "C" not in {r[8] for r in rows}


def test_shadowing_uses_constants_after_folding(write):
    text = fsm(
        state("A", "{when: t > SHORT, to: A}", "{when: t > 2 * SHORT, to: A}"),
        constants="  SHORT: 1.5",
    )
    assert names(write, text) == ["shadowed-transition"]
    text = fsm(
        state("A", "{when: t > 2 * SHORT, to: A}", "{when: t > SHORT, to: A}"),
        constants="  SHORT: 1.5",
    )
    assert names(write, text) == []


@pytest.mark.parametrize(
    "condition",
    ["t < 0", "t < NEG", "t + 1 < 0.5", "bumper and not bumper", "t > 5 and t < 3", "false"],
)
def test_never_true(write, condition):
    text = fsm(
        state("A", "{when: bumper, to: A}", f"{{when: '{condition}', to: A}}"),
        constants="  NEG: -2",
    )
    found = findings(write, text, ignore=["unused-constant"])
    assert [d.check for d in found] == ["never-true"], [d.render() for d in found]
    assert found[0].path == "states.A.transitions[1].when"


@pytest.mark.parametrize("condition", ["t <= 0", "t < 1", "bumper or not bumper", "x < 0"])
def test_not_never_true(write, condition):
    text = fsm(state("A", "{when: bumper, to: A}", f"{{when: '{condition}', to: A}}"))
    assert "never-true" not in names(write, text)


def tree_state(tree: str, *conditions: str) -> str:
    """A machine whose state A runs ``tree`` and leaves for B on each condition."""
    moves = "".join(f"      - {{when: '{c}', to: B}}\n" for c in conditions)
    return (
        "kind: fsm\nname: x\ninitial: A\nstates:\n"
        f"  A:\n    tree: {tree}\n    transitions:\n{moves}  B: {{final: success}}\n"
    )


def test_tree_status_the_tree_never_returns_is_never_true(write):
    """The lab's machine as a state's tree has no final state: it only runs, so
    `tree_status == success` never holds and B is never entered."""
    lab = Path(write((ROOT / "behaviors" / "fsm.yaml").read_text(), name="lab.yaml")).name
    found = findings(write, tree_state(f"{{fsm: {lab}, name: inner}}", "tree_status == success"))
    assert [(d.path, d.check) for d in found] == [
        ("states.A", "trap-state"),
        ("states.A.transitions[0].when", "never-true"),
        ("states.B", "unreachable-state"),
    ]
    assert found[1].message == (
        "`tree_status == success` can never be true (the state's tree can only return "
        "RUNNING), so the transition to B never fires"
    )


def test_tree_status_is_judged_by_what_the_tree_can_return(write):
    only_succeeds = "{type: action, name: Go, drive: {linear: 0.5}, success: t > 1}"
    found = findings(
        write,
        tree_state(only_succeeds, "tree_status == success", "failure == tree_status or bumper"),
    )
    assert [(d.path, d.check) for d in found] == []  # `or bumper` can still hold
    found = findings(
        write,
        tree_state(only_succeeds, "tree_status == success", "tree_status == failure and bumper"),
    )
    assert [(d.path, d.check) for d in found] == [("states.A.transitions[1].when", "never-true")]
    assert "(the state's tree can only return SUCCESS, RUNNING)" in found[0].message
    can_fail = "{type: action, name: Go, drive: {linear: 0.5}, failure: bumper, success: t > 1}"
    conditions = ("tree_status == failure", "tree_status == 0", "tree_status != success")
    assert names(write, tree_state(can_fail, *conditions)) == []
    # A condition that is never true as written says no more than before.
    found = findings(write, tree_state(only_succeeds, "tree_status == success", "t < 0"))
    assert [d.message for d in found] == [
        "`t < 0` can never be true, so the transition to B never fires"
    ]


def test_outcome_zero_holds_while_a_compound_state_is_not_done(write):
    text = fsm(
        "  A:\n    initial: S\n    transitions: [{when: outcome == 0 and t > 3, to: B}]\n"
        "    states:\n      S: {drive: {linear: 0.5}, transitions: [{when: t > 1, to: F}]}\n"
        "      F: {final: success}",
        "  B: {final: success}",
    )
    assert names(write, text) == []


def test_unused_constant(write):
    text = fsm(state("A", "{when: t > USED, to: A}"), constants="  USED: 1\n  SPARE: 2")
    found = findings(write, text)
    assert [d.check for d in found] == ["unused-constant"]
    assert found[0].path == "constants.SPARE" and "SPARE" in found[0].message


def test_constants_used_outside_expressions_count(write):
    text = fsm(
        state("A", "{when: t > LATER, to: A}"),
        constants="  BASE: 1\n  LATER: BASE * 2\n  VMAX: 0.8\n  RUN: 30",
        extra="robot: {max_linear_speed: VMAX}\nsim: {duration: RUN}\n",
    )
    assert names(write, text) == []


def test_constant_used_only_by_a_timeout_is_used(write):
    text = bt(
        "{type: timeout, seconds: LIMIT, child: Go}",
        "  Go: {drive: {linear: 0.5}, failure: bumper, success: t > 3}\n",
        extra="constants:\n  LIMIT: 4\n",
    )
    assert "unused-constant" not in names(write, text)


def test_unused_variable(write):
    text = fsm(
        state(
            "A",
            "{when: t > 1, to: A}",
            more="    on_enter: {spare: 'uniform(0, 1)'}",
        ),
        extra="variables: {global_spare: 0}\n",
    )
    found = findings(write, text)
    assert [d.check for d in found] == ["unused-variable", "unused-variable"]
    assert {d.path for d in found} == {"variables.global_spare", "states.A.on_enter.spare"}


def test_read_variables_are_used(write):
    text = fsm(
        state("A", "{when: t > wait, to: A}", more="    on_enter: {wait: 'uniform(0, 1)'}"),
        extra="variables: {count: 0}\n",
    )
    text = text.replace("{linear: 0.5}", "{linear: 0.5 + 0 * count}", 1)
    assert names(write, text) == []


# -- BT ---------------------------------------------------------------------------------------


def test_unreachable_child_in_sequence(write):
    text = bt(
        "{type: selector, name: root, children: [{type: sequence, name: s, "
        "children: [Spin, Back]}, Go]}",
        LEAVES,
    )
    found = findings(write, text)
    assert "unreachable-child" in [d.check for d in found]
    first = next(d for d in found if d.check == "unreachable-child")
    assert "Back is never ticked" in first.message and "Spin" in first.message
    assert first.path == "tree.children[0].children[1]"


def test_unreachable_child_in_selector(write):
    text = bt("{type: selector, name: root, children: [Back, Go]}", LEAVES)
    found = findings(write, text)
    assert sorted(d.check for d in found) == ["unreachable-child", "unused-leaf"]
    first = next(d for d in found if d.check == "unreachable-child")
    assert "Go is never ticked" in first.message and "can never fail" in first.message


def test_reachable_children_are_silent(write):
    text = bt("{type: selector, name: root, children: [Go, Back]}", LEAVES)
    assert names(write, text) == ["unused-leaf"]  # Spin


def test_never_finishes(write):
    text = bt("{type: sequence, name: root, children: [Back, Spin]}", LEAVES)
    found = findings(write, text)
    assert "never-finishes" in [d.check for d in found]
    message = next(d.message for d in found if d.check == "never-finishes")
    assert "can only return RUNNING" in message
    assert "never-finishes" not in names(
        write, text.replace("kind: bt", "kind: bt\nignore: {never-finishes: it runs forever}")
    )


def test_tree_that_can_finish_is_silent(write):
    text = bt("{type: sequence, name: root, children: [Back, Go]}", LEAVES)
    assert "never-finishes" not in names(write, text)


def test_repeat_never_done(write):
    for kind in ("repeat", "retry"):
        text = bt(f"{{type: {kind}, n: 3, child: Spin}}", "  Spin: {drive: {angular: 1}}\n")
        found = findings(write, text)
        assert "repeat-never-done" in [d.check for d in found], kind
        good = bt(f"{{type: {kind}, n: 3, child: Back}}", "  Back: {success: t > 1}\n")
        assert names(write, good) == []


def test_unused_leaf(write):
    text = bt("{type: selector, name: root, children: [Go, Back]}", LEAVES)
    found = findings(write, text)
    assert [(d.check, d.path) for d in found] == [("unused-leaf", "leaves.Spin")]
    used = bt(
        "{type: selector, name: root, children: [Go, {type: sequence, children: [Back, Spin]}]}",
        LEAVES,
    )
    assert names(write, used) == []


def test_never_true_leaf_conditions(write):
    leaves = "  Go: {drive: {linear: 0.5}, failure: t < -1, success: t > 1}\n"
    found = findings(write, bt("Go", leaves))
    assert [d.check for d in found] == ["never-true"]
    assert found[0].path == "leaves.Go.failure" and "never fails" in found[0].message


def test_success_pre_empted_by_failure_cannot_succeed(write):
    leaves = "  Go: {failure: t > 1, success: t > 2}\n  Back: {success: t > 1}\n"
    found = findings(write, bt("{type: sequence, name: root, children: [Go, Back]}", leaves))
    assert [d.check for d in found] == ["shadowed-transition", "unreachable-child"]
    assert found[0].path == "leaves.Go.success" and "never succeeds" in found[0].message
    assert "failure condition `t > 1` always holds first" in found[1].message
    fine = "  Go: {failure: t > 2, success: t > 1}\n  Back: {success: t > 1}\n"
    assert names(write, bt("{type: sequence, name: root, children: [Go, Back]}", fine)) == []


def test_unhandled_failure(write):
    root_sequence = bt("{type: sequence, name: root, children: [Go, Back]}", LEAVES)
    assert "unhandled-failure" in names(write, root_sequence)
    (found,) = [d for d in findings(write, root_sequence) if d.check == "unhandled-failure"]
    assert "no leaf drives, so the robot keeps its last command" in found.message
    handled = bt("{type: selector, name: root, children: [Go, Back]}", LEAVES)
    assert "unhandled-failure" not in names(write, handled)
    inverted = bt(
        "{type: sequence, name: root, children: [{type: force_success, child: Go}, Back]}", LEAVES
    )
    assert "unhandled-failure" not in names(write, inverted)
    timed = LEAVES.replace("failure: bumper", "failure: t > 10")
    assert "unhandled-failure" not in names(write, bt("{type: sequence, children: [Go]}", timed))


# -- outcome inference ----------------------------------------------------------------------


def outcomes_of(write, tree: str, leaves: str = LEAVES) -> dict[str, frozenset]:
    behavior = validate_file(write(bt(tree, leaves)))
    from roombactl.engine.analysis.base import Findings

    result = infer(behavior.tree, behavior.dt, Findings(behavior).dnf)
    return {n.name: result.outcomes[n.index] for n in behavior.nodes()}


def test_outcome_inference_rules(write):
    S, F, R = SUCCESS, FAILURE, RUNNING
    got = outcomes_of(
        write,
        """
  type: selector
  name: root
  children:
    - {type: inverter, name: inv, child: Back}
    - {type: force_failure, name: ff, child: Go}
    - {type: force_success, name: fs, child: Go}
    - {type: timeout, name: to, seconds: 2, child: Spin}
    - {type: repeat, name: rep, n: -1, child: Back}
    - {type: retry, name: ret, n: 2, child: Go}
    - {type: reactive_sequence, name: rs, children: [Back, Spin]}
    - {type: condition, name: always, when: true}
""",
    )
    assert got["Go"] == {S, F, R} and got["Back"] == {S, R} and got["Spin"] == {R}
    assert got["inv"] == {F, R}
    assert got["ff"] == {F, R}
    assert got["fs"] == {S, R}
    assert got["to"] == {F, R}
    assert got["rep"] == {R}
    assert got["ret"] == {S, F, R}
    assert got["rs"] == {R}
    assert got["always"] == {S}


def test_leaf_that_finishes_at_entry_never_runs(write):
    got = outcomes_of(write, "Now", "  Now: {success: t < 5}\n")
    assert got["Now"] == {SUCCESS}


# -- the interval analysis itself ---------------------------------------------------------


def cond(text: str) -> intervals.Dnf:
    return intervals.dnf(ast.parse(text, mode="eval").body)


def test_interval_analysis_basics():
    assert intervals.never_true(cond("t < 0"))
    assert not intervals.never_true(cond("t <= 0"))
    assert intervals.always_true(cond("t >= 0 or bumper"))
    assert not intervals.always_true(cond("t > 0"))
    assert intervals.true_at_entry(cond("t < 2"))
    assert cond("x > y") == cond("y < x")  # one canonical literal
    assert intervals.never_true(cond("x <= 1 and x > 1"))
    assert intervals.never_true(cond("0 < t < -1"))
    assert not intervals.never_true(cond("not (0 < t < 5)"))
    assert intervals.pre_empted(cond("t > 5"), [cond("t > 3")], 1 / 60) == 0
    assert intervals.pre_empted(cond("t > 3"), [cond("t > 5")], 1 / 60) is None
    huge = " or ".join(f"(b{i} and c{i})" for i in range(9))
    assert intervals.dnf(ast.parse(f"({huge}) and ({huge})", mode="eval").body) is None


# -- ignore, strict, CLI --------------------------------------------------------------------


def test_ignore_in_the_file_and_from_the_caller(write):
    text = fsm(state("A", "{when: t > 1, to: A}"), constants="  SPARE: 2")
    assert names(write, text) == ["unused-constant"]
    assert names(write, text, ignore=["unused-constant"]) == []
    silenced = text.replace("kind: fsm", "kind: fsm\nignore: {unused-constant: kept for --set}")
    assert names(write, silenced) == []


def test_unknown_or_unexplained_ignore_is_a_located_error(write):
    text = fsm(state("A", "{when: t > 1, to: A}")).replace(
        "kind: fsm", "kind: fsm\nignore: {trap-sate: why, never-true: ''}"
    )
    found = findings(write, text)
    assert [d.severity for d in found] == ["error", "error"]
    assert "did you mean 'trap-state'" in found[0].message and found[0].line == 2
    assert "say why never-true is silenced" in found[1].message


def test_a_bad_ignore_silences_nothing_and_the_checks_wait_for_a_valid_file(write):
    # Both checks would warn (SPARE unused, A never left); the file's ignore names one of
    # them without a reason and misspells another: two errors, no warning (checks.md: the
    # checks run on a file otherwise valid), and nothing reported as silenced.
    text = fsm(
        state("A"),
        constants="  SPARE: 2",
        extra="ignore: {unused-constant: '', trap-sate: why}\n",
    )
    path = write(text)
    result = CliRunner().invoke(main, ["validate", path])
    assert result.exit_code == 1
    assert result.output.splitlines() == [
        f"{path}:5:10: ignore.unused-constant: say why unused-constant is silenced: "
        "{unused-constant: <reason>}",
        f"{path}:5:31: ignore.trap-sate: unknown check 'trap-sate' (did you mean "
        f"'trap-state'?); checks: {', '.join(CHECKS)}",
    ]


def test_every_check_is_documented():
    doc = (ROOT / "docs" / "checks.md").read_text(encoding="utf-8")
    for name in CHECKS:
        assert f"`{name}`" in doc, name


def test_cli_validate_warnings_strict_and_ignore(write):
    path = write(fsm(state("A", "{when: t > 1, to: A}"), constants="  SPARE: 2"))
    runner = CliRunner()
    plain = runner.invoke(main, ["validate", path])
    assert plain.exit_code == 0
    assert f"{path}:4:3: warning: constants.SPARE: constant SPARE is never used" in plain.output
    assert "[unused-constant]" in plain.output and "ok (1 warning)" in plain.output
    strict = runner.invoke(main, ["validate", "--strict", path])
    assert strict.exit_code == 1 and "warning:" not in strict.output
    quiet = runner.invoke(main, ["validate", "--strict", "--ignore", "unused-constant", path])
    assert quiet.exit_code == 0 and "[unused-constant]" not in quiet.output
    bad = runner.invoke(main, ["validate", "--ignore", "unused-constnt", path])
    assert bad.exit_code == 2 and "did you mean 'unused-constant'" in bad.output
    as_json = runner.invoke(main, ["validate", "--json", path])
    assert '"check": "unused-constant"' in as_json.output and as_json.exit_code == 0


def test_cli_strict_fails_the_all_sequence_tree():
    result = CliRunner().invoke(main, ["validate", "--strict", ALL_SEQUENCES])
    assert result.exit_code == 1 and "[unhandled-failure]" in result.output


def doc_examples() -> list[tuple[str, str]]:
    doc = (ROOT / "docs" / "checks.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```yaml\n(.*?)```", doc, flags=re.S)
    return [(b.split("\n", 1)[0].removeprefix("# fires: ").strip(), b) for b in blocks]


def test_every_check_has_a_doc_example():
    assert sorted(check for check, _ in doc_examples()) == sorted(CHECKS)


@pytest.mark.parametrize("check, text", doc_examples(), ids=[c for c, _ in doc_examples()])
def test_doc_example_fires_its_check(write, check, text):
    assert check in names(write, text)
