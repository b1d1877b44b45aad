"""Unused subtrees: a subtree declared under `subtrees:` that the tree never uses.

Validation still checks such a subtree for its errors, but builds no instance of it, so
it is in no node's path: a use sits at ``("subtrees", NAME, ...)`` in this file. (An
included file's nodes sit under its own mark, so its subtrees of the same name do not
count.)
"""

from __future__ import annotations

from .. import ir
from .base import Findings


def check_subtrees(behavior: ir.Behavior, out: Findings) -> None:
    if not behavior.subtree_definitions:
        return
    tree = behavior.tree
    used = {
        node.yaml_path[1]
        for node in (tree.walk() if tree is not None else ())
        if node.yaml_path[:1] == ("subtrees",) and len(node.yaml_path) > 1
    }
    for name, path in behavior.subtree_definitions.items():
        if name not in used:
            out.warn(
                "unused-subtree",
                path,
                f"subtree {name} is declared but the tree never uses it",
                key=True,
            )
