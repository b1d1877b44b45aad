"""Unused constants and unused variables.

Constant uses come from validation, which records every constant a field names, folded
numbers (robot, sim, timeout seconds) and leaf definitions the tree never uses included,
and which constants each constant's own expression names.
"""

from __future__ import annotations

from .. import ir
from ..ir import behavior_exprs
from .base import Findings, source_names


def check_usage(behavior: ir.Behavior, out: Findings) -> None:
    exprs = [e for e in behavior_exprs(behavior) if e is not None]
    _constants(behavior, out)
    _variables(behavior, exprs, out)


def _constants(behavior: ir.Behavior, out: Findings) -> None:
    used = set(behavior.constants_used)
    todo = list(used)
    while todo:  # a used constant uses the constants its own expression names
        for name in behavior.constant_deps.get(todo.pop(), ()):
            if name not in used:
                used.add(name)
                todo.append(name)
    for name in behavior.constants:
        if name not in used:
            out.warn(
                "unused-constant",
                behavior.constant_paths.get(name, ("constants", name)),
                f"constant {name} is never used",
                key=True,
            )


def _variables(behavior: ir.Behavior, exprs, out: Findings) -> None:
    read: set[str] = set()
    for expr in exprs:
        read |= source_names(expr)
    shared = {a.local for a in behavior.variables}
    for assign in behavior.variables:
        if assign.local not in read:
            out.warn(
                "unused-variable",
                assign.path,
                f"variable {assign.name} is never read",
                key=True,
            )
    assigns: list[ir.Assign] = []
    if behavior.fsm is not None:
        for state in behavior.fsm.states:
            assigns += state.on_enter.assigns + state.on_exit.assigns
            assigns += [a for t in state.transitions for a in t.do]
    for node in behavior.nodes():
        for hook in node.hooks():
            assigns += hook.assigns
        assigns += node.each_tick
    for assign in assigns:
        if assign.local in shared or assign.local in read:
            continue
        out.warn(
            "unused-variable",
            assign.path,
            f"{assign.name} is set but never read",
            key=True,
        )
