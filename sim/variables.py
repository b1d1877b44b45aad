"""Which variable a bare name reads outside the behavior: ``--vars`` and specs.

A behavior's own variables (its ``variables:``) are read by their names. An included
instance's variables that no ``remap:`` binds stay private to it (docs/format.md); by
name, one is read only when the file has no variable of that name and no other instance
has one. A name private to several instances is ambiguous: an error that names their
paths, never one of them picked silently (the last instance, as a plain dict would).

A state's or leaf's own variables (assigned in its hooks, ``on_enter``, ``on_exit``,
``on_halt``, and not declared) are read by their names too, when one state or leaf
definition assigns that name: the lab FSM's ``turn_time``, Rotate's.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field

from roombactl.engine import ir
from roombactl.engine.loader import PathKey


@dataclass
class ReadableVariables:
    locals: dict[str, str] = field(default_factory=dict)  # name -> the loop's local
    ambiguous: dict[str, str] = field(default_factory=dict)  # name -> why it cannot be read


def readable_variables(behavior: ir.Behavior) -> ReadableVariables:
    out = ReadableVariables()
    private: dict[str, list[ir.Assign]] = {}
    for a in behavior.variables:
        if tuple(a.path) == ("variables", a.name):  # the file's own
            out.locals[a.name] = a.local
        else:
            private.setdefault(a.name, []).append(a)
    for name, found in private.items():
        if name in out.locals:
            continue
        if len(found) == 1:
            out.locals[name] = found[0].local
            continue
        owners, machines = list(_owners(behavior)), _machine_owners(behavior)
        paths = ", ".join(machines.get(a.local) or _instance(owners, a.path[:-2]) for a in found)
        out.ambiguous[name] = (
            f"is private to each of {len(found)} instances ({paths}), so the name alone "
            f"is ambiguous; to read one, remap: it to a variable of {behavior.file}"
        )
    return out


@dataclass(frozen=True)
class StateVariable:
    local: str  # the loop's local
    owners: tuple[int, ...]  # the active codes (``entries`` indices) of those assigning it
    shown: tuple[str, ...]  # their names, as traces show them


@dataclass
class StateVariables:
    found: dict[str, StateVariable] = field(default_factory=dict)
    ambiguous: dict[str, str] = field(default_factory=dict)  # name -> why it cannot be read


def state_variables(behavior: ir.Behavior, wide: ReadableVariables) -> StateVariables:
    """The variables the top-level states' (a tree's leaves') own hooks assign, but for
    the names ``wide`` (readable_variables) reads or refuses. A name that two definitions
    assign is two variables: ambiguous. A leaf definition run by two tree nodes assigns
    one variable: both nodes own it."""
    assigned: dict[str, dict[str, dict[int, str]]] = {}  # name -> local -> {code: shown}
    owners = behavior.fsm.states if behavior.fsm is not None else behavior.leaves()
    for owner in owners:
        shown = owner.display if isinstance(owner, ir.State) else owner.path
        hooks = [owner.on_enter, getattr(owner, "on_exit", None), getattr(owner, "on_halt", None)]
        for hook in hooks:
            for a in hook.assigns if hook is not None else ():
                assigned.setdefault(a.name, {}).setdefault(a.local, {})[owner.index] = shown
    out = StateVariables()
    for name, by_local in assigned.items():
        if name in wide.locals or name in wide.ambiguous:
            continue
        if len(by_local) == 1:
            ((local, codes),) = by_local.items()
            out.found[name] = StateVariable(local, tuple(codes), tuple(codes.values()))
            continue
        shown = ", ".join(next(iter(codes.values())) for codes in by_local.values())
        kind = "states" if behavior.fsm is not None else "leaves"
        out.ambiguous[name] = (
            f"is a variable of each of {len(by_local)} {kind} ({shown}), so the name alone "
            "is ambiguous; to read one, give them different names"
        )
    return out


def _owners(behavior: ir.Behavior, prefix: str = "") -> Iterator[tuple[PathKey, str]]:
    """(where in the files, shown path) of every tree node, a state's tree's included."""
    for node in behavior.nodes():
        yield tuple(node.yaml_path), f"{prefix}{node.path}"
    for state in behavior.fsm.states if behavior.fsm is not None else ():
        if state.tree is not None:
            yield from _owners(state.tree, f"{prefix}{state.display}/")


def _machine_owners(behavior: ir.Behavior, prefix: str = "") -> dict[str, str]:
    """The local of each machine leaf's variable -> the leaf's shown path (a machine leaf
    has no tree nodes of its own to find it by: its locals are renamed by the leaf)."""
    out: dict[str, str] = {}
    for node in behavior.nodes():
        if node.params.get("machine") is not None:
            out.update(dict.fromkeys(node.params["rename"].values(), f"{prefix}{node.path}"))
    for state in behavior.fsm.states if behavior.fsm is not None else ():
        if state.tree is not None:
            out.update(_machine_owners(state.tree, f"{prefix}{state.display}/"))
    return out


def _instance(owners: list[tuple[PathKey, str]], prefix: PathKey) -> str:
    """The shown path of the instance whose file sits at ``prefix`` (its outermost node)."""
    inside = [(len(where), shown) for where, shown in owners if where[: len(prefix)] == prefix]
    return min(inside)[1] if inside else "an included instance"
