"""Behavior coverage (``roombactl test --coverage``): which states, transitions, leaves and
leaf outcomes the specs' runs exercised, and which they never did. Code coverage, for
behaviors: a spec suite that never makes a transition fire says nothing about it."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from roombactl.engine import ir

from .runner import RunRecord, _prepare


@dataclass
class Item:
    kind: str  # state, transition, leaf, outcome
    name: str
    count: int


@dataclass
class BehaviorCoverage:
    behavior_file: str
    runs: int = 0
    items: list[Item] = field(default_factory=list)

    @property
    def exercised(self) -> int:
        return sum(1 for i in self.items if i.count)

    def to_json(self) -> dict:
        return {
            "behavior": self.behavior_file,
            "runs": self.runs,
            "exercised": self.exercised,
            "total": len(self.items),
            "items": [{"kind": i.kind, "name": i.name, "count": i.count} for i in self.items],
        }

    def __repr__(self) -> str:  # (one Item per state, leaf and transition: see items)
        return (
            f"<BehaviorCoverage of {self.behavior_file}: {self.exercised} of "
            f"{len(self.items)} items exercised over {self.runs} runs>"
        )


def behavior_coverage(records: Sequence[RunRecord], behavior_of) -> list[BehaviorCoverage]:
    """Sum entries and fired events over the runs, per behavior file (``behavior_of`` maps
    a run's task to the behavior file it ran)."""
    out: dict[str, BehaviorCoverage] = {}
    sums: dict[str, tuple[list[int], list[int], RunRecord]] = {}
    for r in records:
        key = behavior_of(r.task)
        if key not in sums:
            sums[key] = ([0] * len(r.entries), [0] * len(r.events), r)
            out[key] = BehaviorCoverage(key)
        entries, events, _ = sums[key]
        if len(entries) != len(r.entries) or len(events) != len(r.events):
            continue  # an override changed the behavior's shape: not comparable
        for i, n in enumerate(r.entries):
            entries[i] += n
        for i, n in enumerate(r.events):
            events[i] += n
        out[key].runs += 1
    for key, (entries, events, first) in sums.items():
        states, transitions = machine_parts(_prepare(key, first.task.settings).behavior)
        items = out[key].items
        for i, name in enumerate(first.names):
            if first.is_leaf[i]:  # (a state of any machine in it: its top one, a leaf's...)
                items.append(Item("state" if name in states else "leaf", name, entries[i]))
        owned = zip(first.event_labels, first.event_owners, strict=True)
        for code, (label, owner) in enumerate(owned):
            transition = transitions.get((owner, label))
            if transition is not None:
                items.append(Item("transition", transition, events[code]))
            else:
                items.append(Item("outcome", _by_path(label, owner), events[code]))
    return list(out.values())


def machine_parts(behavior: ir.Behavior, prefix: str = "") -> tuple[set[str], dict]:
    """The states of every machine in ``behavior`` (its own, its machine leaves', those in
    its states' trees), by the paths a run names them with, and their transitions: (the
    path of its state, its event label) -> its name ``SOURCE → TARGET (CONDITION)``. In a
    mixed behavior the kind of an item is known only so: a name or a label alone does not
    tell a state from a leaf, nor a transition from an outcome."""
    states: set[str] = set()
    transitions: dict[tuple[str, str], str] = {}
    for s in behavior.fsm.states if behavior.fsm is not None else ():
        source = prefix + s.display
        states.add(source)
        for t in s.transitions:
            target = prefix + behavior.fsm.states[t.target].display
            transitions[(source, t.label)] = f"{source} → {target} ({t.condition.text})"
        if s.tree is not None:
            _add(machine_parts(s.tree, f"{source}/"), states, transitions)
    for node in behavior.nodes():
        machine = node.params.get("machine")
        if machine is not None:
            _add(machine_parts(machine, f"{prefix}{node.path}/"), states, transitions)
    return states, transitions


def _add(found: tuple[set[str], dict], states: set[str], transitions: dict) -> None:
    states |= found[0]
    transitions.update(found[1])


def _by_path(label: str, owner: str) -> str:
    """An outcome named by its owner's path, as leaves are: a node's label ``NAME: WHAT``
    (two instances of one leaf share it) as ``PATH: WHAT``."""
    name, colon, what = label.partition(": ")
    return f"{owner}: {what if colon and name.isidentifier() else label}"


def render(coverages: Sequence[BehaviorCoverage]) -> list:
    from rich.table import Table
    from rich.text import Text

    tables: list = []
    for c in coverages:
        tables.append(
            Text(
                f"behavior coverage · {c.behavior_file} · {c.exercised}/{len(c.items)} "
                f"exercised over {c.runs} run{'s' * (c.runs != 1)}",
                style="bold",
            )
        )
        table = Table(box=None, padding=(0, 1))
        table.add_column("kind")
        table.add_column("name")
        table.add_column("exercised", justify="right")
        for i in c.items:
            verb = "entered" if i.kind in ("state", "leaf") else "fired"
            count = f"{verb} {i.count:,} time{'s' * (i.count != 1)}" if i.count else "never"
            style = "" if i.count else "yellow"
            table.add_row(i.kind, i.name, count, style=style)
        tables.append(table)
    return tables
