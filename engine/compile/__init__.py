"""Compile stage: a checked Behavior -> Python source for one tick, specialised to it.

The compiled tick is plain code over local variables (see ``engine.library``: each sensor
is a local of its own name; the command goes to ``v`` and ``w``). Whoever runs it, the
simulator's fused loop or the generic ``engine.runtime.Controller``, pastes it into a
function once and calls that function: no pydantic, no dicts, no parsing per tick.
"""

from ..errors import BehaviorFileError
from . import contract
from .base import (
    CodeTooBig,
    CompiledBehavior,
    number_drives,
    too_big_diagnostic,
    too_big_for_python,
)
from .bt import compile_bt
from .fsm import compile_fsm


def compile_behavior(behavior, *, events: bool = False) -> CompiledBehavior:
    """Compile a checked behavior. With ``events``, the tick also records what fired
    (transition or leaf outcome codes) in the local list ``EV``, for traces. Code past
    its limit (base.MAX_CODE_LINES) is a located error (BehaviorFileError), found before
    it is all written; so is code nested deeper than Python compiles (contract.too_deep),
    found here, before any host compiles it."""
    try:
        if behavior.kind == "fsm":
            compiled = compile_fsm(behavior, events=events)
        else:
            compiled = compile_bt(behavior, events=events)
    except CodeTooBig as exc:
        raise BehaviorFileError([too_big_diagnostic(behavior, exc)]) from None
    number_drives(compiled)
    if contract.too_deep(compiled):
        reason = "too many levels of indentation"  # (as Python's compiler says it)
        raise BehaviorFileError([too_big_for_python(behavior, reason)])
    return compiled


__all__ = ["CompiledBehavior", "compile_behavior"]
