"""Behaviors whose compiled loop no other test loads: tests that build, load or look up a
compiled loop need one of their own in the process (and the disk cache) they run in.

Every value of a behavior's constants shares one compiled template (the loop's numbers
are its arguments: sim.fastpath.codegen.parametrize), so another number is not another
loop. A variable's name is in the loop's code: ``tag`` names one, ``own_<tag>``."""

from __future__ import annotations

from pathlib import Path

LAB = Path(__file__).resolve().parent.parent / "behaviors" / "fsm.yaml"
FORWARD = "drive: {linear: FORWARD_SPEED, angular: 0}"


def own_lab_fsm(tag: int) -> str:
    """The lab FSM's text, its loop its own: MoveForward turns at ``0 * own_<tag>`` rad/s,
    a variable that stays 0, which is the lab's 0."""
    text = LAB.read_text(encoding="utf-8")
    assert FORWARD in text and "\ninitial:" in text
    text = text.replace(FORWARD, f'drive: {{linear: FORWARD_SPEED, angular: "0 * own_{tag}"}}')
    return text.replace("\ninitial:", f"\nvariables: {{own_{tag}: 0.0}}\ninitial:", 1)


def own_variable(text: str, expression: str, tag: int) -> str:
    """A behavior's ``text`` with ``expression`` (its text in the file) plus ``0 *
    own_<tag>``, a variable of its own that stays 0: the same values, a loop of its own.
    The text has a ``variables:`` mapping written on one line, ``variables: {...}``, or
    its block form's first line ``variables:``."""
    assert expression in text and "\nvariables:" in text
    text = text.replace(expression, f"{expression} + 0 * own_{tag}")
    return text.replace("\nvariables:", f"\nvariables:\n  own_{tag}: 0.0", 1)
