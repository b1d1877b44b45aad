"""FSM code generation. Per tick: the current state's transitions in declared order; the
first that holds fires and enters its target (t = 0, on_enter) without advancing the
target's timer on that tick; if none fires, t += dt. Then the current state's drive runs.

So a state's checks see t = 0, dt, 2dt, ... on the ticks after its entry tick, and its
drive sees 0 on the entry tick: the lab's state objects, whose ``check_transition``
advances the timer of the state it was called on, which a transition has just replaced.
The initial state is entered before the first tick (its first drive sees t = dt). One
timer suffices because entering a state always resets it.

Dispatch on the current state ``s`` is an ``if/elif`` chain for small machines (the
cheapest for a handful of states) and a binary tree of ``s < k`` tests over short chains
for big ones: O(log N) per tick, and the code nests only log2(N) deep, where one long
``elif`` chain would nest N deep and overflow the compiler's stack. A state with very
many transitions is likewise tested in flat chunks, not one endless ``elif``.
"""

from __future__ import annotations

from .. import ir
from ..ir import behavior_exprs
from .base import (
    CompiledBehavior,
    Writer,
    emit_assigns,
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


CHAIN_STATES = 8  # up to this many states, one if/elif chain (today's fastest for few)
BUCKET_STATES = 4  # the binary tree's leaves: chains of at most this many states
CHUNK_TRANSITIONS = 64  # one state's transitions are tested in elif chains this long


def _state_body(
    out: Writer, state: ir.State, states: list[ir.State], events: bool, dt: float
) -> None:
    """One state's tick: its transitions in order (the first that holds fires), else it
    stays. Past CHUNK_TRANSITIONS, the chain is split; the local ``nf`` says that no
    transition of the chunks so far fired."""
    transitions = state.transitions
    chunks = [
        transitions[i : i + CHUNK_TRANSITIONS]
        for i in range(0, len(transitions), CHUNK_TRANSITIONS)
    ]
    if not chunks:
        _stay(out, state, dt)
    for n, chunk in enumerate(chunks):
        last = n == len(chunks) - 1
        if n:
            out("if nf:")
            out.depth += 1
        if not last:
            out("nf = False")
        for i, tr in enumerate(chunk):
            out.where((*tr.path, "when"))
            with out.block(f"{'elif' if i else 'if'} {tr.condition.source}:"):
                target = states[tr.target]
                emit_hook(out, state.on_exit)  # leaving: on_exit, the transition's do,
                emit_assigns(out, tr.do)  # then the target's entry
                _enter(out, target, tr, events)
                if not _constant_drive(target):
                    emit_drive(out, target.drive)
        with out.block("else:"):
            if last:  # no transition fired: the state stays, its timer advances, it drives
                _stay(out, state, dt)
            else:
                out("nf = True")
        if n:
            out.depth -= 1


def _dispatch(
    out: Writer, states: list[ir.State], lo: int, hi: int, events: bool, dt: float
) -> None:
    """Code running the tick of whichever state ``s`` holds, for states lo..hi-1."""
    if hi - lo <= (CHAIN_STATES if (lo, hi) == (0, len(states)) else BUCKET_STATES):
        for i in range(lo, hi):
            with out.block(f"{'elif' if i > lo else 'if'} s == {i}:"):
                _state_body(out, states[i], states, events, dt)
        return
    mid = (lo + hi) // 2
    with out.block(f"if s < {mid}:"):
        _dispatch(out, states, lo, mid, events, dt)
    with out.block("else:"):
        _dispatch(out, states, mid, hi, events, dt)


def compile_fsm(behavior: ir.Behavior, *, events: bool = False) -> CompiledBehavior:
    fsm = behavior.fsm
    assert fsm is not None
    states = fsm.states
    init = variables_init(behavior)
    _enter(init, states[fsm.initial], None, events)

    tick = Writer(behavior.source)
    _dispatch(tick, states, 0, len(states), events, behavior.dt)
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
