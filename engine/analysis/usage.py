"""Unused constants and unused variables.

Constant uses come from validation, which records every constant a field names, folded
numbers (robot, sim, timeout seconds) and leaf definitions the tree never uses included,
and which constants each constant's own expression names.
"""

from __future__ import annotations

from .. import ir
from ..ir import behavior_exprs, machine_leaves
from .base import Findings, source_names


def check_usage(behavior: ir.Behavior, out: Findings) -> None:
    _constants(behavior, out)
    _variables(behavior, read_locals(behavior), out)


def read_locals(behavior: ir.Behavior) -> set[str]:
    """The behavior's locals some expression reads. A machine leaf's expressions name the
    machine's own locals: read through the leaf's map to this behavior's (an included
    machine's variables are renamed apart, ``engine.compose``)."""
    read: set[str] = set()
    for expr in behavior_exprs(behavior, machines=False):
        if expr is not None:
            read |= source_names(expr)
    for node in machine_leaves(behavior):
        rename = node.params["rename"]
        read |= {rename.get(name, name) for name in read_locals(node.params["machine"])}
    return read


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


def _variables(behavior: ir.Behavior, read: set[str], out: Findings) -> None:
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
