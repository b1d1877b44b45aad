"""The validate stage: every mistake reported at once, each located, with did-you-mean."""

from __future__ import annotations

import pytest
from roombactl.engine.errors import BehaviorFileError, UsageError
from roombactl.engine.validate import validate_file

FSM = """\
kind: fsm
name: t
constants:
  SPEED: 0.5
initial: A
states:
  A:
    drive: {linear: SPEED, angular: 0}
    transitions:
      - {when: t > 1, to: B}
  B:
    drive: {linear: 0, angular: 1}
    transitions:
      - {when: bumper, to: A}
"""


def errors(path: str) -> list[str]:
    with pytest.raises(BehaviorFileError) as info:
        validate_file(path)
    return [d.render() for d in info.value.diagnostics]


def one(path: str) -> str:
    found = errors(path)
    assert len(found) == 1, found
    return found[0]


def test_valid_file_passes(write):
    behavior = validate_file(write(FSM))
    assert [s.name for s in behavior.fsm.states] == ["A", "B"]


def test_unknown_key_with_suggestion_points_at_key(write):
    path = write(FSM.replace("    drive: {linear: SPEED, angular: 0}", "    drve: {linear: SPEED}"))
    assert one(path) == f"{path}:8:5: states.A.drve: unknown key 'drve' (did you mean 'drive'?)"


def test_missing_required_key(write):
    path = write(FSM.replace("initial: A\n", ""))
    assert one(path).endswith("initial: missing required key 'initial'")


def test_wrong_type(write):
    path = write(FSM.replace("transitions:\n      - {when: t > 1, to: B}", "transitions: 5"))
    assert "states.A.transitions: expected a list" in one(path)


def test_list_where_mapping_belongs(write):
    assert "a behavior file is a mapping" in one(write("- kind: fsm\n"))
    assert "states: expected a mapping" in one(write(FSM.split("states:")[0] + "states: [A]\n"))


def test_bad_kind(write):
    assert "kind must be 'fsm' or 'bt'" in one(write("kind: machine\nname: x\n"))
    assert "missing required key 'kind'" in one(write("name: x\n"))
    assert "looks like a spec" not in one(write("name: x\n"))


def test_a_misspelt_kind_is_one_unknown_key_and_the_rest_is_checked(write):
    """`kidn: fsm` (or `type: fsm`, as other formats say) is one mistake, said once at
    its key, and the file is checked as that kind, so every other mistake shows too; with
    a value that is no kind, the one line says that as well."""
    body = FSM.split("\n", 1)[1]
    assert FSM.startswith("kind: fsm\n")
    path = write("kidn: fsm\n" + body.replace("initial: A", "initial: AA"))
    assert errors(path) == [
        f"{path}:1:1: kidn: unknown key 'kidn' (did you mean 'kind'?)",
        f"{path}:5:10: initial: unknown state 'AA' (did you mean 'A'?)",
    ]
    path = write("type: fsm\n" + body)
    assert errors(path) == [
        f"{path}:1:1: type: unknown key 'type' (did you mean 'kind'?"
        " roombactl's name for the file's kind)"
    ]
    # The near miss holding a kind is the one meant; `kidn: world` is only the key's mistake.
    path = write("kid: 3\nknd: fsm\n" + body.replace("initial: A", "initial: AA"))
    assert [e.split(": ", 2)[1] for e in errors(path)] == ["kid", "knd", "initial"]
    path = write("kidn: world\nname: w\n")
    assert errors(path) == [f"{path}:1:1: kidn: unknown key 'kidn' (did you mean 'kind'?)"]
    for value, shown in (("fs", "'fs'"), ("[fsm]", "a list")):
        path = write(f"name: x\nkidn: {value}\n")
        assert errors(path) == [
            f"{path}:2:1: kidn: unknown key 'kidn' (did you mean 'kind'?);"
            f" a file's kind is 'fsm' or 'bt', got {shown}"
        ]
    assert errors(write("nme: x\n"))[0].endswith("kind: missing required key 'kind' (fsm or bt)")


def test_a_bt_written_with_root_is_told_its_name(write):
    """py_trees and BehaviorTree.CPP call the top of the tree its root: `root:` means
    `tree:`, one mistake said once (not also "missing required key 'tree'")."""
    path = write("kind: bt\nname: t\nroot: {type: action, name: a, until: t > 1}\n")
    assert errors(path) == [
        f"{path}:3:1: root: unknown key 'root' (did you mean 'tree'?"
        " roombactl's name for a behavior tree's root)"
    ]


def test_a_spec_read_as_a_behavior_says_it_looks_like_one(write):
    """Specs are told apart by name (``*.spec.yaml``), which stdin has not."""
    spec = "behavior: fsm.yaml\nexpect:\n  - at: 1\n    expect: coverage >= 0\n"
    message = one(write(spec))
    assert "missing required key 'kind'" in message and "looks like a spec" in message


