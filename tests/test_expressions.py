"""Expressions: whitelisted, typed, folded without changing a single bit."""

from __future__ import annotations

import dataclasses
import math
import re

import pytest
from roombactl.engine.expressions import (
    ExpressionError,
    NameFunction,
    Scope,
    compile_expr,
    evaluate_constants,
)
from roombactl.engine.library import BOOL, FUNCTIONS, real_pow

SCOPE = Scope(
    constants={"A": 0.5, "B": 0.2, "C": 0.05},
    sensors={"bumper": "bumper", "x": "x", "theta": "theta"},
    variables={"turn": "V_turn"},
    timer="T",
    sim_time="time_",
)

HOSTILE = [
    "__import__('os').system('echo pwned')",
    "().__class__.__bases__[0].__subclasses__()",
    "x.real",
    "open('/etc/passwd')",
    "eval('1')",
    "exec('1')",
    "globals()",
    "[c for c in ()]",
    "lambda: 0",
    "(y := 1)",
    "{'a': 1}",
    "x[0]",
    "'text'",
    "b'bytes'",
    "f'{x}'",
    "x if bumper",
    "import os",
    "x; y",
    "sqrt(x=1)",
    "sqrt(*[1])",
    "x @ x",
    "x | 1",
    "x in (1, 2)",
    "x is None",
    "9 ** 9 ** 9 ** 9",
    "(" * 300 + "1" + ")" * 300,
    "1 +" * 2000,
]


@pytest.mark.parametrize("text", HOSTILE)
def test_sandbox_escapes_rejected(text):
    with pytest.raises(ExpressionError):
        compile_expr(text, SCOPE)


def test_names_are_resolved_and_folded():
    expr = compile_expr("A / (B + C * t)", SCOPE)
    assert expr.source == "0.5 / (0.2 + 0.05 * T)"
    assert expr.names == {"t"} and expr.constants_used == {"A", "B", "C"}
    assert compile_expr("turn + theta", SCOPE).source == "V_turn + theta"
    assert compile_expr("time", SCOPE).source == "time_"


def test_folding_is_bit_identical():
    """Only pure-constant subtrees fold, so evaluation order (and rounding) is unchanged."""
    scope = Scope(constants={"A": 0.1, "B": 0.2, "C": 0.3}, sensors={"x": "x"})
    for text in ["A + B + C + x", "x + A + B + C", "x * A / B - C", "(A + B) * x", "-A ** x"]:
        expr = compile_expr(text, scope)
        python = eval(text, {"A": 0.1, "B": 0.2, "C": 0.3, "x": 0.7})
        assert eval(expr.source, {"x": 0.7, "fn_pow": real_pow}) == python, text


def test_negative_constants_keep_their_parentheses():
    expr = compile_expr("(-2) ** x", SCOPE)
    assert eval(expr.source, {"x": 2.0, "fn_pow": real_pow}) == 4.0


def test_types_are_checked():
    assert compile_expr("bumper and x > 1", SCOPE).kind == "bool"
    assert compile_expr("x * 2", SCOPE).kind == "number"
    for bad in ["bumper + 1", "x and bumper", "not x", "bumper < 1", "sqrt(bumper)"]:
        with pytest.raises(ExpressionError):
            compile_expr(bad, SCOPE)


def test_unknown_names_suggest():
    with pytest.raises(ExpressionError, match=r"did you mean 'turn'"):
        compile_expr("trun > 1", SCOPE)
    with pytest.raises(ExpressionError, match=r"unknown function 'sqr'.*did you mean 'sqrt'"):
        compile_expr("sqr(2)", SCOPE)
    with pytest.raises(ExpressionError, match="takes 2 arguments"):
        compile_expr("atan2(1)", SCOPE)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("sin(1, 2)", "sin() takes 1 argument, got 2"),
        ("atan2(1)", "atan2() takes 2 arguments, got 1"),
        ("max(1)", "max() takes at least 2 arguments, got 1"),
        # Each refused operator is named.
        ("1 << 100000000", "'<<' is not allowed in expressions"),
        ("x >> 1", "'>>' is not allowed in expressions"),
        ("x @ x", "'@' is not allowed in expressions"),
        ("bumper & bumper", "'&' is not allowed in expressions (use and/or/not)"),
        ("bumper | bumper", "'|' is not allowed in expressions (use and/or/not)"),
        ("bumper ^ bumper", "'^' is not allowed in expressions (use and/or/not)"),
        ("~x", "'~' is not allowed in expressions (use and/or/not)"),
        ("x in x", "'in' is not allowed in expressions (use == and !=)"),
        ("x not in x", "'not in' is not allowed in expressions (use == and !=)"),
        ("x is x", "'is' is not allowed in expressions (use == and !=)"),
        ("x is not x", "'is not' is not allowed in expressions (use == and !=)"),
        # A module prefix (`math.`) is hinted away: the library's names are used bare.
        ("math.sin(x)", "only the library's functions can be called (did you mean sin(x)?)"),
        (
            "m.atan2(x, 1) > 0",
            "only the library's functions can be called (did you mean atan2(x, 1)?)",
        ),
        ("x.real(1)", "only the library's functions can be called"),
        ("math.pi > x", "attribute access not allowed in expressions (did you mean pi?)"),
    ],
)
def test_a_wrong_call_or_a_refused_operator_is_said_exactly(text, message):
    with pytest.raises(ExpressionError) as info:
        compile_expr(text, SCOPE)
    assert str(info.value) == message


