"""``roombactl graph --format btcpp``: BehaviorTree.CPP v4 XML that Groot2 displays.

The structure is checked against expectations written here from docs/nodes.md's mapping;
when the BehaviorTree.CPP Python bindings (behaviortreepy) are installed, BehaviorTree.CPP
itself parses and builds every exported tree.
"""

from __future__ import annotations

import glob
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from click.testing import CliRunner
from docs_pages import examples  # tests/ is on sys.path
from roombactl.cli import main
from roombactl.engine.graph import render
from roombactl.engine.validate import validate_file

ROOT = Path(__file__).resolve().parent.parent
FILES = [
    *sorted(glob.glob(str(ROOT / "behaviors" / "*.yaml"))),
    str(ROOT / "tests/fixtures/bt_all_sequences.yaml"),
]
TREES = [p for p in FILES if "kind: bt" in Path(p).read_text()]
CONTROLS = {"Sequence", "Fallback", "ReactiveSequence", "ReactiveFallback", "Parallel"}
DECORATORS = {"Inverter", "ForceSuccess", "ForceFailure", "Repeat", "RetryUntilSuccessful"}
DECORATORS |= {"Timeout", "Delay", "RunOnce", "Cooldown"}

EVERY_KIND = """\
kind: bt
name: every-kind
leaves:
  Go: {drive: {linear: 0.5}, failure: bumper, success: 't >= 3 and x < 1'}
  Near: {type: condition, when: 'x > 5 and y <= 1'}
tree:
  type: reactive_selector
  name: root
  children:
    - {type: inverter, name: inv, child: Near}
    - {type: timeout, seconds: 2.5, child: {type: retry, n: 3, child: Go}}
    - {type: repeat, n: -1, child: {type: force_success, child: Go}}
    - type: reactive_sequence
      name: guard
      children: [Near, {type: force_failure, child: Go}]
    - type: fallback
      name: alt
      children:
        - {type: sequence, name: seq, children: [Go, {type: selector, name: sel, children: [Go]}]}
    - {type: action, name: Idle, on_enter: {k: 'uniform(0, 1)'}, drive: {angular: 1}, success: 't > k'}
"""

# A machine that counts its runs in n (a variable a remap: can bind) and waits GO seconds.
COUNTER = (
    "kind: fsm\nname: m\nconstants: {GO: 1}\nvariables: {n: 0}\ninitial: A\n"
    "states:\n  A: {on_enter: {n: n + 1}, transitions: [{when: t > GO, to: B}]}\n"
    "  B: {final: success}\n"
)


def export(path: str) -> ET.Element:
    return ET.fromstring(render(validate_file(path), "btcpp"))


def behaviortree_cpp_verifies(text: str) -> None:
    """BehaviorTree.CPP parses and verifies the XML, every leaf of its model a stub (only
    where its Python bindings, behaviortreepy, are installed)."""
    btcpp = pytest.importorskip("behaviortreepy")
    factory = btcpp.BehaviorTreeFactory()
    for entry in ET.fromstring(text).find("TreeNodesModel"):
        factory.register_simple_condition(entry.get("ID"), lambda node: btcpp.NodeStatus.FAILURE)
    factory.register_behavior_tree_from_text(text)


def shape(element: ET.Element) -> tuple:
    """(tag, name, ports, children) of a tree element, recursively."""
    ports = {k: v for k, v in element.attrib.items() if k != "name"}
    return (element.tag, element.get("name"), ports, [shape(c) for c in element])


