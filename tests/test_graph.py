"""Diagrams: Mermaid structure (every line a known statement, every id declared, labels
escaped), DOT accepted by Graphviz when it is installed, the terminal tree, the CLI."""

from __future__ import annotations

import glob
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from click.testing import CliRunner
from docs_pages import examples, scratch  # tests/ is on sys.path
from roombactl.cli import main
from roombactl.engine.errors import UsageError
from roombactl.engine.graph import render
from roombactl.engine.validate import validate_file

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = sorted(glob.glob(str(ROOT / "behaviors" / "*.yaml")))
FIXTURES = [*SHIPPED, str(ROOT / "tests" / "fixtures" / "bt_all_sequences.yaml")]

TRICKY_FSM = """\
kind: fsm
name: 'tricky "name" <x>'
variables: {n: 0, far: false}
initial: A
states:
  A:
    drive: {linear: 0.5}
    transitions:
      - {when: 'bumper or (t >= 1 and x <= 2)', to: B}
      - {when: 'not bumper and t != 3 and y < 1', to: A}
  B:
    on_enter: {k: 'uniform(0, 1)'}
    drive: {linear: -0.1}
    transitions:
      - {when: 't > k', to: End, do: {n: n + 1, far: 'x > 2 or y < 1'}}
  End:
    final: true
"""

TRICKY_BT = """\
kind: bt
name: tricky
leaves:
  Go: {drive: {linear: 0.5}, failure: bumper, success: 't >= 3 and x < 1'}
  Near: {type: condition, when: 'x > 5'}
tree:
  type: reactive_selector
  name: root
  children:
    - {type: inverter, name: inv, child: Near}
    - {type: timeout, seconds: 2, child: {type: retry, n: 3, child: Go}}
    - {type: repeat, n: -1, child: {type: force_success, child: Go}}
    - {type: action, name: Idle, drive: {angular: 1}, success: 't > 1'}
"""

_ENTITIES = {"#lt;": "<", "#gt;": ">", "#quot;": '"', "#35;": "#", "#58;": ":", "#59;": ";",
             "#124;": "|"}  # fmt: skip


def decode(label: str) -> str:
    return re.sub(r"#(lt|gt|quot|35|58|59|124);", lambda m: _ENTITIES[m.group(0)], label)


# A description runs to the next `:` or `;` (stateDiagram.jison's DESCR), but Mermaid
# swaps entity codes (`#gt;`) out before it lexes.
_DESCR = r'((?:[^:;<>"#]|#\w+;)+)'


def check_state_diagram(text: str) -> dict:
    """Every line a stateDiagram-v2 statement; composite states (``state sN {`` ... ``}``,
    a compound state's children or the tree a state runs) nest, each with its own
    ``[*] -->``; the top level has exactly one."""
    lines = text.splitlines()
    assert lines[0] == "stateDiagram-v2"
    declared, edges, initial, depth = {}, [], [], 0
    # A state (s1); a node of the tree state 1 runs (s1n4), the composite of the file it
    # includes there (s1c4), a state of a machine leaf (s1n3s0).
    node = r"(s\d+(?:[nc]\d+(?:s\d+)?)?)"
    for line in lines[1:]:
        ind = " {" + str(4 * (depth + 1)) + "}"
        if m := re.fullmatch(ind + r'state "((?:[^"<>]|<br/>)*)" as ' + node, line):
            declared[m.group(2)] = decode(m.group(1))
        elif m := re.fullmatch(ind + r"state " + node + r" \{", line):
            assert m.group(1) in declared  # a composite of a declared state
            depth += 1
        elif depth and re.fullmatch(" {" + str(4 * depth) + r"}\}", line):
            depth -= 1
        elif m := re.fullmatch(ind + r"\[\*\] --> " + node, line):
            initial.append((depth, m.group(1)))
        elif m := re.fullmatch(ind + node + r" --> " + node + r"(?:: " + _DESCR + ")?", line):
            edges.append((m.group(1), m.group(2), decode(m.group(3) or "")))
        elif m := re.fullmatch(ind + node + r" --> \[\*\]", line):
            edges.append((m.group(1), "[*]", ""))
        else:
            raise AssertionError(f"not a stateDiagram statement: {line!r}")
    assert depth == 0, "every composite state is closed"
    top = [s for d, s in initial if d == 0]
    assert len(top) == 1 and top[0] in declared
    assert all(s in declared for _, s in initial)
    for a, b, _ in edges:
        assert a in declared and (b in declared or b == "[*]")
    return {"states": declared, "edges": edges, "initial": top[0]}


