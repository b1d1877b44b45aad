"""Other libraries' spellings and beginners' slips get an answer, not a bare error
(trials 83 and 84): py_trees'/BehaviorTree.CPP's/sismic's keys, types and values, a
decimal comma in a flow mapping, a dedented state key, a missing kind, an unknown state."""

from __future__ import annotations

import pytest
from roombactl.engine.errors import BehaviorFileError
from roombactl.engine.validate import validate_file


def errors(path: str) -> list[str]:
    with pytest.raises(BehaviorFileError) as info:
        validate_file(path)
    return [d.render() for d in info.value.diagnostics]


def messages(path: str) -> list[str]:
    """Each diagnostic without its FILE:LINE:COL (the path and message)."""
    return [e.split(": ", 1)[1] for e in errors(path)]


def bt(tree: str) -> str:
    return f"kind: bt\nname: t\ntree:\n{tree}"


def fsm(states: str) -> str:
    return f"kind: fsm\nname: t\ninitial: A\nstates:\n{states}"


C = "children: [{type: condition, name: c, when: bumper}]"


@pytest.mark.parametrize(
    ("node", "said"),
    [
        (
            f"{{type: sequence, memory: false, {C}}}",
            "tree.memory: unknown key 'memory' (py_trees' memory=False is roombactl's type:"
            " reactive_sequence, which starts from its first child every tick)",
        ),
        (
            f"{{type: selector, memory: false, {C}}}",
            "tree.memory: unknown key 'memory' (py_trees' memory=False is roombactl's type:"
            " reactive_selector, which starts from its first child every tick)",
        ),
        (
            f"{{type: reactive_sequence, memory: true, {C}}}",
            "tree.memory: unknown key 'memory' (py_trees' memory=True is roombactl's type:"
            " sequence, which resumes its RUNNING child)",
        ),
        (
            f"{{type: parallel, success_count: 1, {C}}}",
            "tree.success_count: unknown key 'success_count' (BehaviorTree.CPP's"
            " success_count is roombactl's policy: {successes: N})",
        ),
        (
            f"{{type: parallel, failure_count: 1, {C}}}",
            "tree.failure_count: unknown key 'failure_count' (did you mean 'failures'?"
            " roombactl's name for BehaviorTree.CPP's failure_count)",
        ),
        (
            f"{{type: parallel, policy: SuccessOnAll, {C}}}",
            "tree.policy: expected all, one or a mapping, got 'SuccessOnAll' (did you mean"
            " 'all'? roombactl's name for py_trees' SuccessOnAll)",
        ),
        (
            f"{{type: parallel, policy: SuccessOnOne, {C}}}",
            "tree.policy: expected all, one or a mapping, got 'SuccessOnOne' (did you mean"
            " 'one'? roombactl's name for py_trees' SuccessOnOne)",
        ),
    ],
)
def test_tree_keys_and_values_of_other_libraries(write, node, said):
    assert messages(write(bt(f"  {node}\n"))) == [said]


def test_parallel_memory_is_not_taken_for_a_sequence(write):
    # py_trees' Parallel has no memory flag: no reactive_parallel is suggested
    found = messages(write(bt(f"  {{type: parallel, memory: false, {C}}}\n")))
    assert found == [
        "tree.memory: unknown key 'memory' (this node takes: name, children, type, policy,"
        " failures)"
    ]


@pytest.mark.parametrize(
    ("written", "hint"),
    [
        (
            "RetryUntilSuccessful",
            "(did you mean 'retry'? roombactl's name for BehaviorTree.CPP's RetryUntilSuccessful)",
        ),
        ("OneShot", "(did you mean 'run_once'? roombactl's name for py_trees' OneShot)"),
        (
            "KeepRunningUntilFailure",
            "(did you mean 'repeat'? roombactl's name for BehaviorTree.CPP's"
            " KeepRunningUntilFailure, with n: -1)",
        ),
        ("SubTree", "(a subtree is no type: it is used as {subtree: NAME})"),
    ],
)
def test_node_types_of_other_libraries(write, written, hint):
    (found,) = messages(
        write(
            bt(
                f"  {{type: {written}, name: x, child: {{type: condition, name: c, when: bumper}}}}\n"
            )
        )
    )
    assert found.startswith(f"tree.type: unknown node type {written!r} {hint}; types: sequence")


@pytest.mark.parametrize(
    ("state", "said"),
    [
        (
            "    transitions:\n      - {event: bump, to: A}\n",
            "states.A.transitions[0].event: unknown key 'event' (roombactl has no events: a"
            " transition fires when its when: condition holds)",
        ),
        (
            "    type: final\n",
            "states.A.type: key 'type' does not belong here (sismic's type: final is"
            " roombactl's final: success or final: failure)",
        ),
        (
            "    final: succes\n",
            "states.A.final: expected true, false, success or failure, got 'succes' (did you"
            " mean 'success'?)",
        ),
        (
            "    history: deep\n    initial: B\n    states: {B: {}}\n",
            "states.A.history: expected true or false, got 'deep' (roombactl has only shallow"
            " history: history: true)",
        ),
    ],
)
def test_state_keys_and_values_of_other_libraries(write, state, said):
    assert messages(write(fsm(f"  A:\n{state}"))) == [said]


