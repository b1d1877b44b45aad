"""Compile stage: a checked Behavior -> Python source for one tick, specialised to it.

The compiled tick is plain code over local variables (see ``engine.library``: each sensor
is a local of its own name; the command goes to ``v`` and ``w``). Whoever runs it, the
simulator's fused loop or the generic ``engine.runtime.Controller``, pastes it into a
function once and calls that function: no pydantic, no dicts, no parsing per tick.
"""

from .base import CompiledBehavior
from .bt import compile_bt
from .fsm import compile_fsm


def compile_behavior(behavior, *, events: bool = False) -> CompiledBehavior:
    """Compile a checked behavior. With ``events``, the tick also records what fired
    (transition or leaf outcome codes) in the local list ``EV``, for traces."""
    if behavior.kind == "fsm":
        return compile_fsm(behavior, events=events)
    return compile_bt(behavior, events=events)


__all__ = ["CompiledBehavior", "compile_behavior"]