def test_division_by_a_literal_zero_is_caught_before_running():
    for text in ["x / 0", "x % (A - A)", "t // 0"]:
        with pytest.raises(ExpressionError, match="division by zero"):
            compile_expr(text, SCOPE)


def test_constant_errors():
    with pytest.raises(ExpressionError, match="division by zero"):
        compile_expr("A / (B - B)", SCOPE)
    with pytest.raises(
        ExpressionError,
        match=r"cannot be evaluated: sqrt\(-0.5\): the argument must not be negative",
    ):
        compile_expr("sqrt(-A)", SCOPE)


def test_draws_are_not_folded_and_flagged():
    expr = compile_expr("uniform(-pi / A, pi / A)", SCOPE)
    assert expr.draws and expr.source == f"fn_uniform(-{2 * math.pi!r}, {2 * math.pi!r})"
    with pytest.raises(ExpressionError, match="not allowed"):
        compile_expr("uniform(0, 1)", Scope(allow_draws=False, where="in constants"))


def test_true_false_spellings():
    assert compile_expr("true", SCOPE).constant is True
    assert compile_expr("not false", SCOPE).constant is True


def test_constants_resolve_in_dependency_order():
    values, errors = evaluate_constants({"A": "B * 2", "B": 3, "C": "t", "D": "E", "E": "D"})
    assert values == {"A": 6.0, "B": 3.0}
    assert "not available" in str(errors["C"]) and "cycle" in str(errors["D"])


def test_library_is_documented():
    assert all(fn.doc for fn in FUNCTIONS.values())


def test_nan_and_yaml_special_floats_say_a_value_must_be_finite():
    from roombactl.engine.expressions import constant_number

    for text, message in [
        ("nan", "nan is not a number: a value must be finite"),
        ("NaN * 2", "nan is not a number: a value must be finite"),
        (".nan", "YAML's .nan and .inf are not numbers here: a value must be finite"),
        ("-.inf", "YAML's .nan and .inf are not numbers here: a value must be finite"),
    ]:
        with pytest.raises(ExpressionError, match=re.escape(message)):
            constant_number(text)
    assert Scope().known_names()  # the names a did-you-mean may offer are still there


@pytest.mark.parametrize(
    ("text", "message", "offset"),
    [
        ("bumper = 1", "invalid expression at column 8: '=' is assignment; did you mean '=='?", 7),
        (" x=1", "invalid expression at column 3: '=' is assignment; did you mean '=='?", 2),
        (
            "x == 1 if bumper",
            "invalid expression at column 17: expected 'else' after 'if' expression",
            16,
        ),
        ("x >", "invalid expression at column 4: invalid syntax", 3),
    ],
)
def test_a_syntax_error_says_where_in_the_expression(text, message, offset):
    with pytest.raises(ExpressionError) as info:
        compile_expr(text, SCOPE)
    assert str(info.value) == message
    assert info.value.spot is not None and info.value.spot.offset == offset
    assert info.value.spot.message == re.sub(r" at column \d+", "", message)


@pytest.mark.parametrize(
    ("text", "part", "message"),
    [
        ("bumper and bumpr", "bumpr", "unknown name 'bumpr' (did you mean 'bumper'?)"),
        ("  x > 1 or bumpr", "bumpr", "unknown name 'bumpr' (did you mean 'bumper'?)"),
        ("x > A and sqrt(1, 2) > 0", "sqrt", "sqrt() takes 1 argument, got 2"),
        ("x > 1 and x << 2", "<<", "'<<' is not allowed in expressions"),
        ("x > 1 and x  not in 2", "not in", "'not in' is not allowed in expressions"),
        ("x > 1 and ~x", "~", "'~' is not allowed in expressions"),
        ("x + m.sin(x)", "m.sin", "only the library's functions can be called"),
        ("x > 1 and -bumper > 0", "bumper", "operand of a sign must be a number"),
        ("x > 1 and x / 0 > 1", "x / 0", "division by zero"),
        # Python counts a line's columns in UTF-8 bytes, a spot in characters.
        ("in_state('Été') and bumpr", "bumpr", "unknown name 'bumpr'"),
        ("in_state('Nope') and x > 1", "'Nope'", "no state 'Nope'"),  # at the name
        ("(x > 1 and\n  bumpr)", "bumpr", "unknown name 'bumpr'"),  # a block scalar's text
    ],
)
def test_a_mistake_about_one_part_is_placed_at_that_part(text, part, message):
    def in_state(name: str) -> str:
        if name == "Nope":
            raise ExpressionError(f"no state {name!r}")
        return "True"

    scope = dataclasses.replace(
        SCOPE, name_functions={"in_state": NameFunction("in_state", BOOL, in_state)}
    )
    with pytest.raises(ExpressionError) as info:
        compile_expr(text, scope)
    assert str(info.value).startswith(message)  # the message does not say the column
    spot = info.value.spot
    assert spot is not None and (spot.text, spot.offset) == (text, text.index(part))
    assert spot.message == str(info.value)


def test_a_mistake_about_the_whole_expression_has_no_place_in_it():
    with pytest.raises(ExpressionError) as info:
        compile_expr("x + 1", SCOPE, expect=BOOL)
    assert info.value.spot is None
