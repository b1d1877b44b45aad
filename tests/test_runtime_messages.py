"""Run-time failures in the product's words, located at what failed (trial 73 #5, #6, #8).

A failing library call says which call and why (math's own "math domain error" names
neither), an operator by zero says so; both engines give the same line. A command that is
not a number is located at the drive that set it; an expression of the initial state's
on_enter at that expression, naming that state (in a machine leaf, and in a state that runs
a tree, too); a behavior tree's first leaf is named, not "the start". A
YAML integer past Python's digit limit is a short line, not Python's advice."""

from __future__ import annotations

import math

import pytest
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.engine.errors import SimulationError
from roombactl.sim import fastpath
from roombactl.sim.api import run
from test_controller_inputs import BOOM  # tests/ is on sys.path

ENGINES = ["python"] + (["fast"] if fastpath.available() else [])

# T's on_enter runs EXPR once S has run 0.5 s: T's timer t is 0 then (the trial's files).
ENTERED_LATER = """\
kind: fsm
name: rt
variables: {k: 0}
initial: S
states:
  S:
    drive: {linear: 0.1, angular: 0}
    transitions:
      - {when: t > 0.5, to: T}
  T:
    final: true
    on_enter:
      k: "EXPR"
"""
AT_K = ":13:10: states.T.on_enter.k: at t = 0.517 s (step 31), in T: "


def failure(path: str, engine: str) -> str:
    with pytest.raises(SimulationError) as info:
        run(path, duration=2, engine=engine)
    return str(info.value)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize(
    "expression, message",
    [
        ("(2 + t) ** 100000", "(2.0) ** 100000.0: the result is too large"),
        ("0 ** (t - 1)", "(0.0) ** -1.0: zero cannot be raised to a negative power"),
        ("1 % (t * 0)", "modulo by zero"),
        ("1 // (t * 0)", "division by zero"),
        ("1 / (t * 0)", "division by zero"),
        ("floor(inf * (t + 1))", "floor(inf): the argument must be finite"),
        ("ceil(-inf * (t + 1))", "ceil(-inf): the argument must be finite"),
        ("acos(2 + t)", "acos(2.0): the argument must be from -1 to 1"),
        ("asin(-2 - t)", "asin(-2.0): the argument must be from -1 to 1"),
        ("sqrt(-1 - t)", "sqrt(-1.0): the argument must not be negative"),
        ("sin(inf * (t + 1))", "sin(inf): the argument must be finite"),
        ("tan(-inf * (t + 1))", "tan(-inf): the argument must be finite"),
        ("log(t - 1)", "log(-1.0): the argument must be positive"),
        ("log(t + 1, 0)", "log(1.0, 0.0): the base must be positive and not 1"),
        ("log(t + 1.5, 1)", "log(1.5, 1.0): the base must be positive and not 1"),
        ("log(t, 2)", "log(0.0, 2.0): the argument must be positive"),
        ("exp(1000 + t)", "exp(1000.0): the result is too large"),
    ],
)
def test_a_failing_expression_says_which_call_failed_and_why(write, engine, expression, message):
    path = write(ENTERED_LATER.replace("EXPR", expression))
    assert failure(path, engine) == path + AT_K + message


def test_the_checked_functions_give_the_bare_ones_values_bit_for_bit():
    from roombactl.engine.library import CHECKED_FUNCTIONS, FUNCTIONS

    values = [0.0, -0.0, 1e-300, 0.3, 1.0, 2.5, 1e10, 700.0, math.pi, -0.7, -1.0, math.nan]
    for name, checked in CHECKED_FUNCTIONS.items():
        bare = FUNCTIONS[name].impl
        for value in values:
            try:
                expected = bare(value)
            except (ArithmeticError, ValueError):
                with pytest.raises(ValueError, match=rf"^{name}\("):
                    checked(value)
                continue
            got = checked(value)
            assert repr(got) == repr(expected) and type(got) is type(expected), (name, value)
    for base in (2.0, 10.0, 0.5):
        assert CHECKED_FUNCTIONS["log"](3.0, base) == math.log(3.0, base)