def test_unknown_target_and_initial_with_suggestion(write):
    path = write(FSM.replace("to: B}", "to: Bb}").replace("initial: A", "initial: AA"))
    found = errors(path)
    assert f"{path}:5:10: initial: unknown state 'AA' (did you mean 'A'?)" in found
    assert (
        f"{path}:10:27: states.A.transitions[0].to: unknown state 'Bb' (did you mean 'B'?)" in found
    )


def test_unknown_constant_in_expression(write):
    path = write(FSM.replace("linear: SPEED,", "linear: SPED,"))
    assert one(path).endswith("states.A.drive.linear: unknown name 'SPED' (did you mean 'SPEED'?)")


def test_constant_cycle(write):
    path = write(FSM.replace("  SPEED: 0.5\n", "  SPEED: LOOP\n  LOOP: SPEED * 2\n"))
    assert any("constants form a cycle: SPEED -> LOOP -> SPEED" in e for e in errors(path))


def test_constants_may_use_later_constants(write):
    path = write(FSM.replace("  SPEED: 0.5\n", "  SPEED: HALF * 2\n  HALF: 0.25\n"))
    assert validate_file(path).constants["SPEED"] == 0.5


def test_non_finite_numbers_rejected(write):
    base = FSM + "sim: {duration: inf, dt: 0}\n"
    found = errors(write(base))
    assert any("sim.duration: must be a finite number" in e for e in found)
    assert any("sim.dt: must be from 0.0001 to 1 s, got 0" in e for e in found)
    assert "must be a finite number" in one(write(FSM.replace("SPEED: 0.5", "SPEED: 1e400")))


def test_unknown_sensor_and_missing_sensor(write):
    path = write(FSM + "robot: {sensors: [bumper, bumpr]}\n")
    assert "unknown sensor 'bumpr' (did you mean 'bumper'?)" in one(path)
    path = write(FSM.replace("when: bumper", "when: bumper_left"))
    assert "the robot has no sensor 'bumper_left'" in one(path)
    ok = write(
        FSM.replace("when: bumper", "when: bumper_left") + "robot: {sensors: [bumper_left]}\n"
    )
    assert "bumper_left" in validate_file(ok).sensors_read


def test_a_variable_named_as_a_built_in_is_one_error_at_its_declaration(write):
    """trial 59: `variables: {log: 0}` and its uses gave ten lines of "'log' is already a
    constant or reserved name" / "cannot assign 'log'"; one line says what log is."""
    path = write(
        """\
        kind: fsm
        name: l
        variables: {log: 0}
        initial: A
        states:
          A:
            on_enter: {log: log + 1}
            transitions:
              - {when: log > 3, to: B, do: {log: 0}}
          B:
            on_exit: {log: 2}
            transitions: [{when: t > 1, to: A}]
        """
    )
    assert located(path) == [
        "3:13: variables.log: 'log' is a built-in function of the expression library "
        "(log(): natural log, or log to a base): a variable needs another name",
    ]


def test_an_undeclared_assignment_to_a_built_in_is_said_once(write):
    text = FSM.replace("  A:\n", "  A:\n    on_enter: {sin: 1}\n")
    text = text.replace("  B:\n", "  B:\n    on_enter: {sin: 2}\n")
    found = errors(write(text))
    assert len(found) == 1 and found[0].endswith(
        "states.A.on_enter.sin: cannot assign 'sin': it is a built-in function of the "
        "expression library (sin(): sine (radians))"
    )


def test_condition_and_number_types(write):
    assert "expected a condition" in one(write(FSM.replace("when: bumper", "when: x + 1")))
    assert "expected a number" in one(write(FSM.replace("linear: 0,", "linear: bumper,")))


def test_reserved_names(write):
    path = write(FSM.replace("  SPEED: 0.5\n", "  SPEED: 0.5\n  pi: 3\n"))
    assert one(path).endswith(
        "constants.pi: 'pi' is a built-in constant (3.14159): a constant needs another name"
    )
    path = write(FSM.replace("  B:\n", "  B:\n    on_enter: {bumper: 1}\n"))
    assert "cannot assign 'bumper'" in one(path)


def test_python_keywords_and_names_starting_with_two_underscores_are_reserved(write):
    """They were taken: `constants: {True: 5}` then `when: t > True` read the keyword."""
    path = write(
        "kind: fsm\nname: k\n"
        "constants: {True: 1, None: 2, lambda: 3, __import__: 4, true: 5, match: 6, _: 7}\n"
        "variables: {class: 0, __y: 1}\n"
        "initial: A\nstates:\n"
        "  A: {drive: {linear: 0.1}, transitions: [{when: t > match + _, to: if}]}\n"
        "  if: {final: true}\n"
    )
    keyword = "is a Python keyword (expressions are written in Python's syntax)"
    dunder = "is a name starting with __ (Python keeps those for its own: __import__, __builtins__)"
    constant, variable = "a constant needs another name", "a variable needs another name"
    assert errors(path) == [
        f"{path}:3:13: constants.True: 'True' is a truth value: {constant}",
        f"{path}:3:22: constants.None: 'None' {keyword}: {constant}",
        f"{path}:3:31: constants.lambda: 'lambda' {keyword}: {constant}",
        f"{path}:3:42: constants.__import__: '__import__' {dunder}: {constant}",
        f"{path}:3:57: constants.true: 'true' is a truth value: {constant}",
        f"{path}:4:13: variables.class: 'class' {keyword}: {variable}",
        f"{path}:4:23: variables.__y: '__y' {dunder}: {variable}",
        f"{path}:8:3: states.if: 'if' {keyword}: a state needs another name",
    ]  # (soft keywords, match and _, are names like any other)