_SHAPES = [r'\("([^"]*)"\)', r'\(\["([^"]*)"\]\)', r'\{\{"([^"]*)"\}\}', r'\["([^"]*)"\]']


def check_flowchart(text: str) -> dict:
    lines = text.splitlines()
    assert lines[0] == "flowchart TD"
    nodes, edges = {}, []
    for line in lines[1:]:
        if m := re.fullmatch(r"    (n\d+) --> (n\d+)", line):
            edges.append((m.group(1), m.group(2)))
            continue
        for shape in _SHAPES:
            if m := re.fullmatch(r"    (n\d+)" + shape, line):
                label = m.group(2)
                assert "<" not in label.replace("<br/>", "") and ">" not in label.replace(
                    "<br/>", ""
                )
                nodes[m.group(1)] = decode(label).split("<br/>")
                break
        else:
            raise AssertionError(f"not a flowchart statement: {line!r}")
    for a, b in edges:
        assert a in nodes and b in nodes
    children = [b for _, b in edges]
    assert len(children) == len(set(children)) == len(nodes) - 1  # a tree
    return {"nodes": nodes, "edges": edges}


@pytest.mark.parametrize("path", FIXTURES, ids=[Path(p).name for p in FIXTURES])
def test_mermaid_of_every_shipped_behavior_is_well_formed(path):
    behavior = validate_file(path)
    text = render(behavior, "mermaid")
    if behavior.kind == "fsm":
        check_state_diagram(text)
    else:
        check_flowchart(text)


def test_fsm_mermaid_content(write):
    behavior = validate_file(str(ROOT / "behaviors" / "fsm.yaml"))
    got = check_state_diagram(render(behavior, "mermaid"))
    names = {k: label.split("<br/>")[0] for k, label in got["states"].items()}  # (then facts)
    assert names[got["initial"]] == "MoveForward"
    labels = [(names[a], names[b], label) for a, b, label in got["edges"]]
    assert labels[:2] == [
        ("MoveForward", "GoBack", "1. bumper"),
        ("MoveForward", "MoveInSpiral", "2. t > MOVE_FORWARD_TIME"),
    ]
    assert ("Rotate", "MoveForward", "1. t > turn_time") in labels
    tricky = check_state_diagram(render(validate_file(write(TRICKY_FSM)), "mermaid"))
    texts = [label for _, _, label in tricky["edges"]]
    assert "1. bumper or (t >= 1 and x <= 2)" in texts
    assert "2. not bumper and t != 3 and y < 1" in texts
    assert ("s2", "[*]", "") in tricky["edges"]  # the final state


def test_a_transition_is_drawn_with_its_do_action(write):
    """A transition's do: was in no picture: `1. t > k → End`, its action left out."""
    behavior = validate_file(write(TRICKY_FSM))
    action = "n = n + 1; far = x > 2 or y < 1"
    text = render(behavior, "text").splitlines()
    assert f"      1. t > k → End / {action}" in text
    assert "      1. bumper or (t >= 1 and x <= 2) → B" in text  # (none: nothing added)
    mermaid = render(behavior, "mermaid")
    # A stateDiagram description ends at `;`: the assignments' separator is #59;.
    assert "    s1 --> s2: 1. t #gt; k / n = n + 1#59; far = x #gt; 2 or y #lt; 1\n" in mermaid
    edges = check_state_diagram(mermaid)["edges"]
    assert ("s1", "s2", f"1. t > k / {action}") in edges
    assert f's1 -> s2 [label="1. t > k / {action}"];' in render(behavior, "dot")
    write(TRICKY_FSM, "tricky.yaml")
    machine = validate_file(write("kind: bt\nname: leaf\ntree: {fsm: tricky.yaml, name: m}\n"))
    label = "1. t #gt; k / n = n + 1; far = x #gt; 2 or y #lt; 1"  # (in quotes: ; as it is)
    assert f'    n0s1 -->|"{label}"| n0s2' in render(machine, "mermaid").splitlines()
    assert f'label="1. t > k / {action}", constraint=false];' in render(machine, "dot")


