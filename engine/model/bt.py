"""The behavior-tree file format: named leaf definitions plus a tree of nodes.

The nodes themselves are the catalogue's (``engine.nodes``): each kind's model lives in
its unit, and the catalogue assembles ``Node`` and ``LeafDef`` and rebuilds this model
with them. Importing ``engine.model`` imports the catalogue, so BtSpec is always whole.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from .common import BehaviorBase, Name


class BtSpec(BehaviorBase):
    """kind: bt. The root is ticked once per simulation step."""

    kind: Literal["bt"] = Field(description="bt: a behavior tree.")
    leaves: dict[Name, LeafDef] = Field(  # noqa: F821 - supplied by engine.nodes
        default_factory=dict, description="Leaves defined once by name, referenced from the tree."
    )
    tree: Node = Field(description="The root node.")  # noqa: F821
