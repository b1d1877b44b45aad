"""fsm: a whole state machine as one leaf of a tree, inline or from another file.

Validation checks the machine as a behavior of its own (``engine.compose``) and keeps
it in ``node.params["machine"]``, with the map from its locals to the instance's own
(``node.params["rename"]``). Code generation compiles the machine with the FSM code
generator, unchanged, and splices its code into the tree's tick with its locals renamed
apart: one flat loop, no call per tick.
"""

from __future__ import annotations

import re
from typing import Any, ClassVar, Literal

from pydantic import Field

from ..compile.base import DRIVE_LOCAL, ORIGIN, ORIGIN_FILE, chain_suffix, origin_part
from ..compose import ShiftedSource, leaf_chain
from ..model.compose import Included
from .base import FAILURE, RUNNING, SUCCESS, NodeKind, instance_ports

OUTCOMES = {"success": SUCCESS, "failure": FAILURE}


class MachineLeaf(Included):
    """A state machine run as a leaf: `{fsm: lab-fsm.yaml}` or `{fsm: {initial: ..., states:
    ...}}`."""

    type: Literal["fsm"] = Field("fsm", description="fsm: a state machine as a leaf.")
    fsm: str | dict[str, Any] = Field(
        description="The machine: a behavior file (kind: fsm) relative to this one, or the "
        "machine itself ({initial: ..., states: ...}, seeing this file's constants and "
        "variables)."
    )
    description: str = Field("", description="Free text about the leaf.")


def state_outcome(state: Any) -> str | None:
    """SUCCESS or FAILURE for a final state that says which (``final: success``)."""
    for value in (getattr(state, "outcome", None), getattr(state, "final", None)):
        if isinstance(value, str) and value in OUTCOMES:
            return OUTCOMES[value]
    return None


def is_inline(machine) -> bool:
    """Whether a machine leaf's machine is written inline (``fsm: {initial: ...}``): its
    source is a part of the including file, which is its ``file``, not a file of its own."""
    return isinstance(machine.source, ShiftedSource)


# What a BehaviorTree.CPP export's fsm port says of an inline machine: it has no file.
INLINE = "(inline)"


def final_states(machine) -> dict[str, list[int]]:
    """Indices of the top-level states that end the machine, by outcome."""
    out: dict[str, list[int]] = {SUCCESS: [], FAILURE: []}
    for state in machine.fsm.states:
        outcome = state_outcome(state)
        if outcome is not None and getattr(state, "parent", None) is None:
            out[outcome].append(state.index)
    return out


# The names a spliced machine shares with the tree around it: the host's contract,
# the library's functions, Python's constants. Every other name it assigns is its own.
_SHARED = frozenset({"v", "w", "st", "active", "entries", "nev", "EV", "time_", DRIVE_LOCAL})
_NAME = re.compile(r"(?<![\w.])([A-Za-z_]\w*)")
_ASSIGNED = re.compile(r"^\s*([A-Za-z_]\w*)\s*(?:\+|-|\*|/)?=(?!=)\s*(.*)$")
_ENTRIES = re.compile(r"\bentries\[(\d+)\]")
_EVENT = re.compile(r"\bEV\.append\((\d+)\)")
_ACTIVE = re.compile(r"^(\s*active = )(?:(\d+)\b)?")


def _zero(value: str) -> str:
    """The start value of a machine's own bookkeeping local, of the type it is given."""
    value = value.strip()
    if value in ("True", "False") or value.startswith("not "):
        return "False"
    return "0" if re.fullmatch(r"-?\d+", value) else "0.0"


