"""engine.reads.recording: nested blocks each keep their own files."""

from __future__ import annotations

from roombactl.engine import reads


def test_nested_recordings_of_the_same_files_end_cleanly(tmp_path):
    """A block nested in another that notes the same file holds an equal dict: leaving it
    must drop the inner block (not the outer, equal one), and the outer block must then
    end without error, having recorded the file too."""
    path = tmp_path / "a.yaml"
    path.write_text("kind: fsm\n")
    with reads.recording() as outer:
        reads.note(path)
        with reads.recording() as inner:
            reads.note(path)
        assert inner == outer  # equal, not the same: the case list.remove got wrong
        reads.note(tmp_path / "b.yaml")  # noted after the inner block: the outer's only
    assert list(outer) == [str(path), str(tmp_path / "b.yaml")]
    assert list(inner) == [str(path)]
    assert reads._recording == []