def test_the_lab_tree_is_exported_node_for_node():
    xml = export(str(ROOT / "behaviors" / "bt.yaml"))
    assert xml.tag == "root"
    assert xml.attrib == {"BTCPP_format": "4", "main_tree_to_execute": "roomba-lab-bt"}
    (body,) = xml.findall("BehaviorTree")
    assert body.get("ID") == "roomba-lab-bt"
    (tree,) = list(body)
    # The file's leaves, as written: a drive under on_enter is set once, on entry.
    forward = {
        "on_enter": "drive (FORWARD_SPEED, 0)",
        "failure": "bumper",
        "success": "t > MOVE_FORWARD_TIME",
    }
    spiral = {
        "failure": "bumper",
        "success": "t > MOVE_IN_SPIRAL_TIME",
        "linear": "FORWARD_SPEED",
        "angular": "FORWARD_SPEED / (INITIAL_RADIUS_SPIRAL + SPIRAL_FACTOR * t)",
    }
    back = {"on_enter": "drive (BACKWARD_SPEED, 0)", "success": "t > GO_BACK_TIME"}
    rotate = {
        "on_enter": "turn_time = uniform(-pi / ANGULAR_SPEED, pi / ANGULAR_SPEED); "
        "drive (0, ANGULAR_SPEED)",
        "success": "t > turn_time",
    }
    assert shape(tree) == (
        "Fallback",
        "root",
        {},
        [
            (
                "Sequence",
                "node1",
                {},
                [
                    ("MoveForward", "MoveForward", forward, []),
                    ("MoveInSpiral", "MoveInSpiral", spiral, []),
                ],
            ),
            (
                "Sequence",
                "node2",
                {},
                [("GoBack", "GoBack", back, []), ("Rotate", "Rotate", rotate, [])],
            ),
        ],
    )
    model = {e.get("ID"): e for e in xml.find("TreeNodesModel")}
    assert list(model) == ["MoveForward", "MoveInSpiral", "GoBack", "Rotate"]
    assert {e.tag for e in model.values()} == {"Action"}
    ports = [p.get("name") for p in model["Rotate"]]
    assert ports == ["on_enter", "success"]
    assert all(p.tag == "input_port" and p.get("type") == "std::string" for p in model["Rotate"])


def test_every_node_kind_maps_as_docs_nodes_md_says(write):
    xml = export(write(EVERY_KIND))
    (tree,) = list(xml.find("BehaviorTree"))
    got = shape(tree)
    # Only the speeds written are ports (Go's angular, Idle's linear are 0, unwritten).
    go = {"failure": "bumper", "success": "t >= 3 and x < 1", "linear": "0.5"}
    near = {"when": "x > 5 and y <= 1"}
    assert got[:3] == ("ReactiveFallback", "root", {})
    inv, timeout, repeat, guard, alt, idle = got[3]
    assert inv == ("Inverter", "inv", {}, [("Near", "Near", near, [])])
    assert timeout[0] == "Timeout" and timeout[2] == {"msec": "2500"}
    assert timeout[3] == [("RetryUntilSuccessful", timeout[3][0][1], {"num_attempts": "3"},
                           [("Go", "Go", go, [])])]  # fmt: skip
    assert repeat[0] == "Repeat" and repeat[2] == {"num_cycles": "-1"}
    assert [c[0] for c in repeat[3]] == ["ForceSuccess"]
    assert guard[:3] == ("ReactiveSequence", "guard", {})
    assert [c[0] for c in guard[3]] == ["Near", "ForceFailure"]
    assert alt[:2] == ("Fallback", "alt")
    assert [c[0] for c in alt[3][0][3]] == ["Go", "Fallback"]  # sequence, then a selector
    assert alt[3][0][:2] == ("Sequence", "seq")
    assert idle == (
        "Idle",
        "Idle",
        {"on_enter": "k = uniform(0, 1)", "success": "t > k", "angular": "1"},
        [],
    )
    model = {e.get("ID"): e for e in xml.find("TreeNodesModel")}
    assert {i: e.tag for i, e in model.items()} == {
        "Near": "Condition",
        "Go": "Action",
        "Idle": "Action",
    }
    assert [p.get("name") for p in model["Near"]] == ["when"]


@pytest.mark.parametrize("path", TREES, ids=[Path(p).name for p in TREES])
def test_every_shipped_tree_is_well_formed(path):
    xml = export(path)
    model = {e.get("ID"): e for e in xml.find("TreeNodesModel")}
    assert all(e.tag in ("Action", "Condition", "Decorator") for e in model.values())
    (tree,) = list(xml.find("BehaviorTree"))
    customs = {e.get("ID") for e in model.values() if e.tag == "Decorator"}
    assert customs == {"Cooldown"} & {e.tag for e in tree.iter()}  # ours BT.CPP lacks
    leaves = 0
    for element in tree.iter():
        if element.tag in CONTROLS:
            assert len(element) >= 1
        elif element.tag in DECORATORS:
            assert len(element) == 1
        else:  # a leaf: declared in the model, every parameter a declared port
            leaves += 1
            assert element.tag in model and len(element) == 0
            declared = {p.get("name") for p in model[element.tag]}
            assert set(element.attrib) - {"name"} <= declared
    assert leaves == sum(1 for n in validate_file(path).tree.walk() if n.is_leaf)


def test_expressions_survive_xml_escaping(write):
    path = write(
        "kind: bt\nname: esc\ntree:\n  type: action\n  name: A\n"
        "  success: 'x < 1 and y > 2 or not (bumper != false)'\n"
    )
    (tree,) = list(export(path).find("BehaviorTree"))
    assert tree.get("success") == "x < 1 and y > 2 or not (bumper != false)"


