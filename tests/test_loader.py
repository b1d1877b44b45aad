"""The load stage: YAML in, data and marks out; hostile input gets a located error."""

from __future__ import annotations

import re

import pytest
from roombactl.engine.errors import BehaviorFileError
from roombactl.engine.loader import load_file, load_text


def only_error(text: str) -> str:
    with pytest.raises(BehaviorFileError) as info:
        load_text(text, "f.yaml")
    assert len(info.value.diagnostics) == 1
    return info.value.diagnostics[0].render()


def test_marks_point_at_values_and_keys():
    loaded = load_text("a:\n  b: 1\n  c: [x, y]\n", "f.yaml")
    assert loaded.data == {"a": {"b": 1, "c": ["x", "y"]}}
    assert loaded.source.values[("a", "b")] == (2, 6)
    assert loaded.source.keys[("a", "c")] == (3, 3)
    assert loaded.source.values[("a", "c", 1)] == (3, 10)


def test_invalid_yaml_is_located():
    assert only_error("a: [1, 2\nb: 3\n").startswith("f.yaml:2:")


def test_empty_and_comment_only_files():
    assert "empty" in only_error("")
    assert "empty" in only_error("# nothing here\n")


def test_several_documents_rejected():
    assert only_error("a: 1\n---\nb: 2\n") == (
        "f.yaml:2:1: (file): a second YAML document starts here: a file holds one document"
    )


def test_duplicate_key_rejected_at_second_occurrence():
    assert only_error("a: 1\nb: 2\na: 3\n") == "f.yaml:3:1: a: duplicate key 'a' (first at 1:1)"


def errors_of(text: str) -> list[str]:
    with pytest.raises(BehaviorFileError) as info:
        load_text(text, "f.yaml")
    return [d.render() for d in info.value.diagnostics]


@pytest.mark.parametrize("anchor", ["", "_anchor: &unused 0\n"])
def test_every_duplicate_key_is_reported(anchor):
    """Not only the first: each with its path and where the key was first written, in
    both builders."""
    text = anchor + "a: 1\nb:\n  c: 1\n  c: 2\na: 3\n"
    n = 1 + bool(anchor)  # the line of `a: 1`
    assert errors_of(text) == [
        f"f.yaml:{n + 3}:3: b.c: duplicate key 'c' (first at {n + 2}:3)",
        f"f.yaml:{n + 4}:1: a: duplicate key 'a' (first at {n}:1)",
    ]


def test_salvage_keeps_the_first_value_and_lists_the_duplicates():
    loaded = load_text("a: 1\nb: {c: 1, c: [2]}\na: 3\n", "f.yaml", salvage=True)
    assert loaded.data == {"a": 1, "b": {"c": 1}}
    assert loaded.source.values[("a",)] == (1, 4)  # the first value's mark stays
    assert [d.render() for d in loaded.problems] == [
        "f.yaml:2:11: b.c: duplicate key 'c' (first at 2:5)",
        "f.yaml:3:1: a: duplicate key 'a' (first at 1:1)",
    ]


def test_a_mapping_met_again_through_an_alias_reports_its_duplicate_once():
    loaded = load_text("x: &m {k: 1, k: 2}\ny: *m\nz: [*m]\n", "f.yaml", salvage=True)
    assert [d.render() for d in loaded.problems] == [
        "f.yaml:1:14: x.k: duplicate key 'k' (first at 1:8)"
    ]


def test_duplicates_before_a_fatal_error_are_reported_with_it():
    assert errors_of("a: 1\na: 2\nb: !foo 5\n") == [
        "f.yaml:2:1: a: duplicate key 'a' (first at 1:1)",
        "f.yaml:3:4: b: bad value: could not determine a constructor for the tag '!foo'",
    ]


def test_a_value_yaml_cannot_build_is_reported_at_its_path_and_the_load_goes_on():
    # A date out of range stopped the load (one line, no path) where a refused tag did not.
    assert errors_of("a: 2001-13-45\nb: 1\nb: 2\nc: !foo 5\n") == [
        "f.yaml:1:4: a: bad value '2001-13-45': month must be in 1..12",
        "f.yaml:3:1: b: duplicate key 'b' (first at 2:1)",
        "f.yaml:4:4: c: bad value: could not determine a constructor for the tag '!foo'",
    ]


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("!!bool maybe", "bad value 'maybe': not a valid !!bool"),
        ("!!timestamp abc", "bad value 'abc': not a valid !!timestamp"),
    ],
)
def test_an_explicit_tag_on_text_it_cannot_build_is_a_located_line(value, message):
    # PyYAML's constructors raise a KeyError or an AttributeError here: a traceback.
    assert errors_of(f"a: {value}\nb: 1\nb: 2\n") == [
        f"f.yaml:1:4: a: {message}",
        "f.yaml:3:1: b: duplicate key 'b' (first at 2:1)",
    ]


