"""Pure data: the tree nodes that compose behaviors (see engine/compose.py).

``{subtree: Escape}`` uses a subtree the file declares under ``subtrees:``;
``{include: escape.yaml}`` a tree from another file. Both are replaced at validation by
an instance of that tree, so neither is a node kind of its own in the catalogue.
"""

from __future__ import annotations

from typing import Any, ClassVar

from pydantic import Field

from .common import Expression, Name, Spec


class SubtreeRef(Spec):
    """A use of a subtree declared under `subtrees:`: a separate instance of it."""

    # Keys of an include that a subtree's use has not, each with why (the validator
    # says so instead of "does not belong here").
    MISPLACED_KEYS: ClassVar[dict[str, str]] = {
        "with": "a subtree takes no with: it is a part of this file and reads this "
        "file's constants (a tree from another file, {include: FILE}, takes with:)",
        "remap": "a subtree takes no remap: it is a part of this file and shares this "
        "file's variables (a tree from another file, {include: FILE}, takes remap:)",
    }

    subtree: Name = Field(description="The subtree's name under `subtrees:`.")
    name: Name | None = Field(
        None, description="The instance's name in tree paths (default: the subtree's)."
    )


class Included(Spec):
    """What every use of another file says: the file, its constants, its variables."""

    with_: dict[Name, Expression] = Field(
        default_factory=dict,
        alias="with",
        description="Overrides of the included file's constants (like --set), each a number "
        "or an expression over this file's constants.",
    )
    remap: dict[Name, Name] = Field(
        default_factory=dict,
        description="Binds the included file's variables to this file's: "
        "{their_variable: my_variable}. Unmapped variables are the instance's own.",
    )
    name: Name | None = Field(
        None, description="The instance's name in tree paths (default: from the file name)."
    )


class IncludeRef(Included):
    """A tree read from another behavior file (kind: bt), as a separate instance."""

    include: str = Field(description="The file, relative to this one (.yaml or .yml).")


class StateTree(Included):
    """The tree an FSM state runs (its `tree:`), checked as a part of the machine."""

    tree: dict[str, Any]