HOOKS = """\
kind: bt
name: hooks-export
variables: {n: 0, busy: false}
tree:
  type: action
  name: Work
  on_enter: {busy: true}
  each_tick: {n: n + 1}
  drive: {linear: 0.2}
  on_exit: {busy: false, drive: {linear: 0, angular: 0}}
  on_halt: {busy: false}
  success: t > 2
"""


def test_a_leafs_each_tick_on_exit_and_on_halt_are_ports_as_its_on_enter_is(write):
    """They were left out without a word: the tree in Groot lost the leaf's cleanup."""
    warnings: list = []
    text = render(validate_file(write(HOOKS)), "btcpp", warnings)
    xml = ET.fromstring(text)
    (leaf,) = list(xml.find("BehaviorTree"))
    assert leaf.tag == "Work" and dict(leaf.attrib) == {
        "name": "Work",
        "on_enter": "busy = true",
        "success": "t > 2",
        "each_tick": "n = n + 1",
        "linear": "0.2",
        "on_exit": "busy = false; drive (0, 0)",
        "on_halt": "busy = false",
    }
    (model,) = list(xml.find("TreeNodesModel"))
    ports = [p.get("name") for p in model.iter("input_port")]
    assert ports == ["on_enter", "success", "each_tick", "linear", "on_exit", "on_halt"]
    assert all(p.text for p in model.iter("input_port"))  # each documented for Groot2
    assert warnings == []  # nothing left out
    behaviortree_cpp_verifies(text)


def test_a_leaf_named_like_a_built_in_uses_the_explicit_form(write):
    path = write("kind: bt\nname: s\ntree: {type: action, name: Sleep, success: 't > 1'}\n")
    (tree,) = list(export(path).find("BehaviorTree"))
    assert (tree.tag, tree.get("ID"), tree.get("success")) == ("Action", "Sleep", "t > 1")