def test_bt_mermaid_content(write):
    got = check_flowchart(render(validate_file(str(ROOT / "behaviors" / "bt.yaml")), "mermaid"))
    titles = [lines[0] for lines in got["nodes"].values()]
    assert titles == ["? root", "→ node1", "MoveForward", "MoveInSpiral", "→ node2", "GoBack",
                      "Rotate"]  # fmt: skip
    assert got["nodes"]["n2"][1:] == [
        "on enter: drive (FORWARD_SPEED, 0)",
        "fail: bumper",
        "succeed: t > MOVE_FORWARD_TIME",
    ]
    assert got["nodes"]["n6"][1] == (
        "on enter: turn_time = uniform(-pi / ANGULAR_SPEED, pi / ANGULAR_SPEED); "
        "drive (0, ANGULAR_SPEED)"
    )
    assert got["edges"][:2] == [("n0", "n1"), ("n0", "n4")]  # children in order
    tricky = check_flowchart(render(validate_file(write(TRICKY_BT)), "mermaid"))
    titles = [lines[0] for lines in tricky["nodes"].values()]
    assert titles[0] == "⁇ root" and "inverter inv" in titles and "◇ Near" in titles
    assert any(t.startswith("timeout 2 s") for t in titles)
    assert any(t.startswith("retry ×3") for t in titles)
    assert any(t.startswith("repeat forever") for t in titles)
    assert ["Go", "fail: bumper", "succeed: t >= 3 and x < 1", "drive: (0.5, 0)"] in list(
        tricky["nodes"].values()
    )


def test_graphs_label_instances_as_traces_and_summaries_name_them(write):
    # A subtree whose root is a leaf keeps the leaf's name (Forward) but runs as the
    # instance (root/patrol/Cruise, root/patrol/cruise_again); a leaf used twice is Go#2.
    path = write(
        """\
        kind: bt
        name: wander
        subtrees:
          Cruise: {type: action, name: Forward, drive: {linear: 0.4}, success: t > 5}
        leaves:
          Go: {drive: {linear: 0.1}, success: t > 1}
        tree:
          type: sequence
          name: patrol
          children:
            - {subtree: Cruise}
            - Go
            - {subtree: Cruise, name: cruise_again}
            - Go
        """
    )
    behavior = validate_file(path)
    got = check_flowchart(render(behavior, "mermaid"))
    titles = [lines[0] for lines in got["nodes"].values()]
    assert titles == ["→ patrol", "Cruise", "Go", "cruise_again", "Go#2"]
    dot = render(behavior, "dot")
    assert 'label="Cruise\\n' in dot and 'label="cruise_again\\n' in dot
    text = render(behavior, "text")
    assert "├── Cruise\n" in text and "├── cruise_again\n" in text and "└── Go#2\n" in text
    assert "Forward" not in text


# One DOT attribute: key=value, the value a quoted string (any escaped character) or an id.
_DOT_ATTR = r'\w+=(?:"(?:[^"\\]|\\.)*"|\w+)'
_DOT_EDGE = rf"(\w+) -> (\w+)(?: \[{_DOT_ATTR}(?:, {_DOT_ATTR})*\])?;"


def check_dot_structure(text: str) -> None:
    assert text.startswith("digraph ") and text.rstrip().endswith("}")
    # Nodes and edges at any depth: compound states and a state's tree are clusters.
    declared = set(re.findall(r"^ +(\w+) \[", text, flags=re.M))
    for line in text.splitlines():
        if " -> " in re.sub(r'"(?:[^"\\]|\\.)*"', '""', line):  # an edge, one a line
            # Every edge is `a -> b [k=v, k=v];`: one attribute list, each attribute whole
            # (an edge between two compound states once wrote `ltail=c0], lhead=c2]`).
            m = re.fullmatch(" +" + _DOT_EDGE, line)
            assert m, f"not a DOT edge statement: {line!r}"
            assert m.group(1) in declared and m.group(2) in declared
    body = re.sub(r'"(?:[^"\\]|\\.)*"', '""', text)  # strings may hold anything
    opened = body.count("{")
    assert opened == body.count("}") == 1 + body.count("subgraph cluster_")


# The docs' example files that show an error on purpose (the page prints its diagnostic).
DOCS_BROKEN_ON_PURPOSE = {"typo.yaml", "broken.yaml"}