def test_every_error_reported_at_once(write):
    text = (
        FSM.replace("initial: A", "initial: Z")
        .replace("linear: SPEED,", "linear: SPD,")
        .replace("to: B}", "to: C}")
        .replace("    drive: {linear: 0, angular: 1}", "    drive: {linear: 0, angula: 1}")
        .replace("when: bumper", "when: bumper.real")
    )
    found = errors(write(text))
    assert len(found) == 5, found
    lines = [int(e.split(":")[1]) for e in found]
    assert lines == sorted(lines)


def test_duplicate_keys_are_reported_with_every_other_error(write):
    """Each duplicate key, located, and the file's other mistakes with them: the first
    value is the one checked."""
    path = write(
        "kind: fsm\nname: x\nname: y\ninitial: S\nstates:\n"
        "  S: {drive: {linear: 0.1}}\n  S: {drive: {linear: 0.2}}\n  T: {drve: 1}\n"
    )
    assert errors(path) == [
        f"{path}:3:1: name: duplicate key 'name' (first at 2:1)",
        f"{path}:7:3: states.S: duplicate key 'S' (first at 6:3)",
        f"{path}:8:7: states.T.drve: unknown key 'drve' (did you mean 'drive'?)",
    ]


def test_duplicate_keys_in_an_included_file_are_reported_there(write, tmp_path):
    write("kind: bt\nname: p\ntree: {type: action, name: A, name: B}\n", "part.yaml")
    path = write("kind: bt\nname: main\ntree: {include: part.yaml, wiht: 1}\n")
    # In reading order: the include (3:17) is written before the misspelt key (3:28).
    assert errors(path) == [
        f"{tmp_path / 'part.yaml'}:3:31: tree.name: duplicate key 'name' (first at 3:22) "
        f"(included from {path}:3:17)",
        f"{path}:3:28: tree.wiht: unknown key 'wiht' (did you mean 'with'?)",
    ]


def test_a_value_no_member_of_a_union_accepts_gets_one_line_saying_what_is_accepted(write):
    """Not one line per member at the same spot; and a value shaped like one member (a
    mapping) gets only that member's errors."""
    path = write(
        "kind: fsm\nname: x\ninitial: S\nrobot: {start: 5}\nstates:\n"
        "  S: {drive: {linear: 0.1}, final: maybe}\n  T: {final: [1]}\n"
    )
    assert errors(path) == [
        f"{path}:4:16: robot.start: expected a mapping or a string, got 5",
        f"{path}:6:36: states.S.final: expected true, false, success or failure, got 'maybe'",
        f"{path}:7:14: states.T.final: expected true, false, success or failure, got a list",
    ]
    path = write("kind: fsm\nname: x\ninitial: S\nrobot: {start: {x: [1]}}\nstates: {S: {}}\n")
    assert errors(path) == [
        f"{path}:4:20: robot.start.x: expected a number or an expression, got a list",
    ]


def test_a_string_that_is_no_name_where_a_union_takes_a_name_gets_one_line(write):
    # A string has the name member's type, but breaks its rule: that is a form the union
    # accepts too, not a second line ("... is not a valid name" and "expected a mapping").
    path = write("kind: fsm\nname: x\ninitial: S\nrobot: {start: a-b}\nstates: {S: {}}\n")
    assert errors(path) == [
        f"{path}:4:16: robot.start: expected a mapping or a name (letters, digits and _, "
        "not starting with a digit), got 'a-b'",
    ]


def test_a_union_member_s_own_reason_is_the_one_line_at_its_spot():
    # A rule no form says (at least 1): the member whose type the value has says why;
    # the members of other types add nothing.
    from typing import Annotated

    from pydantic import Field, ValidationError
    from roombactl.engine.loader import load_text
    from roombactl.engine.model.common import Spec
    from roombactl.engine.validate import pydantic_diagnostics

    class Counted(Spec):
        n: Annotated[int, Field(ge=1)] | dict[str, int]

    loaded = load_text("n: 0\n", "c.yaml")
    with pytest.raises(ValidationError) as exc:
        Counted.model_validate(loaded.data)
    found = pydantic_diagnostics(exc.value, loaded.data, loaded.source)
    assert [d.render() for d in found] == [
        "c.yaml:1:4: n: input should be greater than or equal to 1, got 0"
    ]


BT = """\
kind: bt
name: t
leaves:
  Go: {drive: {linear: 0.5}, failure: bumper, success: t > 1}
  Back: {drive: {linear: -0.1}, success: t > 0.5}
tree:
  type: selector
  name: root
  children:
    - Go
    - {type: sequence, name: s, children: [Back, Go]}
"""


