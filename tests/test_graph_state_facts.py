"""An FSM's diagrams show what each state does (its on enter, on exit and drive, a line
each, as a tree's diagrams show a leaf's): a transition such as ``t > turn_time`` reads a
variable the state's on enter sets, which the picture once left out."""

from __future__ import annotations

from pathlib import Path

from roombactl.engine.graph import render
from roombactl.engine.validate import validate_file
from test_graph import check_dot_structure, check_state_diagram  # tests/ is on sys.path

ROOT = Path(__file__).resolve().parent.parent

NESTED = """\
kind: fsm
name: nested
variables: {laps: 0, note: false}
initial: Work
states:
  Work:
    initial: Go
    on_enter: {note: 'x > 1 and y < 2'}
    on_exit: {laps: laps + 1}
    transitions: [{when: t > 20, to: Home}]
    states:
      Go: {drive: {linear: 0.3}, transitions: [{when: t > 3, to: Turn}]}
      Turn:
        on_exit: {drive: {linear: 0, angular: 0}}
        drive: {angular: 1}
        transitions: [{when: t > 1, to: Go}]
  Home:
    final: true
"""


def test_the_fsm_mermaid_states_say_what_they_do():
    got = check_state_diagram(
        render(validate_file(str(ROOT / "behaviors" / "fsm.yaml")), "mermaid")
    )
    assert got["states"]["s3"] == (
        "Rotate<br/>on enter: turn_time = uniform(-pi / ANGULAR_SPEED, pi / ANGULAR_SPEED)"
        "<br/>drive: (0, ANGULAR_SPEED)"
    )
    assert got["states"]["s0"] == "MoveForward<br/>drive: (FORWARD_SPEED, 0)"


def test_the_fsm_dot_states_say_what_they_do():
    text = render(validate_file(str(ROOT / "behaviors" / "fsm.yaml")), "dot")
    check_dot_structure(text)
    assert (
        '    s3 [label="Rotate\\non enter: turn_time = uniform(-pi / ANGULAR_SPEED, '
        'pi / ANGULAR_SPEED)\\ndrive: (0, ANGULAR_SPEED)"];\n'
    ) in text


def test_compound_and_nested_states_say_what_they_do_escaped(write):
    behavior = validate_file(write(NESTED))
    mermaid = render(behavior, "mermaid")
    got = check_state_diagram(mermaid)  # a composite state with facts is still well formed
    assert got["states"]["s0"] == (
        "Work<br/>on enter: note = x > 1 and y < 2<br/>on exit: laps = laps + 1"
    )
    assert got["states"]["s1"] == "Go<br/>drive: (0.3, 0)"
    assert got["states"]["s2"] == "Turn<br/>on exit: drive (0, 0)<br/>drive: (0, 1)"
    # Escaped as a tree node's label is: no raw < or > in the statement.
    assert (
        '    state "Work<br/>on enter: note = x #gt; 1 and y #lt; 2<br/>'
        'on exit: laps = laps + 1" as s0\n'
    ) in mermaid
    assert "    state s0 {\n" in mermaid
    dot = render(behavior, "dot")
    check_dot_structure(dot)
    assert (
        '        label="Work\\non enter: note = x > 1 and y < 2\\non exit: laps = laps + 1";\n'
    ) in dot
    assert '        s2 [label="Turn\\non exit: drive (0, 0)\\ndrive: (0, 1)"];\n' in dot


def test_the_text_tree_keeps_its_state_facts(write):
    text = render(validate_file(write(NESTED)), "text").splitlines()
    assert text[1:4] == [
        "▶ Work  (initial)",
        "      on enter: note = x > 1 and y < 2",
        "      on exit: laps = laps + 1",
    ]
    assert "          on exit: drive (0, 0)" in text
    assert "          drive: (0, 1)" in text