@pytest.mark.parametrize("engine", ENGINES)
def test_a_nan_linear_command_is_located_at_drive_linear(write, engine):
    fsm = write(
        "kind: fsm\nname: n\ninitial: S\nstates:\n  S:\n    final: true\n    drive:\n"
        "      linear: wrap_angle(inf * (t + 1))\n      angular: 0\n"
    )
    assert failure(fsm, engine) == (
        f"{fsm}:8:15: states.S.drive.linear: at t = 0.000 s (step 0), in S: "
        "the linear speed command is not a number (nan)"
    )
    bt = write(
        "kind: bt\nname: b\nleaves:\n  A:\n    drive:\n"
        '      linear: "wrap_angle(inf*(t+1))"\n      angular: 0\n    success: t > 1\n'
        "tree: {type: sequence, name: root, children: [A]}\n"
    )
    assert failure(bt, engine) == (
        f"{bt}:6:15: leaves.A.drive.linear: at t = 0.000 s (step 0), in root/A: "
        "the linear speed command is not a number (nan)"
    )


@pytest.mark.parametrize("engine", ENGINES)
def test_a_nan_command_is_located_at_the_drive_that_set_it_not_the_last_in_the_code(write, engine):
    # S's drive fails once S is entered (t = 0.5 s); U's code, and its drive, come last.
    path = write(
        "kind: fsm\nname: n\ninitial: T\nstates:\n"
        "  S:\n    drive: {linear: 0.1, angular: 'uniform(inf, -inf) if time > 0.4 else 0'}\n"
        "    transitions: [{when: t > 5, to: T}]\n"
        "  T:\n    drive: {linear: 0.2, angular: 0.5}\n"
        "    transitions: [{when: t > 0.5, to: S}, {when: t > 100, to: U}]\n"
        "  U:\n    drive: {linear: 0.3, angular: 0.1}\n"
        "    transitions: [{when: t > 5, to: T}]\n"
    )
    assert failure(path, engine) == (
        f"{path}:6:35: states.S.drive.angular: at t = 0.517 s (step 31), in S: "
        "the angular speed command is not a number (nan)"
    )


@pytest.mark.parametrize("engine", ENGINES)
def test_the_initial_states_on_enter_is_located_at_its_expression(write, engine):
    variable = write(
        "kind: fsm\nname: i\nvariables: {k: 0}\ninitial: S\nstates:\n  S:\n    final: true\n"
        "    on_enter:\n      k: sqrt(-1 - t)\n    drive: {linear: 0.1, angular: 0}\n"
    )
    assert failure(variable, engine) == (
        f"{variable}:9:10: states.S.on_enter.k: at t = 0.000 s (step 0), in S: "
        "sqrt(-1.0): the argument must not be negative"
    )
    drive = write(
        "kind: fsm\nname: i\ninitial: S\nstates:\n  S:\n    final: true\n    on_enter:\n"
        "      drive: {linear: 'wrap_angle(inf*(t+1))', angular: 0}\n"
    )
    assert failure(drive, engine) == (
        f"{drive}:8:23: states.S.on_enter.drive.linear: at t = 0.000 s (step 0), in S: "
        "the linear speed command is not a number (nan)"
    )


@pytest.mark.parametrize("engine", ENGINES)
def test_a_first_leafs_on_enter_failure_names_the_leaf(write, engine):
    path = write(
        "kind: bt\nname: b\nvariables: {k: 0}\nleaves:\n  A:\n    on_enter:\n"
        '      k: "sqrt(-1 - t)"\n    success: t > 1\n'
        "tree: {type: sequence, name: root, children: [A]}\n"
    )
    assert failure(path, engine) == (
        f"{path}:7:10: leaves.A.on_enter.k: at t = 0.000 s (step 0), in root/A: "
        "sqrt(-1.0): the argument must not be negative"
    )


