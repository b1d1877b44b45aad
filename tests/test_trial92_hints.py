"""Hints that misled in trial 92 (sections 3, 4, 6, 7 and 14): ': ' in text written over
lines, a real state named like a state key, a decimal comma in the {...} of constants,
variables and on_enter, a decimal comma's sign, and a misspelt kind's value."""

from __future__ import annotations

import pytest
from roombactl.engine.errors import BehaviorFileError
from roombactl.engine.validate import validate_text


def errors(text: str) -> list[str]:
    with pytest.raises(BehaviorFileError) as info:
        validate_text(text, "f.yaml")
    return [d.render() for d in info.value.diagnostics]


def test_a_colon_in_text_over_lines_says_quote_it_not_indentation():
    # Was "probably an indentation mistake: this line is indented deeper ..."
    text = (
        "kind: fsm\nname: colon\ndescription: The lab's machine, written for the course\n"
        "  by the TA. Note: it never stops.\ninitial: A\nstates:\n  A:\n"
        "    drive: {linear: 0.5}\n    transitions:\n      - {when: bumper, to: A}\n"
    )
    assert errors(text) == [
        "f.yaml:4:18: (file): invalid YAML: ': ' inside unquoted text that goes on over lines"
        " starts a key; quote the text (mapping values are not allowed in this context)"
    ]
    # A key on its own, deeper than the line before, is still an indentation mistake
    assert "probably an indentation mistake" in errors("a:\n  b: 1\n    c: 2\n")[0]


def test_a_real_state_named_final_gets_no_indented_too_little_hint():
    # Was "... (is it indented too little? it is read as a state named 'final')"
    text = (
        "kind: fsm\nname: f\ninitial: start\nstates:\n  start:\n    drive: {linear: 0.5}\n"
        "    transitions:\n      - {when: bumper, to: final}\n  final:\n"
        "    drive: {linear: 0}\n    transitons:\n      - {when: t > 2, to: start}\n"
    )
    assert errors(text) == [
        "f.yaml:11:5: states.final.transitons: unknown key 'transitons' (did you mean "
        "'transitions'?)"
    ]
    text = (
        "kind: fsm\nname: d\ninitial: on_exit\nstates:\n  on_exit:\n    drive: {linear: 0.5}\n"
        "    trasitions:\n      - {when: bumper, to: on_exit}\n"
    )
    assert "indented too little" not in errors(text)[0]
    # A key dedented under states: (no state goes to it) still gets the hint
    text = (
        "kind: fsm\nname: d\ninitial: A\nstates:\n  A:\n    drive: {linear: 0.5}\n"
        "  transitions:\n    - {when: bumper, to: A}\n"
    )
    assert errors(text)[0].endswith(
        "(is it indented too little? it is read as a state named 'transitions')"
    )


def test_a_decimal_comma_in_the_braces_of_constants_variables_and_on_enter():
    # Was "constants.5: '5' is not a valid name ..." and "... got nothing (null)"
    text = (
        "kind: fsm\nname: c\nconstants: {A: -0,5}\nvariables: {speed: 0,25, k: 1}\n"
        "initial: F\nstates:\n  F:\n    on_enter: {speed: 1,5}\n    transitions:\n"
        "      - {when: t > A + speed + k, to: F}\n"
    )
    tail = "(inside a YAML {{...}} a comma ends the value, and {} is read as a key)"
    assert errors(text) == [
        "f.yaml:3:16: constants.A: '-0,5': a comma is not a decimal point; write -0.5 "
        + tail.format(5),
        "f.yaml:4:20: variables.speed: '0,25': a comma is not a decimal point; write 0.25 "
        + tail.format(25),
        "f.yaml:8:23: states.F.on_enter.speed: '1,5': a comma is not a decimal point; write 1.5 "
        + tail.format(5),
    ]


def test_commas_between_entries_of_constants_still_pass():
    text = (
        "kind: fsm\nname: c\nconstants: {A: 1,B: 2}\nvariables: {n: 0,m: 1}\n"
        "initial: F\nstates:\n  F:\n    on_enter: {n: n+1,m: m+2}\n    transitions:\n"
        "      - {when: t > A + B + n + m, to: F}\n"
    )
    validate_text(text, "f.yaml")


def test_a_block_decimal_comma_keeps_its_minus_sign():
    # Was "'0,1': ... write 0.1", one column past the '-'
    text = (
        "kind: fsm\nname: c4\nconstants:\n  A: -0,5\ninitial: F\nstates:\n  F:\n"
        "    drive:\n      linear: -0,1\n    transitions:\n      - {when: t > A, to: F}\n"
    )
    assert errors(text) == [
        "f.yaml:4:6: constants.A: '-0,5': a comma is not a decimal point; write -0.5",
        "f.yaml:9:15: states.F.drive.linear: '-0,1': a comma is not a decimal point; write -0.1",
    ]
    # A minus between two operands is a subtraction: not part of the number
    text = text.replace("A: -0,5", "A: 1").replace("linear: -0,1", "linear: A -0,5")
    assert errors(text) == [
        "f.yaml:9:18: states.F.drive.linear: '0,5': a comma is not a decimal point; write 0.5"
    ]


def test_a_decimal_comma_in_sim_dt_is_one_line():
    # Was also "sim.dt: must be from 0.0001 to 1 s, got 0"
    text = (
        "kind: fsm\nname: c2\nsim: {dt: 0,05}\ninitial: F\nstates:\n  F:\n"
        "    transitions:\n      - {when: t > 1, to: F}\n"
    )
    assert errors(text) == [
        "f.yaml:3:11: sim.dt: '0,05': a comma is not a decimal point; write 0.05 (inside a "
        "YAML {...} a comma ends the value, and 05 is read as a key)"
    ]


FSM_BODY = (
    "initial: A\nstates:\n  A: {drive: {linear: 0.5}, transitions: [{when: bumper, to: Nope}]}\n"
)
NOPE = "f.yaml:5:62: states.A.transitions[0].to: unknown state 'Nope'; states: A"


@pytest.mark.parametrize("kind", ["fms", "FSM"])
def test_a_kind_near_fsm_says_did_you_mean_and_checks_the_rest(kind):
    # Was "kind must be 'fsm' or 'bt', got 'fms'" alone
    assert errors(f"kind: {kind}\nname: k\n{FSM_BODY}") == [
        f"f.yaml:1:7: kind: kind must be 'fsm' or 'bt', got {kind!r} (did you mean 'fsm'?)",
        NOPE,
    ]


def test_the_other_kind_than_the_keys_say_is_said_at_kind():
    # Was "states: unknown key 'states' (did you mean 'constants'?)" and two more
    assert errors(f"kind: bt\nname: k\n{FSM_BODY}") == [
        "f.yaml:1:7: kind: kind is 'bt', but this file looks like kind: fsm (it has states:, "
        "initial:)",
        NOPE,
    ]
    assert errors("kind: world\nname: k\n")[0].startswith("f.yaml:1:7: kind: kind must be")
