"""Diagrams of a checked behavior: Mermaid, Graphviz DOT, a terminal tree, or (trees only)
BehaviorTree.CPP v4 XML that Groot2 displays.

Display only: it reads the IR and writes text, it never decides anything about what a
behavior does. Conditions are shown as the user wrote them, transitions in declared
order (numbered), tree children in order.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator

from . import hierarchy, inputs, ir, options
from .errors import Diagnostic
from .loader import SourceMap
from .nodes import CATALOGUE

__all__ = ["FORMATS", "TREE_ONLY_FORMATS", "bt_btcpp", "render"]

FORMATS = options.GRAPH_FORMATS
TREE_ONLY_FORMATS = frozenset({"btcpp"})


def render(
    behavior: ir.Behavior, fmt: str = "mermaid", warnings: list[Diagnostic] | None = None
) -> str:
    """The diagram; what the format cannot show is added to ``warnings`` (btcpp only).
    An unknown format, or one for trees given an FSM, is an InputError naming ``format``."""
    options.choice("format", fmt, FORMATS)
    if behavior.fsm is not None:
        if fmt in TREE_ONLY_FORMATS:
            raise inputs.problem(
                "format", f"writes behavior trees (kind: bt); {behavior.file} is an fsm", value=fmt
            )
        return {"mermaid": fsm_mermaid, "dot": fsm_dot, "text": fsm_text}[fmt](behavior)
    if fmt == "btcpp":
        return bt_btcpp(behavior, warnings)
    writers = {"mermaid": bt_mermaid, "dot": bt_dot, "text": bt_text}
    return writers[fmt](behavior)


# -- labels -----------------------------------------------------------------------------------


def one_line(text: str) -> str:
    """A label's text on one line: an expression written as a YAML block (``when: |``) keeps
    its newlines, which would end a Mermaid statement or split a text line; every run of
    whitespace is one space (display only: the expression means the same)."""
    return " ".join(text.split())


def node_title(node: ir.Node) -> str:
    """The headline of a tree node, as its kind writes it (``engine.nodes``): composites
    by symbol and name (BehaviorTree.CPP / Groot style), decorators by type and parameter.
    The name is the instance's, as traces and summaries call it: a subtree whose root is a
    leaf keeps the leaf's name (its events say ``Forward: SUCCESS``) but is the instance
    ``root/patrol/Cruise``, and a leaf used twice is ``Go#2`` the second time."""
    instance = instance_name(node)
    if instance != node.name:
        node = dataclasses.replace(node, name=instance)
    return one_line(node.kind.title(node))


def instance_name(node: ir.Node) -> str:
    """The last part of the node's tree path: ``Cruise`` for a subtree instance whose
    action is ``Forward``, ``Go#2`` for the second use of ``Go`` under one parent."""
    return node.path.rsplit("/", 1)[-1]


def drive_text(drive: ir.Drive) -> str:
    return one_line(f"drive: ({drive.linear.text}, {drive.angular.text})")


def leaf_lines(node: ir.Node) -> list[str]:
    """What a leaf does, one fact a line: on enter, fail/succeed conditions, drive, hooks."""
    lines = []
    if node.on_enter:
        lines.append("on enter: " + node.on_enter.text)
    if node.when is not None:
        lines.append(f"when: {node.when.text}")
    if node.failure is not None:
        lines.append(f"fail: {node.failure.text}")
    if node.success is not None:
        lines.append(f"succeed: {node.success.text}")
    if node.each_tick:
        lines.append("each tick: " + ir.assigns_text(node.each_tick))
    if node.drive is not None:
        lines.append(drive_text(node.drive))
    if node.on_exit:
        lines.append("on exit: " + node.on_exit.text)
    if node.on_halt:
        lines.append("on halt: " + node.on_halt.text)
    return [one_line(line) for line in lines]


def state_lines(state: ir.State) -> list[str]:
    """What a state does, one fact a line, as ``leaf_lines`` a leaf's: on enter, on exit,
    drive (a transition's condition may read what on enter sets: ``t > turn_time``)."""
    lines = []
    if state.on_enter:
        lines.append("on enter: " + state.on_enter.text)
    if state.on_exit:
        lines.append("on exit: " + state.on_exit.text)
    if state.drive is not None:
        lines.append(drive_text(state.drive))
    return [one_line(line) for line in lines]


