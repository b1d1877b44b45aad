"""Composition found wanting by a new user's trial (trial 72): a part's counts set through
an include's `with:`, a composition that grows exponentially, the flow-collection hint
given where no comma could have cut a value, and an explicit name that clashes with an
include's default instance name. Each expectation is written out here by hand."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest
from roombactl.engine.compile import compile_behavior
from roombactl.engine.errors import BehaviorFileError
from roombactl.engine.validate import validate_file


def write(folder: Path, name: str, text: str) -> Path:
    """The file, named relative to ``folder`` (the tests run in it: diagnostics say
    ``part.yaml:7:12``, as a user's would)."""
    (folder / name).write_text(textwrap.dedent(text), encoding="utf-8")
    return Path(name)


def includer(folder: Path, constants: str, *children: str) -> Path:
    """top.yaml: a sequence `root` of these children (one a line, from line 8 on)."""
    lines = ["kind: bt", "name: top", f"constants: {constants}", "tree:", "  type: sequence"]
    lines += ["  name: root", "  children:", *(f"    - {child}" for child in children)]
    return write(folder, "top.yaml", "\n".join(lines) + "\n")


def written(folder: Path, monkeypatch, name: str, text: str) -> Path:
    """``write``, with the test run in ``folder``."""
    monkeypatch.chdir(folder)
    return write(folder, name, text)


def errors(path: Path) -> list[str]:
    with pytest.raises(BehaviorFileError) as exc:
        validate_file(str(path))
    return [d.render() for d in exc.value.diagnostics]


# -- counts are constant expressions (#3) --------------------------------------------------

PART = """\
    kind: bt
    name: part
    constants: {T: 2, R: 1, N: 2, F: 1}
    tree:
      type: timeout
      name: limit
      seconds: T
      child:
        type: repeat
        name: rep
        n: R
        child:
          type: parallel
          name: both
          policy: {successes: N}
          failures: F
          children:
            - {type: action, name: Go, drive: {linear: 0.1}, success: t > 1}
            - {type: condition, name: Free, when: not bumper}
    """


def with_part(folder: Path, monkeypatch, constants: str, *children: str) -> Path:
    """PART as part.yaml, and top.yaml including it (see ``includer``), run in folder."""
    monkeypatch.chdir(folder)
    write(folder, "part.yaml", PART)
    return includer(folder, constants, *children)


def test_counts_take_constants_and_with_values(tmp_path, monkeypatch):
    top = with_part(
        tmp_path,
        monkeypatch,
        "{THRICE: 3}",
        "{include: part.yaml}",
        "{include: part.yaml, name: again, with: {R: THRICE, N: 1, F: THRICE - 1}}",
    )
    behavior = validate_file(str(top))
    counts = {
        node.path: (node.params.get("n"), node.params.get("successes"), node.params.get("failures"))
        for node in behavior.tree.walk()
        if node.type in ("repeat", "parallel")
    }
    assert counts == {
        "root/part/rep": (1, None, None),
        "root/part/rep/both": (None, 2, 1),
        "root/again/rep": (3, None, None),
        "root/again/rep/both": (None, 1, 2),
    }
    assert all(type(v) is int for c in counts.values() for v in c if v is not None)
    # The counts are numbers in the generated code: no constant is looked up per tick.
    code = "\n".join(compile_behavior(behavior).tick)
    assert ">= 3:" in code and "THRICE" not in code


def test_wrong_counts_are_located_per_instance(tmp_path, monkeypatch):
    top = with_part(
        tmp_path,
        monkeypatch,
        "{NEG: -1}",
        "{include: part.yaml, name: a, with: {R: 0.5}}",
        "{include: part.yaml, name: b, with: {R: 0, T: NEG}}",
        "{include: part.yaml, name: c, with: {N: 3, F: 0}}",
        "{include: part.yaml, name: d, with: {R: 2000000}}",
    )
    assert errors(top) == [
        "part.yaml:11:8: tree.child.n: must be a whole number, got 0.5"
        " (included from top.yaml:8:17)",
        "part.yaml:7:12: tree.seconds: must be greater than 0 and at most 1e+06 s, got -1"
        " (included from top.yaml:9:17)",
        "part.yaml:11:8: tree.child.n: must be at least 1 (or -1 for forever)"
        " (included from top.yaml:9:17)",
        "part.yaml:15:27: tree.child.child.policy.successes: must be at most the number of"
        " children (2), got 3 (included from top.yaml:10:17)",
        "part.yaml:16:17: tree.child.child.failures: must be at least 1, got 0"
        " (included from top.yaml:10:17)",
        "part.yaml:11:8: tree.child.n: must be from -1 to 1000000 (-1: forever; not 0),"
        " got 2000000 (included from top.yaml:11:17)",
    ]


def test_a_count_that_is_not_a_constant_says_so(tmp_path, monkeypatch):
    path = written(
        tmp_path,
        monkeypatch,
        "b.yaml",
        """\
        kind: bt
        name: b
        variables: {k: 2}
        tree:
          type: parallel
          policy: {successes: k}
          failures: t
          children:
            - {type: repeat, n: bumper, child: A}
            - {type: retry, n: "uniform(1, 3)", child: A}
            - {type: repeat, n: true, child: A}
        leaves:
          A: {success: t > 1}
        """,
    )
    constant = "a whole-number field takes a constant expression (numbers, constants, with: values)"
    assert errors(path) == [
        f"b.yaml:6:23: tree.policy.successes: 'k' changes while the behavior runs: {constant}",
        f"b.yaml:7:13: tree.failures: 't' is not available here: {constant}",
        f"b.yaml:9:25: tree.children[0].n: 'bumper' changes while the behavior runs: {constant}",
        "b.yaml:10:25: tree.children[1].n: random draws like uniform() are not allowed here:"
        f" {constant}",
        "b.yaml:11:25: tree.children[2].n: must be a whole number, got true",
    ]


# -- the size once expanded (#6) -------------------------------------------------------------


def write_doubling(folder: Path, files: int) -> Path:
    """g0.yaml ... : each file's tree is a sequence of two includes of the next, the last
    one leaf: 2**files - 1 instances, from a few hundred bytes."""
    for i in range(files):
        tree = (
            f"{{type: sequence, name: s{i}, children: [{{include: g{i + 1}.yaml, name: a}},"
            f" {{include: g{i + 1}.yaml, name: b}}]}}"
            if i + 1 < files
            else "{type: action, name: Leaf, drive: {linear: 0.1}, success: t > 0.01}"
        )
        write(folder, f"g{i}.yaml", f"kind: bt\nname: g{i}\ntree: {tree}\n")
    return Path("g0.yaml")


def test_a_composition_past_the_instance_limit_is_one_error_at_the_include(tmp_path, monkeypatch):
    """2,047 instances: the 1,001st is refused, at its include, with the chain; nothing
    after it is checked (each file is read once per instance)."""
    monkeypatch.chdir(tmp_path)
    top = write_doubling(tmp_path, 11)
    from roombactl.engine import validate

    reads = []
    load_file = validate.load_file
    monkeypatch.setattr(
        validate, "load_file", lambda *a, **k: reads.append(a) or load_file(*a, **k)
    )
    # The 1,001st instance, counted in the order they are checked (g0's a holds 1,023):
    # g0's a (#1), g1's b (#513), g2's b, g3's b, g4's b, g5's b (#993), g6's a, g7's a,
    # g8's b (#999), then g9's a (#1000) and its b.
    a, b = "3:55", "3:84"
    ways = [b, a, a, b, b, b, b, b, a]  # g8 ... g0
    chain = ", from ".join(
        f"g{i}.yaml:{way}" for i, way in zip(range(8, -1, -1), ways, strict=True)
    )
    assert errors(top) == [
        "g9.yaml:3:85: tree.children[1].include: the behavior is too big once expanded: at "
        "this include it has 1,001 instances of included files and parts, more than the "
        "limit of 1,000 (each use counts, with the uses inside it): use parts fewer times"
        f" (included from {chain})"
    ]
    assert len(reads) == 1 + 1_000  # the top file, and each instance checked


def test_a_composition_past_the_node_limit_is_one_error_at_the_subtree_use(tmp_path, monkeypatch):
    """Subtrees multiply too (S0 uses S1 ten times, ...): at most MAX_NODES nodes built."""
    from roombactl.engine import compose

    monkeypatch.setattr(compose, "MAX_NODES", 100)
    lines = ["kind: bt", "name: s", "subtrees:"]
    for i in range(4):
        uses = ", ".join([f"{{subtree: S{i + 1}}}"] * 10)
        lines.append(f"  S{i}: {{type: sequence, children: [{uses}]}}")
    lines += ["  S4: {type: action, name: Go, success: t > 1}", "tree: {subtree: S0}"]
    monkeypatch.chdir(tmp_path)
    path = write(tmp_path, "s.yaml", "\n".join(lines) + "\n")
    # Each use counts twice, as the use and as the subtree's root (the depth limit counts
    # a use as a level too). tree: {subtree: S0}, S0, S1, S2's first use: 8; each of the
    # first uses of S3 adds 2 + 10 * 2: S2's 5th child's S3 is 95 and 96, then its
    # children's uses and leaves 97 ... 100, and its 3rd child's use is the 101st.
    assert errors(path) == [
        "s.yaml:7:75: subtrees.S3.children[2].subtree: the behavior is too big once expanded:"
        " at this subtree use it has 101 tree nodes and states, more than the limit of 100"
        " (each use counts, with the uses inside it): use parts fewer times"
    ]


# -- the flow-collection hint only where a comma cut the value (#10) ------------------------

COMMA = " (inside a YAML {...} or [...] a comma ends the value: quote the expression)"


def test_the_comma_hint_is_given_only_where_a_comma_cut_a_plain_value(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write(
        tmp_path,
        "part.yaml",
        "kind: bt\nname: part\nconstants: {BACK: 1}\n"
        "tree: {type: action, name: Go, success: t > BACK}\n",
    )
    top = includer(
        tmp_path,
        "{W: 1}",
        '{include: part.yaml, name: a, with: {BACK: "nope("}}',  # quoted: no comma in it
        "{include: part.yaml, name: b, with: {BACK: min(W, 2)}}",  # cut: min(W
        "{type: action, name: A, on_enter: {turn: uniform(-pi, pi)}, success: t > turn}",
        "{type: action, name: B, success: 'min(t , 1'}",
    )
    with (tmp_path / top).open("a", encoding="utf-8") as out:
        out.write("    - type: action\n      name: C\n      success: min(t, 1\n")
    found = [e for e in errors(top) if "never closed" in e]
    assert found == [
        "top.yaml:8:55: tree.children[0].with.BACK: invalid expression: '(' was never closed",
        f"top.yaml:9:53: tree.children[1].with.BACK: invalid expression: '(' was never closed{COMMA}",
        "top.yaml:10:55: tree.children[2].on_enter.turn: invalid expression: '(' was never"
        f" closed{COMMA}",
        "top.yaml:11:44: tree.children[3].success: invalid expression: '(' was never closed",
        "top.yaml:14:19: tree.children[4].success: invalid expression: '(' was never closed",
    ]


def test_no_comma_hint_for_an_override_which_is_no_yaml(tmp_path, monkeypatch):
    from roombactl.engine.inputs import InputError

    path = written(
        tmp_path,
        monkeypatch,
        "b.yaml",
        "kind: bt\nname: b\nconstants: {W: 1}\ntree: {type: action, name: Go, success: t > W}\n",
    )
    with pytest.raises(InputError) as exc:
        validate_file(str(path), {"W": "nope("})
    assert "'(' was never closed" in str(exc.value) and "comma" not in str(exc.value)


# -- a name written in the file keeps it (#11) -----------------------------------------------

ESCAPE = """\
    kind: bt
    name: escape
    leaves:
      GoBack: {on_enter: {drive: {linear: -0.1}}, success: t > 0.5}
    tree: {type: sequence, name: escape, children: [GoBack]}
    """


def test_a_written_name_keeps_its_path_and_default_names_are_numbered_around_it(
    tmp_path, monkeypatch
):
    write(tmp_path, "escape.yaml", ESCAPE)
    top = written(
        tmp_path,
        monkeypatch,
        "top.yaml",
        """\
        kind: bt
        name: top
        subtrees:
          Cruise: {type: action, name: Forward, drive: {linear: 0.2}, success: t > 1}
        tree:
          type: sequence
          name: root
          children:
            - {include: escape.yaml}
            - {subtree: Cruise}
            - {include: escape.yaml}
            - {type: sequence, name: escape, children: [{type: action, name: X, success: t > 1}]}
            - {type: action, name: Cruise, success: t > 1}
            - {type: sequence, children: [{include: escape.yaml}]}
        """,
    )
    paths = [leaf.path for leaf in validate_file(str(top)).leaves()]
    assert paths == [
        "root/escape#2/GoBack",
        "root/Cruise#2",
        "root/escape#3/GoBack",
        "root/escape/X",
        "root/Cruise",
        "root/sequence8/escape/GoBack",  # another parent: no clash
    ]
