"""Composition (issue 10): subtrees, included files with `with:` and `remap:`, a state
machine as a tree leaf. Each rule is pinned against a reference written out by hand: the
same behavior without composition (the subtree copied in, the constant edited), whose
trace must be the composed one's apart from the names."""

from __future__ import annotations

import shutil
import textwrap
from pathlib import Path

import pytest
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.engine import compose
from roombactl.engine.errors import BehaviorFileError
from roombactl.engine.validate import validate_file
from roombactl.sim.api import trace

ROOT = Path(__file__).resolve().parent.parent
LAB_FSM = ROOT / "behaviors" / "fsm.yaml"


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def errors(path: Path) -> list[str]:
    with pytest.raises(BehaviorFileError) as exc:
        validate_file(str(path))
    return [d.render() for d in exc.value.diagnostics]


def steps(path: Path, **options) -> list[tuple]:
    """The trace's numbers, without the active column."""
    return [tuple(row)[:8] for row in trace(str(path), **options)]


def actives(path: Path, **options) -> list[str]:
    return [row.active for row in trace(str(path), **options)]


def segments(names: list[str]) -> list[tuple[str, int]]:
    """Runs of the same active name: (name, ticks)."""
    out: list[tuple[str, int]] = []
    for name in names:
        if out and out[-1][0] == name:
            out[-1] = (name, out[-1][1] + 1)
        else:
            out.append((name, 1))
    return out


ESCAPE = """\
    kind: bt
    name: escape
    constants:
      BACK_TIME: 0.5
      TURN_SPEED: 0.5
    variables:
      turn_time: 0.0
      escapes: 0
    leaves:
      GoBack:
        on_enter: {escapes: escapes + 1, drive: {linear: -0.1, angular: 0}}
        success: t > BACK_TIME
      Rotate:
        on_enter:
          turn_time: uniform(0, pi / TURN_SPEED)
          drive: {linear: 0, angular: TURN_SPEED}
        success: t > turn_time
    tree:
      type: sequence
      name: escape
      children: [GoBack, Rotate]
"""


# -- subtrees -----------------------------------------------------------------------------------


def test_subtree_instances_have_separate_state_and_path_names(tmp_path):
    composed = write(
        tmp_path,
        "composed.yaml",
        """\
        kind: bt
        name: composed
        subtrees:
          Two:
            type: sequence
            children:
              - {type: action, name: A, drive: {linear: 0.2}, success: t > 0.2}
              - {type: action, name: B, drive: {angular: 0.5}, success: t > 0.3}
        tree:
          type: sequence
          name: root
          children: [{subtree: Two}, {subtree: Two, name: again}]
        """,
    )
    # The reference: the same tree with the subtree copied in twice by hand.
    by_hand = write(
        tmp_path,
        "by_hand.yaml",
        """\
        kind: bt
        name: by-hand
        tree:
          type: sequence
          name: root
          children:
            - type: sequence
              name: Two
              children:
                - {type: action, name: A, drive: {linear: 0.2}, success: t > 0.2}
                - {type: action, name: B, drive: {angular: 0.5}, success: t > 0.3}
            - type: sequence
              name: again
              children:
                - {type: action, name: A2, drive: {linear: 0.2}, success: t > 0.2}
                - {type: action, name: B2, drive: {angular: 0.5}, success: t > 0.3}
        """,
    )
    assert steps(composed, duration=3) == steps(by_hand, duration=3)
    got = [name for name, _ in segments(actives(composed, duration=1.2))]
    assert got == ["root/Two/A", "root/Two/B", "root/again/A", "root/again/B", "root/Two/A"]


def test_unknown_subtree_and_subtree_cycle(tmp_path):
    path = write(
        tmp_path,
        "bad.yaml",
        """\
        kind: bt
        name: bad
        subtrees:
          Loop:
            type: sequence
            children: [{subtree: Loop}]
        tree:
          type: sequence
          children: [{subtree: Lop}, {subtree: Loop}]
        """,
    )
    found = errors(path)
    assert (
        f"{path}:9:24: tree.children[0].subtree: unknown subtree 'Lop' (did you mean 'Loop'?)"
        in found
    )
    assert any("subtree cycle: Loop -> Loop" in line for line in found)


def subtree_chain(count: int, last: str, tree: str = "{subtree: S0}") -> str:
    """S0 uses S1, which uses S2, ... S{count-1} is ``last``."""
    links = "".join(f"  S{i}: {{subtree: S{i + 1}}}\n" for i in range(count - 1))
    return f"kind: bt\nname: chain\nsubtrees:\n{links}  S{count - 1}: {last}\ntree: {tree}\n"


GO = "{type: action, name: Go, drive: {linear: 0.1}, success: t > 1}"


def test_a_chain_too_deep_is_one_error_where_it_first_goes_too_deep(tmp_path):
    # tree: {subtree: S0} is level 0, S0's root level 1, ... S24's root level 25.
    path = write(tmp_path, "chain.yaml", subtree_chain(1500, GO))
    assert errors(path) == [f"{path}:28:8: subtrees.S24: the tree is deeper than 24 levels"]
    # The same chain, unused by the tree: one error still, and a mistake past the cut is
    # reported too.
    bad_leaf = "{type: action, name: Go, drive: {linear: 0.1}, failure: bumpr}"
    path = write(tmp_path, "unused.yaml", subtree_chain(90, bad_leaf, tree=GO))
    assert errors(path) == [
        f"{path}:28:8: subtrees.S24: the tree is deeper than 24 levels",
        f"{path}:93:64: subtrees.S89.failure: unknown name 'bumpr' (did you mean 'bumper'?)",
    ]
    assert validate_file(str(write(tmp_path, "ok.yaml", subtree_chain(24, GO)))).tree.name == "Go"


def test_the_documented_depth_limits_are_the_enforced_ones():
    from roombactl.engine import loader, validate

    text = " ".join((ROOT / "docs" / "format.md").read_text(encoding="utf-8").split())
    assert f"at most {validate.MAX_TREE_DEPTH} levels below its root" in text
    assert f"nesting is at most {loader.MAX_DEPTH} levels" in text
    assert f"includes nest at most {compose.MAX_INCLUDE_DEPTH} files deep" in text
    assert f"nest at most {compose.MAX_PART_DEPTH} parts deep" in text


def include_chain(folder: Path, files: int, machines: bool) -> Path:
    """``files`` files, each including the next: BT files by ``{include: next}``, or FSM
    files whose state A runs the next as a machine leaf (``tree: {fsm: next}``, one
    inline part, the state's tree, besides the file). Returns the first."""
    for i in range(files):
        last = i == files - 1
        if machines:
            leaf = "drive: {linear: 0.1}" if last else f"tree: {{fsm: f{i + 1}.yaml}}"
            text = f"kind: fsm\nname: f{i}\ninitial: A\nstates:\n  A:\n    {leaf}\n"
        else:
            leaf = GO if last else f"{{include: f{i + 1}.yaml}}"
            text = f"kind: bt\nname: f{i}\ntree: {leaf}\n"
        (folder / f"f{i}.yaml").write_text(text, encoding="utf-8")
    return folder / "f0.yaml"


