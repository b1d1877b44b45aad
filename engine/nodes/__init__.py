"""The node catalogue: every behavior-tree node kind, one unit each, registered once.

Each module of this package holds one kind or a small family of them (``KINDS`` lists
its instances; see ``base.NodeKind`` for what a kind owns). The modules are found by
walking the package, so adding a kind is adding a module: validation, code generation,
the static analysis, ``graph``, the JSON Schema and docs/nodes.md all read this
catalogue. ``tests/test_nodes_catalogue.py`` fails for a kind that lacks a piece.

The models of the tree's nodes refer to one another through ``Node`` (a child is any
node); that union is assembled here from the kinds' models and handed back to them.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys
from typing import Annotated, Any, Union

from pydantic import Discriminator, Tag

from ..model.compose import IncludeRef, SubtreeRef
from .base import CATEGORIES, NodeKind

__all__ = [
    "CATALOGUE",
    "NODE_TYPES",
    "NodeKind",
    "catalogue_table",
    "complete",
    "kind_of",
    "tagged_model",
]


def _discover() -> list[NodeKind]:
    found: list[NodeKind] = []
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        if info.name == "base":
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        found.extend(getattr(module, "KINDS", ()))
    return sorted(found, key=lambda k: k.order)


CATALOGUE: list[NodeKind] = _discover()
_BY_TYPE: dict[str, NodeKind] = {t: kind for kind in CATALOGUE for t in kind.types}
NODE_TYPES: tuple[str, ...] = tuple(_BY_TYPE)  # every type a file may write, aliases too
LEAF_TYPES: tuple[str, ...] = tuple(k.type for k in CATALOGUE if k.category == "leaf")


def kind_of(node_type: str) -> NodeKind:
    return _BY_TYPE[node_type]


# Nodes written by a key instead of a type: `{subtree: Escape}`, `{include: escape.yaml}`
# (replaced at validation by an instance of that tree), `{fsm: lab.yaml}` (a kind).
_KEYED = {"subtree": SubtreeRef, "include": IncludeRef, "fsm": None}


def _tag(name: str) -> str:
    """The union tag of a node written ``name`` (its type, or the key of `{subtree: S}`).
    Pydantic puts the tag in an error's location, between the node's path and the bad
    key: bracketed, it is never a key of the node. (A bare `include` was taken for the
    node's key `include`, and `name:`'s error blamed the file name.)"""
    return f"<{name}>"


def _node_tag(value: Any) -> str | None:
    if isinstance(value, str):
        return _tag("ref")
    if isinstance(value, dict) and "type" not in value:
        for key in _KEYED:
            if key in value:
                return _tag(key)
    for key, model in _KEYED.items():
        if model is not None and isinstance(value, model):
            return _tag(key)
    kind = value.get("type") if isinstance(value, dict) else getattr(value, "type", None)
    return _tag(kind) if isinstance(kind, str) and kind in _BY_TYPE else None


def _leaf_tag(value: Any) -> str | None:
    kind = value.get("type", "action") if isinstance(value, dict) else getattr(value, "type", None)
    return _tag(kind) if isinstance(kind, str) else None


# Each tag's model: the one an error's location names by the tag (see validate).
_TAGGED: dict[str, Any] = {
    _tag("ref"): str,
    _tag("subtree"): SubtreeRef,
    _tag("include"): IncludeRef,
    **{_tag(t): kind.model for kind in CATALOGUE for t in kind.types},
}
_LEAF_TAGGED = {_tag(k.type): k.definition for k in CATALOGUE if k.category == "leaf"}


def tagged_model(tag: Any) -> type | None:
    """The model of the tree nodes whose union tag is ``tag``; None if it is no node's."""
    found = _TAGGED.get(tag) if isinstance(tag, str) else None
    return found if found is not str else None


Node = Annotated[
    Union[  # noqa: UP007 - built from a tuple
        tuple(Annotated[model, Tag(tag)] for tag, model in _TAGGED.items())
    ],
    Discriminator(
        _node_tag,
        custom_error_type="node_type",
        custom_error_message="a tree node is a leaf name, {subtree: NAME}, {include: FILE}, "
        "{fsm: FILE}, or a mapping whose type is one of: " + ", ".join(NODE_TYPES),
    ),
]

LeafDef = Annotated[
    Union[  # noqa: UP007
        tuple(Annotated[model, Tag(tag)] for tag, model in _LEAF_TAGGED.items())
    ],
    Discriminator(
        _leaf_tag,
        custom_error_type="leaf_type",
        custom_error_message="a leaf is a mapping with type "
        + " or ".join(f"'{t}'" + (" (default)" if t == "action" else "") for t in LEAF_TYPES),
    ),
]


def models() -> list[type]:
    """Every pydantic model the catalogue defines (for key suggestions)."""
    out: list[type] = []
    for kind in CATALOGUE:
        for model in (kind.model, getattr(kind, "definition", None)):
            if model is not None and model not in out:
                out.append(model)
    return out


# The tree models refer to ``Node`` and ``LeafDef`` before they exist. Building their
# validators takes a tenth of a second at start-up, which a state machine never needs:
# the names are put where the models are defined, so pydantic completes a model on its
# first use (validation, JSON Schema), and ``complete()`` builds them all at once for
# the code that reads their fields' types (validate's salvage of a broken tree).
_complete = False


def _provide_names() -> None:
    from ..model import bt

    modules = {sys.modules[m.__module__] for m in [*models(), SubtreeRef, IncludeRef, bt.BtSpec]}
    for module in modules | {sys.modules[f"{__name__}.base"]}:
        module.Node = Node  # type: ignore[attr-defined]
        module.LeafDef = LeafDef  # type: ignore[attr-defined]


def complete() -> None:
    """Build every tree model now (once): before validating a tree."""
    global _complete
    if _complete:
        return
    from ..model import bt

    namespace = {"Node": Node, "LeafDef": LeafDef}
    for model in [*models(), SubtreeRef, IncludeRef]:
        model.model_rebuild(force=True, _types_namespace=namespace)
    bt.BtSpec.model_rebuild(force=True, _types_namespace=namespace)
    _complete = True


_provide_names()


# -- docs -------------------------------------------------------------------------------------

TABLE_START = "<!-- catalogue: generated from engine/nodes; test_nodes_catalogue checks it -->"
TABLE_END = "<!-- end of catalogue -->"


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def catalogue_table() -> str:
    """docs/nodes.md's table, from the kinds' docstrings and equivalents."""
    lines = [
        "| node | category | semantics | py_trees | BehaviorTree.CPP |",
        "|---|---|---|---|---|",
    ]
    for kind in CATALOGUE:
        names = f"`{kind.type}`"
        if kind.aliases:
            names += " (alias " + ", ".join(f"`{a}`" for a in kind.aliases) + ")"
        if kind.params:
            names += f" ({kind.params})"
        lines.append(
            f"| {names} | {kind.category} | {_cell(kind.semantics())} | "
            f"{_cell(kind.py_trees)} | {_cell(kind.btcpp)} |"
        )
    return "\n".join([TABLE_START, *lines, TABLE_END]) + "\n"


assert all(k.category in CATEGORIES for k in CATALOGUE)
