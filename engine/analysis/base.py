"""What every check module shares: the check catalogue and a located-warning helper."""

from __future__ import annotations

import ast
import functools
from collections.abc import Callable, Iterator
from dataclasses import dataclass

from .. import compose, ir
from ..errors import Diagnostic
from ..expressions import Expr
from ..loader import PathKey
from ..nodes.machine import is_inline
from . import intervals

# Every static check, with a one-line summary (shown by docs and did-you-mean on ignores).
CHECKS: dict[str, str] = {
    "unreachable-state": "FSM: no path of transitions from the initial state reaches the state",
    "trap-state": "FSM: a state with no way out that is not declared final",
    "final-has-exit": "FSM: a state declared `final: true` that a transition can leave",
    "shadowed-transition": "an earlier transition (or a leaf's failure) always fires first",
    "never-true": "a condition that can never hold",
    "timer-equality": "a timer compared with `==` or `!=` to a time it never lands on",
    "command-beyond-limit": "a constant drive command beyond the robot's speed limit",
    "unused-constant": "a constant no expression uses",
    "unused-variable": "a variable (behavior-wide, or set by a hook or transition) nothing reads",
    "unreachable-child": "BT: a child its composite can never tick",
    "never-finishes": "BT: the root can never return SUCCESS or FAILURE",
    "repeat-never-done": "BT: a repeat/retry whose child can never succeed",
    "unused-leaf": "BT: a leaf definition the tree never uses",
    "unused-subtree": "BT: a subtree under `subtrees:` the tree never uses",
    "unhandled-failure": "BT: a leaf's FAILURE reaches the root and nothing recovers from it",
}


class Findings:
    """Collects warnings for one behavior, located through its source map."""

    def __init__(self, behavior: ir.Behavior) -> None:
        self.behavior = behavior
        self.items: list[Diagnostic] = []
        self._dnf: dict[int, intervals.Dnf] = {}

    def warn(self, check: str, path: PathKey, message: str, *, key: bool = False) -> None:
        assert check in CHECKS, check
        self.items.append(
            self.behavior.source.diagnostic(path, message, key=key, severity="warning", check=check)
        )

    def dnf(self, expr: Expr | None) -> intervals.Dnf:
        """The condition's conjuncts (cached per expression); [] for a missing condition."""
        if expr is None:
            return []
        found = self._dnf.get(id(expr))
        if found is None and id(expr) not in self._dnf:
            found = intervals.dnf(expr.tree)
            self._dnf[id(expr)] = found
        return found


@dataclass(frozen=True)
class Part:
    """A behavior checked on its own inside another (a state's tree, a machine leaf's
    machine), or the behavior itself."""

    behavior: ir.Behavior
    # Where it is included from, innermost first, beyond what its own map says (a machine
    # file's map knows nothing of its includer): its diagnostics end with it.
    chain: tuple[str, ...] = ()
    # The checks silenced here: its own file's `ignore:` and the enclosing parts' (the top
    # file's is the caller's, applied to every finding).
    ignore: frozenset[str] = frozenset()


def parts(behavior: ir.Behavior, outer: Part | None = None) -> Iterator[Part]:
    """The behavior, then its states' trees and its machine leaves, each with its own source
    map (a part's paths are its own): for the checks that look inside them."""
    here = Part(
        behavior,
        outer.chain if outer is not None else (),
        frozenset(behavior.ignore) | (outer.ignore if outer is not None else frozenset()),
    )
    yield here
    for state in behavior.fsm.states if behavior.fsm is not None else ():
        if state.tree is not None:  # inline: located in this part's map
            yield from parts(state.tree, here)
    for node in behavior.nodes():
        machine = node.params.get("machine")
        if machine is not None:
            site = (*(node.definition_path or node.yaml_path), "fsm")
            chain = compose.leaf_chain(behavior.source, site, is_inline(machine))
            yield from parts(machine, Part(here.behavior, (*chain, *here.chain), here.ignore))


def check_parts(
    behavior: ir.Behavior, out: Findings, check: Callable[[ir.Behavior, Findings], None]
) -> None:
    """Run ``check`` on the behavior and on each of its parts (``parts``), and add their
    findings to ``out``: each once, but for those the part silences, with its include
    chain."""
    seen = set(out.items)
    for part in parts(behavior):
        found = Findings(part.behavior)
        check(part.behavior, found)
        for d in found.items:
            if d.check in part.ignore:
                continue
            for where in part.chain:
                d = d.included_from(where)
            if d not in seen:
                seen.add(d)
                out.items.append(d)


def quote(expr: Expr) -> str:
    return f"`{expr.text}`"


def source_names(expr: Expr) -> set[str]:
    """The generated code's local names an expression reads."""
    return set(_source_names(expr.source))


@functools.lru_cache(maxsize=4096)
def _source_names(source: str) -> frozenset[str]:
    # Once per source text: big machines repeat theirs in thousands of states.
    try:
        tree = ast.parse(source, mode="eval")
    except SyntaxError:  # pragma: no cover - sources are generated by ast.unparse
        return frozenset()
    return frozenset(n.id for n in ast.walk(tree) if isinstance(n, ast.Name))