# Mermaid entity codes for the characters that would end or confuse a label; a
# stateDiagram description (``s0 --> s1: ...``, ``s0n1: ...``) runs up to the next ``:``
# or ``;``, so those too. (One pass: the codes' own ``#`` and ``;`` stay as they are.)
_MERMAID = str.maketrans({"#": "#35;", '"': "#quot;", "<": "#lt;", ">": "#gt;", "|": "#124;"})
_DESCRIPTION = str.maketrans({**_MERMAID, ord(":"): "#58;", ord(";"): "#59;"})


def _mermaid_text(text: str) -> str:
    return text.translate(_MERMAID)


def _mermaid_lines(lines: list[str]) -> str:
    """A Mermaid label of several lines (a node's title, then what it does)."""
    return "<br/>".join(_mermaid_text(line) for line in lines)


def _mermaid_description(text: str) -> str:
    return text.translate(_DESCRIPTION)


def _dot_text(text: str) -> str:
    return text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")


def _dot_lines(lines: list[str]) -> str:
    """A DOT label of several lines (a node's title, then what it does)."""
    return _dot_text("\n".join(lines))


# -- FSM --------------------------------------------------------------------------------------


def _levels(fsm: ir.Fsm) -> dict[int | None, list[ir.State]]:
    """The states of each compound state (None: the top), in order."""
    out: dict[int | None, list[ir.State]] = {None: fsm.top()}
    for s in fsm.states:
        if s.children:
            out[s.index] = [fsm.states[k] for k in s.children]
    return out


def _edges_by_level(fsm: ir.Fsm) -> dict[int | None, set[int]]:
    """Where each state's transitions are drawn: inside the deepest compound state that
    holds both ends (None: at the top)."""
    out: dict[int | None, set[int]] = {}
    for s in fsm.states:
        for tr in s.transitions:
            out.setdefault(hierarchy.domain(fsm, s, fsm.states[tr.target]), set()).add(s.index)
    return out


def _action(tr: ir.Transition) -> str:
    """A transition's ``do:`` as a statechart writes an action: `` / seq = seq + 1``."""
    return f" / {one_line(ir.assigns_text(tr.do))}" if tr.do else ""


def _edge_label(k: int, tr: ir.Transition) -> str:
    """A diagram's edge: its number among the state's transitions, condition, action."""
    return f"{k}. {one_line(tr.condition.text)}{_action(tr)}"


def _marks(fsm: ir.Fsm, s: ir.State) -> list[str]:
    marks = []
    if s.index == fsm.initial or (s.parent is not None and fsm.states[s.parent].initial == s.index):
        marks.append("initial")
    if s.outcome:
        marks.append(f"final: {s.outcome}")
    elif s.final:
        marks.append("final")
    if s.history:
        marks.append("history")
    return marks


def fsm_mermaid(behavior: ir.Behavior) -> str:
    """A stateDiagram-v2; compound states are composite states (``state s0 { ... }``),
    each transition drawn inside the deepest one that holds both its ends."""
    fsm = behavior.fsm
    assert fsm is not None
    levels, edges = _levels(fsm), _edges_by_level(fsm)
    lines = ["stateDiagram-v2"]

    def level(owner: int | None, indent: str) -> None:
        states = levels[owner]
        for s in states:
            label = _mermaid_lines([s.name, *state_lines(s)])
            lines.append(f'{indent}state "{label}" as s{s.index}')
            if s.tree is not None and s.tree.tree is not None:  # the tree it runs, inside it
                lines.extend(_tree_in_state_mermaid(s, indent))
        first = fsm.initial if owner is None else fsm.states[owner].initial
        lines.append(f"{indent}[*] --> s{first}")
        for s in states:
            if s.children:
                lines.append(f"{indent}state s{s.index} {{")
                level(s.index, indent + "    ")
                lines.append(f"{indent}}}")
        drawn = edges.get(owner, set()) | {x.index for x in states if x.final}
        for s in (fsm.states[i] for i in sorted(drawn)):
            for k, tr in enumerate(s.transitions, start=1):
                if hierarchy.domain(fsm, s, fsm.states[tr.target]) != owner:
                    continue
                label = _mermaid_description(_edge_label(k, tr))
                lines.append(f"{indent}s{s.index} --> s{tr.target}: {label}")
            if s.final and s.parent == owner:
                lines.append(f"{indent}s{s.index} --> [*]")

    level(None, "    ")
    return "\n".join(lines) + "\n"


