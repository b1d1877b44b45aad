"""Behavior-tree checks, driven by the outcome inference of outcomes.py."""

from __future__ import annotations

from .. import ir
from . import intervals
from .base import Findings, quote
from .outcomes import FAILURE, SUCCESS, Inference, infer


def check_bt(behavior: ir.Behavior, out: Findings) -> None:
    tree = behavior.tree
    assert tree is not None
    result = infer(tree, behavior.dt, out.dnf)
    why = _Why(result, behavior.dt, out)
    _never_true(behavior, out)
    _unreachable_children(tree, result, why, out)
    if SUCCESS not in result.outcomes[tree.index] and FAILURE not in result.outcomes[tree.index]:
        out.warn(
            "never-finishes",
            tree.yaml_path,
            f"the tree never finishes: its root {tree.name} can only return "
            f"{result.text(tree)} ({why.no_finish(tree)}); if that is intended, say so with "
            "`ignore: {never-finishes: <reason>}`",
        )
    for node in tree.walk():
        if node.index in result.reachable:
            node.kind.findings(node, why, out.warn)
    _unused_leaves(behavior, out)
    _unhandled_failures(tree, result, out)


class _Why:
    """Short explanations of why a node can never return an outcome; each kind refines
    them for itself (``NodeKind.why_not``)."""

    def __init__(self, result: Inference, dt: float, out: Findings) -> None:
        self.result, self.dt, self.out = result, dt, out
        self.dnf = out.dnf

    def can(self, node: ir.Node, outcome: str) -> bool:
        return self.result.can(node, outcome)

    def text(self, node: ir.Node) -> str:
        return self.result.text(node)

    def no(self, node: ir.Node, outcome: str) -> str:
        found = node.kind.why_not(node, outcome, self)
        return found if found is not None else f"it can only return {self.result.text(node)}"

    def no_finish(self, node: ir.Node) -> str:
        return node.kind.why_never_finishes(node, self)


def _word(outcome: str) -> str:
    return "succeed" if outcome == SUCCESS else "fail"


def _never_true(behavior: ir.Behavior, out: Findings) -> None:
    seen = set()
    for node in behavior.leaves():
        checks = [
            ("failure", node.failure, "never fails"),
            ("success", node.success, "never succeeds"),
            ("when", node.when, "always fails"),
        ]
        for key, cond, effect in checks:
            where = (*node.definition_path, key)
            if cond is None or where in seen:
                continue
            seen.add(where)
            if intervals.never_true(out.dnf(cond)):
                out.warn(
                    "never-true",
                    where,
                    f"{quote(cond)} can never be true, so {node.name} {effect}",
                )
            elif (
                key == "success"
                and node.failure is not None
                and intervals.pre_empted(out.dnf(cond), [out.dnf(node.failure)], behavior.dt)
                is not None
            ):
                out.warn(
                    "shadowed-transition",
                    where,
                    f"{quote(cond)} never decides: the failure condition {quote(node.failure)} "
                    f"is checked first and always holds by then, so {node.name} never succeeds",
                )


def _unreachable_children(node: ir.Node, result: Inference, why: _Why, out: Findings) -> None:
    if node.index not in result.reachable:
        return  # its parent's warning covers the whole subtree
    blocked = node.kind.blocking(node, result.kids(node))
    if blocked is not None:
        blocker, needed = blocked
        rest = node.children[node.children.index(blocker) + 1 :]
        noun = getattr(node.kind, "noun", node.base_type)
        for child in rest:
            out.warn(
                "unreachable-child",
                child.yaml_path,
                f"{child.name} is never ticked: in {noun} {node.name}, {blocker.name} before "
                f"it can never {_word(needed)} ({why.no(blocker, needed)})",
            )
    for child in node.children:
        _unreachable_children(child, result, why, out)


def _unused_leaves(behavior: ir.Behavior, out: Findings) -> None:
    used = {n.definition for n in behavior.nodes() if n.definition}
    for name, path in behavior.leaf_definitions.items():
        if name not in used:
            out.warn(
                "unused-leaf",
                path,
                f"leaf {name} is defined but the tree never uses it",
                key=True,
            )


def _unhandled_failures(tree: ir.Node, result: Inference, out: Findings) -> None:
    """A leaf failure nothing recovers from restarts the tree. When the failure does not
    depend on the leaf's timer (a sensor, say), the restarted tree meets the same leaf
    and fails again at once, every tick. No leaf's per-tick drive runs then; only the
    leaf each restart enters first may command the robot, through its on_enter drive.
    That is the lab report's all-sequence tree, pinned against a wall."""
    parents: dict[int, ir.Node] = {}
    for node in tree.walk():
        for child in node.children:
            parents[child.index] = node
    first = tree
    while first.children:  # what a restarted tree enters first
        first = first.children[0]
    entry_drive = first.on_enter.drive if first.type == "action" else None
    if entry_drive is None:
        command = "and no leaf drives, so the robot keeps its last command"
    else:
        command = (
            f"and each restart enters {first.name}, whose on_enter drive commands "
            f"({entry_drive.linear.text}, {entry_drive.angular.text}) on every tick"
        )
    for leaf in tree.walk():
        if (
            leaf.type != "action"
            or leaf.failure is None
            or leaf.index not in result.reachable
            or not result.can(leaf, FAILURE)
            or intervals.uses_timer(leaf.failure.tree)
        ):
            continue
        chain, node = [leaf.name], leaf
        while node.index in parents:
            parent = parents[node.index]
            if not parent.kind.passes_failure(parent, node):
                break
            chain.append(parent.name)
            node = parent
        else:
            out.warn(
                "unhandled-failure",
                (*leaf.definition_path, "failure"),
                f"when {quote(leaf.failure)} holds, {leaf.name} fails and nothing recovers: "
                f"the failure reaches the root ({' → '.join(chain)}), the tree restarts and "
                f"fails again on every tick while it holds, {command}; a selector above it "
                "could run a recovery branch",
            )
