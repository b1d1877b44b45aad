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

from .. import hierarchy, ir
from ..ir import behavior_exprs
from . import state_tree
from .base import (
    CompiledBehavior,
    Writer,
    emit_assigns,
    emit_drive,
    emit_hook,
    used_functions,
    variables_init,
)


def _constant(drive: ir.Drive | None) -> bool:
    return (
        drive is not None
        and drive.linear.constant is not None
        and (drive.angular.constant is not None)
    )


class _Machine:
    """Code generation for one machine: the transitions of a leaf's whole chain, checked
    outermost first in one ``if/elif`` chain; leaving and entering along the chains
    (``engine.hierarchy``). A flat machine generates exactly the code it always had."""

    def __init__(self, fsm: ir.Fsm, events: bool, dt: float) -> None:
        self.fsm, self.states, self.events, self.dt = fsm, fsm.states, events, dt
        labels = sum(len(s.transitions) for s in fsm.states)
        self.trees = state_tree.prepare(fsm, events, len(fsm.states), labels)

    def drive_of(self, leaf: ir.State) -> ir.Drive | None:
        return hierarchy.effective_drive(self.fsm, leaf)

    # -- entering --------------------------------------------------------------------------
    def enter(self, out: Writer, path: list[ir.State], transition: ir.Transition | None) -> None:
        """Enter the states of ``path`` (outermost first), then the target's default
        descent: its initial child, or with history the child last active, down to a leaf.
        Ends with the leaf's constant drive (the command persists)."""
        for n, state in enumerate(path):
            if not state.children:
                out(f"s = {state.index}")
            out(f"{hierarchy.timer_local(state.depth)} = 0.0")
            out(f"entries[{state.index}] += 1")
            if n == 0 and transition is not None:
                out("nev += 1")
                if self.events:
                    out(f"EV.append({transition.index})")
            if state.children and any(self.states[k].outcome for k in state.children):
                out(f"{hierarchy.done_local(state)} = False")
                out(f"{hierarchy.outcome_local(state)} = 0.0")
            emit_hook(out, state.on_enter)
            self.trees.enter(out, state)
            if state.outcome:
                self.finish(out, state)
        self.descend(out, path[-1])

    def finish(self, out: Writer, final: ir.State) -> None:
        """A final state's outcome: its enclosing state is done (at the top, the run)."""
        code = hierarchy.OUTCOMES[final.outcome or ""]
        if final.parent is None:
            out(f"{FINISHED} = {int(code)}")
        else:
            parent = self.states[final.parent]
            out(f"{hierarchy.done_local(parent)} = True")
            out(f"{hierarchy.outcome_local(parent)} = {code!r}")

    def descend(self, out: Writer, state: ir.State) -> None:
        if not state.children:
            if _constant(self.drive_of(state)):
                emit_drive(out, self.drive_of(state))
            return
        if not state.history:
            assert state.initial is not None
            self.enter(out, [self.states[state.initial]], None)
            return
        for n, k in enumerate(state.children):  # the child it was in when it was left
            with out.block(f"{'elif' if n else 'if'} {hierarchy.history_local(state)} == {k}:"):
                out.where(self.states[k].path)
                self.enter(out, [self.states[k]], None)

    # -- one leaf's tick -------------------------------------------------------------------
    def fire(self, out: Writer, leaf: ir.State, tr: ir.Transition) -> None:
        """A transition of ``leaf``'s chain fires: leave the chain below the domain,
        innermost first (on_exit; a compound with history remembers its child), the
        transition's do, then enter the target's chain below the domain."""
        chain = self.fsm.chain(leaf.index)
        source, target = self.states[tr.owner], self.states[tr.target]
        top = hierarchy.domain(self.fsm, source, target)
        keep = 0 if top is None else self.states[top].depth + 1  # levels that stay active
        leaving = chain[keep:]
        for i in range(len(leaving) - 1, -1, -1):
            state = leaving[i]
            self.trees.halt(out, state)  # a state's tree is inside it: halted first
            emit_hook(out, state.on_exit)
            if state.history:
                out(f"{hierarchy.history_local(state)} = {leaving[i + 1].index}")
        emit_assigns(out, tr.do)
        self.enter(out, self.fsm.chain(target.index)[keep:], tr)
        for depth in range(keep):  # the levels that stay active: their time goes on
            out(f"{hierarchy.timer_local(depth)} += {self.dt!r}")
        self.drive_after(out, self.states[tr.target])

    def drive_after(self, out: Writer, target: ir.State) -> None:
        """The non-constant drive of the leaf a transition ends in (per leaf, when entering
        with history can end in several)."""
        ends = hierarchy.default_leaves(self.fsm, target)
        drives = {id(self.drive_of(leaf)) for leaf in ends}
        if len(drives) == 1:
            drive = self.drive_of(ends[0])
            if not _constant(drive):
                emit_drive(out, drive)
            return
        for n, leaf in enumerate(ends):
            drive = self.drive_of(leaf)
            if not _constant(drive) and drive is not None:
                with out.block(f"{'elif' if n else 'if'} s == {leaf.index}:"):
                    out.where(leaf.path)
                    emit_drive(out, drive)

    def stay(self, out: Writer, leaf: ir.State) -> None:
        for depth in range(leaf.depth + 1):
            out(f"{hierarchy.timer_local(depth)} += {self.dt!r}")
        if not _constant(self.drive_of(leaf)):
            emit_drive(out, self.drive_of(leaf))

    def body(self, out: Writer, leaf: ir.State) -> None:
        """One leaf's tick: the transitions of its chain, outermost state first, in
        declared order (the first that holds fires), else it stays. Past
        CHUNK_TRANSITIONS, the chain is split; the local ``nf`` says that no transition of
        the chunks so far fired."""
        transitions = [t for s in self.fsm.chain(leaf.index) for t in s.transitions]
        chunks = [
            transitions[i : i + CHUNK_TRANSITIONS]
            for i in range(0, len(transitions), CHUNK_TRANSITIONS)
        ]
        if not chunks:
            self.stay(out, leaf)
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
                    self.fire(out, leaf, tr)
            with out.block("else:"):
                if last:  # nothing fired: every level stays, its timer advances; it drives
                    self.stay(out, leaf)
                else:
                    out("nf = True")
            if n:
                out.depth -= 1

    def dispatch(self, out: Writer, leaves: list[ir.State], lo: int, hi: int) -> None:
        """Code running the tick of whichever leaf ``s`` holds, for leaves[lo:hi]."""
        _switch(out, leaves, lo, hi, self.body, None)

    def run_trees(self, out: Writer) -> None:
        """After the leaf's tick, the tree of the tree state ``s`` holds (stayed in or just
        entered) runs: each tree's code once, not once per transition that can end in its
        state (a machine leaf in a tree state of a machine leaf's machine ... multiplied
        the code by the transitions at every level). Else what is active is ``s``."""
        leaves = [self.states[k] for k in sorted(self.trees.by_state)]
        _switch(out, leaves, 0, len(leaves), self.trees.tick, "active = s")

    def init_locals(self, out: Writer) -> None:
        """Deeper timers, done/outcome and history: defined before the first entry."""
        depth = max(s.depth for s in self.states)
        for level in range(1, depth + 1):
            out(f"{hierarchy.timer_local(level)} = 0.0")
        for s in self.states:
            if s.children:
                out(f"{hierarchy.done_local(s)} = False")
                out(f"{hierarchy.outcome_local(s)} = 0.0")
            if s.history:
                out(f"{hierarchy.history_local(s)} = {s.initial}")
        if any(s.outcome and s.parent is None for s in self.states):
            out(f"{FINISHED} = 0")
        for tree in self.trees.by_state.values():
            for line in tree.init:
                out(line)


