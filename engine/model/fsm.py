"""The finite-state-machine file format."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from .common import Assignments, BehaviorBase, Drive, Expression, Name, Spec


class Transition(Spec):
    when: Expression = Field(
        description="Condition; the first transition whose condition holds fires."
    )
    to: Name = Field(description="Target state.")


class State(Spec):
    """One state: what it drives, and the transitions out of it."""

    description: str = Field("", description="Free text about the state.")
    on_enter: Assignments = Field(default_factory=dict)
    drive: Drive | None = Field(
        None, description="Command applied every tick; omitted: the previous command is kept."
    )
    transitions: list[Transition] = Field(
        default_factory=list, description="Checked in order, at most one fires per tick."
    )
    final: bool = Field(False, description="A state meant to have no way out.")


class FsmSpec(BehaviorBase):
    """kind: fsm. Each tick: first firing transition (enter target: t = 0, on_enter), then
    the current state's drive, then t += dt."""

    kind: Literal["fsm"] = Field(description="fsm: a finite state machine.")
    initial: Name = Field(description="The state the machine starts in.")
    states: dict[Name, State] = Field(
        min_length=1, description="The states by name, each with its drive and transitions."
    )