@pytest.mark.parametrize(
    ("machines", "where"), [(False, "3:17: tree.include"), (True, "6:17: states.A.tree.fsm")]
)
def test_includes_nest_16_files_deep_a_machine_leaf_counting_once(tmp_path, machines, where):
    """A state's machine leaf counted twice, the state's tree (an inline part of its file)
    and the file: a chain of FSM files was refused at its 9th."""
    limit = compose.MAX_INCLUDE_DEPTH
    assert limit == 16
    ok = tmp_path / "ok"
    ok.mkdir()
    validate_file(str(include_chain(ok, limit, machines)))
    top = include_chain(tmp_path, limit + 1, machines)
    at = where.split(":")[0] + ":" + where.split(":")[1]
    chain = ", from ".join(f"{tmp_path}/f{i}.yaml:{at}" for i in range(limit - 2, -1, -1))
    assert errors(top) == [
        f"{tmp_path}/f{limit - 1}.yaml:{where}: includes nest deeper than 16 files "
        f"(included from {chain})"
    ]


def test_inline_parts_nest_at_most_32_deep_with_the_files(tmp_path):
    """Each file's state runs an inline machine whose state runs the next file: four parts
    a file (the file, the state's tree, the machine, its state's tree). The parts bound the
    recursion: 16 files of some 30 inline parts each took it past Python's stack (a
    RecursionError traceback) once the state's tree no longer counted as a file."""
    assert compose.MAX_PART_DEPTH == 32

    def write_parts(folder: Path, files: int) -> Path:
        folder.mkdir()
        for i in range(files):
            leaf = GO if i == files - 1 else f"{{fsm: f{i + 1}.yaml}}"
            tree = f"{{fsm: {{initial: A, states: {{A: {{tree: {leaf}}}}}}}}}"
            (folder / f"f{i}.yaml").write_text(
                f"kind: fsm\nname: f{i}\ninitial: A\nstates:\n  A:\n    tree: {tree}\n",
                encoding="utf-8",
            )
        return folder / "f0.yaml"

    validate_file(str(write_parts(tmp_path / "ok", 8)))  # 1 + 7 * 4 + 3 = 32 parts
    folder = tmp_path / "deep"
    top = write_parts(folder, 9)
    chain = ", from ".join(f"{folder}/f{i}.yaml:6:55" for i in range(6, -1, -1))
    assert errors(top) == [
        f"{folder}/f7.yaml:6:55: states.A.tree.fsm.states.A.tree.fsm: included files, "
        f"states' trees and inline machines nest deeper than 32 parts (included from {chain})"
    ]


# -- included files -------------------------------------------------------------------------


def test_with_overrides_a_constant_like_editing_it(tmp_path):
    write(tmp_path, "escape.yaml", ESCAPE)
    write(tmp_path, "edited/escape.yaml", ESCAPE.replace("BACK_TIME: 0.5", "BACK_TIME: 0.8"))
    main_text = """\
        kind: bt
        name: main
        constants: {LONGER: 0.4}
        leaves:
          Forward: {drive: {linear: 0.5}, failure: bumper}
        tree:
          type: selector
          name: root
          children: [Forward, {include: INCLUDED}]
        """
    composed = write(
        tmp_path,
        "composed.yaml",
        main_text.replace(
            "{include: INCLUDED}", "{include: escape.yaml, with: {BACK_TIME: LONGER * 2}}"
        ),
    )
    edited = write(tmp_path, "edited.yaml", main_text.replace("INCLUDED", "edited/escape.yaml"))
    assert steps(composed, duration=20) == steps(edited, duration=20)
    back = [n for n in segments(actives(composed, duration=20)) if n[0] == "root/escape/GoBack"]
    plain = write(tmp_path, "plain.yaml", main_text.replace("INCLUDED", "escape.yaml"))
    short = [n for n in segments(actives(plain, duration=20)) if n[0] == "root/escape/GoBack"]
    assert back and short and back[0][1] > short[0][1] + 15  # 0.8 s against 0.5 s


def test_with_is_checked_like_set(tmp_path):
    write(tmp_path, "escape.yaml", ESCAPE)
    path = write(
        tmp_path,
        "main.yaml",
        """\
        kind: bt
        name: main
        tree: {include: escape.yaml, with: {BAKC_TIME: 0.8, TURN_SPEED: nope}}
        """,
    )
    assert errors(path) == [
        f"{path}:3:37: tree.with.BAKC_TIME: unknown constant (did you mean 'BACK_TIME'? "
        "constants: BACK_TIME, TURN_SPEED)",
        f"{path}:3:65: tree.with.TURN_SPEED: unknown name 'nope'",
    ]


REMAPPED = """\
    kind: bt
    name: main
    variables: {first: 0, second: 0}
    tree:
      type: sequence
      name: root
      children:
        - {include: escape.yaml, remap: {escapes: first}}
        - {include: escape.yaml}
        - {include: escape.yaml, remap: {escapes: second}}
"""


def test_remap_binds_variables_and_unmapped_ones_stay_private(tmp_path):
    write(tmp_path, "escape.yaml", ESCAPE)
    path = write(tmp_path, "main.yaml", REMAPPED)
    rows = trace(str(path), duration=60, variables=["first", "second"])
    by_leaf: dict[str, set] = {}
    for row in rows:
        by_leaf.setdefault(row[8], set()).add((row[9], row[10]))
    # Each bound instance counts its own escapes; the private one touches neither.
    assert min(by_leaf["root/escape/GoBack"]) == (1.0, 0.0)
    assert min(by_leaf["root/escape#2/GoBack"]) == (1.0, 0.0)
    assert min(by_leaf["root/escape#3/GoBack"]) == (1.0, 1.0)
    assert max(v for v, _ in by_leaf["root/escape#3/Rotate"]) >= 1.0


def test_remap_errors(tmp_path):
    write(tmp_path, "escape.yaml", ESCAPE)
    path = write(
        tmp_path,
        "main.yaml",
        """\
        kind: bt
        name: main
        variables: {flag: false, count: 0}
        tree:
          type: sequence
          children:
            - {include: escape.yaml, remap: {escape: count}}
            - {include: escape.yaml, remap: {escapes: cnt}}
            - {include: escape.yaml, remap: {escapes: flag}}
            - {include: seen.yaml, remap: {count: count}}
        """,
    )
    write(
        tmp_path,
        "seen.yaml",
        "kind: bt\nname: seen\nvariables: {count: false}\n"
        "tree: {type: action, name: A, on_enter: {count: bumper}}\n",
    )
    shown = tmp_path / "escape.yaml"
    assert errors(path) == [
        f"{path}:7:38: tree.children[0].remap.escape: 'escape' is not a variable of {shown} "
        "(did you mean 'escapes'?)",
        f"{path}:8:47: tree.children[1].remap.escapes: 'cnt' is not a variable of this file "
        "(did you mean 'count'?): declare it under variables:",
        # Each side's type, said where the names alone cannot tell them apart.
        f"{path}:9:47: tree.children[2].remap.escapes: 'escapes' is a number in {shown} "
        "but 'flag' is true/false here",
        f"{path}:10:43: tree.children[3].remap.count: 'count' is true/false in "
        f"{tmp_path / 'seen.yaml'} but 'count' is a number here",
    ]


# -- where a composition node's own mistakes are reported ---------------------------------
# The node's key (include, subtree, fsm) is its union's tag too: an error under the tag
# must land at the bad key, never at the tag's key with the file or subtree as the value.