def _switch(out: Writer, leaves: list[ir.State], lo: int, hi: int, body, otherwise) -> None:
    """``body(out, leaf)`` for whichever of leaves[lo:hi] (by index) ``s`` holds, else the
    line ``otherwise`` (if any): an ``if/elif`` chain for a few, a binary tree of ``s < k``
    tests over short chains for many (O(log N) per tick, log2(N) deep)."""
    if hi - lo <= (CHAIN_STATES if (lo, hi) == (0, len(leaves)) else BUCKET_STATES):
        for i in range(lo, hi):
            with out.block(f"{'elif' if i > lo else 'if'} s == {leaves[i].index}:"):
                out.where(leaves[i].path)  # names the state `s == k` is
                body(out, leaves[i])
        if otherwise is not None:
            with out.block("else:"):
                out(otherwise)
        return
    mid = (lo + hi) // 2
    with out.block(f"if s < {leaves[mid].index}:"):
        _switch(out, leaves, lo, mid, body, otherwise)
    with out.block("else:"):
        _switch(out, leaves, mid, hi, body, otherwise)


CHAIN_STATES = 8  # up to this many states, one if/elif chain (today's fastest for few)
BUCKET_STATES = 4  # the binary tree's leaves: chains of at most this many states
CHUNK_TRANSITIONS = 64  # one state's transitions are tested in elif chains this long
FINISHED = "fin"  # the local a top-level final state sets: 1 success, 2 failure


def compile_fsm(behavior: ir.Behavior, *, events: bool = False) -> CompiledBehavior:
    fsm = behavior.fsm
    assert fsm is not None
    states = fsm.states
    machine = _Machine(fsm, events, behavior.dt)
    init = variables_init(behavior)
    machine.init_locals(init)
    first = hierarchy.default_leaves(fsm, states[fsm.initial])[0]
    if machine.trees.by_state:  # `active`, not `s`: a failing initial on_enter names it
        init(f"active = {first.index}")
    machine.enter(init, [states[fsm.initial]], None)

    tick = Writer(behavior.source)
    leaves = hierarchy.leaves(fsm)
    machine.dispatch(tick, leaves, 0, len(leaves))
    trees = machine.trees
    active = "s"
    if trees.by_state:  # what is active is a tree's leaf while a tree state runs
        active = "active"
        machine.run_trees(tick)
        init("active = s")
    functions, draws = used_functions(behavior_exprs(behavior))
    labels = [t.label for s in states for t in s.transitions] + trees.labels
    finals = any(s.outcome and s.parent is None for s in states)
    return CompiledBehavior(
        kind="fsm",
        name=behavior.name,
        names=[s.display for s in states] + trees.names,
        is_leaf=[not s.children and s.tree is None for s in states] + trees.is_leaf,
        init=init.lines,
        tick=tick.lines,
        active_local=active,
        status_local=None,
        event_labels=labels,
        event_owners=[s.display for s in states for _ in s.transitions] + trees.owners,
        functions=functions,
        draws=draws,
        reads_time=behavior.reads_time,
        sensors_read=behavior.sensors_read,
        initial_active=first.index,
        behavior=behavior,
        event_edges=[(s.display, states[t.target].display) for s in states for t in s.transitions],
        finished_local=FINISHED if finals else None,
    )
