"""Every node kind in the catalogue has every piece: model, semantics, equivalents, code,
outcome rule, failure rule, graph title, schema entry and docs row. A kind added without
one of them fails here, by name."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from roombactl.engine import graph, nodes
from roombactl.engine.analysis import analyze
from roombactl.engine.nodes.base import ORDER, NodeKind
from roombactl.engine.runtime import Controller
from roombactl.engine.schema import schema
from roombactl.engine.validate import validate_text

DOCS = Path(__file__).resolve().parent.parent / "docs"
KINDS = nodes.CATALOGUE
ids = [k.type for k in KINDS]


def _sample_value(info) -> object:
    """A valid value for a required parameter, from its annotation."""
    text = str(info.annotation)
    return 1 if "int" in text.lower() else 0.2


def sample(kind: NodeKind) -> dict:
    """The smallest tree whose root is this kind."""
    spec: dict = {"type": kind.type, "name": "Root"}
    for field, info in kind.model.model_fields.items():
        if field in ("type", "name") or not info.is_required():
            continue
        if field == "children":
            spec[field] = ["Go", "Check"]
        elif field == "child":
            spec[field] = "Go"
        elif field == "when":
            spec[field] = "bumper"
        else:
            spec[field] = _sample_value(info)
    return {
        "kind": "bt",
        "name": "sample",
        "leaves": {
            "Go": {"drive": {"linear": 0.2}, "success": "t > 0.05"},
            "Check": {"type": "condition", "when": "not bumper"},
        },
        "tree": spec,
    }


def own(kind: NodeKind, method: str) -> bool:
    return getattr(type(kind), method) is not getattr(NodeKind, method)


@pytest.mark.parametrize("kind", KINDS, ids=ids)
def test_kind_has_its_declarations(kind):
    assert kind.category in ("leaf", "composite", "decorator")
    assert kind.semantics(), "the class docstring's first paragraph is the docs row"
    assert kind.py_trees and kind.btcpp, "py_trees and BehaviorTree.CPP equivalents"
    assert kind.btcpp_element, "graph --format btcpp's element"
    literal = kind.model.model_fields["type"].annotation
    assert set(kind.types) <= set(getattr(literal, "__args__", ())), "model's type literal"
    for method in ("emit", "outcomes", "passes_failure"):
        assert own(kind, method), f"{kind.type} lacks {method}"
    if kind.category == "leaf":
        assert getattr(kind, "definition", None) is not None, "a leaves: definition model"


@pytest.mark.parametrize("kind", KINDS, ids=ids)
def test_kind_validates_compiles_runs_analyses_and_renders(kind):
    doc = sample(kind)
    text = yaml.safe_dump(doc, sort_keys=False)
    behavior = validate_text(text)
    assert behavior.tree.kind is kind
    controller, robot = Controller(behavior), _Robot()
    for k in range(5):
        controller.tick(robot, k / 60)
        assert controller.status in ORDER
    analyze(behavior)  # runs the kind's outcome rule and explanations
    title = graph.node_title(behavior.tree)
    assert kind.type in title or (kind.symbol and kind.symbol in title) or "Root" in title
    for fmt in graph.FORMATS:
        text = graph.render(behavior, fmt)
        if fmt not in graph.TREE_ONLY_FORMATS:  # btcpp: BehaviorTree.CPP's XML
            assert title.split()[0] in text


@pytest.mark.parametrize("kind", KINDS, ids=ids)
def test_kind_is_in_the_json_schema(kind):
    text = json.dumps(schema("bt"))
    for name in kind.types:
        assert json.dumps(name) in text, f"{name} missing from the schema"


def test_docs_table_is_the_catalogues():
    doc = (DOCS / "nodes.md").read_text(encoding="utf-8")
    start, end = doc.index(nodes.TABLE_START), doc.index(nodes.TABLE_END)
    committed = doc[start : end + len(nodes.TABLE_END)] + "\n"
    assert committed == nodes.catalogue_table(), (
        "regenerate the table: python -c 'from roombactl.engine.nodes import "
        "catalogue_table; print(catalogue_table())'"
    )


def test_node_types_in_the_error_are_the_catalogues():
    doc = sample(KINDS[0])
    doc["tree"]["type"] = "paralel"
    from roombactl.engine.errors import BehaviorFileError

    with pytest.raises(BehaviorFileError) as exc:
        validate_text(yaml.safe_dump(doc))
    message = str(exc.value)
    assert "did you mean 'parallel'?" in message
    assert all(t in message for t in nodes.NODE_TYPES)


class _Robot:
    bumper, x, y, theta = False, 0.0, 0.0, 0.0

    def set_velocity(self, linear, angular):
        pass