# A file with one subtree, S, and a machine file beside it; each test writes its tree.
MAIN_WITH_S = """\
kind: bt
name: main
constants: {X: 1}
subtrees:
  S: {type: action, name: Go, drive: {linear: 0.1}, success: t > X}
tree:
  type: sequence
  name: root
  children:
"""


def main_with_s(folder: Path, children: str) -> Path:
    write(folder, "escape.yaml", ESCAPE)
    write(folder, "m.yaml", "kind: fsm\nname: m\ninitial: A\nstates:\n  A: {drive: {}}\n")
    return write(folder, "main.yaml", MAIN_WITH_S + textwrap.indent(children, "    "))


def test_a_bad_name_with_or_remap_is_reported_at_its_key(tmp_path):
    path = main_with_s(
        tmp_path,
        """\
- {include: escape.yaml, name: "bad-name"}
- {include: escape.yaml, with: {BACK_TIME: [1]}, name: ok1}
- {include: escape.yaml, with: "notamap", name: ok2}
- {include: escape.yaml, remap: [a], name: ok3}
- {subtree: S, name: "bad-name"}
- {fsm: m.yaml, name: "x y"}
- {fsm: m.yaml, with: 3}
""",
    )
    name = "is not a valid name (letters, digits and _, not starting with a digit)"
    assert errors(path) == [
        f"{path}:10:36: tree.children[0].name: 'bad-name' {name}",
        f"{path}:11:48: tree.children[1].with.BACK_TIME: "
        "expected a number or an expression, got a list",
        f"{path}:12:36: tree.children[2].with: expected a mapping, got 'notamap'",
        f"{path}:13:37: tree.children[3].remap: expected a mapping, got a list",
        f"{path}:14:26: tree.children[4].name: 'bad-name' {name}",
        f"{path}:15:27: tree.children[5].name: 'x y' {name}",
        f"{path}:16:27: tree.children[6].with: expected a mapping, got 3",
    ]


def test_did_you_mean_names_what_a_file_writes(tmp_path):
    """`with`, not the field's name in the model (`with_`); `S` for `s`, a slip of case
    that is too short for a similarity ratio."""
    path = main_with_s(tmp_path, "- {include: escape.yaml, wiht: {BACK_TIME: 1}}\n- {subtree: s}\n")
    assert errors(path) == [
        f"{path}:10:30: tree.children[0].wiht: unknown key 'wiht' (did you mean 'with'?)",
        f"{path}:11:17: tree.children[1].subtree: unknown subtree 's' (did you mean 'S'?)",
    ]


def test_a_slip_in_a_tree_node_is_matched_against_that_nodes_own_keys(tmp_path):
    """`{subtre: S}` got the list of every kind of node; `repeat:` in a repeat node got
    "did you mean 'expect'?", a key of the behavior file, not of the node."""
    path = main_with_s(
        tmp_path,
        "- {subtre: S}\n- {includ: escape.yaml}\n- {type: repeat, n: 2, repeat: 2, child: S}\n"
        "- {type: repeat, nn: 2, child: S}\n",
    )
    found = errors(path)
    assert found[:3] == [
        f"{path}:10:8: tree.children[0].subtre: unknown key 'subtre' (did you mean 'subtree'?)",
        f"{path}:11:8: tree.children[1].includ: unknown key 'includ' (did you mean 'include'?)",
        f"{path}:12:28: tree.children[2].repeat: unknown key 'repeat' (this node takes: name, "
        "child, type, n)",
    ]
    assert f"{path}:13:22: tree.children[3].nn: unknown key 'nn' (did you mean 'n'?)" in found


def test_text_given_as_another_type_says_so(tmp_path):
    """pydantic's "input should be a valid string" (with `got 123`, or nothing for a list)."""
    path = main_with_s(tmp_path, "- {include: [a]}\n- {include: escape.yaml, name: 123}\n")
    assert errors(path) == [
        f"{path}:10:17: tree.children[0].include: expected text, got a list",
        f"{path}:11:36: tree.children[1].name: expected text, got 123 (a name: letters, digits "
        "and _, not starting with a digit)",
    ]


def test_a_subtree_says_it_takes_no_with_or_remap(tmp_path):
    path = main_with_s(
        tmp_path,
        "- {subtree: S, with: {X: 2}}\n- {subtree: S, remap: {a: b}}\n- {subtree: S, wiht: 3}\n",
    )
    with_ = (
        "a subtree takes no with: it is a part of this file and reads this file's "
        "constants (a tree from another file, {include: FILE}, takes with:)"
    )
    remap = (
        "a subtree takes no remap: it is a part of this file and shares this file's "
        "variables (a tree from another file, {include: FILE}, takes remap:)"
    )
    assert errors(path) == [
        f"{path}:10:20: tree.children[0].with: {with_}",
        f"{path}:11:20: tree.children[1].remap: {remap}",
        f"{path}:12:20: tree.children[2].wiht: unknown key 'wiht'; if 'with' is meant: {with_}",
    ]


def test_errors_in_included_files_are_located_there_with_the_chain(tmp_path):
    write(
        tmp_path,
        "lib/inner.yaml",
        """\
        kind: bt
        name: inner
        constants: {SPEED: 0.5}
        tree: {type: action, name: Go, drive: {linear: SPED}}
        """,
    )
    write(
        tmp_path,
        "lib/outer.yaml",
        """\
        kind: bt
        name: outer
        tree:
          type: sequence
          children: [{include: inner.yaml}]
        """,
    )
    path = write(
        tmp_path,
        "main.yaml",
        """\
        kind: bt
        name: main
        tree:
          type: sequence
          children:
            - {include: lib/outer.yaml}
            - {include: lib/inner.yaml}
        """,
    )
    inner, outer = tmp_path / "lib" / "inner.yaml", tmp_path / "lib" / "outer.yaml"
    # Reported once, though included twice: at the first place that includes it.
    assert errors(path) == [
        f"{inner}:4:48: tree.drive.linear: unknown name 'SPED' (did you mean 'SPEED'?) "
        f"(included from {outer}:5:24, from {path}:6:17)"
    ]


def test_validate_reports_included_errors_one_line_each(tmp_path, monkeypatch):
    write(
        tmp_path,
        "bad.yaml",
        "kind: bt\nname: bad\ntree: {type: action, name: Go, drive: {linear: nope}}\n",
    )
    write(tmp_path, "main.yaml", "kind: bt\nname: main\ntree: {include: bad.yaml}\n")
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(main, ["validate", "main.yaml"])
    assert result.exit_code == 1
    assert result.output.splitlines() == [
        "bad.yaml:3:48: tree.drive.linear: unknown name 'nope' (included from main.yaml:3:17)"
    ]


def test_diagnostics_are_listed_in_reading_order_included_ones_at_their_include(
    tmp_path, monkeypatch
):
    write(
        tmp_path,
        "sub/to.yaml",
        """\
        kind: bt
        name: to
        constants: {LIMIT: 2}
        tree: {type: timeout, seconds: LIMIT, child: {type: action, name: Go, success: t > 1}}
        """,
    )
    write(tmp_path, "empty.yaml", "")
    write(
        tmp_path,
        "main.yaml",
        """\
        kind: bt
        name: ordered
        tree:
          type: sequence
          children:
            - {include: missing.yaml}
            - {include: sub/to.yaml, with: {LIMIT: -5}}
            - {include: sub/to.yaml, with: {LIMIT: 1e300}}
            - {include: empty.yaml}
            - {include: sub/to.yaml, with: {LIMIT: 0}}
            - {include: lab.txt}
        """,
    )
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(main, ["validate", "main.yaml"])
    seconds = "sub/to.yaml:4:32: tree.seconds: must be greater than 0 and at most 1e+06 s, got"
    assert result.output.splitlines() == [
        "main.yaml:6:17: tree.children[0].include: no such file 'missing.yaml' (relative to .)",
        f"{seconds} -5 (included from main.yaml:7:17)",
        f"{seconds} 1e+300 (included from main.yaml:8:17)",
        "empty.yaml:1:1: (file): the file is empty (included from main.yaml:9:17)",
        f"{seconds} 0 (included from main.yaml:10:17)",
        "main.yaml:11:17: tree.children[5].include: 'lab.txt' is not a YAML file (.yaml or .yml)",
    ]


