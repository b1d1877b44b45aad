"""Diagrams of a checked behavior: Mermaid, Graphviz DOT, a terminal tree, or (trees only)
BehaviorTree.CPP v4 XML that Groot2 displays.

Display only: it reads the IR and writes text, it never decides anything about what a
behavior does. Conditions are shown as the user wrote them, transitions in declared
order (numbered), tree children in order.
"""

from __future__ import annotations

from . import ir
from .nodes import CATALOGUE

__all__ = ["FORMATS", "TREE_ONLY_FORMATS", "bt_btcpp", "render"]

FORMATS = ("mermaid", "dot", "text", "btcpp")
TREE_ONLY_FORMATS = frozenset({"btcpp"})


def render(behavior: ir.Behavior, fmt: str = "mermaid") -> str:
    if fmt not in FORMATS:
        raise ValueError(f"unknown format {fmt!r}; use one of {', '.join(FORMATS)}")
    if behavior.fsm is not None:
        if fmt in TREE_ONLY_FORMATS:
            raise ValueError(
                f"--format {fmt} writes behavior trees (kind: bt); {behavior.file} is an fsm"
            )
        return {"mermaid": fsm_mermaid, "dot": fsm_dot, "text": fsm_text}[fmt](behavior)
    writers = {"mermaid": bt_mermaid, "dot": bt_dot, "text": bt_text, "btcpp": bt_btcpp}
    return writers[fmt](behavior)


# -- labels -----------------------------------------------------------------------------------


def node_title(node: ir.Node) -> str:
    """The headline of a tree node, as its kind writes it (``engine.nodes``): composites
    by symbol and name (BehaviorTree.CPP / Groot style), decorators by type and parameter."""
    return node.kind.title(node)


def drive_text(drive: ir.Drive) -> str:
    return f"drive: ({drive.linear.text}, {drive.angular.text})"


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
        lines.append("each tick: " + "; ".join(f"{a.name} = {a.expr.text}" for a in node.each_tick))
    if node.drive is not None:
        lines.append(drive_text(node.drive))
    if node.on_exit:
        lines.append("on exit: " + node.on_exit.text)
    if node.on_halt:
        lines.append("on halt: " + node.on_halt.text)
    return lines


def _mermaid_text(text: str) -> str:
    """Mermaid entity codes for the characters that would end or confuse a label."""
    out = text.replace("#", "#35;").replace('"', "#quot;")
    return out.replace("<", "#lt;").replace(">", "#gt;").replace("|", "#124;")


def _dot_text(text: str) -> str:
    return text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")


# -- FSM --------------------------------------------------------------------------------------


def fsm_mermaid(behavior: ir.Behavior) -> str:
    fsm = behavior.fsm
    assert fsm is not None
    lines = ["stateDiagram-v2"]
    for s in fsm.states:
        lines.append(f'    state "{_mermaid_text(s.name)}" as s{s.index}')
    lines.append(f"    [*] --> s{fsm.initial}")
    for s in fsm.states:
        for k, tr in enumerate(s.transitions, start=1):
            label = _mermaid_text(f"{k}. {tr.condition.text}").replace(":", "#58;")
            lines.append(f"    s{s.index} --> s{tr.target}: {label}")
        if s.final:
            lines.append(f"    s{s.index} --> [*]")
    return "\n".join(lines) + "\n"


def fsm_dot(behavior: ir.Behavior) -> str:
    fsm = behavior.fsm
    assert fsm is not None
    lines = [
        f'digraph "{_dot_text(behavior.name)}" {{',
        "    rankdir=LR;",
        '    node [shape=box, style=rounded, fontname="Helvetica"];',
        '    edge [fontname="Helvetica", fontsize=10];',
        '    __start [shape=point, label=""];',
    ]
    for s in fsm.states:
        extra = ", peripheries=2" if s.final else ""
        lines.append(f'    s{s.index} [label="{_dot_text(s.name)}"{extra}];')
    lines.append(f"    __start -> s{fsm.initial};")
    for s in fsm.states:
        for k, tr in enumerate(s.transitions, start=1):
            label = _dot_text(f"{k}. {tr.condition.text}")
            lines.append(f'    s{s.index} -> s{tr.target} [label="{label}"];')
    lines.append("}")
    return "\n".join(lines) + "\n"