CORE_TAGS = ["str", "int", "float", "bool", "null", "timestamp", "binary", "merge", "value"]
CORE_TAGS += ["set", "omap", "pairs", "map", "seq", "python/name:os.system", "yaml"]
TAG_TEXTS = ["", "x", "maybe", "1.5.2", "2024-13-99", "2024-01-01 25:61", "%%", "9" * 400]
TAG_TEXTS += ["-.inf", "0x1G", "'a b'", "[1]", "{a: 1}"]


@pytest.mark.parametrize("tag", CORE_TAGS)
def test_any_core_tag_on_any_text_is_a_value_or_located_lines(tag):
    # Never another exception: PyYAML's constructors raise what they like on bad text.
    for text in TAG_TEXTS:
        for doc in (f"a: !!{tag} {text}\n", f"? !!{tag} {text}\n: 1\n", f"- !!{tag} {text}\n"):
            try:
                load_text(doc, "f.yaml")
            except BehaviorFileError as exc:
                assert all(d.render().startswith("f.yaml:") for d in exc.diagnostics), doc


def test_a_tagged_key_is_refused_and_plain_keys_stay_text():
    # The tag on a key was ignored: `!baz A:` was the key 'A', `? !!binary aGk=` 'aGk='.
    text = "!baz A: 1\n? !!binary aGk=\n: 2\n1: x\nyes: y\nnull: z\n2024-01-01: w\nc: &k 3\n"
    assert errors_of(text) == [
        "f.yaml:1:1: A: bad value: could not determine a constructor for the tag '!baz'",
        "f.yaml:2:3: aGk=: bad value: binary data (!!binary); write text",
    ]
    loaded = load_text(text.replace("!baz A: 1\n? !!binary aGk=\n: 2\n", ""), "f.yaml")
    assert loaded.data == {"1": "x", "yes": "y", "null": "z", "2024-01-01": "w", "c": 3}


def test_alias_bomb_is_refused():
    lines = ['a0: &a0 ["x", "x", "x", "x", "x", "x", "x", "x", "x", "x"]']
    for i in range(1, 12):
        prev = f"*a{i - 1}"
        lines.append(f"a{i}: &a{i} [{', '.join([prev] * 10)}]")
    message = only_error("\n".join(lines) + "\n")
    assert "alias bomb" in message


def test_merge_key_bomb_stays_small():
    """Shared anchors merged into each other are expanded once each, not exponentially."""
    lines = ["a0: &a0 {k: 1}"]
    for i in range(1, 30):
        refs = ", ".join([f"*a{i - 1}"] * 10)
        lines.append(f"a{i}: &a{i} {{<<: [{refs}]}}")
    data = load_text("\n".join(lines) + "\n").data
    assert data["a29"] == {"k": 1}


@pytest.mark.parametrize("depth", [200, 20_000])
def test_deep_nesting_is_refused(depth):
    message = only_error("a: " + "[" * depth + "]" * depth + "\n")
    assert "deeper" in message or "too deep" in message or "nesting depth" in message


def test_merge_keys_and_names_stay_strings():
    data = load_text("base: &b {x: 1, y: 2}\nd:\n  <<: *b\n  y: 3\nOn: 1\nyes: 2\n").data
    assert data["d"] == {"x": 1, "y": 3}
    assert "On" in data and "yes" in data


def test_binary_garbage_and_nul_bytes(tmp_path):
    garbage = tmp_path / "g.yaml"
    garbage.write_bytes(b"kind: fsm\n\xff\xfe\x00\x81 binary")
    with pytest.raises(BehaviorFileError) as info:
        load_file(garbage)
    assert info.value.diagnostics[0].render().startswith(f"{garbage}:2:1:")
    nul = tmp_path / "n.yaml"
    nul.write_bytes(b"kind: fsm\nname: a\x00b\n")
    with pytest.raises(BehaviorFileError) as info:
        load_file(nul)
    assert "NUL" in info.value.diagnostics[0].message