def test_bt_valid_and_paths(write):
    behavior = validate_file(write(BT))
    assert [n.path for n in behavior.nodes()] == [
        "root",
        "root/Go",
        "root/s",
        "root/s/Back",
        "root/s/Go",
    ]


def test_bt_unknown_leaf_with_suggestion(write):
    assert "unknown leaf 'Bak' (did you mean 'Back'?)" in one(write(BT.replace("[Back,", "[Bak,")))


def test_bt_bad_node_type_and_duplicate_names(write):
    assert "tree.children[1].type: unknown node type 'sequense' (did you mean 'sequence'?)" in one(
        write(BT.replace("type: sequence", "type: sequense"))
    )
    assert "name 'root' is used twice" in one(write(BT.replace("name: s,", "name: root,")))
    assert "already a leaf definition" in one(write(BT.replace("name: s,", "name: Go,")))


def test_bt_decorator_parameters(write):
    text = BT.replace("    - Go\n", "    - {type: repeat, n: 0, child: Go}\n")
    assert "must be at least 1" in one(write(text))
    text = BT.replace("    - Go\n", "    - {type: timeout, seconds: -1, child: Go}\n")
    assert "must be greater than 0" in one(write(text))


def test_errors_inside_a_broken_tree_still_checked(write):
    text = BT.replace("    - Go\n", "    - {type: inverter, chld: Go}\n    - Goo\n")
    found = errors(write(text))
    assert any("unknown key 'chld'" in e for e in found)
    assert any("unknown leaf 'Goo'" in e for e in found)


# A tree's file head: its tree starts on line 5.
WITH_BACK = """\
kind: bt
name: t
leaves:
  Back: {drive: {linear: -0.1}, success: t > 0.5}
"""


def located(path: str) -> list[str]:
    """The file's diagnostics as `LINE:COL: path: message`, without the file name."""
    return [e.removeprefix(f"{path}:") for e in errors(path)]


def places(path: str) -> list[list[str]]:
    """Where the file's diagnostics are: [LINE:COL, path] each."""
    return [e.split(": ", 2)[:2] for e in located(path)]


def test_a_node_of_unknown_type_hides_none_of_its_childrens_mistakes(write):
    """trial 59: `type: sequense` hid the unknown leaf and `n: 0` inside it."""
    path = write(
        WITH_BACK
        + """\
tree:
  type: selector
  name: root
  children:
    - {type: sequense, children: [Bak, {type: repeat, n: 0, child: Back}]}
    - {type: timeout, seconds: -1, child: Back}
    - Bakk
"""
    )
    assert places(path) == [
        ["9:14", "tree.children[0].type"],
        ["9:35", "tree.children[0].children[0]"],
        ["9:58", "tree.children[0].children[1].n"],
        ["10:32", "tree.children[1].seconds"],
        ["11:7", "tree.children[2]"],
    ]
    found = located(path)
    assert found[1].endswith("unknown leaf 'Bak' (did you mean 'Back'?)")
    assert found[2].endswith("n: must be at least 1 (or -1 for forever)")


def test_a_node_of_unknown_type_keeps_its_name(write):
    """A node whose type is unknown still claims the name written on it: a second use of
    that name is reported in the same pass, as it is for a node of a known type."""
    tree = """\
tree:
  type: sequence
  children:
    - {type: sequense, name: inner, children: [Bak]}
    - {type: action, name: inner, drive: {linear: 0.2}}
"""
    path = write(WITH_BACK + tree)
    assert places(path) == [
        ["8:14", "tree.children[0].type"],
        ["8:48", "tree.children[0].children[0]"],
        ["9:28", "tree.children[1].name"],
    ]
    assert located(path)[2].endswith("name 'inner' is used twice in the tree (also at 8:30)")
    known = write(WITH_BACK + tree.replace("sequense", "sequence"))
    assert located(known)[-1] == located(path)[2]
    # A leaf meant, written as a mapping: one mistake, one line (not also "already a leaf").
    for node in ("{name: Back}", "{leaf: Back, name: Back}", "{type: leaf, name: Back}"):
        one(write(WITH_BACK + f"tree:\n  type: sequence\n  children:\n    - Back\n    - {node}\n"))


def test_an_included_file_with_a_misspelt_kind_is_still_checked_as_its_kind(write, tmp_path):
    """`{fsm: part.yaml}` where part.yaml says `kidn: bt`: the misspelt key, and the
    include's own mistake (a tree given where a machine goes) in the same pass."""
    (tmp_path / "part.yaml").write_text(
        "kidn: bt\nname: p\ntree: {type: action, name: Go, drive: {linear: 0.1}}\n",
        encoding="utf-8",
    )
    host = tmp_path / "host.yaml"
    host.write_text(
        "kind: bt\nname: h\ntree:\n  type: sequence\n  children:\n    - {fsm: part.yaml}\n",
        encoding="utf-8",
    )
    found = errors(str(host))
    assert any(e.endswith("part.yaml is a tree (kind: bt); use {include: FILE}") for e in found)


