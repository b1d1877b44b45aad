"""sequence and selector, with memory (the lab's) and reactive."""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import Field

from .base import (
    FAILURE,
    FAILURE_CODE,
    RUNNING,
    SUCCESS,
    SUCCESS_CODE,
    CompositeSpec,
    NodeKind,
)


class SequenceSpec(CompositeSpec):
    type: Literal["sequence"] = Field(description="sequence: children in order, with memory.")


class SelectorSpec(CompositeSpec):
    type: Literal["selector", "fallback"] = Field(
        description="selector (alias fallback): the first child that does not fail wins."
    )


class ReactiveSequenceSpec(CompositeSpec):
    type: Literal["reactive_sequence"] = Field(
        description="reactive_sequence: restarts from the first child every tick."
    )


class ReactiveSelectorSpec(CompositeSpec):
    type: Literal["reactive_selector", "reactive_fallback"] = Field(
        description="reactive_selector (alias reactive_fallback): restarts from the first "
        "child every tick."
    )


def _word(outcome: str) -> str:
    return "succeed" if outcome == SUCCESS else "fail"


class _Composite(NodeKind):
    """Shared by the four: a child returning ``go_on`` hands over to the next child within
    the same tick; ``stop`` or RUNNING is returned at once."""

    category = "composite"
    go_on: ClassVar[str]
    noun: ClassVar[str]

    @property
    def go_on_code(self) -> int:
        return SUCCESS_CODE if self.go_on == SUCCESS else FAILURE_CODE

    @property
    def stop(self) -> str:
        return FAILURE if self.go_on == SUCCESS else SUCCESS

    def outcomes(self, node, kids, ctx):
        out = set()
        for k in kids:  # child k+1 runs only after child k returned go_on
            out |= k & {self.stop, RUNNING}
            if self.go_on not in k:
                return out
        return out | {self.go_on}

    def ticked_children(self, node, kids):
        out = []
        for child, k in zip(node.children, kids, strict=True):
            out.append(child)
            if self.go_on not in k:
                break
        return out

    def blocking(self, node, kids):
        for child, k in zip(node.children[:-1], kids, strict=False):
            if self.go_on not in k:
                return child, self.go_on
        return None

    def passes_failure(self, node, child):
        if self.go_on == SUCCESS:
            return True  # a sequence fails with its child
        return node.children[-1] is child  # a selector gives the next child its turn

    def why_not(self, node, outcome, why):
        for child in node.children:
            if not why.can(child, self.go_on):
                if outcome == self.go_on:
                    return f"its child {child.name} can never {_word(self.go_on)}"
                break
        if outcome != self.go_on:
            word = {SUCCESS: "succeed", FAILURE: "fail", RUNNING: "run"}[outcome]
            return f"no child it can reach can {word}"
        return None

    def title(self, node):
        return f"{self.symbol} {node.name}"


class _Memory(_Composite):
    def emit(self, c, out, node):
        """Resume the running child; a child returning `go_on` hands over within the tick."""
        pos = c.state(node, "pos", "0")
        last = len(node.children) - 1
        for k, child in enumerate(node.children):
            with out.block(f"if {pos} == {k}:"):
                c.node(out, child)
                if k < last:
                    with out.block(f"if st == {self.go_on_code}:"):
                        out(f"{pos} = {k + 1}")
        # Finished (either way): forget the position so the next tick starts afresh.
        with out.block("if st:"):
            out(f"{pos} = 0")

    def halt(self, c, out, node):
        out(f"{c.state(node, 'pos', '0')} = 0")


class _Reactive(_Composite):
    def emit(self, c, out, node):
        """Start from the first child every tick; halt a running child we moved away from."""
        was = c.state(node, "running", "-1")  # index of the child left RUNNING last tick
        now = c.scratch(node, "at")
        out(f"{now} = 0")
        for k, child in enumerate(node.children):
            if k == 0:
                c.node(out, child)
                continue
            with out.block(f"if st == {self.go_on_code}:"):
                out(f"{now} = {k}")
                c.node(out, child)
        for k, child in enumerate(node.children):
            if k == 0:
                continue
            with out.block(f"if {was} == {k} and {now} < {k}:"):
                c.halt(out, child)
        out(f"{was} = {now} if st == 0 else -1")

    def halt(self, c, out, node):
        out(f"{c.state(node, 'running', '-1')} = -1")


class Sequence(_Memory):
    """Ticks its children in order, **resuming the child that was RUNNING** last tick. A child's
    SUCCESS hands control to the next child *within the same tick*; RUNNING returns RUNNING;
    FAILURE returns FAILURE. SUCCESS once the last child succeeds. Finished, it forgets its
    position; halted, likewise. (The lab's semantics; the default.)"""

    type = "sequence"
    btcpp_element = "Sequence"
    order = 10
    model = SequenceSpec
    go_on = SUCCESS
    noun = "sequence"
    symbol = "→"
    py_trees = "`Sequence(memory=True)`"
    btcpp = (
        "`Sequence` (it also resumes its RUNNING child and restarts once finished; "
        "`SequenceWithMemory` would keep its place after a FAILURE too)"
    )


class Selector(_Memory):
    """Like `sequence` with SUCCESS and FAILURE swapped: a child's FAILURE hands over to the next
    child in the same tick, SUCCESS returns SUCCESS, FAILURE once every child has failed.
    Resumes the RUNNING child; finished or halted, it starts from its first child again."""

    type = "selector"
    btcpp_element = "Fallback"
    aliases = ("fallback",)
    order = 11
    model = SelectorSpec
    go_on = FAILURE
    noun = "selector"
    symbol = "?"
    py_trees = "`Selector(memory=True)`"
    btcpp = "`Fallback`"


class ReactiveSequence(_Reactive):
    """Starts from the **first child every tick**, so earlier children (typically conditions) are
    re-checked each tick. If it stops at a child before the one that was RUNNING last tick, that
    child is halted."""

    type = "reactive_sequence"
    btcpp_element = "ReactiveSequence"
    order = 12
    model = ReactiveSequenceSpec
    go_on = SUCCESS
    noun = "sequence"
    symbol = "⇉"
    py_trees = "`Sequence(memory=False)`"
    btcpp = "`ReactiveSequence`"


class ReactiveSelector(_Reactive):
    """Starts from the first child every tick; a higher-priority child that now succeeds or runs
    pre-empts (halts) the lower-priority RUNNING child."""

    type = "reactive_selector"
    btcpp_element = "ReactiveFallback"
    aliases = ("reactive_fallback",)
    order = 13
    model = ReactiveSelectorSpec
    go_on = FAILURE
    noun = "selector"
    symbol = "⁇"
    py_trees = "`Selector(memory=False)`"
    btcpp = "`ReactiveFallback`"


KINDS = [Sequence(), Selector(), ReactiveSequence(), ReactiveSelector()]
