"""Unused constants and unused variables.

Constant uses come from the compiled expressions plus the parts of the file that are
folded to plain numbers before the IR (constants over constants, robot, sim, timeout
seconds) or never compiled (leaf definitions the tree does not use), which is why this
check reads the loaded data too.
"""

from __future__ import annotations

import ast
from typing import Any

from .. import ir
from ..compile.base import behavior_exprs
from ..expressions import ExpressionError, parse
from .base import Findings, source_names

_TEXT_KEYS = {"name", "description", "type", "to", "sensors", "kind"}


def check_usage(behavior: ir.Behavior, data: Any, out: Findings) -> None:
    exprs = [e for e in behavior_exprs(behavior) if e is not None]
    if isinstance(data, dict):
        _constants(behavior, data, exprs, out)
    _variables(behavior, exprs, out)


def _names_in(value: Any) -> set[str]:
    """Every name an expression-valued field mentions (nothing for non-expressions)."""
    if not isinstance(value, str):
        return set()
    try:
        tree = parse(value)
    except ExpressionError:
        return set()
    return {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}


def _scan(value: Any) -> set[str]:
    """Names in every string of a subtree, skipping keys that hold plain text or names."""
    if isinstance(value, dict):
        found: set[str] = set()
        for key, item in value.items():
            if key not in _TEXT_KEYS:
                found |= _scan(item)
        return found
    if isinstance(value, list):
        return set().union(*(_scan(v) for v in value)) if value else set()
    return _names_in(value)


def _timeout_seconds(value: Any) -> set[str]:
    found: set[str] = set()
    if isinstance(value, dict):
        if value.get("type") == "timeout":
            found |= _names_in(value.get("seconds"))
        for item in value.values():
            found |= _timeout_seconds(item)
    elif isinstance(value, list):
        for item in value:
            found |= _timeout_seconds(item)
    return found


def _constants(behavior: ir.Behavior, data: dict, exprs, out: Findings) -> None:
    raw = data.get("constants")
    if not isinstance(raw, dict):
        return
    used: set[str] = set()
    for expr in exprs:
        used |= set(expr.constants_used)
    for section in ("robot", "sim", "leaves", "variables"):
        used |= _scan(data.get(section))
    used |= _timeout_seconds(data.get("tree"))
    todo = list(used & set(raw))
    while todo:  # a used constant uses the constants its own expression names
        for name in _names_in(raw.get(todo.pop())):
            if name in raw and name not in used:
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
            assigns += state.on_enter
    for node in behavior.nodes():
        assigns += node.on_enter
    for assign in assigns:
        if assign.local in shared or assign.local in read:
            continue
        out.warn(
            "unused-variable",
            assign.path,
            f"{assign.name} is set on entry but never read",
            key=True,
        )