def test_a_node_used_twice_through_an_alias_says_so(write):
    """Both uses of an aliased node are the anchor's text, so "also at" named the very
    place reported (review 68): the message says it is the same node again."""
    path = write(
        "kind: bt\nname: t\ntree:\n  type: sequence\n  children:\n"
        "    - &go {type: action, name: dup, drive: {linear: 0.1}, success: t > 1}\n"
        "    - *go\n"
    )
    assert one(path) == (
        f"{path}:6:32: tree.children[1].name: name 'dup' is used twice in the tree (this node"
        " again, through a YAML alias: give each use its own name, or make it a leaf"
        " definition and name it in each place)"
    )


def test_a_root_of_unknown_type_hides_none_of_the_trees_mistakes(write):
    """`type: selecter` at the root: pydantic looks no further, so its children's shape
    errors are found apart, and their other mistakes too."""
    tree = (
        "tree:\n  type: selecter\n"
        "  child: {type: sequense, children: [Bak, {type: repeat, n: 2.5, child: Back}]}\n"
    )
    assert places(write(WITH_BACK + tree)) == [
        ["6:9", "tree.type"],
        ["7:17", "tree.child.type"],
        ["7:38", "tree.child.children[0]"],
        ["7:61", "tree.child.children[1].n"],
    ]


def test_a_decorator_with_a_bad_parameter_still_checks_its_child(write):
    path = write(
        """\
        kind: bt
        name: t
        variables: {flag: false}
        tree:
          type: repeat
          n: 2.5
          child: {type: action, name: A, drive: {linear: flag}, success: t > 1}
        """
    )
    assert located(path) == [
        "6:6: tree.n: must be a whole number, got 2.5",
        "7:50: tree.child.drive.linear: expected a number, got a condition (true/false)",
    ]


def test_a_decorator_without_its_child_still_checks_its_parameters(write):
    """`children:` for `child:`: the stray key (which says child, so the missing child is
    not said again), the range of seconds, and the nodes written under the wrong key."""
    path = write(WITH_BACK + "tree: {type: timeout, seconds: -1, children: [Back, Bak]}\n")
    assert places(path) == [
        ["5:32", "tree.seconds"],
        ["5:36", "tree.children"],
        ["5:53", "tree.children[1]"],
    ]


def test_key_suggestions_come_from_the_keys_valid_where_the_key_is(write):
    """trial 59: in a transition (when, to, do) `cond` got "did you mean 'seconds'?", a
    key of a timeout node. Another library's name gets roombactl's; no close key, the
    valid ones are listed."""
    path = write(
        """\
        kind: fsm
        name: k
        initial: A
        states:
          A:
            transitions:
              - {cond: t > 3, target: A}
              - {when: bumper, to: A, action: {n: 1}}
              - {when: bumper, to: A, guard: bumper}
              - {when: bumper, to: A, unless: bumper}
              - {when: bumper, to: A, drive: {linear: 1}}
              - {when: bumper, to: A, too: A}
        """
    )
    guard = "(did you mean 'when'? roombactl's name for a guard)"
    listed = "(valid keys here: when, to, do)"
    found = [e for e in located(path) if "missing required key" not in e]
    assert found == [
        f"7:10: states.A.transitions[0].cond: unknown key 'cond' {guard}",
        "7:23: states.A.transitions[0].target: unknown key 'target' "
        "(did you mean 'to'? roombactl's name for a transition's target)",
        "8:31: states.A.transitions[1].action: unknown key 'action' "
        "(did you mean 'do'? roombactl's name for a transition's action)",
        "9:31: states.A.transitions[2].guard: unknown key 'guard' (roombactl's name for a "
        "guard is 'when', written here already)",
        f"10:31: states.A.transitions[3].unless: unknown key 'unless' {listed}",
        f"11:31: states.A.transitions[4].drive: key 'drive' does not belong here {listed}",
        # `to:` is written already: `too` is no slip of it.
        f"12:31: states.A.transitions[5].too: unknown key 'too' {listed}",
    ]


def test_another_librarys_name_is_only_answered_where_roombactls_is_valid(write):
    """`action:` means `do:` in a transition only; in a leaf the leaf's own keys answer,
    and py_trees' names do in tree nodes."""
    path = write(
        WITH_BACK.replace("success: t > 0.5}", "success: t > 0.5, action: 1, update: {}}")
        + "tree: {type: repeat, num_cycles: 2, child: Back}\n"
    )
    found = [e.split(": ", 2)[2] for e in located(path)]
    assert found == [
        "unknown key 'action' (this node takes: name, type, description, on_enter, each_tick, "
        "drive, failure, success, on_exit, on_halt)",
        "unknown key 'update' (did you mean 'each_tick'? roombactl's name for py_trees' update())",
        "unknown key 'num_cycles' (did you mean 'n'? roombactl's name for Repeat's num_cycles)",
    ]


