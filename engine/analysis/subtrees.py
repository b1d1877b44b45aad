"""Unused subtrees: a subtree declared under `subtrees:` that the tree never uses.

Validation still checks such a subtree for its errors, but builds no instance of it: the
tree's instances are ``Behavior.subtrees_used``, as the validator built them (a subtree
whose body is an include or another subtree has no node of its own to find it by). One
used only by another unused subtree is unused too. An included file's subtrees are its
own: one of the same name here is not used by it.
"""

from __future__ import annotations

from .. import ir
from .base import Findings


def check_subtrees(behavior: ir.Behavior, out: Findings) -> None:
    if not behavior.subtree_definitions:
        return
    for name, path in behavior.subtree_definitions.items():
        if name not in behavior.subtrees_used:
            out.warn(
                "unused-subtree",
                path,
                f"subtree {name} is declared but the tree never uses it",
                key=True,
            )