def test_include_cycles_are_errors_naming_the_cycle(tmp_path, monkeypatch):
    write(tmp_path, "a.yaml", "kind: bt\nname: a\ntree: {include: b.yaml}\n")
    write(tmp_path, "b.yaml", "kind: bt\nname: b\ntree: {include: a.yaml}\n")
    write(tmp_path, "self.yaml", "kind: bt\nname: s\ntree: {include: self.yaml}\n")
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(main, ["validate", "a.yaml", "self.yaml"])
    assert result.exit_code == 1
    assert result.output.splitlines() == [
        "b.yaml:3:17: tree.include: include cycle: a.yaml -> b.yaml -> a.yaml "
        "(included from a.yaml:3:17)",
        "self.yaml:3:17: tree.include: include cycle: self.yaml -> self.yaml",
    ]


@pytest.mark.parametrize(
    ("target", "message"),
    [
        (
            "/etc/passwd.yaml",
            "'/etc/passwd.yaml' is an absolute path: include files relative to this one",
        ),
        (
            "~/x.yaml",
            "'~/x.yaml' is a home-relative (~) path: include files relative to this one",
        ),
        ("../outside.yaml", "'../outside.yaml' lies outside the top behavior file's folder"),
        ("missing.yaml", "no such file 'missing.yaml'"),
        ("folder.yaml", "'folder.yaml' is a directory, not a file"),
        ("script.py", "'script.py' is not a YAML file (.yaml or .yml)"),
        ("fsm.yaml", "fsm.yaml is a state machine (kind: fsm); use {fsm: FILE}"),
    ],
)
def test_hostile_include_paths_get_located_errors(tmp_path, monkeypatch, target, message):
    top = tmp_path / "top"
    (top / "folder.yaml").mkdir(parents=True)
    write(tmp_path, "outside.yaml", ESCAPE)
    write(top, "script.py", "import os\n")
    shutil.copy(LAB_FSM, top / "fsm.yaml")
    write(top, "main.yaml", f'kind: bt\nname: main\ntree: {{include: "{target}"}}\n')
    monkeypatch.chdir(top)
    result = CliRunner().invoke(main, ["validate", "main.yaml"])
    assert result.exit_code == 1 and len(result.output.splitlines()) == 1
    assert result.output.startswith("main.yaml:3:17: tree.include: ")
    assert message in result.output


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"foo: [\n", "notyaml.yaml:2:1: (file): invalid YAML"),
        (b"\x00\x01binary", "notyaml.yaml:1:1: (file): file contains NUL bytes"),
        (b"- a list\n", "notyaml.yaml:1:1: (file): a behavior file is a mapping"),
    ],
)
def test_included_files_that_are_not_behaviors(tmp_path, monkeypatch, content, message):
    (tmp_path / "notyaml.yaml").write_bytes(content)
    write(tmp_path, "main.yaml", "kind: bt\nname: main\ntree: {include: notyaml.yaml}\n")
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(main, ["validate", "main.yaml"])
    assert result.exit_code == 1
    assert result.output.startswith(message)
    assert result.output.rstrip().endswith("(included from main.yaml:3:17)")
    assert len(result.output.splitlines()) == 1


def test_run_time_errors_are_located_in_the_included_file(tmp_path, monkeypatch):
    write(
        tmp_path,
        "div.yaml",
        "kind: bt\nname: d\ntree: {type: action, name: Go, drive: {linear: 1 / (t - t)}}\n",
    )
    write(tmp_path, "main.yaml", "kind: bt\nname: main\ntree: {include: div.yaml}\n")
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(main, ["run", "main.yaml", "--duration", "1"])
    assert result.exit_code == 1
    assert result.output.startswith("div.yaml:3:48: tree.drive.linear: at t = 0.000 s")
    assert result.output.rstrip().endswith("(included from main.yaml:3:17)")


DIVIDES = "drive: {linear: 1 / (t - t)}"


@pytest.mark.parametrize(
    "files, top, error",
    [
        (  # a machine leaf's file
            {"m.yaml": f"kind: fsm\nname: m\ninitial: A\nstates:\n  A: {{{DIVIDES}}}\n"},
            "kind: bt\nname: top\ntree: {fsm: m.yaml}\n",
            "m.yaml:5:23: states.A.drive.linear: (included from top.yaml:3:13)",
        ),
        (  # an inline machine, in a file included twice over
            {
                "inl.yaml": f"kind: bt\nname: inl\ntree: {{fsm: {{initial: A, states: {{A: {{{DIVIDES}}}}}}}}}\n",
                "mid.yaml": "kind: bt\nname: mid\ntree: {include: inl.yaml}\n",
            },
            "kind: bt\nname: top\ntree: {include: mid.yaml}\n",
            "inl.yaml:3:55: tree.fsm.states.A.drive.linear: "
            "(included from mid.yaml:3:17, from top.yaml:3:17)",
        ),
        (  # a state's tree from a file, in a machine leaf's file
            {
                "div.yaml": f"kind: bt\nname: d\ntree: {{type: action, name: Go, {DIVIDES}}}\n",
                "m.yaml": "kind: fsm\nname: m\ninitial: A\nstates:\n  A:\n"
                "    tree: {include: div.yaml}\n"
                "    transitions: [{when: tree_status == success, to: A}]\n",
            },
            "kind: bt\nname: top\ntree: {fsm: m.yaml}\n",
            "div.yaml:3:48: tree.drive.linear: (included from m.yaml:6:21, from top.yaml:3:13)",
        ),
    ],
    ids=["machine-file", "inline-machine-included-twice", "state-tree-in-machine-file"],
)
def test_run_time_errors_carry_the_include_chain_as_static_ones_do(
    tmp_path, monkeypatch, files, top, error
):
    for name, text in files.items():
        write(tmp_path, name, text)
    write(tmp_path, "top.yaml", top)
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(main, ["run", "top.yaml", "--duration", "1"])
    assert result.exit_code == 1
    (line,) = result.output.splitlines()
    # FILE:LINE:COL: path: at t = ..., in ...: division by zero (included from ...)
    where, _, rest = line.partition(" at t = ")
    message, _, chain = rest.partition(" (included from")
    assert f"{where} (included from{chain}" == error
    assert message.endswith(": division by zero")
    # The same place and chain a static error there gets.
    for name, text in files.items():
        write(tmp_path, name, text.replace("1 / (t - t)", "nosuch"))
    static = CliRunner().invoke(main, ["validate", "top.yaml"])
    assert static.exit_code == 1
    assert f"{where} unknown name 'nosuch' (included from{chain}" in static.output