def test_other_libraries_names_lead_to_real_keys():
    from roombactl.engine.key_names import OTHER_NAMES
    from roombactl.engine.validate import _KNOWN_KEYS

    assert {ours for ours, _what in OTHER_NAMES.values()} <= set(_KNOWN_KEYS)
    assert all(name == name.casefold() for name in OTHER_NAMES)


def test_set_overrides(write):
    path = write(FSM)
    assert validate_file(path, {"SPEED": "0.25"}).constants["SPEED"] == 0.25
    with pytest.raises(UsageError, match="did you mean 'SPEED'"):
        validate_file(path, {"SPEEED": "1"})
    with pytest.raises(UsageError, match="--set SPEED=nope: unknown name 'nope'"):
        validate_file(path, {"SPEED": "nope"})
    with pytest.raises(UsageError, match="--set SPEED=1e400: must be a finite number"):
        validate_file(path, {"SPEED": "1e400"})


def test_an_invalid_constant_is_reported_once(write):
    path = write(FSM.replace("SPEED: 0.5", "SPEED: '\"hello\"'"))
    found = errors(path)
    assert len(found) == 1 and "constants.SPEED" in found[0]


def test_condition_leaf_has_no_timer(write):
    text = BT.replace("    - Go\n", "    - {type: condition, name: C, when: t > 1}\n    - Go\n")
    assert "'t' is not available in a condition leaf" in one(write(text))


def test_a_leaf_used_twice_under_one_parent_gets_distinct_paths(write):
    text = BT.replace("children: [Back, Go]", "children: [Back, Go, Back]")
    paths = [n.path for n in validate_file(write(text)).nodes()]
    assert paths == ["root", "root/Go", "root/s", "root/s/Back", "root/s/Go", "root/s/Back#2"]


def test_unused_leaf_definitions_are_checked_too(write):
    text = BT.replace("  Back:", "  Spare: {drive: {linear: SPED}}\n  Back:")
    assert "leaves.Spare.drive.linear: unknown name 'SPED'" in one(write(text))


def test_constant_uses_are_recorded_for_the_analysis(write):
    text = FSM.replace("  SPEED: 0.5\n", "  SPEED: BASE * 2\n  BASE: 0.25\n  R: 0.2\n  LONG: 60\n")
    behavior = validate_file(write(text + "robot: {radius: R}\nsim: {duration: LONG}\n"))
    assert behavior.constants_used == {"SPEED", "R", "LONG"}
    assert behavior.constant_deps["SPEED"] == {"BASE"}


def test_plain_messages_for_common_shape_errors(write):
    text = (
        BT.replace("    - Go\n", "    - {type: repeat, n: true, child: Go}\n")
        + "sim: {seed: 1.5}\n"
    )
    found = errors(write(text))
    assert any("children[0].n: must be a whole number, got true" in e for e in found)
    assert any("sim.seed: must be a whole number, got 1.5" in e for e in found)
    assert "needs at least one item" in one(
        write(BT.replace("children: [Back, Go]", "children: []"))
    )
    assert "key 'initial' does not belong here" in one(write(BT + "initial: A\n"))


# -- on_enter hooks: assignments plus an optional drive ----------------------------------------
HOOK_FSM = FSM.replace("  B:\n    drive: {linear: 0, angular: 1}\n", "  B:\n    on_enter: HOOK\n")


def hook(write, text: str, fsm: str = HOOK_FSM) -> str:
    return write(fsm.replace("on_enter: HOOK", f"on_enter: {text}"))


def test_on_enter_drive_is_valid_and_compiled(write):
    behavior = validate_file(hook(write, "{k: 'uniform(0, 1)', drive: {linear: k}}"))
    state = behavior.fsm.states[1]
    assert [a.name for a in state.on_enter.assigns] == ["k"]
    assert state.on_enter.drive.linear.text == "k" and state.drive is None
    # The drive may be written before the assignments it reads: it runs after them all.
    assert validate_file(hook(write, "{drive: {linear: k}, k: 1}")).fsm.states[1].on_enter.drive


def test_on_enter_drive_errors_are_located(write):
    path = hook(write, "{drive: {lienar: 1}}")
    assert one(path) == (
        f"{path}:12:24: states.B.on_enter.drive.lienar: unknown key 'lienar' "
        "(did you mean 'linear'?)"
    )
    path = hook(write, "{drive: 3}")
    assert one(path) == f"{path}:12:23: states.B.on_enter.drive: expected a mapping, got 3"
    path = hook(write, "{drive: {linear: SPED}}")
    assert one(path) == (
        f"{path}:12:32: states.B.on_enter.drive.linear: unknown name 'SPED' (did you mean 'SPEED'?)"
    )
    path = hook(write, "{drive: {linear: bumper}}")
    assert "states.B.on_enter.drive.linear: expected a number" in one(path)


def test_other_errors_still_reported_next_to_a_bad_on_enter_drive(write):
    # A shape error in the hook's drive keeps its assignments: their uses still resolve.
    text = HOOK_FSM.replace("when: bumper", "when: t > k or bumpr")
    found = errors(hook(write, "{k: 1, drive: {lienar: 1}}", text))
    assert len(found) == 2, found
    assert "unknown key 'lienar'" in found[0] and "unknown name 'bumpr'" in found[1]