def test_cli_writes_btcpp_and_refuses_an_fsm(tmp_path):
    bt = str(ROOT / "behaviors" / "bt.yaml")
    out = tmp_path / "bt.xml"
    result = CliRunner().invoke(main, ["graph", bt, "--format", "btcpp", "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert out.read_text() == render(validate_file(bt), "btcpp")
    assert out.read_text().startswith(
        '<?xml version="1.0" encoding="UTF-8"?>\n<root BTCPP_format="4"'
    )
    fsm = CliRunner().invoke(main, ["graph", str(ROOT / "behaviors/fsm.yaml"), "--format", "btcpp"])
    assert fsm.exit_code == 2
    assert "Error: --format btcpp: writes behavior trees (kind: bt)" in fsm.output


@pytest.mark.parametrize(
    "path",
    [*TREES, "every-kind", "subtrees"],
    ids=[Path(p).name for p in TREES] + ["every-kind", "subtrees"],
)
def test_behaviortree_cpp_loads_the_export(path, write):
    """BehaviorTree.CPP parses and verifies the XML (every ID registered), then builds it
    (with stub leaves: its Python bindings cannot declare a leaf's ports, so the leaves'
    parameters are dropped for that step; the built-in nodes keep theirs) and ticks it."""
    btcpp = pytest.importorskip("behaviortreepy")
    every_kind = path == "every-kind"
    if every_kind:
        path = write(EVERY_KIND)
    elif path == "subtrees":  # SubTrees of subtrees: and of an include, nested
        write(ESC.replace("LEAF", "A"), "esc.yaml")
        path = write(SUBTREES)
    text = render(validate_file(path), "btcpp")
    xml = ET.fromstring(text)
    started: list[str] = []

    def factory():
        f = btcpp.BehaviorTreeFactory()
        for entry in xml.find("TreeNodesModel"):
            leaf = entry.get("ID")
            if entry.tag == "Action":
                f.register_simple_stateful_action(
                    leaf,
                    lambda node, leaf=leaf: started.append(leaf) or btcpp.NodeStatus.RUNNING,
                    lambda node: btcpp.NodeStatus.RUNNING,
                )
            elif entry.tag == "Decorator":  # a kind of ours BehaviorTree.CPP lacks: its stub
                f.register_simple_decorator(leaf, lambda status, node: status)
            else:
                f.register_simple_condition(leaf, lambda node: btcpp.NodeStatus.FAILURE)
        return f

    verifying = factory()
    verifying.register_behavior_tree_from_text(text)
    ids = [tree.get("ID") for tree in xml.findall("BehaviorTree")]  # the main one first
    assert ids[0] == xml.get("main_tree_to_execute")
    assert sorted(verifying.registered_behavior_trees()) == sorted(ids)
    model = {e.get("ID") for e in xml.find("TreeNodesModel")}
    for element in xml.iter():  # (the SubTrees' definitions too)
        if element.tag in model and element.get("name") is not None:  # the stubs: no ports
            element.attrib = {"name": element.get("name")}
    tree = factory().create_tree_from_text(ET.tostring(xml, "unicode"))
    status = tree.tick_once()
    if every_kind:  # conditions fail: the root's first child, inverter(Near), succeeds
        assert (status, started) == (btcpp.NodeStatus.SUCCESS, [])
    else:  # the stub actions run forever: the first tick starts the first leaf down each
        # branch (every child of a parallel, the first child of anything else), as ours does
        # (conditions fail, so which branch starts is BT.CPP's business; only a parallel
        # starts more than one)
        assert status == btcpp.NodeStatus.RUNNING and len(set(started)) == len(started) >= 1
        if not any(n.type == "parallel" for n in validate_file(path).tree.walk()):
            assert len(started) == 1


def test_a_machine_leaf_exports_its_with_overrides_as_written(tmp_path):
    # Without them the exported leaf names a file that runs with its own constants.
    (tmp_path / "m.yaml").write_text(
        "kind: fsm\nname: m\nconstants: {GO: 1, SPEED: 0.2}\ninitial: A\n"
        "states:\n  A: {drive: {linear: SPEED}, transitions: [{when: t > GO, to: B}]}\n"
        "  B: {final: success}\n"
    )
    top = tmp_path / "top.yaml"
    top.write_text(
        "kind: bt\nname: top\nconstants: {T: 10}\n"
        "tree: {fsm: m.yaml, name: run, with: {GO: 2 * T, SPEED: 0.3}}\n"
    )
    xml = export(str(top))
    (leaf,) = xml.find("BehaviorTree")
    assert (leaf.tag, leaf.attrib) == (
        "run",
        {"name": "run", "fsm": str(tmp_path / "m.yaml"), "with": "GO = 2 * T; SPEED = 0.3"},
    )
    ports = [p.get("name") for p in xml.find("TreeNodesModel/Action[@ID='run']")]
    assert ports == ["fsm", "with"]
    # No with: no port.
    top.write_text("kind: bt\nname: top\ntree: {fsm: m.yaml, name: run}\n")
    assert "with" not in export(str(top)).find("BehaviorTree")[0].attrib


def test_an_inline_machine_leaf_names_no_file(tmp_path):
    # docking.yaml (docs/format.md): seek is `fsm: {initial: Search, states: ...}`, written
    # in docking.yaml, which is not the machine; a file's machine leaf names its file.
    (tmp_path / "docking.yaml").write_text(dict(examples("format.md")[0])["docking.yaml"])
    sequence = export(str(tmp_path / "docking.yaml")).find("BehaviorTree/Sequence")
    seek = sequence.find("seek")
    assert seek.attrib == {"name": "seek", "fsm": "(inline)"}
    (tmp_path / "m.yaml").write_text(
        "kind: fsm\nname: m\ninitial: A\nstates:\n  A: {transitions: [{when: t > 1, to: B}]}\n"
        "  B: {final: success}\n"
    )
    (tmp_path / "top.yaml").write_text("kind: bt\nname: top\ntree: {fsm: m.yaml, name: run}\n")
    (run,) = export(str(tmp_path / "top.yaml")).find("BehaviorTree")
    assert run.attrib == {"name": "run", "fsm": str(tmp_path / "m.yaml")}


def test_nodes_are_named_by_their_instance_as_in_the_other_formats(tmp_path, write):
    # wander.yaml (docs/format.md) runs its action Forward as two instances, Cruise and
    # cruise_again; a leaf used twice under one parent is Go, then Go#2 (traces' names).
    files = dict(examples("format.md")[0])
    for name in ("wander.yaml", "escape.yaml"):
        (tmp_path / name).write_text(files[name], encoding="utf-8")
    # Its subtree Cruise and its two includes of escape.yaml (with with: and remap:) are
    # SubTrees named by their instance; each definition names its nodes as its own
    # subtrees: entry or file does.
    main, cruise, escape = export(str(tmp_path / "wander.yaml")).findall("BehaviorTree")
    assert [(e.tag, e.get("name")) for e in main[0].iter()] == [
        ("Fallback", "root"),
        ("Sequence", "patrol"),
        ("SubTree", "Cruise"),
        ("SubTree", "turn"),
        ("SubTree", "cruise_again"),
        ("SubTree", "escape"),
    ]
    assert [e.get("ID") for e in main[0].iter("SubTree")] == ["Cruise", "escape"] * 2
    assert cruise.get("ID") == "Cruise"
    assert [(e.tag, e.get("name")) for e in cruise] == [("Forward", "Forward")]
    assert escape.get("ID") == "escape"
    assert [(e.tag, e.get("name")) for e in escape[0].iter()] == [
        ("Sequence", "escape"),
        ("GoBack", "GoBack"),
        ("Rotate", "Rotate"),
    ]
    twice = write(
        "kind: bt\nname: twice\nleaves:\n  Go: {drive: {linear: 0.5}, success: t > 1}\n"
        "tree: {type: sequence, name: root, children: [Go, Go]}\n"
    )
    xml = export(twice)
    (tree,) = xml.find("BehaviorTree")
    assert [(e.tag, e.get("name")) for e in tree] == [("Go", "Go"), ("Go", "Go#2")]
    assert [e.get("ID") for e in xml.find("TreeNodesModel")] == ["Go"]  # declared once


def test_an_instance_exports_its_remap_as_written(tmp_path):
    # A machine leaf, and an included file whose tree is a leaf, are the instance: their
    # remap: (and with:) are ports, as written; the file alone keeps its variables private.
    (tmp_path / "m.yaml").write_text(COUNTER)
    (tmp_path / "back.yaml").write_text(
        "kind: bt\nname: back\nconstants: {BACK_TIME: 0.5}\nvariables: {escapes: 0}\n"
        "tree: {type: action, name: GoBack, on_enter: {escapes: escapes + 1}, "
        "success: t > BACK_TIME}\n"
    )
    (tmp_path / "esc.yaml").write_text(
        "kind: bt\nname: esc\nvariables: {escapes: 0}\n"
        "tree: {type: sequence, name: esc, children: [{type: action, name: A, success: t > 1}]}\n"
    )
    top = tmp_path / "top.yaml"
    top.write_text(
        "kind: bt\nname: top\nvariables: {bumps: 0}\ntree:\n  type: sequence\n  name: root\n"
        "  children:\n"
        "    - {fsm: m.yaml, name: run, remap: {n: bumps}}\n"
        "    - {include: back.yaml, name: undo, with: {BACK_TIME: 0.2}, remap: {escapes: bumps}}\n"
        "    - {include: back.yaml, name: plain}\n"
        "    - {include: esc.yaml, remap: {escapes: bumps}}\n"
    )
    text = render(validate_file(str(top)), "btcpp")
    xml = ET.fromstring(text)
    run, undo, plain, esc = xml.find("BehaviorTree/Sequence")
    assert (run.tag, run.attrib) == (
        "run",
        {"name": "run", "fsm": str(tmp_path / "m.yaml"), "remap": "n = bumps"},
    )
    assert (undo.tag, undo.get("name"), undo.get("with"), undo.get("remap")) == (
        "GoBack",
        "undo",
        "BACK_TIME = 0.2",
        "escapes = bumps",
    )
    assert (plain.get("name"), plain.get("with"), plain.get("remap")) == ("plain", None, None)
    # A built-in control takes no port BehaviorTree.CPP does not know: a SubTree does.
    assert (esc.tag, esc.attrib) == ("SubTree", {"ID": "esc", "name": "esc", "escapes": "{bumps}"})
    model = {e.get("ID"): [p.get("name") for p in e] for e in xml.find("TreeNodesModel")}
    assert model["run"] == ["fsm", "remap"]
    assert model["GoBack"] == ["on_enter", "success", "with", "remap"]
    behaviortree_cpp_verifies(text)


def test_an_include_of_a_composite_tree_is_a_subtree_with_its_bindings(tmp_path):
    # A built-in control cannot carry with: and remap: as ports; BehaviorTree.CPP says
    # them as a SubTree's: a constant set to the value as written, a variable pointed at
    # the includer's ({bumps}). Instances alike share one definition.
    (tmp_path / "esc.yaml").write_text(
        "kind: bt\nname: esc\nconstants: {BACK_TIME: 0.5}\nvariables: {escapes: 0}\n"
        "tree: {type: sequence, name: back, children: [{type: action, name: GoBack, "
        "on_enter: {escapes: escapes + 1}, success: t > BACK_TIME}]}\n"
    )
    top = tmp_path / "top.yaml"
    top.write_text(
        "kind: bt\nname: top\nconstants: {T: 0.1}\nvariables: {bumps: 0}\ntree:\n"
        "  type: sequence\n  name: root\n  children:\n"
        "    - {include: esc.yaml, name: undo, with: {BACK_TIME: 2 * T}, remap: {escapes: bumps}}\n"
        "    - {include: esc.yaml, name: again, with: {BACK_TIME: 0.3}}\n"
        "    - {include: esc.yaml, name: plain}\n"
    )
    text = render(validate_file(str(top)), "btcpp")
    xml = ET.fromstring(text)
    main, esc = xml.findall("BehaviorTree")
    undo, again, plain = main.find("Sequence")
    assert (undo.tag, undo.attrib) == (
        "SubTree",
        {"ID": "esc", "name": "undo", "BACK_TIME": "2 * T", "escapes": "{bumps}"},
    )
    assert (again.tag, again.attrib) == (
        "SubTree",
        {"ID": "esc", "name": "again", "BACK_TIME": "0.3"},
    )
    assert (plain.tag, plain.get("name")) == ("Sequence", "plain")  # no bindings: inline
    assert esc.get("ID") == "esc"
    assert [(e.tag, e.get("name")) for e in esc.iter()][1:] == [
        ("Sequence", "back"),
        ("GoBack", "GoBack"),
    ]
    behaviortree_cpp_verifies(text)


def test_an_include_of_a_machine_or_of_an_include_keeps_every_binding(tmp_path):
    # A machine leaf's ports say how it includes its machine, and an included leaf's
    # how its file includes it: the outer include's with: and remap: are a SubTree's.
    (tmp_path / "m.yaml").write_text(COUNTER)
    (tmp_path / "mach.yaml").write_text(
        "kind: bt\nname: mach\nconstants: {G: 2}\nvariables: {k: 0}\n"
        "tree: {fsm: m.yaml, name: run, with: {GO: G}, remap: {n: k}}\n"
    )
    (tmp_path / "leaf.yaml").write_text(
        "kind: bt\nname: leaf\nconstants: {B: 0.5}\n"
        "tree: {type: action, name: Back, success: t > B}\n"
    )
    (tmp_path / "mid.yaml").write_text(
        "kind: bt\nname: mid\nconstants: {T: 0.5}\ntree: {include: leaf.yaml, with: {B: T}}\n"
    )
    top = tmp_path / "top.yaml"
    top.write_text(
        "kind: bt\nname: top\nvariables: {bumps: 0}\ntree:\n  type: sequence\n"
        "  name: root\n  children:\n"
        "    - {include: mach.yaml, with: {G: 3}, remap: {k: bumps}}\n"
        "    - {include: mid.yaml, with: {T: 0.1}}\n"
        "    - {include: mid.yaml, name: again}\n"
    )
    xml = ET.fromstring(render(validate_file(str(top)), "btcpp"))
    main, mach, mid = xml.findall("BehaviorTree")
    run, leaf, again = main.find("Sequence")
    assert (run.tag, run.attrib) == (
        "SubTree",
        {"ID": "mach", "name": "mach", "G": "3", "k": "{bumps}"},
    )
    assert (mach.get("ID"), mach[0].tag, mach[0].attrib) == (
        "mach",
        "run",
        {"name": "run", "fsm": str(tmp_path / "m.yaml"), "with": "GO = G", "remap": "n = k"},
    )
    assert (leaf.tag, leaf.attrib) == ("SubTree", {"ID": "mid", "name": "mid", "T": "0.1"})
    assert (mid.get("ID"), mid[0].tag, mid[0].get("name"), mid[0].get("with")) == (
        "mid",
        "Back",
        "leaf",
        "B = T",
    )
    # An include with no bindings of its own keeps the inner include's.
    assert (again.tag, again.get("name"), again.get("with")) == ("Back", "again", "B = T")


def test_a_binding_no_subtree_port_can_name_is_a_located_warning(tmp_path):
    # BehaviorTree.CPP port names start with a letter: _x cannot be one. The XML leaves
    # it out, and says so at the key.
    (tmp_path / "esc.yaml").write_text(
        "kind: bt\nname: esc\nvariables: {_x: 0, hits: 0}\n"
        "tree: {type: sequence, name: s, children: [{type: action, name: A, "
        "on_enter: {_x: _x + 1, hits: hits + 1}, success: t > 1}]}\n"
    )
    top = tmp_path / "top.yaml"
    top.write_text(
        "kind: bt\nname: top\nvariables: {bumps: 0}\n"
        "tree: {include: esc.yaml, remap: {_x: bumps, hits: bumps}}\n"
    )
    result = CliRunner().invoke(main, ["graph", str(top), "--format", "btcpp"])
    assert result.exit_code == 0, result.output
    xml = ET.fromstring(result.stdout)
    assert xml.find("BehaviorTree")[0].attrib == {"ID": "esc", "name": "esc", "hits": "{bumps}"}
    assert result.stderr.splitlines() == [
        f"{top}:4:35: warning: tree.remap._x: BehaviorTree.CPP takes no SubTree port named "
        "'_x' (a port name starts with a letter and is not name or ID): the XML leaves it out"
    ]


def subtree_ids_resolve(xml: ET.Element) -> dict[str, ET.Element]:
    """Every <BehaviorTree> by its ID, after checking that no two share an ID and that
    every <SubTree> names exactly one of them, never the main tree."""
    ids = [tree.get("ID") for tree in xml.findall("BehaviorTree")]
    assert len(ids) == len(set(ids)), ids
    used = [s.get("ID") for s in xml.iter("SubTree")]
    assert all(ids.count(i) == 1 for i in used), (used, ids)
    assert xml.get("main_tree_to_execute") not in used
    return {tree.get("ID"): tree for tree in xml.findall("BehaviorTree")}


# An included file named esc whose tree is one sequence around the leaf LEAF.
ESC = (
    "kind: bt\nname: esc\nconstants: {T: 1}\n"
    "tree: {type: sequence, name: s, children: [{type: action, name: LEAF, success: t > T}]}\n"
)


def includer(path: Path, name: str, *children: str) -> str:
    """The export of a tree named ``name``, written at ``path``: a sequence of ``children``."""
    items = "".join(f"    - {child}\n" for child in children)
    path.write_text(
        f"kind: bt\nname: {name}\ntree:\n  type: sequence\n  name: root\n  children:\n{items}"
    )
    return render(validate_file(str(path)), "btcpp")


def test_files_named_alike_but_written_differently_get_file_name_2(tmp_path):
    # docs/nodes.md: instances written alike share one definition, else FILE_NAME_2.
    for folder, leaf in (("a", "A"), ("b", "B")):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "esc.yaml").write_text(ESC.replace("LEAF", leaf))
    text = includer(
        tmp_path / "two.yaml",
        "two",
        "{include: a/esc.yaml, name: first, with: {T: 2}}",
        "{include: b/esc.yaml, name: second, with: {T: 3}}",
        "{include: a/esc.yaml, name: third, with: {T: 4}}",
    )
    trees = subtree_ids_resolve(ET.fromstring(text))
    assert list(trees) == ["two", "esc", "esc_2"]
    first, second, third = trees["two"].find("Sequence")
    assert [(s.get("name"), s.get("ID"), s.get("T")) for s in (first, second, third)] == [
        ("first", "esc", "2"),
        ("second", "esc_2", "3"),
        ("third", "esc", "4"),  # the first's file again: its definition, shared
    ]
    assert [e.tag for e in trees["esc"].iter()][1:] == ["Sequence", "A"]
    assert [e.tag for e in trees["esc_2"].iter()][1:] == ["Sequence", "B"]
    behaviortree_cpp_verifies(text)


def test_an_included_file_named_like_its_includer_does_not_take_the_main_id(tmp_path):
    # The main tree's ID is reserved: a SubTree ID="esc" would run the includer itself.
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "esc.yaml").write_text(ESC.replace("LEAF", "A"))
    text = includer(
        tmp_path / "top.yaml", "esc", "{include: a/esc.yaml, name: inner, with: {T: 2}}"
    )
    xml = ET.fromstring(text)
    trees = subtree_ids_resolve(xml)
    assert xml.get("main_tree_to_execute") == "esc"
    assert list(trees) == ["esc", "esc_2"]
    (inner,) = trees["esc"].find("Sequence")
    assert (inner.tag, inner.attrib) == ("SubTree", {"ID": "esc_2", "name": "inner", "T": "2"})
    assert [e.tag for e in trees["esc_2"].iter()][1:] == ["Sequence", "A"]
    behaviortree_cpp_verifies(text)