DIVIDING_TREE = (
    f"{{type: sequence, name: root, children: [{{type: action, name: div, {DIVIDES}}}]}}"
)


@pytest.mark.parametrize("engine", ["python", "fast"])
def test_a_run_time_error_in_a_machine_leafs_state_tree_names_the_running_leaf(
    tmp_path, monkeypatch, engine
):
    # As the same tree directly in a BT: its leaf `div`, under the machine leaf and its
    # state (the tree's `active` is set in the machine's numbering, moved as it is set);
    # and so for a machine whose state tree holds that machine leaf.
    if engine == "fast":
        pytest.importorskip("numba")
    write(
        tmp_path,
        "m.yaml",
        f"kind: fsm\nname: m\ninitial: A\nstates:\n  A: {{tree: {DIVIDING_TREE}}}\n",
    )
    write(tmp_path, "direct.yaml", f"kind: bt\nname: direct\ntree: {DIVIDING_TREE}\n")
    write(tmp_path, "leaf.yaml", "kind: bt\nname: leaf\ntree: {fsm: m.yaml}\n")
    write(
        tmp_path,
        "outer.yaml",
        "kind: fsm\nname: outer\ninitial: P\nstates:\n"
        "  P: {drive: {linear: 0.1}, transitions: [{when: t > 0.5, to: Q}]}\n"
        "  Q:\n    tree:\n      type: sequence\n      name: r\n      children:\n"
        "        - {type: action, name: pre, success: t > 0.2}\n"
        "        - {fsm: m.yaml, name: inner}\n",
    )
    write(tmp_path, "host.yaml", "kind: bt\nname: host\ntree: {fsm: outer.yaml, name: o}\n")
    monkeypatch.chdir(tmp_path)
    expected = {
        "direct.yaml": "root/div",
        "leaf.yaml": "m/A/root/div",
        "host.yaml": "o/Q/r/inner/A/root/div",
    }
    for file, leaf in expected.items():
        argv = ["run", file, "--duration", "2", "--engine", engine]
        result = CliRunner().invoke(main, argv)
        assert result.exit_code == 1
        assert f", in {leaf}: division by zero" in result.output


@pytest.mark.parametrize("engine", ["python", "fast"])
def test_an_fsm_with_state_trees_as_a_leaf_gives_the_fsm_trace(tmp_path, monkeypatch, engine):
    # Its trees' `active` is moved as it is set: the same leaf at every step's end, the
    # same numbers, on both engines.
    if engine == "fast":
        pytest.importorskip("numba")
    shutil.copytree(ROOT / "behaviors", tmp_path / "behaviors")
    tree = "{fsm: behaviors/clean-and-dock.yaml, name: cd}"
    write(tmp_path, "leaf.yaml", f"kind: bt\nname: leaf\ntree: {tree}\n")
    monkeypatch.chdir(tmp_path)
    out = {}
    for name, file in (("direct", "behaviors/clean-and-dock.yaml"), ("leaf", "leaf.yaml")):
        argv = ["trace", file, "--duration", "330", "--seed", "1", "--format", "csv"]
        result = CliRunner().invoke(main, [*argv, "--engine", engine, "-o", f"{name}.csv"])
        assert result.exit_code == 0, result.output
        out[name] = (tmp_path / f"{name}.csv").read_text().splitlines()
    direct = out["direct"]
    leaf = out["leaf"][: len(direct)]  # it docks: the FSM's run ends, the tree's goes on
    assert [line.replace(",cd/", ",") for line in leaf] == direct
    assert {line.rsplit(",", 1)[1].split("/")[0] for line in direct[1:]} >= {"Work", "GoHome"}


def test_a_file_is_standalone_and_includable(tmp_path):
    path = write(tmp_path, "escape.yaml", ESCAPE)
    assert validate_file(str(path)).tree.name == "escape"


# -- a state machine as a leaf ----------------------------------------------------------------


@pytest.fixture
def lab_leaf(tmp_path):
    shutil.copy(LAB_FSM, tmp_path / "fsm.yaml")
    return write(tmp_path, "leaf.yaml", "kind: bt\nname: leaf\ntree: {fsm: fsm.yaml, name: lab}\n")


@pytest.mark.parametrize("seed", [0, 1, 5])
def test_lab_fsm_as_the_only_leaf_gives_the_fsm_trace(lab_leaf, seed):
    direct = trace(str(LAB_FSM), duration=120, seed=seed)
    leaf = trace(str(lab_leaf), duration=120, seed=seed)
    assert [r[:8] for r in leaf] == [r[:8] for r in direct]
    assert [r.active for r in leaf] == ["lab/" + r.active for r in direct]
    assert len({r.active for r in direct}) == 4  # every state ran: a real comparison


@pytest.mark.parametrize("engine", ["python", "fast"])
def test_lab_fsm_as_a_leaf_csv_is_the_fsm_csv(lab_leaf, tmp_path, monkeypatch, engine):
    if engine == "fast":
        pytest.importorskip("numba")
    monkeypatch.chdir(tmp_path)
    out = {}
    for name, file in (("direct", str(LAB_FSM)), ("leaf", "leaf.yaml")):
        argv = ["trace", file, "--duration", "90", "--seed", "3", "--format", "csv"]
        result = CliRunner().invoke(main, [*argv, "--engine", engine, "-o", f"{name}.csv"])
        assert result.exit_code == 0, result.output
        out[name] = (tmp_path / f"{name}.csv").read_text().splitlines()
    assert [line.replace(",lab/", ",") for line in out["leaf"]] == out["direct"]


def test_inline_machine_sees_the_files_constants_and_variables(tmp_path):
    path = write(
        tmp_path,
        "inline.yaml",
        """\
        kind: bt
        name: inline
        constants: {SPEED: 0.3}
        variables: {turns: 0}
        tree:
          fsm:
            initial: Go
            states:
              Go:
                drive: {linear: SPEED}
                transitions: [{when: t > 0.5, to: Turn, do: {turns: turns + 1}}]
              Turn:
                drive: {angular: 1}
                transitions: [{when: t > 0.5, to: Go}]
        """,
    )
    rows = trace(str(path), duration=2.2, variables=["turns"])
    assert rows[1][5] == 0.3
    assert [name for name, _ in segments([r[8] for r in rows])] == [
        "fsm0/Go",
        "fsm0/Turn",
        "fsm0/Go",
        "fsm0/Turn",
        "fsm0/Go",
    ]
    assert rows[-1][9] == 2.0


def test_machine_leaf_errors_are_located_in_its_file(tmp_path):
    write(
        tmp_path,
        "m.yaml",
        "kind: fsm\nname: m\ninitial: A\nstates:\n  A: {transitions: [{when: t > 1, to: B}]}\n",
    )
    path = write(tmp_path, "main.yaml", "kind: bt\nname: main\ntree: {fsm: m.yaml}\n")
    assert errors(path) == [
        f"{tmp_path / 'm.yaml'}:5:39: states.A.transitions[0].to: unknown state 'B'; states: A "
        f"(included from {path}:3:13)"
    ]


