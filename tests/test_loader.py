"""The load stage: YAML in, data and marks out; hostile input gets a located error."""

from __future__ import annotations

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
    assert "one YAML document" in only_error("a: 1\n---\nb: 2\n")


def test_duplicate_key_rejected_at_second_occurrence():
    assert only_error("a: 1\nb: 2\na: 3\n") == "f.yaml:3:1: duplicate key 'a'"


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