def test_missing_file(tmp_path):
    with pytest.raises(BehaviorFileError) as info:
        load_file(tmp_path / "nope.yaml")
    assert "cannot read" in info.value.diagnostics[0].message


# -- the builder for plain documents (no anchor, no merge key) ----------------------------

# Each is loaded as written (the plain builder) and with an anchor nobody uses (the
# general one, which tracks aliases): both must give the same data, marks and errors.
_PLAIN_CASES = [
    "kind: fsm\nstates:\n  A: {drive: {linear: 0.2}, transitions: [{when: t > 1, to: A}]}\n",
    "a: [1, 2.5, -3e2, 0x10, 017, 1_000, yes, On, null, ~, '5', \"q\", 2020-01-01]\nb: {}\n",
    "On: 1\nyes: 2\n1: 3\n",
    "a: [[[[1]]], {b: [{c: d}]}]\n",
    "a: 1\nb: 2\na: 3\n",  # duplicate key
    "a: {[1]: 2}\n",  # a collection as a key
    "a: !foo 5\n",  # an unknown tag
    "a: " + "[" * 64 + "]" * 64 + "\n",  # as deep as allowed
    "a: " + "[" * 65 + "]" * 65 + "\n",  # one level deeper
    "a: " + "{b: " * 64 + "1" + "}" * 64 + "\n",  # a scalar one level too deep
]


def _outcome(text: str):
    try:
        loaded = load_text(text, "f.yaml")
    except BehaviorFileError as exc:
        return [d.render() for d in exc.diagnostics]
    return loaded.data, loaded.source.values, loaded.source.keys


@pytest.mark.parametrize("text", _PLAIN_CASES)
def test_plain_documents_load_as_with_the_alias_tracking_builder(text):
    tracked = "_anchor: &unused 0\n" + text  # an anchor: the general builder
    got, expected = _outcome(text), _outcome(tracked)
    if isinstance(expected, list):  # an error: the same one, a line further down
        assert [e.replace("f.yaml:", "") for e in got] == [
            _shift_line(e.replace("f.yaml:", "")) for e in expected
        ]
    else:
        data, values, keys = expected
        data.pop("_anchor")
        shifted = {k: (line - 1, col) for k, (line, col) in values.items() if k[:1] != ("_anchor",)}
        shifted[()] = got[1][()]  # the document itself starts at the top either way
        assert got == (
            data,
            shifted,
            {k: (line - 1, col) for k, (line, col) in keys.items() if k != ("_anchor",)},
        )


def _shift_line(rendered: str) -> str:
    """One line up: the diagnostic's own line:col, and any it names (`first at 3:1`)."""
    return re.sub(r"\b(\d+):(\d+)\b", lambda m: f"{int(m[1]) - 1}:{m[2]}", rendered)


@pytest.mark.parametrize("anchor", ["", "_anchor: &unused 0\n"])
def test_the_node_budget_is_reported_before_a_later_error(monkeypatch, anchor):
    """Past the budget, the value that passed it is reported, not a later mistake; with
    or without anchors (the two builders)."""
    from roombactl.engine import loader

    monkeypatch.setattr(loader, "MAX_NODES", 8)
    text = anchor + "a: [1, 2, 3, 4, 5, 6, 7, 8, 9]\na: 2\n"
    first = 1 + bool(anchor)  # the line of `a: [...]`
    # The root, (the anchor's value), `a`'s list and its items: value 9 is `7`, or `6`.
    col = 23 if not anchor else 20
    assert only_error(text) == (
        f"f.yaml:{first}:{col}: (file): document has more than 8 values; refusing to load it"
    )
    assert only_error(anchor + "a: [1, 2]\na: 2\n") == (
        f"f.yaml:{first + 1}:1: a: duplicate key 'a' (first at {first}:1)"
    )
    # A duplicate key before the budget's value is reported with it, one after it not.
    assert errors_of(anchor + "b: 0\nb: 1\na: [1, 2, 3, 4, 5, 6, 7, 8, 9]\na: 2\n") == [
        f"f.yaml:{first + 1}:1: b: duplicate key 'b' (first at {first}:1)",
        f"f.yaml:{first + 2}:{col - 3}: (file): document has more than 8 values; refusing to load it",
    ]
