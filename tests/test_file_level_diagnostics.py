"""Every diagnostic has the documented form ``FILE:LINE:COL: path: message``, the ones about
a file as a whole too (empty, binary, not UTF-8, not a mapping, not a trace): their path
is ``(file)``, in text and in ``--json`` (trial 73 #12). A file of several YAML documents
is checked all the same, its extra document located at its ``---``; an empty document
(``---`` and only comments) is no document (trial 73 #11)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.engine.loader import MAX_BYTES
from roombactl.sim.observe.files import TraceError, read_jsonl

# FILE:LINE:COL: [warning: ]path: message, the path non-empty and without ": ".
DIAGNOSTIC = re.compile(r"^.+:\d+:\d+: (warning: )?[^:\s][^:]*: .+$")

FSM = "kind: fsm\nname: x\ninitial: S\nstates:\n  S: {final: true, drive: {linear: 0.1}}\n"
HEADER = {
    "roombactl_trace": 1, "behavior": "x", "kind": "fsm", "file": "x.yaml", "world": "lab",
    "seed": 0, "dt": 0.5, "radius": 0.17, "steps": 2, "names": ["A"], "event_labels": [],
    "event_edges": [], "row_events": True,
}  # fmt: skip
ROW = (
    '{{"step": {k}, "t": {t}, "x": 1.0, "y": 2.0, "theta": 0.0, "v": 0.5, "w": 0.0, '
    '"bumper": false, "active": "A"}}'
)
TRAILER = (
    '{"roombactl_trace_end": 1, "interrupted": false, "finished": false, "steps": 2, '
    '"x": 1.0, "y": 2.0, "theta": 0.0}'
)


def trace_text(*lines: str) -> bytes:
    return ("\n".join(lines) + "\n").encode()


GOOD_ROWS = (ROW.format(k=0, t=0.0), ROW.format(k=1, t=0.5))

# Files a behavior, world or spec reader refuses, as bytes (the trial's and more).
BEHAVIORS: dict[str, bytes] = {
    "empty.yaml": b"",
    "bomonly.yaml": b"\xef\xbb\xbf",
    "comments.yaml": b"# nothing here\n\n",
    "dashes.yaml": b"---\n# nothing\n",
    "nul.yaml": b"kind: fsm\nname: a\x00b\n",
    "badutf.yaml": b"kind: fsm\nname: \xe9t\xe9\n",
    "bell.yaml": b"kind: fsm\nname: a\x07\n",
    "scalar.yaml": b"k\n",
    "list.yaml": b"- kind\n",
    "null.yaml": b"~\n",
    "badyaml.yaml": b"foo: [\n",
    "tabs.yaml": b"kind: fsm\n\tname: x\n",
    "deep.yaml": b"kind: " + b"[" * 100 + b"]" * 100 + b"\n",
    "big.yaml": b"# " + b"x" * MAX_BYTES + b"\n",
    "multidoc.yaml": b"kind: fsm\nname: x\ninitial: S\nstates:\n  S: {final: true, drve: 1}\n"
    b"---\n# nothing\n",
    "twodocs.yaml": FSM.encode() + b"---\nkind: bt\n",
    "y1.yaml": b"kind: fsm\nname: y1\nname: y2\nsim: !custom {dt: 0.01}\ninitial: S\n"
    b"states:\n  S: {final: true, description: !!binary aGVsbG8=}\n---\nkind: bt\n",
    "markup.yaml": b"kind: fsm\nname: x\ninitial: S\nstates:\n  S:\n    transitions:\n"
    b'      - {when: "t > 1", to: "[/]"}\n',
    "alias.yaml": b"kind: fsm\nname: &a x\n<<: 3\n",
    "world.yaml": b"kind: world\nname: w\nroom: {width: -1, height: 3}\n",
    "world_empty.yaml": b"kind: world\n",
    "include_empty.yaml": b"kind: bt\nname: x\ntree: {include: empty.yaml}\n",
    "include_folder.yaml": b"kind: bt\nname: x\ntree: {include: folder.yaml}\n",
}
SPECS: dict[str, bytes] = {
    "scalar.spec.yaml": b"7\n",
    "empty.spec.yaml": b"",
    "nul.spec.yaml": b"behavior: a\x00\n",
    "missing.spec.yaml": b"behavior: nope.yaml\nexpect: []\n",
    "twodocs.spec.yaml": b"behavior: nope.yaml\nexpect: []\n---\n7\n",
}
TRACES: dict[str, bytes] = {
    "empty.jsonl": b"",
    "noheader.jsonl": trace_text('{"a": 1}'),
    "notjson.jsonl": trace_text("hello"),
    "badutf.jsonl": b"\xe9\n",
    "badheader.jsonl": trace_text(json.dumps({**HEADER, "dt": 0}), *GOOD_ROWS, TRAILER),
    "duplicate.jsonl": trace_text(json.dumps(HEADER)[:-1] + ', "dt": 1}', *GOOD_ROWS, TRAILER),
    "list_row.jsonl": trace_text(json.dumps(HEADER), "[1, 2]", TRAILER),
    "bad_row.jsonl": trace_text(json.dumps(HEADER), "{", TRAILER),
    "row_key.jsonl": trace_text(json.dumps(HEADER), ROW.format(k=0, t="NaN"), TRAILER),
    "after.jsonl": trace_text(json.dumps(HEADER), *GOOD_ROWS, TRAILER, TRAILER),
    "cut.jsonl": trace_text(json.dumps(HEADER), GOOD_ROWS[0]),
    "trailer.jsonl": trace_text(json.dumps(HEADER), *GOOD_ROWS, TRAILER.replace("2,", "7,")),
}


def write_all(folder: Path, files: dict[str, bytes]) -> list[str]:
    for name, data in files.items():
        (folder / name).write_bytes(data)
    return [str(folder / name) for name in files]


def failing(*args: str) -> list[str]:
    """The stderr lines of a command that must fail (exit 1), no traceback."""
    result = CliRunner().invoke(main, list(args))
    assert result.exit_code == 1 and isinstance(result.exception, SystemExit), result.output
    assert "Traceback" not in result.output
    return result.stderr.splitlines()


def assert_all_located(lines: list[str]) -> None:
    assert lines
    bad = [line for line in lines if not DIAGNOSTIC.match(line)]
    assert not bad, bad


@pytest.fixture
def corpus(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "folder.yaml").mkdir()
    return tmp_path


def test_every_behavior_and_world_diagnostic_has_a_path(corpus):
    files = [Path(f).name for f in write_all(corpus, BEHAVIORS)]
    for name in files:
        lines = failing("validate", name)
        assert_all_located(lines)
        listed = json.loads(CliRunner().invoke(main, ["validate", "--json", name]).stdout)
        assert listed and all(d["path"] for d in listed), (name, listed)


def test_every_spec_diagnostic_has_a_path(corpus):
    for name in write_all(corpus, SPECS):
        result = CliRunner().invoke(main, ["test", Path(name).name])
        assert result.exit_code in (1, 2) and "Traceback" not in result.output, result.output
        assert_all_located([line for line in result.stderr.splitlines() if line.strip()])


def test_every_trace_diagnostic_has_a_path(corpus):
    for name in [*write_all(corpus, TRACES), "folder.yaml"]:
        short = Path(name).name
        if short != "folder.yaml":  # (the command refuses a folder itself: a usage error)
            assert_all_located(failing("trace", short))
        with pytest.raises(TraceError) as raised:
            _, rows = read_jsonl(short)
            list(rows)
        assert all(d.path for d in raised.value.diagnostics), raised.value.diagnostics


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("nul.yaml", "nul.yaml:2:8: (file): file contains NUL bytes (binary data?)"),
        ("empty.yaml", "empty.yaml:1:1: (file): the file is empty"),
        ("bomonly.yaml", "bomonly.yaml:1:1: (file): the file is empty"),
        ("comments.yaml", "comments.yaml:1:1: (file): the file is empty"),
        ("dashes.yaml", "dashes.yaml:1:1: (file): the file is empty"),
        ("badutf.yaml", "badutf.yaml:2:7: (file): file is not UTF-8 text (binary data?)"),
        (
            "scalar.yaml",
            "scalar.yaml:1:1: (file): a behavior file is a mapping with a 'kind' key, "
            "got a single value ('k')",
        ),
    ],
)
def test_a_file_level_diagnostic_names_the_file_as_its_path(corpus, name, expected):
    write_all(corpus, BEHAVIORS)
    assert failing("validate", name) == [expected]
    listed = json.loads(CliRunner().invoke(main, ["validate", "--json", name]).stdout)
    assert [d["path"] for d in listed] == ["(file)"]


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        (
            "noheader.jsonl",
            "noheader.jsonl:1:1: (file): not a roombactl JSONL trace (no header line)",
        ),
        ("after.jsonl", "after.jsonl:5:1: (file): lines after the trailer"),
        (
            "cut.jsonl",
            "cut.jsonl:2:1: (file): the trace ends after 1 of its 2 steps, with no trailer: "
            "the file was cut short",
        ),
        (
            "list_row.jsonl",
            "list_row.jsonl:2:1: (file): expected an object of step, t, x, y, theta, v, w, "
            "bumper, active",
        ),
        (
            "badheader.jsonl",
            "badheader.jsonl:1:{dt}: header.dt: must be a number of seconds in [1e-06, 10]",
        ),
        ("trailer.jsonl", "trailer.jsonl:4:{steps}: trailer.steps: expected 2, the rows read"),
    ],
)
def test_a_trace_diagnostic_has_a_path(corpus, name, expected):
    write_all(corpus, TRACES)
    dt, steps = json.dumps(HEADER).index('"dt"') + 1, TRAILER.index('"steps"') + 1
    assert failing("trace", name) == [expected.format(dt=dt, steps=steps)]


def test_an_extra_document_is_located_at_its_dashes_and_the_first_is_still_checked(corpus):
    write_all(corpus, BEHAVIORS)
    assert failing("validate", "twodocs.yaml") == [
        "twodocs.yaml:6:1: (file): a second YAML document starts here: a file holds one document"
    ]
    assert failing("validate", "y1.yaml") == [
        "y1.yaml:3:1: name: duplicate key 'name' (first at 2:1)",
        "y1.yaml:4:6: sim: bad value: could not determine a constructor for the tag '!custom'",
        "y1.yaml:7:33: states.S.description: bad value: binary data (!!binary); write text",
        "y1.yaml:8:1: (file): a second YAML document starts here: a file holds one document",
    ]


def test_an_empty_trailing_document_is_no_document(corpus):
    write_all(corpus, BEHAVIORS)
    assert failing("validate", "multidoc.yaml") == [
        "multidoc.yaml:5:20: states.S.drve: unknown key 'drve' (did you mean 'drive'?)"
    ]
    (corpus / "ok.yaml").write_text(FSM + "---\n# the end\n\n---\n")
    result = CliRunner().invoke(main, ["validate", "ok.yaml"])
    assert result.exit_code == 0, result.output


def test_the_documented_expression_limits_are_the_enforced_ones(write):
    """docs/format.md's size limits name the expression limits (trial 73 #15), and they are
    the limits: a sum of 125 names fits in 500 parts, one of 126 does not."""
    from roombactl.engine import expressions
    from roombactl.engine.validate import validate_file

    root = Path(__file__).resolve().parent.parent
    text = " ".join((root / "docs" / "format.md").read_text(encoding="utf-8").split())
    length, parts = expressions.MAX_LENGTH, expressions.MAX_NODES
    assert f"An expression is at most {length:,} characters and {parts} parts" in text
    assert f"`expression is longer than {length} characters`" in text
    assert f"`expression has more than {parts} parts`" in text
    assert (length, parts) == (2000, 500)

    def angular(expression: str) -> str:
        return write(
            "kind: fsm\nname: x\ninitial: S\nstates:\n"
            f'  S: {{final: true, drive: {{linear: 0.1, angular: "{expression}"}}}}\n'
        )

    validate_file(angular(" + ".join(["t"] * 125)))
    for too_big, message in (
        (" + ".join(["t"] * 126), f"expression has more than {parts} parts"),
        ("1" + " " * length, f"expression is longer than {length} characters"),
    ):
        result = CliRunner().invoke(main, ["validate", angular(too_big)])
        assert result.exit_code == 1
        assert result.stderr.rstrip().endswith(f"states.S.drive.angular: {message}")


def test_a_malformed_unknown_name_is_one_mistake_reported_once(write):
    """`to: "[/]"` was both "not a valid name" and "unknown state" at the same place
    (trial 73 #10): the unknown reference is kept, with its did-you-mean."""
    path = write(
        """\
        kind: fsm
        name: x
        initial: "[/]"
        states:
          GoBack:
            drive: {linear: 0.1, angular: 0}
            transitions:
              - {when: "t > 1", to: "Go Back"}
              - {when: "t > 2", to: "[/]"}
        """
    )
    tree = write(
        """\
        kind: bt
        name: x
        subtrees:
          S: {type: action, name: S, drive: {linear: 0.1}}
        tree: {type: sequence, name: q, children: [{subtree: "[S]"}, {subtree: S}]}
        """
    )
    assert failing("validate", path) == [
        f"{path}:3:10: initial: unknown state '[/]'; states: GoBack",
        f"{path}:8:29: states.GoBack.transitions[0].to: unknown state 'Go Back' "
        "(did you mean 'GoBack'?)",
        f"{path}:9:29: states.GoBack.transitions[1].to: unknown state '[/]'; states: GoBack",
    ]
    assert failing("validate", tree) == [
        f"{tree}:5:54: tree.children[0].subtree: unknown subtree '[S]'"
    ]