def test_graph_draws_a_machine_leaf_as_a_composite(lab_leaf):
    from roombactl.engine import graph

    behavior = validate_file(str(lab_leaf))
    mermaid = graph.render(behavior, "mermaid")
    assert 'subgraph n0["⊞ lab"]' in mermaid
    # Each state shows what it does (the FSM's own diagram too): Rotate's draw defines
    # the turn_time its transition reads.
    assert (
        'n0s3(["Rotate<br/>on enter: turn_time = uniform(-pi / ANGULAR_SPEED, pi / '
        'ANGULAR_SPEED)<br/>drive: (0, ANGULAR_SPEED)"])'
    ) in mermaid
    assert 'n0s2 -->|"1. t #gt; GO_BACK_TIME"| n0s3' in mermaid
    dot = graph.render(behavior, "dot")
    assert (
        "subgraph cluster_n0 {" in dot
        and 'n0s0 [shape=box, style=rounded, label="MoveForward\\ndrive: (FORWARD_SPEED, 0)"];'
        in dot
    )


# -- the JSON Schema knows composition --------------------------------------------------------

COMPOSED = """\
kind: bt
name: composed
variables: {mine: 0.0}
subtrees:
  Escape: {type: sequence, children: [{type: action, name: Back, success: t > 1}]}
tree:
  type: sequence
  children:
    - {subtree: Escape}
    - {include: escape.yaml, with: {BACK_TIME: 0.8}, remap: {turn_time: mine}, name: esc}
    - {fsm: lab.yaml, name: lab}
    - fsm: {initial: A, states: {A: {drive: {linear: 0.5}}}}
"""


def _schema_errors(data) -> list[str]:
    import json

    import jsonschema

    document = json.loads((ROOT / "docs" / "schema" / "bt.schema.json").read_text("utf-8"))
    return [e.message for e in jsonschema.Draft202012Validator(document).iter_errors(data)]


def test_the_schema_accepts_composed_trees():
    import yaml

    assert _schema_errors(yaml.safe_load(COMPOSED)) == []


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ("{subtree: Escape}", "{subtree: 5}"),
        ("remap: {turn_time: mine}", "remap: {turn_time: [mine]}"),
        ("{fsm: lab.yaml, name: lab}", "{fsm: lab.yaml, name: lab, colour: red}"),
        ("with: {BACK_TIME: 0.8}", "with: [0.8]"),
    ],
)
def test_the_schema_rejects_broken_composition(old, new):
    import yaml

    assert _schema_errors(yaml.safe_load(COMPOSED.replace(old, new)))


# -- outcomes crossing from the machine to the tree -------------------------------------------

FINALS = """\
kind: fsm
name: finals
initial: Go
states:
  Go:
    drive: {linear: 0.3}
    transitions:
      - {when: t > GO_TIME, to: Done}
  Done: {final: success}
  Failed: {final: failure}
constants: {GO_TIME: 1}
"""


def test_a_final_success_finishes_the_leaf_and_the_sequence_goes_on(tmp_path):
    write(tmp_path, "finals.yaml", FINALS)
    path = write(
        tmp_path,
        "tree.yaml",
        """\
        kind: bt
        name: tree
        tree:
          type: sequence
          name: root
          children:
            - {fsm: finals.yaml, name: m}
            - {type: action, name: Turn, drive: {angular: 1}, success: t > 0.5}
        """,
    )
    got = segments(actives(path, duration=3.5))
    # Go's check sees t > 1 on its 61st tick, which enters Done: the leaf succeeds on that
    # tick and Turn runs at once; Turn's 31st tick succeeds, and the machine starts again.
    assert got[:3] == [("root/m/Go", 60), ("root/Turn", 32), ("root/m/Go", 60)]
    assert "root/m/Done" not in {name for name, _ in got}  # a final state has no tick


def test_a_final_failure_makes_the_selector_try_the_next_child(tmp_path):
    write(tmp_path, "finals.yaml", FINALS.replace("to: Done", "to: Failed"))
    path = write(
        tmp_path,
        "tree.yaml",
        """\
        kind: bt
        name: tree
        tree:
          type: selector
          name: root
          children:
            - {fsm: finals.yaml, name: m}
            - {type: action, name: Recover, drive: {angular: -1}, success: t > 0.5}
        """,
    )
    assert segments(actives(path, duration=2))[:2] == [("root/m/Go", 60), ("root/Recover", 32)]


def test_halting_the_leaf_halts_the_machine_and_it_starts_afresh(tmp_path):
    write(tmp_path, "finals.yaml", FINALS.replace("GO_TIME: 1", "GO_TIME: 100"))
    path = write(
        tmp_path,
        "tree.yaml",
        """\
        kind: bt
        name: tree
        tree:
          type: reactive_selector
          name: root
          children:
            - {type: condition, name: Late, when: time > 1 and time < 1.5}
            - {fsm: finals.yaml, name: m}
        """,
    )
    rows = trace(str(path), duration=3)
    names = segments([r.active for r in rows])
    assert [n for n, _ in names] == ["root/m/Go", "root/Late", "root/m/Go"]
    # Re-entered, the machine's timer starts from 0 again: GO's drive is its entry drive.
    restart = sum(k for _, k in names[:2])
    assert rows[restart].v == 0.3


def test_the_analysis_infers_a_machine_leafs_outcomes_from_its_final_states(tmp_path):
    from roombactl.engine.analysis import analyze

    shutil.copy(LAB_FSM, tmp_path / "lab.yaml")
    write(tmp_path, "finals.yaml", FINALS)
    tree = """\
        kind: bt
        name: tree
        tree:
          type: sequence
          name: root
          children:
            - {fsm: MACHINE, name: m}
            - {type: action, name: Turn, drive: {angular: 1}, success: t > 0.5}
        """
    never = analyze(
        validate_file(str(write(tmp_path, "a.yaml", tree.replace("MACHINE", "lab.yaml"))))
    )
    assert any(
        d.check == "unreachable-child" and "its machine has no final state" in d.message
        for d in never
    ), [d.render() for d in never]
    ends = analyze(
        validate_file(str(write(tmp_path, "b.yaml", tree.replace("MACHINE", "finals.yaml"))))
    )
    assert not [d for d in ends if d.check == "unreachable-child"]


# A machine whose two variables only its transition reads (the new-user report's D4).
READS_ITS_VARIABLES = """\
kind: fsm
name: m
variables: {hx: 0.0, n: 0}
initial: A
states:
  A:
    on_enter: {hx: x, n: n + 1}
    drive: {linear: 0.2}
    transitions: [{when: x - hx > 0.5 and n > 0, to: B}]
  B: {final: success}
"""

MACHINE_THEN_STOP = """\
kind: bt
name: top
tree:
  type: sequence
  name: root
  children:
    - {fsm: MACHINE}
    - {type: action, name: Stop, drive: {linear: 0}, success: t > 1}
"""


def _unused(path: Path) -> list[str]:
    from roombactl.engine.analysis import analyze

    return [d.render() for d in analyze(validate_file(str(path))) if d.check == "unused-variable"]


def test_a_machine_leafs_variables_read_by_its_own_expressions_are_used(tmp_path, monkeypatch):
    write(tmp_path, "m.yaml", READS_ITS_VARIABLES)
    top = write(tmp_path, "top.yaml", MACHINE_THEN_STOP.replace("MACHINE", "m.yaml"))
    assert _unused(top) == []
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(main, ["validate", "--strict", "top.yaml"])
    assert (result.exit_code, result.output) == (0, "top.yaml: ok\n")
    # Through an included subtree whose tree is the machine leaf, too.
    write(tmp_path, "sub.yaml", "kind: bt\nname: sub\ntree: {fsm: m.yaml, name: inner}\n")
    outer = write(
        tmp_path, "outer.yaml", MACHINE_THEN_STOP.replace("{fsm: MACHINE}", "{include: sub.yaml}")
    )
    assert _unused(outer) == []