def docs_behaviors(where: Path) -> list[str]:
    """Every behavior file the docs pages show (`<!-- file: NAME -->`), written beside
    copies of behaviors/ and tests/fixtures/ as the docs tests run them (a spec, which
    has no `kind:`, is not a behavior)."""
    pages = sorted(p.name for p in (ROOT / "docs").glob("*.md"))
    files = [f for page in pages for f in examples(page)[0]]
    scratch(where, files, ("behaviors", "tests/fixtures"))
    return [
        str(where / name)
        for name, text in files
        if re.search(r"^kind: (fsm|bt)$", text, flags=re.M) and name not in DOCS_BROKEN_ON_PURPOSE
    ]


def all_graph_inputs(write, tmp_path) -> list[str]:
    docs = docs_behaviors(tmp_path / "docs")
    assert len(docs) >= 6  # the pages' examples were found
    return [*FIXTURES, *docs, write(TRICKY_FSM), write(TRICKY_BT)]


def test_the_graph_inputs_hold_a_transition_between_two_compound_states(write, tmp_path):
    """The case that once wrote a stray `]`: clean-and-dock's Work -> GoHome."""
    fsms = [validate_file(p).fsm for p in all_graph_inputs(write, tmp_path)]
    assert any(
        fsm.states[tr.target].children
        for fsm in fsms
        if fsm is not None
        for s in fsm.states
        if s.children
        for tr in s.transitions
    )


def test_mermaid_of_every_state_machine_is_well_formed(write, tmp_path):
    # The docs' examples too; clean-and-dock's Work -> GoHome is `s0 --> s2` at the top,
    # a composite state to a composite state, which stateDiagram-v2 draws as such.
    # (Trees: check_flowchart reads no subgraphs, which the docs' includes draw.)
    for path in all_graph_inputs(write, tmp_path):
        behavior = validate_file(path)
        if behavior.kind == "fsm":
            check_state_diagram(render(behavior, "mermaid"))


def test_dot_structure(write, tmp_path):
    for path in all_graph_inputs(write, tmp_path):
        check_dot_structure(render(validate_file(path), "dot"))


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz `dot` is not installed")
def test_dot_is_accepted_by_graphviz(write, tmp_path):
    for path in all_graph_inputs(write, tmp_path):
        text = render(validate_file(path), "dot")
        done = subprocess.run(
            ["dot", "-Tsvg"], input=text.encode(), capture_output=True, timeout=60, check=False
        )
        assert done.returncode == 0, (path, done.stderr.decode())
        assert b"<svg" in done.stdout


SELF_LOOPS = """\
kind: fsm
name: selfloop
initial: Outer
states:
  Outer:
    initial: A
    transitions: [{when: bumper, to: Outer}, {when: t > 50, to: B}]
    states:
      A: {drive: {linear: 0.3, angular: 0}, transitions: [{when: t > 3, to: B}]}
      B: {drive: {linear: 0, angular: 1}, transitions: [{when: t > 1, to: Outer}]}
"""


def test_an_edge_is_clipped_at_a_cluster_only_when_its_other_end_is_outside_it(write):
    # Outer -> Outer, Outer -> its child B and B -> Outer all have both ends inside
    # Outer's cluster: clipping there makes Graphviz warn ("head is inside tail cluster").
    text = render(validate_file(write(SELF_LOOPS, "selfloop.yaml")), "dot")
    edges = [line.strip() for line in text.splitlines() if " -> " in line]
    assert 's1 -> s1 [label="1. bumper"];' in edges
    assert 's1 -> s2 [label="2. t > 50"];' in edges
    assert 's2 -> s1 [label="1. t > 1"];' in edges
    assert "__start -> s1 [lhead=cluster_s0];" in edges  # (from outside: clipped)
    if shutil.which("dot"):
        done = subprocess.run(["dot", "-Tsvg"], input=text.encode(), capture_output=True)
        assert done.returncode == 0 and done.stderr == b"", done.stderr


