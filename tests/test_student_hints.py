"""A new user's mistakes get a hint in plain words (new-user trial 83, sections 4, 5 and 13):
a decimal comma, a tab or a wrong indentation in the YAML, a maths symbol for an operator
or a constant."""

from __future__ import annotations

import pytest
from roombactl.engine.errors import BehaviorFileError
from roombactl.engine.expressions import Scope, compile_expr
from roombactl.engine.library import CONSTANTS
from roombactl.engine.validate import validate_text

FSM = """\
kind: fsm
name: lab
constants:
  SPEED: {speed}
initial: A
states:
  A:
    drive: {{linear: SPEED, angular: 0}}
    transitions:
      - {{when: {when}, to: A}}
"""


def errors(text: str) -> list[str]:
    with pytest.raises(BehaviorFileError) as info:
        validate_text(text, "f.yaml")
    return [d.render() for d in info.value.diagnostics]


def lab(speed: str = "0.3", when: str = "bumper") -> str:
    return FSM.format(speed=speed, when=when)


def test_a_decimal_comma_in_a_constant_says_write_a_point():
    # `0,5` was "tuples not allowed in expressions"; `0,05` Python's advice to use 0o.
    assert errors(lab(speed="0,5")) == [
        "f.yaml:4:10: constants.SPEED: '0,5': a comma is not a decimal point; write 0.5"
    ]
    assert errors(lab(speed="-0,05")) == [
        "f.yaml:4:10: constants.SPEED: '-0,05': a comma is not a decimal point; write -0.05"
    ]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("t > 0,5", "'0,5': a comma is not a decimal point; write 0.5"),
        ("(0,5)", "'0,5': a comma is not a decimal point; write 0.5"),
        ("2 * 0,5 + 1,5e-3", "'0,5': a comma is not a decimal point; write 0.5 (and 1.5e-3)"),
        (
            "1,000",
            "'1,000': a comma is not a decimal point; write 1.000 "
            "(or 1000, if the comma groups thousands)",
        ),
    ],
)
def test_a_decimal_comma_in_an_expression_is_placed_at_its_number(text, message):
    with pytest.raises(Exception) as info:
        compile_expr(text, Scope(timer="t"))
    spot = info.value.spot
    assert (spot.offset, spot.message) == (text.index(message[1:4]), message)


@pytest.mark.parametrize("text", ["min(0,5)", "uniform(-pi, pi)", "max(t, 0,5)"])
def test_commas_between_arguments_are_no_decimal_commas(text):
    """A comma in a call separates arguments: no hint, the call is checked as written."""
    try:
        compile_expr(text, Scope(timer="t"))
    except Exception as exc:  # max(t, 0, 5) is fine; a wrong count would say so
        assert "decimal" not in str(exc)


@pytest.mark.parametrize("text", ["0,5, 1,5", "SPEED, 1", "0,5,3"])
def test_a_real_tuple_keeps_its_message(text):
    assert errors(lab(speed=f'"{text}"'))[0].endswith("tuples not allowed in expressions")


def test_a_tab_in_the_indentation_says_so_at_the_tab():
    text = lab().replace("    transitions:", "\ttransitions:")
    assert errors(text) == ["f.yaml:9:1: (file): a tab cannot indent YAML; use spaces"]
    text = lab().replace("    transitions:", "  \t  transitions:")
    assert errors(text) == ["f.yaml:9:3: (file): a tab cannot indent YAML; use spaces"]


def test_a_key_indented_one_space_too_deep_is_an_indentation_mistake():
    text = lab().replace("    transitions:", "     transitions:")
    assert errors(text) == [
        "f.yaml:9:6: (file): invalid YAML, probably an indentation mistake: the keys of one "
        "mapping line up, and this one's first key is at 8:5 (did not find expected key "
        "while parsing a block mapping)"
    ]
    text = "a:\n  b: 1\n\n   c: 2\n"
    assert errors(text) == [
        "f.yaml:4:5: (file): invalid YAML, probably an indentation mistake: this line is "
        "indented deeper than the one before it (mapping values are not allowed in this context)"
    ]


def test_a_colon_in_a_value_is_no_indentation_mistake():
    assert errors("a:\n  b: c: d\n") == [
        "f.yaml:2:7: (file): invalid YAML: mapping values are not allowed in this context"
    ]


def test_pi_written_as_a_symbol_says_write_pi():
    # Was "name 'π' is not plain ASCII (it would read as 'π')".
    assert errors(lab(when="'t > π'"))[0] == (
        "f.yaml:10:21: states.A.transitions[0].when: name 'π' is not plain ASCII; write pi "
        "(names are letters A-Z, a-z, digits and _)"
    )
    with pytest.raises(Exception, match=r"name 'τ' is not plain ASCII; write tau \("):
        compile_expr("τ", Scope())
    assert {"pi", "tau"} <= set(CONSTANTS)


def test_pi_after_a_number_is_a_syntax_error_that_says_write_pi():
    """`2π` parses as no name and no number (trial 92): the hint still says what to write."""
    with pytest.raises(Exception, match=r"invalid syntax; write pi for π, with an operator"):
        compile_expr("t > 2π", Scope(sensors={"t": "t"}))


def test_a_lookalike_name_still_says_how_it_reads():
    with pytest.raises(Exception) as info:
        compile_expr("ｂｕｍｐｅｒ", Scope())
    assert "(it would read as 'bumper')" in str(info.value)
    with pytest.raises(Exception) as info:
        compile_expr("θ", Scope())
    assert (
        str(info.value) == "name 'θ' is not plain ASCII: names are letters A-Z, a-z, digits and _"
    )


@pytest.mark.parametrize(
    ("symbol", "instead"),
    [("≥", ">="), ("≤", "<="), ("≠", "!="), ("×", "*"), ("÷", "/"), ("−", "-")],
)
def test_a_maths_symbol_for_an_operator_says_which_to_write(symbol, instead):
    assert errors(lab(when=f"'t {symbol} 1'"))[0].endswith(
        f"when: invalid expression: invalid character '{symbol}' "
        f"(U+{ord(symbol):04X}); write {instead}"
    )


def test_smart_quotes_say_write_a_straight_quote():
    with pytest.raises(Exception, match=r"U\+2018\); write ' \(a straight quote\)$"):
        compile_expr("in_state(‘A’)", Scope())