def fsm_text(behavior: ir.Behavior) -> str:
    fsm = behavior.fsm
    assert fsm is not None
    lines = [f"{behavior.name} (fsm)"]
    for s in fsm.states:
        marks = [m for m, on in (("initial", s.index == fsm.initial), ("final", s.final)) if on]
        head = ("▶ " if s.index == fsm.initial else "  ") + s.name
        lines.append(head + (f"  ({', '.join(marks)})" if marks else ""))
        if s.on_enter:
            lines.append(f"      on enter: {s.on_enter.text}")
        if s.on_exit:
            lines.append(f"      on exit: {s.on_exit.text}")
        if s.drive is not None:
            lines.append(f"      {drive_text(s.drive)}")
        for k, tr in enumerate(s.transitions, start=1):
            lines.append(f"      {k}. {tr.condition.text} → {tr.target_name}")
    return "\n".join(lines) + "\n"


# -- BT ---------------------------------------------------------------------------------------


def bt_mermaid(behavior: ir.Behavior) -> str:
    tree = behavior.tree
    assert tree is not None
    lines = ["flowchart TD"]
    edges = []
    for node in tree.walk():
        text = "<br/>".join(_mermaid_text(t) for t in [node_title(node), *leaf_lines(node)])
        if node.type == "action":
            shape = f'("{text}")'
        elif node.type == "condition":
            shape = f'(["{text}"])'
        elif node.kind.category == "decorator":
            shape = '{{"' + text + '"}}'
        else:
            shape = f'["{text}"]'
        lines.append(f"    n{node.index}{shape}")
        for child in node.children:
            edges.append(f"    n{node.index} --> n{child.index}")
    return "\n".join(lines + edges) + "\n"


def bt_dot(behavior: ir.Behavior) -> str:
    tree = behavior.tree
    assert tree is not None
    lines = [
        f'digraph "{_dot_text(behavior.name)}" {{',
        "    ordering=out;",
        '    node [fontname="Helvetica"];',
    ]
    edges = []
    for node in tree.walk():
        label = _dot_text("\n".join([node_title(node), *leaf_lines(node)]))
        if node.type == "action":
            attrs = "shape=box, style=rounded"
        elif node.type == "condition":
            attrs = "shape=ellipse"
        elif node.kind.category == "composite":
            attrs = "shape=box"
        else:
            attrs = "shape=hexagon"
        lines.append(f'    n{node.index} [{attrs}, label="{label}"];')
        for child in node.children:
            edges.append(f"    n{node.index} -> n{child.index};")
    return "\n".join([*lines, *edges, "}"]) + "\n"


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
    "linear": "linear speed command (m/s) while RUNNING",
    "angular": "angular speed command (rad/s) while RUNNING",
}


_CUSTOM_PORT_DOCS = {port: doc for kind in CATALOGUE for port, doc in kind.btcpp_port_docs.items()}


def _leaf_id(node: ir.Node) -> str:
    return node.definition or node.name


def bt_btcpp(behavior: ir.Behavior) -> str:
    """The tree as BehaviorTree.CPP v4 XML (``BTCPP_format="4"``), with a TreeNodesModel
    declaring every leaf ID, its kind and its ports, and every node kind BehaviorTree.CPP
    does not build in (cooldown), which a C++ user registers under that ID."""
    import xml.etree.ElementTree as ET

    tree = behavior.tree
    assert tree is not None
    root = ET.Element("root", BTCPP_format="4", main_tree_to_execute=behavior.name)
    body = ET.SubElement(root, "BehaviorTree", ID=behavior.name)
    models: dict[str, tuple[str, list[str]]] = {}

    def add(node: ir.Node, parent: ET.Element) -> None:
        tag, ports = node.kind.btcpp_element, node.kind.btcpp_ports(node)
        if not node.is_leaf:
            element = ET.SubElement(parent, tag, {"name": node.name, **ports})
            if node.kind.btcpp_custom:  # not built in: declared, so Groot2 knows its ports
                models.setdefault(tag, (node.kind.btcpp_custom, list(ports)))
        else:
            leaf_id = _leaf_id(node)
            known = models.setdefault(leaf_id, (tag, []))[1]
            known += [p for p in ports if p not in known]
            if leaf_id in _BTCPP_BUILTINS:
                element = ET.SubElement(parent, tag, {"ID": leaf_id, "name": node.name, **ports})
            else:
                element = ET.SubElement(parent, leaf_id, {"name": node.name, **ports})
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