def test_text_tree():
    text = render(validate_file(str(ROOT / "behaviors" / "bt.yaml")), "text")
    lines = text.splitlines()
    assert lines[:4] == ["roomba-lab-bt (bt)", "? root", "├── → node1", "│   ├── MoveForward"]
    assert "│   │   fail: bumper" in lines and "└── → node2" in lines
    assert "    └── Rotate" in lines
    fsm = render(validate_file(str(ROOT / "behaviors" / "fsm.yaml")), "text").splitlines()
    assert fsm[1] == "▶ MoveForward  (initial)"
    assert fsm.index("      1. bumper → GoBack") < fsm.index(
        "      2. t > MOVE_FORWARD_TIME → MoveInSpiral"
    )


def test_unknown_format():
    with pytest.raises(UsageError, match=r"^--format svg: unknown format; choose from mermaid"):
        render(validate_file(str(ROOT / "behaviors" / "fsm.yaml")), "svg")


def test_cli_graph(tmp_path, write):
    runner = CliRunner()
    fsm = str(ROOT / "behaviors" / "fsm.yaml")
    default = runner.invoke(main, ["graph", fsm])
    assert default.exit_code == 0 and default.output.startswith("stateDiagram-v2")
    out = tmp_path / "bt.dot"
    done = runner.invoke(main, ["graph", str(ROOT / "behaviors" / "bt.yaml"), "--format", "dot",
                                "-o", str(out)])  # fmt: skip
    assert done.exit_code == 0 and out.read_text().startswith('digraph "roomba-lab-bt"')
    text = runner.invoke(main, ["graph", fsm, "--format", "text"])
    assert "▶ MoveForward" in text.output
    assert runner.invoke(main, ["graph", fsm, "--format", "svg"]).exit_code == 2
    bad = runner.invoke(main, ["graph", write("kind: fsm\nname: x\n")])
    assert bad.exit_code == 1 and "missing required key 'initial'" in bad.output
    helped = runner.invoke(main, ["graph", "--help"])
    assert "Example:" in helped.output and "roombactl graph" in helped.output


# Expressions written as YAML blocks (`when: |`): their newlines are the file's, not the
# label's (a Mermaid statement ended at the first one).
MULTILINE_FSM = """\
kind: fsm
name: blocks
variables: {seq: 0}
initial: A
states:
  A:
    on_enter:
      seq: |
        (seq
        + 1)
    drive: {linear: 0.1}
    transitions:
      - when: |
          (t > 1 and
          not bumper)
        to: B
        do:
          seq: |
            (seq * 10
            + 9)
  B:
    final: true
"""

MULTILINE_BT = """\
kind: bt
name: blocks
tree:
  type: timeout
  seconds: 3
  child:
    type: action
    name: Go
    drive: {linear: 0.1}
    success: |
      (t > 1 and
        x < 2)
"""


def test_a_multi_line_expression_is_one_line_in_every_label(write):
    fsm = validate_file(write(MULTILINE_FSM))
    condition, action = "(t > 1 and not bumper)", "seq = (seq * 10 + 9)"
    mermaid = render(fsm, "mermaid")
    assert "    s0 --> s1: 1. (t #gt; 1 and not bumper) / seq = (seq * 10 + 9)\n" in mermaid
    assert check_state_diagram(mermaid)["edges"][0] == ("s0", "s1", f"1. {condition} / {action}")
    text = render(fsm, "text").splitlines()
    assert "      on enter: seq = (seq + 1)" in text
    assert f"      1. {condition} → B / {action}" in text
    assert f'    s0 -> s1 [label="1. {condition} / {action}"];' in render(fsm, "dot")
    bt = validate_file(write(MULTILINE_BT))
    assert check_flowchart(render(bt, "mermaid"))["nodes"] == {
        "n0": ["timeout 3 s"],
        "n1": ["Go", "succeed: (t > 1 and x < 2)", "drive: (0.1, 0)"],
    }
    dot = render(bt, "dot")
    assert 'label="timeout 3 s"' in dot
    assert 'label="Go\\nsucceed: (t > 1 and x < 2)\\ndrive: (0.1, 0)"' in dot
    assert render(bt, "text").splitlines()[1:] == [
        "timeout 3 s",
        "└── Go",
        "    succeed: (t > 1 and x < 2)",
        "    drive: (0.1, 0)",
    ]
    xml = render(bt, "btcpp")  # (an attribute's newline is written &#10;)
    assert '<Go name="Go" success="(t &gt; 1 and x &lt; 2)" linear="0.1" />' in xml