# trial 59's main.yaml: a composite subtree used twice, one use renamed, beside an include.
SUBTREES = """\
kind: bt
name: main
constants: {CRUISE: 0.4}
subtrees:
  Cruise:
    type: reactive_sequence
    name: cruise
    children:
      - {type: condition, name: Clear, when: not bumper}
      - {type: action, name: Forward, drive: {linear: CRUISE}, success: t > 5}
  Guarded: {type: timeout, name: guard, seconds: 2.5, child: {subtree: Cruise, name: inner}}
  esc: {type: action, name: Back, drive: {linear: -0.1, angular: 0}, success: t > 1}
tree:
  type: reactive_fallback
  name: root
  children:
    - {subtree: Cruise}
    - {subtree: Guarded}
    - {type: retry, name: tries, n: 3, child: {subtree: Cruise, name: cruise2}}
    - {include: esc.yaml, with: {T: 2}}
    - {subtree: esc}
"""


def test_declared_subtrees_are_subtrees_with_their_own_root_names(tmp_path):
    """subtrees: were written inline, a copy per use, and the subtree's root name lost
    (<ReactiveSequence name="Cruise">, name="cruise2"); a drive's unwritten angular was
    a port (angular="0.0")."""
    (tmp_path / "esc.yaml").write_text(ESC.replace("LEAF", "A"))
    (tmp_path / "main.yaml").write_text(SUBTREES)
    text = render(validate_file(str(tmp_path / "main.yaml")), "btcpp")
    xml = ET.fromstring(text)
    trees = subtree_ids_resolve(xml)
    # The same ID scheme as includes', the user's names kept: the file named esc is esc_2.
    assert list(trees) == ["main", "Cruise", "Guarded", "esc_2", "esc"]
    assert shape(trees["main"][0]) == (
        "ReactiveFallback",
        "root",
        {},
        [
            ("SubTree", "Cruise", {"ID": "Cruise"}, []),
            ("SubTree", "Guarded", {"ID": "Guarded"}, []),
            ("RetryUntilSuccessful", "tries", {"num_attempts": "3"},
             [("SubTree", "cruise2", {"ID": "Cruise"}, [])]),
            ("SubTree", "esc", {"ID": "esc_2", "T": "2"}, []),
            ("SubTree", "esc#2", {"ID": "esc"}, []),  # (a second esc under root)
        ],
    )  # fmt: skip
    forward = {"success": "t > 5", "linear": "CRUISE"}
    assert shape(trees["Cruise"][0]) == (
        "ReactiveSequence",
        "cruise",
        {},
        [("Clear", "Clear", {"when": "not bumper"}, []), ("Forward", "Forward", forward, [])],
    )
    # A subtree using a subtree: a SubTree inside its definition, the one Cruise.
    assert shape(trees["Guarded"][0]) == (
        "Timeout", "guard", {"msec": "2500"}, [("SubTree", "inner", {"ID": "Cruise"}, [])]
    )  # fmt: skip
    assert [(e.tag, e.get("name")) for e in trees["esc_2"].iter()][1:] == [
        ("Sequence", "s"),
        ("A", "A"),
    ]
    back = {"success": "t > 1", "linear": "-0.1", "angular": "0"}  # (both written)
    assert shape(trees["esc"][0]) == ("Back", "Back", back, [])
    model = {e.get("ID"): [p.get("name") for p in e] for e in xml.find("TreeNodesModel")}
    assert model["Forward"] == ["success", "linear"]
    behaviortree_cpp_verifies(text)


