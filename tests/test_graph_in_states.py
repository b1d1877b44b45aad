"""A tree inside an FSM state is drawn as a ``kind: bt`` file's tree (trial 72, #7): in
Mermaid and DOT too, its leaves with their conditions and drives, a machine leaf as a
composite of its states with their numbered transitions, an included file's tree in a
cluster (DOT: dashed) or composite (Mermaid) named after the file, as `--format text`
and docs/format.md ("Names") have it."""

from __future__ import annotations

import re

import pytest
from composed_files import write_composed  # tests/ is on sys.path
from roombactl.engine.graph import render
from roombactl.engine.validate import validate_file
from test_graph import check_dot_structure, check_state_diagram


@pytest.fixture
def main_yaml(tmp_path, monkeypatch):
    write_composed(tmp_path)
    monkeypatch.chdir(tmp_path)
    return validate_file("main.yaml")


def test_mermaid_draws_the_tree_of_a_state_whole(main_yaml):
    text = render(main_yaml, "mermaid")
    got = check_state_diagram(text)
    states = got["states"]
    assert states["s1n2"] == "Cruise<br/>fail: bumper<br/>succeed: t > CRUISE<br/>drive: (0.4, 0)"
    assert states["s1n5"] == (
        "GoBack<br/>on enter: escapes = escapes + 1; drive (-0.1, 0)<br/>succeed: t > BACK_TIME"
    )
    # The included files, each a composite named after it, holding its tree.
    assert states["s1c0"] == "parts/clean.yaml" and states["s1c4"] == "parts/escape.yaml"
    assert '            state s1c0 {\n                state "? clean" as s1n0\n' in text
    assert '                state s1c4 {\n                    state "→ escape" as s1n4\n' in text
    # The machine leaf: a composite of its states and their numbered transitions.
    assert states["s1n3"] == "⊞ spot"
    assert [states[f"s1n3s{k}"] for k in range(3)] == [
        "Spin<br/>drive: (0.2, SPIN)",
        "Done",
        "Fail",
    ]
    assert ("s1n3s0", "s1n3s2", "1. bumper") in got["edges"]
    assert ("s1n3s0", "s1n3s1", "2. t > SPOT_TIME") in got["edges"]
    # The tree's edges: into an included tree, to its composite (whose [*] is its root).
    assert ("s1n0", "s1c4", "") in got["edges"] and ("s1n4", "s1n5", "") in got["edges"]
    assert "                    [*] --> s1n4\n" in text


def test_dot_draws_the_tree_of_a_state_whole(main_yaml):
    text = render(main_yaml, "dot")
    check_dot_structure(text)
    assert (
        's1n2 [shape=box, style=rounded, label="Cruise\\nfail: bumper\\nsucceed: t > CRUISE'
        '\\ndrive: (0.4, 0)"];'
    ) in text
    assert (
        'subgraph cluster_s1c0 {\n                label="parts/clean.yaml"; style=dashed;' in text
    )
    assert (
        'subgraph cluster_s1c4 {\n                    label="parts/escape.yaml"; style=dashed;'
        in (text)
    )
    assert 'subgraph cluster_s1n3 {\n                    label="⊞ spot"; style=rounded;' in text
    # A machine leaf's state shows what it does, as the FSM's own diagram does.
    assert 's1n3s0 [shape=box, style=rounded, label="Spin\\ndrive: (0.2, SPIN)"];' in text
    assert 's1n3s0 -> s1n3s2 [label="1. bumper", constraint=false];' in text
    assert 's1n3s0 -> s1n3s1 [label="2. t > SPOT_TIME", constraint=false];' in text
    assert "s1n0 -> s1n4;" in text and "s1 -> s1n0 [style=dotted, arrowhead=none];" in text


def test_a_states_tree_has_the_labels_of_the_same_tree_drawn_alone(main_yaml):
    """One renderer: every node label of the state's tree is the bt file's, in order."""
    alone = validate_file("parts/clean.yaml")
    labels = r'\[(?:shape=\w+(?:, style=\w+)?), label="((?:[^"\\]|\\.)*)"\]'
    in_state = re.findall(r"s1n\d+ " + labels, render(main_yaml, "dot"))
    drawn_alone = re.findall(r"  n\d+ " + labels, render(alone, "dot"))
    # (the root is the include's instance there: named after it, as traces name it)
    assert in_state[0] == "? clean" and drawn_alone[0] == "? root"
    assert in_state[1:] == drawn_alone[1:]
    assert len(in_state) == 7 and in_state[3] == ""  # (the machine leaf: its point)
