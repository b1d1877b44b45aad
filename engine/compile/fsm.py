"""FSM code generation. Per tick: the current state's transitions in declared order; the
first that holds fires and enters its target (t = 0, on_enter) without advancing the
target's timer on that tick; if none fires, t += dt. Then the current state's drive runs.

So a state's checks see t = 0, dt, 2dt, ... on the ticks after its entry tick, and its
drive sees 0 on the entry tick: the lab's state objects, whose ``check_transition``
advances the timer of the state it was called on, which a transition has just replaced.
The initial state is entered before the first tick (its first drive sees t = dt). One
timer suffices because entering a state always resets it.
"""

from __future__ import annotations

from .. import ir
from ..ir import behavior_exprs
from .base import (
    CompiledBehavior,
    Writer,
    emit_drive,
    emit_hook,
    used_functions,
    variables_init,
)


def _constant_drive(state: ir.State) -> bool:
    d = state.drive
    return d is not None and d.linear.constant is not None and d.angular.constant is not None


def _enter(out: Writer, state: ir.State, transition: ir.Transition | None, events: bool) -> None:
    out(f"s = {state.index}")
    out("T = 0.0")
    out(f"entries[{state.index}] += 1")
    if transition is not None:
        out("nev += 1")
        if events:
            out(f"EV.append({transition.index})")
    emit_hook(out, state.on_enter)
    if _constant_drive(state):
        # The command persists, so a constant drive needs setting only on entry.
        emit_drive(out, state.drive)


def _stay(out: Writer, state: ir.State, dt: float) -> None:
    out(f"T += {dt!r}")
    if not _constant_drive(state):
        emit_drive(out, state.drive)


def compile_fsm(behavior: ir.Behavior, *, events: bool = False) -> CompiledBehavior:
    fsm = behavior.fsm
    assert fsm is not None
    states = fsm.states
    init = variables_init(behavior)
    _enter(init, states[fsm.initial], None, events)

    tick = Writer()
    for state in states:
        keyword = "if" if state.index == 0 else "elif"
        with tick.block(f"{keyword} s == {state.index}:"):
            first = True
            for tr in state.transitions:
                with tick.block(f"{'if' if first else 'elif'} {tr.condition.source}:"):
                    target = states[tr.target]
                    _enter(tick, target, tr, events)
                    if not _constant_drive(target):
                        emit_drive(tick, target.drive)
                first = False
            # No transition fired: the state stays, its timer advances, then it drives.
            if state.transitions:
                with tick.block("else:"):
                    _stay(tick, state, behavior.dt)
            else:
                _stay(tick, state, behavior.dt)
    functions, draws = used_functions(behavior_exprs(behavior))
    labels = [t.label for s in states for t in s.transitions]
    return CompiledBehavior(
        kind="fsm",
        name=behavior.name,
        names=[s.name for s in states],
        is_leaf=[True] * len(states),
        init=init.lines,
        tick=tick.lines,
        active_local="s",
        status_local=None,
        event_labels=labels,
        functions=functions,
        draws=draws,
        reads_time=behavior.reads_time,
        sensors_read=behavior.sensors_read,
        initial_active=fsm.initial,
        behavior=behavior,
        event_edges=[(s.name, t.target_name) for s in states for t in s.transitions],
    )