def fsm_dot(behavior: ir.Behavior) -> str:
    """Compound states are clusters; an edge to or from one ends at the leaf it enters
    first, clipped at the cluster (``lhead``/``ltail``)."""
    fsm = behavior.fsm
    assert fsm is not None
    levels = _levels(fsm)
    nested = fsm.nested
    lines = [
        f'digraph "{_dot_text(behavior.name)}" {{',
        "    rankdir=LR;",
        *(["    compound=true;"] if nested else []),
        '    node [shape=box, style=rounded, fontname="Helvetica"];',
        '    edge [fontname="Helvetica", fontsize=10];',
        '    __start [shape=point, label=""];',
    ]

    def anchor(s: ir.State) -> str:
        return f"s{hierarchy.default_leaves(fsm, s)[0].index}"

    def level(owner: int | None, indent: str) -> None:
        for s in levels[owner]:
            if s.children:
                lines.append(f"{indent}subgraph cluster_s{s.index} {{")
                history = " (history)" if s.history else ""
                label = _dot_lines([s.name + history, *state_lines(s)])
                lines.append(f'{indent}    label="{label}";')
                lines.append(f"{indent}    style=rounded;")
                lines.append(f'{indent}    __start_s{s.index} [shape=point, label=""];')
                level(s.index, indent + "    ")
                initial = fsm.states[s.initial] if s.initial is not None else s
                lines.append(f"{indent}    __start_s{s.index} -> {anchor(initial)};")
                lines.append(f"{indent}}}")
                continue
            extra = ", peripheries=2" if s.final else ""
            label = _dot_lines([s.name, *state_lines(s)])
            lines.append(f'{indent}s{s.index} [label="{label}"{extra}];')
            if s.tree is not None and s.tree.tree is not None:  # the tree it runs, beside it
                lines.extend(_tree_in_state_dot(s, indent))

    level(None, "    ")
    start = fsm.states[fsm.initial]
    start_clip = _clip("lhead", start)
    attrs = f" [{', '.join(start_clip)}]" if start_clip else ""
    lines.append(f"    __start -> {anchor(start)}{attrs};")
    for s in fsm.states:
        for k, tr in enumerate(s.transitions, start=1):
            target = fsm.states[tr.target]
            label = _dot_text(_edge_label(k, tr))
            # An edge is clipped at a cluster only when its other end lies outside it (a
            # compound state's edge to itself or into itself stays whole: Graphviz refuses
            # to clip at a cluster holding both ends).
            tail = _clip("ltail", s) if not _within(fsm, target, s) else []
            head = _clip("lhead", target) if not _within(fsm, s, target) else []
            attrs = ", ".join([f'label="{label}"', *tail, *head])
            lines.append(f"    {anchor(s)} -> {anchor(target)} [{attrs}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _within(fsm: ir.Fsm, s: ir.State, outer: ir.State) -> bool:
    """Whether state ``s`` is ``outer`` or lies inside it."""
    return any(a.index == outer.index for a in fsm.chain(s.index))


def _clip(key: str, s: ir.State) -> list[str]:
    """The attribute clipping an edge at a compound state's cluster (none for a leaf):
    a list, so that an edge between two compound states joins both into one ``[...]``."""
    return [f"{key}=cluster_s{s.index}"] if s.children else []


def fsm_text(behavior: ir.Behavior) -> str:
    """One state a line, children indented under their compound state."""
    fsm = behavior.fsm
    assert fsm is not None
    levels = _levels(fsm)
    lines = [f"{behavior.name} (fsm)"]

    def level(owner: int | None, indent: str) -> None:
        for s in levels[owner]:
            marks = _marks(fsm, s)
            head = indent + ("▶ " if "initial" in marks else "  ") + s.name
            lines.append(head + (f"  ({', '.join(marks)})" if marks else ""))
            detail = indent + "      "
            lines.extend(detail + fact for fact in state_lines(s))
            if s.tree is not None and s.tree.tree is not None:
                lines.append(f"{detail}runs:")
                lines.extend(f"{detail}  " + line for line in bt_text(s.tree).splitlines()[1:])
            for k, tr in enumerate(s.transitions, start=1):
                condition = one_line(tr.condition.text)
                lines.append(f"{detail}{k}. {condition} → {tr.target_name}{_action(tr)}")
            if s.children:
                level(s.index, indent + "    ")

    level(None, "")
    return "\n".join(lines) + "\n"


def _tree_in_state_mermaid(state: ir.State, indent: str = "    ") -> list[str]:
    """A tree state as a Mermaid composite state holding its tree, drawn as a ``kind: bt``
    file's is (``_tree_parts``: the same labels, an included file's tree inside a
    composite named after it, a machine leaf as a composite of its states with their
    numbered transitions), in stateDiagram's words: a tree edge into an included tree
    ends at its composite, whose ``[*]`` is the included root (a transition cannot enter
    another composite's state)."""
    assert state.tree is not None and state.tree.tree is not None
    prefix = f"s{state.index}"

    def entry(node: ir.Node) -> str:  # where an edge to ``node`` ends
        return f"{prefix}{'c' if node.params.get('included') else 'n'}{node.index}"

    def pad(depth: int) -> str:
        return indent + "    " * (depth + 1)

    out = [f"{indent}state {prefix} {{"]
    # The transitions of each open composite (the state's, then its included files'),
    # written before it closes: where both their ends are.
    edges = [[f"[*] --> {entry(state.tree.tree)}"]]
    for step, node, depth in _tree_parts(state.tree.tree):
        own = f"{prefix}n{node.index}"
        if step == "close":
            out.extend(pad(depth + 1) + edge for edge in edges.pop())
            out.append(pad(depth) + "}")
        elif step == "open":
            included = _mermaid_text(node.params["included"])
            out.append(f'{pad(depth)}state "{included}" as {entry(node)}')
            out.append(f"{pad(depth)}state {entry(node)} {{")
            edges.append([f"[*] --> {own}"])
        elif node.params.get("machine") is not None:
            out.append(f'{pad(depth)}state "{_mermaid_text(node_title(node))}" as {own}')
            out.extend(_machine_state_diagram(node.params["machine"].fsm, own, pad(depth)))
        else:
            out.append(f'{pad(depth)}state "{_mermaid_label(node)}" as {own}')
            edges[-1] += [f"{own} --> {entry(child)}" for child in node.children]
    out.extend(pad(0) + edge for edge in edges.pop())
    out.append(f"{indent}}}")
    return out


def _machine_state_diagram(fsm: ir.Fsm, own: str, indent: str) -> list[str]:
    """A machine leaf's states and numbered transitions, as bt_mermaid draws them, as a
    stateDiagram composite."""
    inner = indent + "    "
    out = [f"{indent}state {own} {{"]
    out += [
        f'{inner}state "{_mermaid_lines([st.name, *state_lines(st)])}" as {own}s{st.index}'
        for st in fsm.states
    ]
    out.append(f"{inner}[*] --> {own}s{fsm.initial}")
    for st in fsm.states:
        for k, tr in enumerate(st.transitions, start=1):
            label = _mermaid_description(_edge_label(k, tr))
            out.append(f"{inner}{own}s{st.index} --> {own}s{tr.target}: {label}")
    out.append(f"{indent}}}")
    return out


def _tree_in_state_dot(state: ir.State, indent: str = "    ") -> list[str]:
    """A tree state's tree as a DOT cluster named after the state, drawn as a ``kind: bt``
    file's tree is (``_tree_dot``)."""
    assert state.tree is not None and state.tree.tree is not None
    inner = indent + "    "
    # Cluster names are global in DOT: "runs" keeps it apart from a compound state's.
    out = [
        f"{indent}subgraph cluster_s{state.index}_runs {{",
        f'{inner}label="{_dot_text(state.name)} runs"; style=dashed;',
        f"{inner}node [style=solid];",  # (as in a tree's graph: the FSM's nodes are rounded)
    ]
    nodes, edges = _tree_dot(state.tree.tree, f"s{state.index}", inner)
    out += [*nodes, *edges, f"{indent}}}"]
    root = state.tree.tree.index
    out.append(f"{indent}s{state.index} -> s{state.index}n{root} [style=dotted, arrowhead=none];")
    return out


# -- BT ---------------------------------------------------------------------------------------


def _tree_parts(tree: ir.Node) -> Iterator[tuple[str, ir.Node, int]]:
    """A tree in drawing order, with the clusters of its included files around their
    nodes, for every diagram of a tree: ``("open", root, depth)`` opens the cluster of the
    file included at ``root``, ``("node", node, depth)`` draws a node, ``("close", root,
    depth)`` ends the cluster opened at ``root``; ``depth``: how many clusters are open
    around it (outside the one it opens or closes)."""
    opened: list[ir.Node] = []
    for node in tree.walk():
        while opened and not _inside(node, opened[-1]):
            root = opened.pop()
            yield "close", root, len(opened)
        if node.params.get("included"):  # a subtree from another file: a cluster
            yield "open", node, len(opened)
            opened.append(node)
        yield "node", node, len(opened)
    while opened:
        root = opened.pop()
        yield "close", root, len(opened)


def _mermaid_label(node: ir.Node) -> str:
    """A tree node's Mermaid label: its title, then what it does (a leaf), a line each."""
    return _mermaid_lines([node_title(node), *leaf_lines(node)])


def bt_mermaid(behavior: ir.Behavior) -> str:
    tree = behavior.tree
    assert tree is not None
    lines = ["flowchart TD"]
    edges: list[str] = []
    for step, node, depth in _tree_parts(tree):
        pad = "    " * (depth + 1)
        if step == "close":
            lines.append(pad + "end")
            continue
        if step == "open":
            included = _mermaid_text(node.params["included"])
            lines.append(f'{pad}subgraph c{node.index}["{included}"]')
            continue
        machine = node.params.get("machine")
        if machine is not None:  # a state machine as a leaf: a composite of its states
            lines.append(f'{pad}subgraph n{node.index}["{_mermaid_text(node_title(node))}"]')
            lines.append(f"{pad}    direction LR")
            for st in machine.fsm.states:
                label = _mermaid_lines([st.name, *state_lines(st)])
                lines.append(f'{pad}    n{node.index}s{st.index}(["{label}"])')
            lines.append(f"{pad}end")
            lines.append(f"{pad}n{node.index}i(( )) --> n{node.index}s{machine.fsm.initial}")
            for st in machine.fsm.states:
                for k, tr in enumerate(st.transitions, start=1):
                    label = _mermaid_text(_edge_label(k, tr))
                    edges.append(
                        f'    n{node.index}s{st.index} -->|"{label}"| n{node.index}s{tr.target}'
                    )
            continue
        text = _mermaid_label(node)
        if node.type == "action":
            shape = f'("{text}")'
        elif node.type == "condition":
            shape = f'(["{text}"])'
        elif node.kind.category == "decorator":
            shape = '{{"' + text + '"}}'
        else:
            shape = f'["{text}"]'
        lines.append(f"{pad}n{node.index}{shape}")
        for child in node.children:
            edges.append(f"    n{node.index} --> n{child.index}")
    return "\n".join(lines + edges) + "\n"


def _inside(node: ir.Node, root: ir.Node) -> bool:
    """Is ``node`` in ``root``'s subtree? (Tree paths nest: root/a/b is in root/a.)"""
    return node is root or node.path.startswith(root.path + "/")


def bt_dot(behavior: ir.Behavior) -> str:
    tree = behavior.tree
    assert tree is not None
    lines = [
        f'digraph "{_dot_text(behavior.name)}" {{',
        "    ordering=out;",
        '    node [fontname="Helvetica"];',
    ]
    nodes, edges = _tree_dot(tree, "", "    ")
    return "\n".join([*lines, *nodes, *edges, "}"]) + "\n"


def _tree_dot(tree: ir.Node, prefix: str, indent: str) -> tuple[list[str], list[str]]:
    """A tree's DOT statements, its nodes (in the clusters of its included files and
    machine leaves) and its edges, at ``indent``; every id starts with ``prefix`` (a
    state's tree: ``s1``), which keeps a state's tree apart from another's."""
    lines: list[str] = []
    edges: list[str] = []
    for step, node, depth in _tree_parts(tree):
        pad = indent + "    " * depth
        own = f"{prefix}n{node.index}"
        if step == "close":
            lines.append(pad + "}")
            continue
        if step == "open":
            lines.append(f"{pad}subgraph cluster_{prefix}c{node.index} {{")
            lines.append(f'{pad}    label="{_dot_text(node.params["included"])}"; style=dashed;')
            continue
        machine = node.params.get("machine")
        if machine is not None:  # a state machine as a leaf: a cluster of its states
            lines.append(f"{pad}subgraph cluster_{own} {{")
            lines.append(f'{pad}    label="{_dot_text(node_title(node))}"; style=rounded;')
            lines.append(f'{pad}    {own} [shape=point, label=""];')
            for st in machine.fsm.states:
                state_label = _dot_lines([st.name, *state_lines(st)])
                lines.append(
                    f'{pad}    {own}s{st.index} [shape=box, style=rounded, label="{state_label}"];'
                )
            lines.append(f"{pad}}}")
            edges.append(f"{indent}{own} -> {own}s{machine.fsm.initial};")
            for st in machine.fsm.states:
                for k, tr in enumerate(st.transitions, start=1):
                    label = _dot_text(_edge_label(k, tr))
                    edges.append(
                        f"{indent}{own}s{st.index} -> {own}s{tr.target} "
                        f'[label="{label}", constraint=false];'
                    )
            continue
        label = _dot_lines([node_title(node), *leaf_lines(node)])
        if node.type == "action":
            attrs = "shape=box, style=rounded"
        elif node.type == "condition":
            attrs = "shape=ellipse"
        elif node.kind.category == "composite":
            attrs = "shape=box"
        else:
            attrs = "shape=hexagon"
        lines.append(f'{pad}{own} [{attrs}, label="{label}"];')
        for child in node.children:
            edges.append(f"{indent}{own} -> {prefix}n{child.index};")
    return lines, edges


def bt_text(behavior: ir.Behavior) -> str:
    """A unicode tree in the manner of py_trees' ``unicode_tree``."""
    tree = behavior.tree
    assert tree is not None
    lines = [f"{behavior.name} (bt)"]

    def walk(node: ir.Node, prefix: str, last: bool, top: bool) -> None:
        branch = "" if top else ("└── " if last else "├── ")
        facts = leaf_lines(node)
        lines.append(prefix + branch + node_title(node))
        inner = prefix + ("" if top else ("    " if last else "│   "))
        detail = inner + ("│   " if node.children else "")
        for fact in facts:
            lines.append(detail + fact)
        machine = node.params.get("machine")
        if machine is not None:  # the machine's states, as `graph` draws an FSM
            lines.extend(inner + "  " + line for line in fsm_text(machine).splitlines()[1:])
        for k, child in enumerate(node.children):
            walk(child, inner, k == len(node.children) - 1, False)

    walk(tree, "", True, True)
    return "\n".join(lines) + "\n"


# -- BehaviorTree.CPP v4 XML ----------------------------------------------------------------
#
# Each kind names its element and its ports (``NodeKind.btcpp_element``, ``btcpp_ports``;
# docs/nodes.md gives the mapping and where the semantics differ). A leaf is written as
# Groot2 writes it, an element named by its ID with a port per parameter
# (<MoveForward failure="bumper" .../>),
# and declared once as <Action ID=...> or <Condition ID=...> in <TreeNodesModel>, which
# tells BehaviorTree.CPP and Groot2 its kind and ports. (The explicit form, <Action ID=...>
# inside the tree, is refused by BehaviorTree.CPP 4 under reactive nodes.) Expressions are
# written as the user wrote them.


# Node IDs BehaviorTree.CPP 4 builds in: a leaf named like one is written in the explicit
# form (<Action ID="Sleep" .../>), so that it is not taken for the built-in.
_BTCPP_BUILTINS = frozenset(
    {kind.btcpp_element for kind in CATALOGUE if not kind.btcpp_custom}
    | {
        "Action", "AlwaysFailure", "AlwaysSuccess", "BehaviorTree", "Condition", "Control",
        "Decorator", "Delay", "IfThenElse", "KeepRunningUntilFailure", "LoopBool",
        "LoopDouble", "LoopInt", "LoopString", "Parallel", "ParallelAll", "Precondition",
        "ReactiveSequence", "RunOnce", "Script", "ScriptCondition", "SequenceWithMemory",
        "SetBlackboard", "SkipUnlessUpdated", "Sleep", "SubTree", "Switch2", "Switch3",
        "Switch4", "Switch5", "Switch6", "TreeNodesModel", "UnsetBlackboard",
        "WaitValueUpdate", "WasEntryUpdated", "WhileDoElse",
    }
)  # fmt: skip

# What each leaf port means, for Groot2's node palette.
_PORT_DOCS = {
    "on_enter": "assignments (and a drive) applied once, when the leaf is entered",
    "when": "SUCCESS while this holds, FAILURE otherwise",
    "failure": "FAILURE as soon as this holds",
    "success": "SUCCESS as soon as this holds",
    "each_tick": "assignments evaluated on every tick the leaf returns RUNNING, before its drive",
    "linear": "linear speed command (m/s) while RUNNING",
    "angular": "angular speed command (rad/s) while RUNNING",
    "on_exit": "assignments (and a drive) applied on the tick the leaf finishes",
    "on_halt": "assignments (and a drive) applied when a parent halts the leaf while RUNNING",
    # an instance of another file (a machine leaf, an included leaf): engine.nodes.base
    "with": "overrides of its file's constants, as written (CLEAN_TIME = 20)",
    "remap": "its file's variables bound to this file's, as written (escapes = bumps)",
}


_CUSTOM_PORT_DOCS = {port: doc for kind in CATALOGUE for port, doc in kind.btcpp_port_docs.items()}


def _leaf_id(node: ir.Node) -> str:
    return node.definition or node.name


def bt_btcpp(behavior: ir.Behavior, warnings: list[Diagnostic] | None = None) -> str:
    """The tree as BehaviorTree.CPP v4 XML (``BTCPP_format="4"``), with a TreeNodesModel
    declaring every leaf ID, its kind and its ports, and every node kind BehaviorTree.CPP
    does not build in (cooldown), which a C++ user registers under that ID. Each use of a
    ``subtrees:`` entry is a ``<SubTree>``, and so is an included tree whose include has
    ``with:`` or ``remap:`` and that is not one plain leaf (see ``_subtree_ports``): the
    validator marks them with an ir.Binding; what a SubTree cannot carry is added to
    ``warnings``."""
    import xml.etree.ElementTree as ET

    tree = behavior.tree
    assert tree is not None
    root = ET.Element("root", BTCPP_format="4", main_tree_to_execute=behavior.name)
    body = ET.SubElement(root, "BehaviorTree", ID=behavior.name)
    models: dict[str, tuple[str, list[str]]] = {}
    # Each SubTree's definition by ID, as text: instances written alike share one. The
    # main tree's ID and "root" (which BehaviorTree.CPP reserves) are taken. A subtrees:
    # entry's ID is the name the user wrote; the NAME_k made for another tree of a name
    # (an include's, a second file's entry) skips every such name, found first.
    definitions: dict[str, str | None] = dict.fromkeys((behavior.name, "root", "Root"))
    written = {b.file_name for n in tree.walk() for b in n.params.get("bindings", []) if b.subtree}

    def subtree(node: ir.Node, binding: ir.Binding, parent: ET.Element, bound: int) -> None:
        definition = ET.Element("BehaviorTree")
        add(node, definition, bound + 1)
        text = ET.tostring(definition, "unicode")

        def free(tree_id: str, own: bool) -> bool:
            if tree_id in definitions:
                return definitions[tree_id] == text  # (instances written alike share it)
            return own or tree_id not in written

        tree_id, k = binding.file_name, 1
        while not free(tree_id, binding.subtree and k == 1):
            k += 1
            tree_id = f"{binding.file_name}_{k}"
        if tree_id not in definitions:
            definitions[tree_id] = text
            definition.set("ID", tree_id)
            root.append(definition)
        ports = _subtree_ports(binding, behavior.source, warnings)
        name = _bound_name(node, bound)
        ET.SubElement(parent, "SubTree", {"ID": tree_id, "name": name, **ports})

    def add(node: ir.Node, parent: ET.Element, bound: int = 0) -> None:
        bindings = node.params.get("bindings", [])
        if bound < len(bindings):  # an include, outermost first: a SubTree around the rest
            subtree(node, bindings[bound], parent, bound)
            return
        tag = node.kind.btcpp_element
        ports = {port: one_line(value) for port, value in node.kind.btcpp_ports(node).items()}
        name = _bound_name(node, bound)  # as traces and the other formats call it
        if not node.is_leaf:
            element = ET.SubElement(parent, tag, {"name": name, **ports})
            if node.kind.btcpp_custom:  # not built in: declared, so Groot2 knows its ports
                models.setdefault(tag, (node.kind.btcpp_custom, list(ports)))
        else:
            leaf_id = _leaf_id(node)
            known = models.setdefault(leaf_id, (tag, []))[1]
            known += [p for p in ports if p not in known]
            if leaf_id in _BTCPP_BUILTINS:
                element = ET.SubElement(parent, tag, {"ID": leaf_id, "name": name, **ports})
            else:
                element = ET.SubElement(parent, leaf_id, {"name": name, **ports})
        for child in node.children:
            add(child, element)

    add(tree, body)
    model = ET.SubElement(root, "TreeNodesModel")
    for leaf_id, (tag, ports) in models.items():
        entry = ET.SubElement(model, tag, ID=leaf_id)
        for port in ports:
            doc = _PORT_DOCS.get(port) or _CUSTOM_PORT_DOCS[port]
            ET.SubElement(entry, "input_port", name=port, type="std::string").text = doc
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, "unicode") + "\n"


