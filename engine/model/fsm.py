"""The finite-state-machine file format."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, StrictBool

from .common import BehaviorBase, Drive, Expression, Hook, Name, Spec


class Transition(Spec):
    when: Expression = Field(
        description="Condition; the first transition whose condition holds fires."
    )
    to: Name = Field(
        description="Target state, any state of the machine by its (unique) name: a compound "
        "state enters its initial (or history) child, a nested state the chain down to it."
    )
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
    tree: dict[str, Any] | None = Field(
        None,
        description="A behavior tree the state runs instead of a drive: ticked once per tick "
        "while the state is active; its transitions can test tree_status == success or "
        "failure. A tree node: inline, or {include: FILE}.",
    )
    final: StrictBool | Literal["success", "failure"] = Field(
        False,
        description="true: a state meant to have no way out. success or failure: a final "
        "state, which ends its enclosing compound state with that outcome (at the top, the "
        "run); it has no transitions, drive or states of its own.",
    )
    initial: Name | None = Field(
        None, description="A compound state's child entered when it is entered."
    )
    states: dict[Name, State] | None = Field(
        None,
        min_length=1,
        description="Child states: this state is a compound state. Its transitions are "
        "checked before its active child's on every tick; names are unique in the machine.",
    )
    history: bool = Field(
        False,
        description="A compound state re-entered enters the child that was active when it "
        "was left, instead of its initial one.",
    )


class FsmSpec(BehaviorBase):
    """kind: fsm. Each tick: the first firing transition, outermost state first, enters
    its target (t = 0, on_enter; the timer does not advance on that tick); every level
    still active advances its own t += dt. Then the innermost drive runs."""

    kind: Literal["fsm"] = Field(description="fsm: a finite state machine.")
    initial: Name = Field(description="The state the machine starts in.")
    states: dict[Name, State] = Field(
        min_length=1, description="The states by name, each with its drive and transitions."
    )