def test_clean_and_dock_as_a_machine_leaf_has_no_unused_variables(tmp_path):
    # Its home pose is read in hypot(...) and its escapes' turn_time by the state trees'
    # leaves: variables of the machine, of its state trees and of their includes.
    shutil.copy(ROOT / "behaviors" / "clean-and-dock.yaml", tmp_path / "cd.yaml")
    shutil.copytree(ROOT / "behaviors" / "parts", tmp_path / "parts")
    top = write(tmp_path, "top.yaml", MACHINE_THEN_STOP.replace("MACHINE", "cd.yaml"))
    assert _unused(top) == []


def test_a_machine_leafs_variable_nothing_reads_is_still_reported(tmp_path):
    unread = READS_ITS_VARIABLES.replace(", n: n + 1", "").replace(" and n > 0", "")
    write(tmp_path, "m.yaml", unread)
    top = write(tmp_path, "top.yaml", MACHINE_THEN_STOP.replace("MACHINE", "m.yaml"))
    assert _unused(top) == [
        f"{tmp_path / 'm.yaml'}:3:22: warning: variables.n: variable n is never read "
        f"[unused-variable] (included from {top}:7:13)"
    ]


def test_an_inline_machines_unread_variable_is_located_in_the_machine(tmp_path):
    """Its variables join the host's: they were located by their path in the machine
    (`variables.k`), at 1:1 of the host."""
    top = write(tmp_path, "top.yaml", MACHINE_THEN_STOP.replace(
        "{fsm: MACHINE}", "{name: mach, fsm: {variables: {k: 0.0}, initial: A, states: "
        "{A: {drive: {linear: 0.2}, transitions: [{when: x > 0.5, to: B}]}, "
        "B: {final: success}}}}"))  # fmt: skip
    line = next(
        i for i, text in enumerate(Path(top).read_text().splitlines(), 1) if "k: 0.0" in text
    )
    column = Path(top).read_text().splitlines()[line - 1].index("k: 0.0") + 1
    assert _unused(top) == [
        f"{top}:{line}:{column}: warning: tree.children[0].fsm.variables.k: variable k is "
        "never read [unused-variable]"
    ]


# -- a tree inside a state, and back ---------------------------------------------------------

TREE_STATE = """\
kind: fsm
name: tree-state
initial: Explore
states:
  Explore:
    drive: {linear: 0.4}
    transitions: [{when: bumper, to: Escape}]
  Escape:
    tree: TREE
    transitions:
      - {when: tree_status == success, to: Explore}
      - {when: tree_status == failure, to: Stuck}
  Stuck: {drive: {linear: 0, angular: 0}}
"""

# The same machine with the tree's two steps written as states by hand.
BY_HAND = """\
kind: fsm
name: by-hand
initial: Explore
states:
  Explore:
    drive: {linear: 0.4}
    transitions: [{when: bumper, to: Back}]
  Back:
    on_enter: {drive: {linear: -0.1, angular: 0}}
    transitions: [{when: t > 0.5, to: Turn}]
  Turn:
    on_enter: {drive: {linear: 0, angular: 0.5}}
    transitions: [{when: t > 2, to: Explore}]
  Stuck: {drive: {linear: 0, angular: 0}}
"""

SEQUENCE = """{type: sequence, name: escape, children: [
      {type: action, name: Back, on_enter: {drive: {linear: -0.1, angular: 0}}, success: t > 0.5},
      {type: action, name: Turn, on_enter: {drive: {linear: 0, angular: 0.5}}, success: t > 2}]}"""


def test_a_state_runs_its_tree_and_its_transitions_read_tree_status(tmp_path):
    composed = write(tmp_path, "composed.yaml", TREE_STATE.replace("TREE", SEQUENCE))
    by_hand = write(tmp_path, "by_hand.yaml", BY_HAND)
    got, want = trace(str(composed), duration=40), trace(str(by_hand), duration=40)
    # A tree leaf finishes on the tick its condition holds, and the state's transition
    # fires on the next tick: the tree takes one tick more per step than states would.
    # So compare the sequence of what ran, and the first escape's start, not tick by tick.
    names = [n for n, _ in segments([r.active for r in got])]
    assert names[:4] == ["Explore", "Escape/escape/Back", "Escape/escape/Turn", "Explore"]
    assert [n for n, _ in segments([r.active for r in want])][:4] == [
        "Explore",
        "Back",
        "Turn",
        "Explore",
    ]
    first = next(i for i, r in enumerate(got) if r.active != "Explore")
    assert first == next(i for i, r in enumerate(want) if r.active != "Explore")
    assert [r[:8] for r in got[: first + 1]] == [r[:8] for r in want[: first + 1]]


def test_a_state_tree_from_a_file_and_its_failure(tmp_path):
    write(
        tmp_path,
        "fails.yaml",
        """\
        kind: bt
        name: fails
        tree: {type: action, name: Try, drive: {angular: 1}, failure: t > 0.5}
        """,
    )
    path = write(tmp_path, "m.yaml", TREE_STATE.replace("TREE", "{include: fails.yaml}"))
    names = [n for n, _ in segments(actives(path, duration=20))]
    assert names[:3] == ["Explore", "Escape/fails", "Stuck"]  # the instance, named after its file


def test_tree_status_is_only_for_tree_states(tmp_path):
    path = write(
        tmp_path,
        "m.yaml",
        "kind: fsm\nname: m\ninitial: A\nstates:\n  A: {transitions: [{when: tree_status == success, to: A}]}\n",
    )
    assert any("unknown name 'tree_status'" in line for line in errors(path))


def test_a_tree_state_has_no_drive(tmp_path):
    path = write(
        tmp_path,
        "m.yaml",
        TREE_STATE.replace("    tree: TREE", f"    drive: {{linear: 1}}\n    tree: {SEQUENCE}"),
    )
    assert any("a state that runs a tree has no drive" in line for line in errors(path))


def test_errors_inside_a_state_tree_are_located_under_the_states_tree(tmp_path):
    """The state's tree is checked as a tree of its own, whose paths start at its `tree`:
    they sit under the state's `tree` key, not under `tree.tree`."""
    write(tmp_path, "m.yaml", "kind: fsm\nname: m\ninitial: A\nstates:\n  A: {drive: {}}\n")
    path = write(
        tmp_path,
        "ts.yaml",
        """\
        kind: fsm
        name: ts
        initial: Explore
        states:
          Explore: {drive: {linear: 0.4}, transitions: [{when: bumper, to: Escape2}]}
          Escape2:
            tree: {include: m.yaml}
            transitions: [{when: t > 1, to: Explore}]
          Escape3:
            tree: {type: sequence, name: s, children: [Nope]}
            transitions: [{when: t > 1, to: Explore}]
        """,
    )
    assert errors(path) == [
        f"{path}:7:21: states.Escape2.tree.include: {tmp_path / 'm.yaml'} is a state machine "
        "(kind: fsm); "
        "use {fsm: FILE}",
        f"{path}:10:48: states.Escape3.tree.children[0]: unknown leaf 'Nope'",
    ]