def test_fsm_state_with_drive_and_on_enter_drive_is_an_error(write):
    text = FSM.replace("  B:\n", "  B:\n    on_enter: {drive: {linear: 1}}\n")
    path = write(text)
    assert one(path) == (
        f"{path}:12:16: states.B.on_enter.drive: never takes effect: the state's own drive "
        "runs on the tick it is entered and replaces it; keep one of the two"
    )


def test_drive_is_not_a_variable_name(write):
    path = write(FSM + "variables: {drive: 0}\n")
    assert one(path).endswith(
        "variables.drive: 'drive' is reserved: in on_enter it sets the command"
    )


@pytest.mark.parametrize(
    "name, shown",
    [("x\x1b[2Jy", "\\x1b"), ("bell\x07", "\\x07"), ("rtl \u202e", "\\u202e"), ("a\tb", "\\t")],
)
def test_a_name_with_control_or_invisible_characters_is_refused_located(write, name, shown):
    """Names are printed as they are in tables, summaries and graphs: an escape sequence
    there could clear or recolour the terminal. Printable text (markup-looking included:
    it is never rendered as markup) stays allowed."""
    import json

    path = write(FSM.replace("name: ", f"name: {json.dumps(name)}  # ", 1))
    message = one(path)
    assert message.startswith(f"{path}:2:7: name: a name is printed as it is")
    assert message.endswith(f"(found {shown})") and message.isprintable()
    fine = validate_file(write(FSM.replace("name: ", 'name: "[red]x[/red] — ok"  # ', 1)))
    assert fine.name == "[red]x[/red] — ok"


# A syntax error in an expression is placed at its character in the file, plain or quoted
# (a quote shifts the value one column), or past the end when what is missing is at the
# end; a block scalar, which is not the value character for character, at its start with
# the column in the expression said in the message.
SYNTAX = """\
kind: fsm
name: syntax
initial: A
constants:
  K: "1 = 2"
states:
  A:
    drive: {linear: 0.1, angular: math.sin(t)}
    transitions:
      - {when: "bumper = 1", to: A}
      - {when: bumper = 1, to: A}
      - {when: 't > 1 if bumper', to: A}
      - {when: t > 1 if bumper, to: A}
      - {when: t >, to: A}
      - {when: "  t >", to: A}
      - when: t >
        to: A
      - when: |
          t = 1
        to: A
      - {when: "\\tt = 1", to: A}
"""
ASSIGN = "invalid expression: '=' is assignment; did you mean '=='?"
ELSE = "invalid expression: expected 'else' after 'if' expression"
SYNTAX_ERRORS = [
    f"5:9: constants.K: {ASSIGN}",
    "8:35: states.A.drive.angular: only the library's functions can be called "
    "(did you mean sin(t)?)",
    f"10:24: states.A.transitions[0].when: {ASSIGN}",
    f"11:23: states.A.transitions[1].when: {ASSIGN}",
    f"12:32: states.A.transitions[2].when: {ELSE}",
    f"13:31: states.A.transitions[3].when: {ELSE}",
    "14:19: states.A.transitions[4].when: invalid expression: invalid syntax",
    "15:22: states.A.transitions[5].when: invalid expression: invalid syntax",
    "16:18: states.A.transitions[6].when: invalid expression: invalid syntax",
    "18:15: states.A.transitions[7].when: invalid expression at column 3: '=' is assignment; "
    "did you mean '=='?",
    "21:16: states.A.transitions[8].when: invalid expression at column 4: '=' is assignment; "
    "did you mean '=='?",
]


def test_an_expression_syntax_error_is_located_at_its_character(write):
    path = write(SYNTAX)
    assert errors(path) == [f"{path}:{line}" for line in SYNTAX_ERRORS]


# Any other mistake about one part of an expression is placed at that part: a name, a
# call, an operator, an operand, a sensor the robot lacks; in constants too. A part past
# the first line of a scalar written over several lines is at the value's start.
PARTS = """\
kind: fsm
name: parts
initial: A
constants:
  K: 2 * SPED
states:
  A:
    drive: {linear: 0.1, angular: 1 + foo(t)}
    transitions:
      - {when: bumper and bumpr, to: A}
      - {when: "t > 1 and t << 2", to: A}
      - {when: t > 1 and (t) is not 2, to: A}
      - {when: t > 1 and math.sin(t) > 0, to: A}
      - {when: t > 1 and clamp(t) > 0, to: A}
      - {when: t > 1 and 3, to: A}
      - {when: t > 1 and 1 / 0 > 1, to: A}
      - {when: t > 1 or bumper_left, to: A}
      - when: t > 1 and
          bumpr
        to: A
"""