def _bound_name(node: ir.Node, bound: int) -> str:
    """The name of ``node`` inside the definitions of its first ``bound`` SubTrees: the
    instance's, as traces call it, at the top; inside a definition, the name the included
    file gives it (the SubTree element carries the instance's), so that instances of one
    file written alike share one definition."""
    if not bound:
        return instance_name(node)
    return node.params["bindings"][bound - 1].own_name


def _subtree_ports(
    binding: ir.Binding, source: SourceMap, warnings: list[Diagnostic] | None
) -> dict[str, str]:
    """A SubTree's ports, as BehaviorTree.CPP remaps a subtree's blackboard: ``with:``
    sets the included file's constant to the value as written (``BACK_TIME="0.2"``),
    ``remap:`` points its variable at this file's (``escapes="{bumps}"``). A name
    BehaviorTree.CPP refuses as a port (it must start with a letter; ``name`` and ``ID``
    are the element's own) cannot be written: a warning located at it says so."""
    pairs = [("with", k, one_line(str(v))) for k, v in binding.with_.items()]
    pairs += [("remap", k, "{" + v + "}") for k, v in binding.remap.items()]
    ports = {}
    for key, port, value in pairs:
        if port[:1].isalpha() and port not in ("name", "ID"):
            ports[port] = value
        elif warnings is not None:
            message = (
                f"BehaviorTree.CPP takes no SubTree port named {port!r} (a port name starts "
                "with a letter and is not name or ID): the XML leaves it out"
            )
            at = (*binding.path, key, port)
            found = source.diagnostic(at, message, key=True, severity="warning")
            # Once, however often its file is included (as validation reports it).
            if all(d.finding != found.finding for d in warnings):
                warnings.append(found)
    return ports
