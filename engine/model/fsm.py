"""The finite-state-machine file format."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from .common import BehaviorBase, Drive, Expression, Hook, Name, Spec


class Transition(Spec):
    when: Expression = Field(
        description="Condition; the first transition whose condition holds fires."
    )
    to: Name = Field(description="Target state.")
    do: dict[Name, Expression] = Field(
        default_factory=dict,
        description="Assignments evaluated in order when the transition fires: after the "
        "state's on_exit, before the target's on_enter.",
    )


class State(Spec):
    """One state: what it drives, and the transitions out of it."""

    description: str = Field("", description="Free text about the state.")
    on_enter: Hook = Field(
        default_factory=Hook,
        description="Runs when the state is entered (t = 0): assignments, then an optional "
        "drive (only in a state without its own drive, which would replace it at once).",
    )
    drive: Drive | None = Field(
        None, description="Command applied every tick; omitted: the previous command is kept."
    )
    transitions: list[Transition] = Field(
        default_factory=list, description="Checked in order, at most one fires per tick."
    )
    on_exit: Hook = Field(
        default_factory=Hook,
        description="Runs when a transition leaves the state (a transition to itself "
        "included), before the transition's do: assignments, then an optional drive.",
    )
    final: bool = Field(False, description="A state meant to have no way out.")


class FsmSpec(BehaviorBase):
    """kind: fsm. Each tick: the first firing transition enters its target (t = 0,
    on_enter; the timer does not advance on that tick); otherwise t += dt. Then the
    current state's drive runs."""

    kind: Literal["fsm"] = Field(description="fsm: a finite state machine.")
    initial: Name = Field(description="The state the machine starts in.")
    states: dict[Name, State] = Field(
        min_length=1, description="The states by name, each with its drive and transitions."
    )