def test_an_expression_mistake_is_located_at_its_part(write):
    path = write(PARTS)
    lines = PARTS.splitlines()

    def at(line: int, part: str) -> str:
        return f"{path}:{line}:{lines[line - 1].index(part) + 1}"

    when = "states.A.transitions"
    assert errors(path) == [
        f"{at(5, 'SPED')}: constants.K: unknown name 'SPED'",
        f"{at(8, 'foo')}: states.A.drive.angular: unknown function 'foo' (did you mean "
        "'floor'?); available: abs, acos, asin, atan, atan2, ceil, clamp, cos, exp, floor, "
        "hypot, lerp, log, max, min, normal, sign, sin, sqrt, tan, uniform, wrap_angle",
        f"{at(10, 'bumpr')}: {when}[0].when: unknown name 'bumpr' (did you mean 'bumper'?)",
        f"{at(11, '<<')}: {when}[1].when: '<<' is not allowed in expressions",
        f"{at(12, 'is not')}: {when}[2].when: 'is not' is not allowed in expressions "
        "(use == and !=)",
        f"{at(13, 'math')}: {when}[3].when: only the library's functions can be called "
        "(did you mean sin(t)?)",
        f"{at(14, 'clamp')}: {when}[4].when: clamp() takes 3 arguments, got 1",
        f"{at(15, '3')}: {when}[5].when: operand of 'and' must be a condition, not a number",
        f"{at(16, '1 / 0')}: {when}[6].when: division by zero",
        f"{at(17, 'bumper_left')}: {when}[7].when: the robot has no sensor 'bumper_left': "
        "add it to robot.sensors",
        f"{at(18, 't > 1')}: {when}[8].when: unknown name 'bumpr' (did you mean 'bumper'?)",
    ]


# One mistake, one line: an unknown key that means a required key of its mapping (another
# library's name for it, or a slip of it) is reported, not that key missing as well.
MEANT = """\
kind: fsm
name: meant
initial: A
states:
  A:
    drive: {linear: 0.1, angular: 0}
    transitions:
      - {cond: bumper, to: A}
      - {when: bumper, target: A}
      - {wen: bumper, to: A}
      - {guard: bumper, dest: A}
      - {unless: bumper, to: A}
      - {to: A}
tree_x: 1
"""


def test_an_unknown_key_meaning_a_missing_required_key_is_one_line(write):
    path = write(MEANT)
    at = "states.A.transitions"
    guard = "(did you mean 'when'? roombactl's name for a guard)"
    target = "(did you mean 'to'? roombactl's name for a transition's target)"
    assert errors(path) == [
        f"{path}:8:10: {at}[0].cond: unknown key 'cond' {guard}",
        f"{path}:9:24: {at}[1].target: unknown key 'target' {target}",
        f"{path}:10:10: {at}[2].wen: unknown key 'wen' (did you mean 'when'?)",
        f"{path}:11:10: {at}[3].guard: unknown key 'guard' {guard}",
        f"{path}:11:25: {at}[3].dest: unknown key 'dest' {target}",
        # No hint names `when`: it is missing, and `unless` is not it.
        f"{path}:12:9: {at}[4].when: missing required key 'when'",
        f"{path}:12:10: {at}[4].unless: unknown key 'unless' (valid keys here: when, to, do)",
        f"{path}:13:9: {at}[5].when: missing required key 'when'",
        f"{path}:14:1: tree_x: unknown key 'tree_x' (valid keys here: name, description, "
        "constants, variables, robot, world, sim, ignore, expect, kind, initial, states)",
    ]


def test_no_hint_names_a_key_its_mapping_has_already(write):
    # review63 #8: `on:` beside `do:` was "did you mean 'do'?", `too:` beside `to:` 'to':
    # a misspelling is never taken for a key written, another library's name says so.
    path = write(
        "kind: fsm\nname: x\ninitial: A\nstates:\n  A:\n    drive: {linear: 0.1}\n"
        "    transitions:\n"
        "      - {when: bumper, to: A, do: {}, 'on': {}}\n"
        "      - {when: bumper, to: A, too: B}\n"
        "      - {when: bumper, too: B}\n"
    )
    at, listed = "states.A.transitions", "(valid keys here: when, to, do)"
    assert errors(path) == [
        f"{path}:8:39: {at}[0].on: unknown key 'on' (roombactl's name for a transition's "
        "action is 'do', written here already)",
        f"{path}:9:31: {at}[1].too: unknown key 'too' {listed}",
        f"{path}:10:24: {at}[2].too: unknown key 'too' (did you mean 'to'?)",
    ]


def test_a_tree_nodes_key_under_another_name_is_one_line(write):
    path = write(
        WITH_BACK
        + "tree:\n  type: sequence\n  children:\n"
        + "    - {type: timeout, duration: 3, child: Back}\n"
        + "    - {type: repeat, num_cycles: 2, child: Back}\n"
        + "    - {type: repeat, child: Back}\n"
    )
    assert [e.split(": ", 1)[1] for e in located(path)] == [
        "tree.children[0].duration: unknown key 'duration' (did you mean 'seconds'? "
        "roombactl's name for a Timeout's duration)",
        "tree.children[1].num_cycles: unknown key 'num_cycles' (did you mean 'n'? "
        "roombactl's name for Repeat's num_cycles)",
        "tree.children[2].n: missing required key 'n'",
    ]