# A machine's initial state whose on_enter fails on the first tick: a plain state, and
# one that runs a tree (what is active is then `active`, not the machine's `s`).
MACHINE_PART = """\
kind: fsm
name: part
variables: {k: 0}
initial: A
states:
  A:
    on_enter: {k: "acos(2 + time)"}
    STATE_BODY
    transitions: []
"""
PLAIN = "drive: {linear: 0.1, angular: 0}"
WITH_TREE = "tree: {type: action, name: Go, drive: {linear: 0.1, angular: 0}}"


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("body", [PLAIN, WITH_TREE], ids=["plain", "tree"])
def test_a_machine_leafs_initial_on_enter_failure_names_its_state(write, engine, body):
    part = write(MACHINE_PART.replace("STATE_BODY", body), "part.yaml")
    path = write(
        "kind: bt\nname: b\ntree:\n  type: sequence\n  children:\n    - {fsm: part.yaml}\n"
    )
    assert failure(path, engine) == (
        f"{part}:7:19: states.A.on_enter.k: at t = 0.000 s (step 0), in sequence0/part/A: "
        f"acos(2.0): the argument must be from -1 to 1 (included from {path}:6:13)"
    )


@pytest.mark.parametrize("engine", ENGINES)
def test_a_machine_leafs_state_entered_by_a_transition_is_named_when_its_on_enter_fails(
    write, engine
):
    """The shared `active` follows the machine's state at once (trial 92 #10, helper-100's
    note): Boom's failing on_enter names Boom, as the machine run alone does, not Drive."""
    # (Drive → Boom after 1 s, whose on_enter fails: the machine's sim.dt is the tree's.)
    part = write(BOOM, "part.yaml")
    path = write(
        "kind: bt\nname: b\ntree:\n  type: sequence\n  children:\n    - {fsm: part.yaml}\n"
    )
    assert failure(path, engine) == (
        f"{part}:11:23: states.Boom.on_enter.count: at t = 1.000 s (step 60), in "
        f"sequence0/part/Boom: sqrt(-1.0): the argument must not be negative (included from "
        f"{path}:6:13)"
    )


@pytest.mark.parametrize("engine", ENGINES)
def test_a_tree_states_initial_on_enter_failure_names_the_state(write, engine):
    path = write(MACHINE_PART.replace("STATE_BODY", WITH_TREE))
    assert failure(path, engine) == (
        f"{path}:7:19: states.A.on_enter.k: at t = 0.000 s (step 0), in A: "
        "acos(2.0): the argument must be from -1 to 1"
    )


def test_an_integer_past_pythons_digit_limit_is_a_short_line(write):
    digits = "1" * 5000
    path = write(
        f"kind: fsm\nname: big\nconstants:\n  A: {digits}\ninitial: S\n"
        "states:\n  S: {final: true, drive: {linear: 0.1, angular: 0}}\n"
    )
    result = CliRunner().invoke(main, ["validate", path])
    assert result.exit_code == 1
    assert result.output == (
        f"{path}:4:6: constants.A: bad value 1111111111... (5000 digits): the number is too large\n"
    )


@pytest.mark.skipif("fast" not in ENGINES, reason="numba is not installed")
def test_a_comparison_on_the_fast_engine_of_a_behavior_failing_at_once_is_located(write):
    # Its loop is loaded (and run a step) before the runs: that step failed with a traceback.
    path = write(
        "kind: fsm\nname: n\ninitial: S\nstates:\n  S:\n    final: true\n    drive:\n"
        "      linear: wrap_angle(inf * (t + 1))\n      angular: 0\n"
    )
    argv = ["compare", path, "--engine", "fast", "--duration", "2", "--seeds", "0-1", "-j", "1"]
    result = CliRunner().invoke(main, argv)
    assert result.exit_code == 1, result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)
    assert f"{path}:8:15: states.S.drive.linear: at t = 0.000 s (step 0), in S: " in result.output