def test_parallel_state_says_there_are_no_orthogonal_regions(write):
    found = messages(write(fsm("  A:\n    type: parallel\n")))
    assert found == [
        "states.A.type: key 'type' does not belong here (roombactl has no orthogonal"
        " (parallel) regions: one chain of states is active; a state can run a tree whose"
        " parallel node ticks several children)"
    ]


def test_decimal_comma_in_a_flow_mapping_is_said_at_the_number(write):
    path = write(fsm("  A:\n    drive: {linear: -0,1, angular: 2,5}\n"))
    assert [e.split(": ", 1)[0].rsplit(":", 2)[1:] for e in errors(path)] == [
        ["6", "21"],
        ["6", "36"],
    ]
    assert messages(path) == [
        "states.A.drive.linear: '-0,1': a comma is not a decimal point; write -0.1 (inside"
        " a YAML {...} a comma ends the value, and 1 is read as a key)",
        "states.A.drive.angular: '2,5': a comma is not a decimal point; write 2.5 (inside"
        " a YAML {...} a comma ends the value, and 5 is read as a key)",
    ]


def test_decimal_comma_that_may_group_thousands_says_so_in_a_flow_mapping(write):
    # The same words as in an expression (test_student_hints): one hint, not two.
    path = write(fsm("  A:\n    drive: {linear: 0.1, angular: 1,500}\n"))
    assert messages(path) == [
        "states.A.drive.angular: '1,500': a comma is not a decimal point; write 1.500 (or"
        " 1500, if the comma groups thousands) (inside a YAML {...} a comma ends the value,"
        " and 500 is read as a key)",
    ]


def test_decimal_comma_ending_a_flow_mapping_condition_is_said_at_the_number(write):
    # `{when: t > 0,5, to: B}` loads as `when: t > 0` and a key 5: the condition's text
    # ends in the number's whole part.
    path = write(fsm("  A:\n    transitions: [{when: t > 0,5, to: A}]\n"))
    assert errors(path) == [
        f"{path}:6:30: states.A.transitions[0].when: '0,5': a comma is not a decimal point;"
        " write 0.5 (inside a YAML {...} a comma ends the value, and 5 is read as a key)",
    ]


@pytest.mark.parametrize(
    "transition",
    [
        "{when: 't > 0', 5: , to: A}",  # quoted: no comma cut it
        "{when: t > x, 5: , to: A}",  # no number before the comma
    ],
)
def test_a_digit_key_after_a_condition_not_cut_from_a_number_stays_unknown(write, transition):
    path = write(fsm(f"  A:\n    transitions: [{transition}]\n"))
    assert messages(path) == [
        "states.A.transitions[0].5: unknown key '5' (valid keys here: when, to, do)"
    ]


def test_dedented_state_key_is_said_to_be_read_as_a_state(write):
    path = write(fsm("  A:\n    drive: {linear: 1}\n  transitions:\n    - {when: bumper, to: A}\n"))
    assert messages(path) == [
        "states.transitions: expected a mapping, got a list (is it indented too little? it"
        " is read as a state named 'transitions')"
    ]


def test_missing_kind_of_a_plain_fsm_checks_the_rest_as_one(write):
    text = fsm("  A:\n    drvie: {linear: 1}\n    transitions:\n      - {when: t > 1, to: B}\n")
    found = messages(write(text.removeprefix("kind: fsm\n")))
    assert found == [
        "kind: missing required key 'kind' (this looks like kind: fsm)",
        "states.A.drvie: unknown key 'drvie' (did you mean 'drive'?)",
        "states.A.transitions[0].to: unknown state 'B'; states: A",
    ]


def test_missing_kind_of_a_plain_bt_checks_the_rest_as_one(write):
    found = messages(write("name: t\ntree: {type: condition, name: c, when: bumpr}\n"))
    assert found == [
        "kind: missing required key 'kind' (this looks like kind: bt)",
        "tree.when: unknown name 'bumpr' (did you mean 'bumper'?)",
    ]


def test_unknown_state_lists_the_states_when_none_is_close(write):
    names = [f"S{i}" for i in range(12)]
    states = "".join(f"  {n}: {{transitions: [{{when: bumper, to: Stop}}]}}\n" for n in names)
    text = f"kind: fsm\nname: t\ninitial: S0\nstates:\n{states}"
    found = messages(write(text))
    listed = ", ".join(names[:10])
    assert found[0] == f"states.S0.transitions[0].to: unknown state 'Stop'; states: {listed}, …"
    few = messages(write(fsm("  A:\n    transitions: [{when: bumper, to: Stop}]\n  Bb: {}\n")))
    assert few == ["states.A.transitions[0].to: unknown state 'Stop'; states: A, Bb"]
