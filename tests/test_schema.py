"""The JSON Schema for editors: generated from the models, committed in docs/schema/,
described on every field, accepting every shipped behavior and rejecting broken ones."""

from __future__ import annotations

import glob
import json
import re
from pathlib import Path

import jsonschema
import pytest
import yaml
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.engine.errors import BehaviorFileError
from roombactl.engine.schema import schema, schema_text
from roombactl.engine.validate import validate_text

ROOT = Path(__file__).resolve().parent.parent
SCHEMAS = ROOT / "docs" / "schema"
BEHAVIORS = [
    *sorted(glob.glob(str(ROOT / "behaviors" / "*.yaml"))),
    str(ROOT / "tests" / "fixtures" / "bt_all_sequences.yaml"),
]


def validator(kind: str) -> jsonschema.protocols.Validator:
    document = json.loads((SCHEMAS / f"{kind}.schema.json").read_text(encoding="utf-8"))
    cls = jsonschema.validators.validator_for(document)
    cls.check_schema(document)
    return cls(document)


def errors(kind: str, data) -> list[str]:
    return [e.message for e in validator(kind).iter_errors(data)]


@pytest.mark.parametrize("kind", ["fsm", "bt"])
def test_committed_schema_is_the_generated_one(kind):
    committed = (SCHEMAS / f"{kind}.schema.json").read_text(encoding="utf-8")
    assert committed == schema_text(kind), "regenerate: roombactl schema --kind " + kind


@pytest.mark.parametrize("kind", ["fsm", "bt"])
def test_every_field_has_a_description(kind):
    missing = []

    def walk(node, where):
        if isinstance(node, dict):
            for name, prop in node.get("properties", {}).items():
                if "description" not in prop:
                    missing.append(f"{where}.{name}")
            for key, value in node.items():
                walk(value, f"{where}/{key}")
        elif isinstance(node, list):
            for i, value in enumerate(node):
                walk(value, f"{where}[{i}]")

    walk(schema(kind), kind)
    assert missing == []


@pytest.mark.parametrize("path", BEHAVIORS, ids=[Path(p).name for p in BEHAVIORS])
def test_shipped_behaviors_match_their_schema(path):
    data = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    if not isinstance(data, dict) or data.get("kind") not in ("fsm", "bt"):
        pytest.skip("not a behavior file")
    assert errors(data["kind"], data) == []


SHIPPED = BEHAVIORS[:-1]


@pytest.mark.parametrize("path", SHIPPED, ids=[Path(p).name for p in SHIPPED])
def test_modelines_point_at_the_schema_of_their_kind(path):
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    kind = yaml.safe_load(text).get("kind")
    found = re.findall(r"^# yaml-language-server: \$schema=(\S+)$", text, flags=re.M)
    assert text.splitlines()[0].startswith("# yaml-language-server: $schema=")
    assert len(found) == 1
    for target in found:
        assert (path.parent / target).resolve() == (SCHEMAS / f"{kind}.schema.json").resolve()


FSM = """\
kind: fsm
name: ok
initial: A
states:
  A:
    drive: {linear: 0.5}
    transitions:
      - {when: bumper, to: A}
"""

BT = """\
kind: bt
name: ok
leaves:
  Go: {drive: {linear: 0.5}, failure: bumper, success: t > 3}
tree: {type: selector, name: root, children: [Go]}
"""

BROKEN = [
    ("fsm", FSM + "colour: red\n", "unknown top-level key"),
    ("fsm", FSM.replace("initial: A\n", ""), "missing initial"),
    ("fsm", FSM.replace(", to: A}", "}"), "transition without a target"),
    ("fsm", FSM.replace("drive: {linear: 0.5}", "drive: [0.5, 0]"), "drive as a list"),
    ("fsm", FSM.replace("  A:\n", "  1bad:\n").replace("initial: A", "initial: 1bad"), "bad name"),
    ("fsm", FSM.replace("drive: {linear: 0.5}", "drive: {linear: 0.5, speed: 1}"), "drive key"),
    ("fsm", FSM + "ignore: {trap-sate: typo}\n", "unknown check in ignore"),
    ("fsm", FSM.replace("kind: fsm", "kind: bt"), "wrong kind"),
    ("bt", BT.replace("type: selector", "type: whileloop"), "unknown node type"),
    ("bt", BT.replace("children: [Go]", "children: []"), "no children"),
    (
        "bt",
        BT.replace(
            "tree: {type: selector, name: root, children: [Go]}",
            "tree: {type: repeat, n: {three: 3}, child: Go}",
        ),
        "n not a number",
    ),
    (
        "bt",
        BT.replace(
            "tree: {type: selector, name: root, children: [Go]}",
            "tree: {type: repeat, n: -2, child: Go}",
        ),
        "n below -1",
    ),
    ("bt", BT.replace("success: t > 3}", "success: t > 3, colour: red}"), "leaf key"),
    ("bt", BT.replace("{drive:", "{on_enter: {drive: 3}, drive:"), "on_enter drive a number"),
    ("bt", BT.replace("{drive:", "{on_enter: {drive: {lin: 1}}, drive:"), "on_enter drive key"),
    ("bt", BT.replace("{drive:", "{on_enter: {k: [1]}, drive:"), "on_enter value a list"),
    ("bt", BT.replace("tree: {type: selector, name: root, children: [Go]}", ""), "no tree"),
    (
        "bt",
        BT.replace("children: [Go]", "children: [{type: action, drive: {linear: 1}}]"),
        "inline leaf without a name",
    ),
]


def test_the_good_examples_pass():
    assert errors("fsm", yaml.safe_load(FSM)) == []
    assert errors("bt", yaml.safe_load(BT)) == []
    # A hook is one mapping: variables, and `drive` as the command.
    hooked = BT.replace("{drive:", "{on_enter: {k: 1, drive: {linear: k}}, drive:")
    assert errors("bt", yaml.safe_load(hooked)) == []


@pytest.mark.parametrize("kind, text, why", BROKEN, ids=[why for _, _, why in BROKEN])
def test_broken_files_are_rejected(kind, text, why):
    assert errors(kind, yaml.safe_load(text)), why
    with pytest.raises(BehaviorFileError):  # and validation agrees
        behavior = validate_text(text)
        from roombactl.engine.analysis import analyze

        problems = [d for d in analyze(behavior) if d.severity == "error"]
        if problems:
            raise BehaviorFileError(problems)


def test_cli_schema():
    runner = CliRunner()
    fsm = runner.invoke(main, ["schema"])
    assert fsm.exit_code == 0 and json.loads(fsm.output)["properties"]["kind"]["const"] == "fsm"
    bt = runner.invoke(main, ["schema", "--kind", "bt"])
    assert json.loads(bt.output)["title"] == "roombactl bt behavior"
    assert runner.invoke(main, ["schema", "--kind", "xml"]).exit_code == 2
    helped = runner.invoke(main, ["schema", "--help"])
    assert "Example:" in helped.output and "roombactl schema" in helped.output