class Machine(NodeKind):
    """Runs a whole state machine (`fsm:`, a file or inline). Entering the leaf enters the
    machine (its initial state, `t = 0`, `on_enter`); each tick the leaf runs ticks the machine
    once and returns RUNNING, or SUCCESS/FAILURE on the tick it reaches a top-level final state
    with that outcome (`final: success` / `final: failure`), which finishes the leaf. Halted,
    the machine stops where it is, without `on_exit`; the next tick enters it afresh."""

    type = "fsm"
    btcpp_element = "Action"
    category = "leaf"
    order = 92
    model = MachineLeaf
    definition = MachineLeaf
    py_trees = "no equivalent (a `Behaviour` that steps its own state machine)"
    btcpp = "no built-in equivalent (a `StatefulActionNode` stepping a state machine)"
    symbol = "⊞"
    btcpp_port_docs: ClassVar[dict[str, str]] = {
        "fsm": f"the state machine it runs: a behavior file, or {INLINE} for one written in "
        "the tree",
    }

    @staticmethod
    def sample() -> dict:
        """The smallest valid node of this kind (for the catalogue's test)."""
        return {
            "type": "fsm",
            "name": "Root",
            "fsm": {
                "initial": "Go",
                "states": {"Go": {"drive": {"linear": 0.2}}},
            },
        }

    def emit(self, c, out, node):
        from ..compile.base import CodeTooBig

        try:
            self._emit(c, out, node)
        except CodeTooBig as exc:  # located at the outermost machine leaf it is in
            exc.at = (c.behavior.source, (*(node.definition_path or node.yaml_path), "fsm"))
            raise

    def _emit(self, c, out, node):
        from ..compile.base import variables_end
        from ..compile.fsm import compile_fsm

        machine = node.params["machine"]
        compiled = compile_fsm(machine, events=c.events)
        own = variables_end(compiled)  # its variables live in the tree's init
        entry, tick = compiled.init[own:], compiled.tick
        rename = dict(node.params["rename"])
        for line in entry + tick:
            found = _ASSIGNED.match(line)
            if found and found[1] not in rename and found[1] not in _SHARED:
                rename[found[1]] = c.state(node, found[1], _zero(found[2]))
        names = [f"{node.path}/{s}" for s in compiled.names]
        first_name = c.extra_names(node, names, compiled.is_leaf)
        owners = [f"{node.path}/{owner}" for owner in compiled.event_owners]
        first_label = c.extra_labels(compiled.event_labels, owners)
        # Its origin comments name its file, and where it is included from as the tree
        # it is in sees it (run-time errors say "included from", as static ones do).
        inline = is_inline(machine)
        site = (*(node.definition_path or node.yaml_path), "fsm")
        outer = chain_suffix(leaf_chain(c.behavior.source, site, inline))
        file = machine.source.file

        # The machine entering a state (``s = 3``: its state local before renaming): the
        # shared ``active`` follows at once, so an on_enter that fails names the state
        # entered, as in the machine run alone. (A machine whose states run trees sets
        # ``active`` itself.)
        local = compiled.active_local
        entering = re.compile(rf"^(\s*){re.escape(local)} = (\d+)$") if local != "active" else None

        def splice(lines: list[str]) -> None:
            for line in lines:
                out(_rewrite(line, rename, first_name, first_label, (file, outer)))
                entered_state = entering.match(line) if entering else None
                if entered_state:  # (per transition, not per tick)
                    out(f"{entered_state[1]}active = {first_name + int(entered_state[2])}")

        # What is active: the machine's state (a private local once renamed), moved past
        # the tree's names around its tick; or, for a machine whose states run trees, the
        # shared `active`, which its code sets as it goes (``_rewrite`` moves each
        # assignment), so a failing tick names the leaf of its tree that runs.
        state = rename.get(compiled.active_local, compiled.active_local)
        entered = c.state(node, "in", "False")
        c.where(out, node)
        with out.block(f"if not {entered}:"):
            out(f"{entered} = True")
            out(f"entries[{node.index}] += 1")
            if state != "active":  # a failing initial on_enter names its state
                out(f"active = {first_name + compiled.initial_active}")
            splice(entry)
        if state != "active":
            out(f"active = {first_name} + {state}")  # a failing tick names its state
        splice(tick)
        if state != "active":
            out(f"active = {first_name} + {state}")
        finished = compiled.finished_local  # 1 or 2 once a top-level final state is in
        if finished is None:
            out("st = 0")
            return
        out(f"st = {rename.get(finished, finished)}")
        with out.block("if st:"):
            out(f"{entered} = False")  # finished: the next tick enters it afresh
        for outcome, code in ((SUCCESS, 1), (FAILURE, 2)):
            if final_states(machine)[outcome]:
                with out.block(f"if st == {code}:"):
                    c.event(out, node, f"{outcome} (final state)")

    def halt(self, c, out, node):
        out(f"{c.state(node, 'in', 'False')} = False")

    def outcomes(self, node, kids, ctx):
        machine = node.params.get("machine")
        out = {RUNNING}
        if machine is not None:
            out |= {o for o, states in final_states(machine).items() if states}
        return out

    def passes_failure(self, node, child):
        return False  # a leaf has no children

    def why_not(self, node, outcome, why):
        if outcome in (SUCCESS, FAILURE):
            return f"its machine has no final state with `final: {outcome.lower()}`"
        return None

    def title(self, node):
        return f"{self.symbol} {node.name}"

    def detail(self, node):
        machine = node.params.get("machine")
        return machine.name if machine is not None else ""

    def btcpp_ports(self, node):
        machine = node.params.get("machine")
        if machine is None:
            return {"fsm": "", **instance_ports(node)}
        return {"fsm": INLINE if is_inline(machine) else machine.file, **instance_ports(node)}


def _rewrite(
    line: str, rename: dict[str, str], first_name: int, first_label: int, where: tuple[str, str]
):
    """One line of the machine's generated code, as a line of the tree's (``where``: the
    machine's file and the origin comment's chain suffix for where it is included)."""
    stripped = line.lstrip()
    if stripped.startswith("#"):
        if stripped.startswith(ORIGIN):
            file, outer = where
            if ORIGIN_FILE not in stripped:  # in the machine's own file: name it
                line += ORIGIN_FILE + origin_part(file)
            return line + outer
        return line
    line = _ENTRIES.sub(lambda m: f"entries[{first_name + int(m[1])}]", line)
    line = _EVENT.sub(lambda m: f"EV.append({first_label + int(m[1])})", line)
    line = _shift_active(line, first_name)
    return _NAME.sub(lambda m: rename.get(m[1], m[1]), line)


def _shift_active(line: str, first_name: int) -> str:
    """An assignment of the shared ``active`` (a machine whose states run trees), in the
    tree's numbering: ``active = 2`` → ``active = 3``, ``active = s`` → ``active = 1 + s``
    (whose number a host that splices this code in turn moves again)."""
    found = _ACTIVE.match(line)
    if found is None:
        return line
    head, number, rest = found[1], found[2], line[found.end() :]
    return f"{head}{first_name + int(number)}{rest}" if number else f"{head}{first_name} + {rest}"


KINDS = [Machine()]