def test_a_generated_subtree_id_never_takes_a_name_the_user_wrote(tmp_path):
    """With subtrees Step and Step_2 and an include of a file named Step, the include was
    ID="Step_2" and the user's own Step_2 renamed Step_2_2 (review 63's st2.yaml)."""
    (tmp_path / "part.yaml").write_text(ESC.replace("name: esc", "name: Step").replace("LEAF", "P"))
    (tmp_path / "st2.yaml").write_text("""\
kind: bt
name: st2
subtrees:
  Step: {type: action, name: Go, drive: {linear: 0.1}, success: t > 0.3}
  Step_2: {type: action, name: Go, drive: {linear: 0.3}, success: t > 0.3}
tree:
  type: sequence
  name: Root
  children:
    - {subtree: Step}
    - {include: part.yaml, with: {T: 0.4}}
    - {subtree: Step_2}
    - {include: part.yaml, with: {T: 0.5}}
""")  # fmt: skip
    text = render(validate_file(str(tmp_path / "st2.yaml")), "btcpp")
    trees = subtree_ids_resolve(ET.fromstring(text))
    assert list(trees) == ["st2", "Step", "Step_3", "Step_2"]
    uses = [(s.get("ID"), s.get("name"), s.get("T")) for s in trees["st2"].find("Sequence")]
    assert uses == [
        ("Step", "Step", None),
        ("Step_3", "part", "0.4"),
        ("Step_2", "Step_2", None),
        ("Step_3", "part#2", "0.5"),
    ]
    assert trees["Step_2"].find("Go").get("linear") == "0.3"  # the user's own Step_2
    assert [e.tag for e in trees["Step_3"].iter()][1:] == ["Sequence", "P"]
    behaviortree_cpp_verifies(text)