def test_a_missing_key_in_a_state_tree_is_under_the_states_tree(tmp_path):
    # A missing key was placed by its path alone, without the state's prefix. (Written
    # as `children:`, it is that unknown key's mistake, said there alone.)
    text = """\
        kind: fsm
        name: ts
        initial: A
        states:
          A:
            tree: {type: inverter, name: inv}
            transitions: [{when: tree_status == failure, to: B}]
          B: {final: success}
        """
    path = write(tmp_path, "ts.yaml", text)
    assert errors(path) == [f"{path}:6:11: states.A.tree.child: missing required key 'child'"]
    text = text.replace("name: inv}", "name: inv, children: [{type: action, name: Go}]}")
    path = write(tmp_path, "children.yaml", text)
    assert errors(path) == [
        f"{path}:6:39: states.A.tree.children: unknown key 'children' (did you mean 'child'?)",
    ]


def test_outcomes_cross_from_a_tree_to_a_machine_to_a_tree(tmp_path):
    """tree -> machine leaf -> state tree: the inner tree's SUCCESS moves the machine to
    its final state, which finishes the leaf, which lets the outer sequence go on."""
    write(
        tmp_path,
        "machine.yaml",
        """\
        kind: fsm
        name: machine
        initial: Work
        states:
          Work:
            tree: {type: action, name: Step, drive: {linear: 0.2}, success: t > 0.5}
            transitions: [{when: tree_status == success, to: Done}]
          Done: {final: success}
        """,
    )
    path = write(
        tmp_path,
        "outer.yaml",
        """\
        kind: bt
        name: outer
        tree:
          type: sequence
          name: root
          children:
            - {fsm: machine.yaml, name: m}
            - {type: action, name: After, drive: {angular: 1}, success: t > 0.5}
        """,
    )
    names = [n for n, _ in segments(actives(path, duration=3))]
    assert names[:3] == ["root/m/Work/Step", "root/After", "root/m/Work/Step"]


def test_an_unused_subtree_is_checked_too(tmp_path):
    path = write(
        tmp_path,
        "u.yaml",
        """\
        kind: bt
        name: u
        subtrees:
          Spare: {type: action, name: Go, drive: {linear: SPED}}
        tree: {type: action, name: Go, drive: {linear: 0.1}}
        """,
    )
    assert errors(path) == [f"{path}:4:51: subtrees.Spare.drive.linear: unknown name 'SPED'"]


def test_an_unused_subtree_is_a_warning(tmp_path):
    """Unused: not in the tree, even if another unused subtree uses it; an included
    file's subtree of the same name is not a use of this file's."""
    from roombactl.engine.analysis import analyze

    write(
        tmp_path,
        "part.yaml",
        """\
        kind: bt
        name: part
        subtrees:
          Spin: {type: action, name: Spin, drive: {angular: 1}, success: t > 1}
        tree: {subtree: Spin}
        """,
    )
    path = write(
        tmp_path,
        "main.yaml",
        """\
        kind: bt
        name: main
        subtrees:
          Go: {type: action, name: Go, drive: {linear: 0.2}, success: t > 1}
          Spin: {type: action, name: Spin, drive: {angular: 1}, success: t > 1}
          Dance: {type: sequence, name: d, children: [{subtree: Spin}]}
        tree: {type: sequence, name: root, children: [{subtree: Go}, {include: part.yaml}]}
        """,
    )
    found = [d.render() for d in analyze(validate_file(str(path))) if d.check == "unused-subtree"]
    assert found == [
        f"{path}:5:3: warning: subtrees.Spin: subtree Spin is declared but the tree never "
        "uses it [unused-subtree]",
        f"{path}:6:3: warning: subtrees.Dance: subtree Dance is declared but the tree never "
        "uses it [unused-subtree]",
    ]
    used = path.read_text().replace("{include: part.yaml}", "{subtree: Dance}")
    assert not analyze(validate_file(str(write(tmp_path, "used.yaml", used))))
    # Used, with no node of its own: a subtree whose body is an include, or another subtree.
    through = write(
        tmp_path,
        "through.yaml",
        """\
        kind: bt
        name: through
        subtrees:
          Part: {include: part.yaml}
          Inner: {type: action, name: Go, drive: {linear: 0.2}, success: t > 1}
          Outer: {subtree: Inner}
        tree: {type: sequence, name: root, children: [{subtree: Part}, {subtree: Part},
                                                      {subtree: Outer}]}
        """,
    )
    assert not analyze(validate_file(through))


def test_a_tree_state_inside_a_compound_state_is_halted_by_its_transition(tmp_path):
    write(tmp_path, "escape.yaml", ESCAPE.replace("BACK_TIME: 0.5", "BACK_TIME: 100"))
    path = write(
        tmp_path,
        "m.yaml",
        """\
        kind: fsm
        name: compound
        initial: Work
        states:
          Work:
            initial: Explore
            transitions: [{when: time > 10, to: Home}]
            states:
              Explore:
                drive: {linear: 0.4}
                transitions: [{when: bumper, to: Escape}]
              Escape:
                tree: {include: escape.yaml}
                transitions: [{when: tree_status == success, to: Explore}]
          Home: {drive: {linear: 0, angular: 0}}
        """,
    )
    names = [n for n, _ in segments(actives(path, duration=12))]
    # The outer transition leaves the escape's GoBack (100 s long) while it runs.
    assert names == ["Work/Explore", "Work/Escape/escape/GoBack", "Home"]


def test_a_machine_leafs_summary_rows_are_its_leaves_as_when_it_runs_alone(tmp_path):
    # clean-and-dock as a leaf: its compound states (Work, GoHome), its tree states
    # (Clean, Escape) and their trees' inner nodes (cleaning, clean, escape) are not
    # leaves, in the summary or in the never-entered faults.
    from roombactl.sim.api import run
    from roombactl.sim.observe.summary import summarize

    shutil.copy(ROOT / "behaviors" / "clean-and-dock.yaml", tmp_path / "cd.yaml")
    shutil.copytree(ROOT / "behaviors" / "parts", tmp_path / "parts")
    top = write(
        tmp_path,
        "top.yaml",
        MACHINE_THEN_STOP.replace("MACHINE}", "cd.yaml, name: cad, with: {CLEAN_TIME: 20}}"),
    )
    summary = summarize(run(str(top), duration=30, seed=0, diagnostics=True))
    assert [row["name"] for row in summary["leaves"]] == [
        "root/Stop",
        "root/cad/GoHome/Face",
        "root/cad/GoHome/Approach",
        "root/cad/GoHome/Sidestep",
        "root/cad/Align",
        "root/cad/Dock",
        "root/cad/Work/Clean/cleaning/clean/MoveForward",
        "root/cad/Work/Clean/cleaning/clean/MoveInSpiral",
        "root/cad/Work/Clean/cleaning/escape/GoBack",
        "root/cad/Work/Clean/cleaning/escape/Rotate",
        "root/cad/GoHome/Escape/escape_home/GoBack",
        "root/cad/GoHome/Escape/escape_home/Rotate",
    ]
    never = {d["name"] for d in summary["diagnostics"] if d["check"] == "never-entered"}
    assert never == {
        "root/cad/GoHome/Sidestep",
        "root/cad/Work/Clean/cleaning/escape/GoBack",
        "root/cad/Work/Clean/cleaning/escape/Rotate",
        "root/cad/GoHome/Escape/escape_home/GoBack",
        "root/cad/GoHome/Escape/escape_home/Rotate",
    }
