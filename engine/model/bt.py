"""The behavior-tree file format: named leaf definitions plus a tree of nodes."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Discriminator, Field, StrictInt, Tag

from .common import BehaviorBase, Drive, Expression, Hook, Name, Spec

COMPOSITES = (
    "sequence",
    "selector",
    "fallback",
    "reactive_sequence",
    "reactive_selector",
    "reactive_fallback",
)
DECORATORS = ("inverter", "force_success", "force_failure", "repeat", "retry", "timeout")


class ActionLeaf(Spec):
    """Each tick: failure holds -> FAILURE; else success holds -> SUCCESS; else drive,
    t += dt, RUNNING. on_enter runs when the leaf is entered (t = 0), before the checks,
    so its drive commands the robot even if the leaf finishes on that tick."""

    type: Literal["action"] = Field(
        "action", description="action (the default): a leaf that drives."
    )
    name: Name | None = Field(None, description="The leaf's name (inline leaves need one).")
    description: str = Field("", description="Free text about the leaf.")
    on_enter: Hook = Field(
        default_factory=Hook,
        description="Runs when the leaf is entered (t = 0), before its checks: "
        "assignments, then an optional drive.",
    )
    drive: Drive | None = Field(
        None,
        description="Command applied on every tick the leaf returns RUNNING; omitted: kept as is.",
    )
    failure: Expression | None = Field(None, description="Checked first; FAILURE when true.")
    success: Expression | None = Field(None, description="Checked second; SUCCESS when true.")


class ConditionLeaf(Spec):
    """SUCCESS when the condition holds, FAILURE otherwise; never RUNNING, no action."""

    type: Literal["condition"] = Field(description="condition: SUCCESS when `when` holds.")
    name: Name | None = Field(None, description="The leaf's name (inline leaves need one).")
    description: str = Field("", description="Free text about the leaf.")
    when: Expression


def _leaf_tag(value: Any) -> str | None:
    if isinstance(value, dict):
        return value.get("type", "action")
    return getattr(value, "type", None)


LeafDef = Annotated[
    Annotated[ActionLeaf, Tag("action")] | Annotated[ConditionLeaf, Tag("condition")],
    Discriminator(
        _leaf_tag,
        custom_error_type="leaf_type",
        custom_error_message="a leaf is a mapping with type 'action' (default) or 'condition'",
    ),
]


class Composite(Spec):
    """sequence / selector (alias fallback) resume their running child; reactive_* restart
    from the first child every tick and halt a running child they switch away from."""

    type: Literal[COMPOSITES] = Field(  # type: ignore[valid-type]
        description="sequence, selector (fallback), or their reactive_ variants."
    )
    name: Name | None = Field(None, description="Optional name, shown in tree paths.")
    children: list[Node] = Field(
        min_length=1, description="Ticked in order: leaf names or inline nodes."
    )


class Decorator(Spec):
    """inverter, force_success, force_failure: transform the child's result."""

    type: Literal["inverter", "force_success", "force_failure"] = Field(
        description="inverter swaps SUCCESS and FAILURE; force_* turn both into one."
    )
    name: Name | None = Field(None, description="Optional name, shown in tree paths.")
    child: Node = Field(description="The decorated node.")


class Repeat(Spec):
    """Tick the child until it has succeeded n times (RUNNING between runs); FAILURE stops."""

    type: Literal["repeat", "retry"] = Field(
        description="repeat counts the child's successes, retry its failures."
    )
    name: Name | None = Field(None, description="Optional name, shown in tree paths.")
    n: StrictInt = Field(ge=-1, description="How many times; -1 means forever.")
    child: Node = Field(description="The repeated node.")


class Timeout(Spec):
    """FAILURE (and halt the child) once the child has run for `seconds`."""

    type: Literal["timeout"] = Field(description="timeout: FAILURE after `seconds` running.")
    name: Name | None = Field(None, description="Optional name, shown in tree paths.")
    seconds: Expression
    child: Node = Field(description="The node under the time limit.")


class InlineAction(ActionLeaf):
    """An action leaf written inside the tree: type and name are required."""

    type: Literal["action"] = Field(description="action: a leaf that drives.")  # type: ignore[assignment]
    name: Name = Field(description="The leaf's name.")


class InlineCondition(ConditionLeaf):
    """A condition leaf written inside the tree: the name is required."""

    name: Name = Field(description="The leaf's name.")


def _node_tag(value: Any) -> str | None:
    if isinstance(value, str):
        return "ref"
    kind = value.get("type") if isinstance(value, dict) else getattr(value, "type", None)
    if kind in COMPOSITES:
        return "composite"
    if kind in ("repeat", "retry"):
        return "repeat"
    return kind if isinstance(kind, str) else None


Node = Annotated[
    Annotated[str, Tag("ref")]
    | Annotated[Composite, Tag("composite")]
    | Annotated[Decorator, Tag("inverter")]
    | Annotated[Decorator, Tag("force_success")]
    | Annotated[Decorator, Tag("force_failure")]
    | Annotated[Repeat, Tag("repeat")]
    | Annotated[Timeout, Tag("timeout")]
    | Annotated[InlineAction, Tag("action")]
    | Annotated[InlineCondition, Tag("condition")],
    Discriminator(
        _node_tag,
        custom_error_type="node_type",
        custom_error_message="a tree node is a leaf name or a mapping whose type is one of: "
        + ", ".join((*COMPOSITES, *DECORATORS, "action", "condition")),
    ),
]


class BtSpec(BehaviorBase):
    """kind: bt. The root is ticked once per simulation step."""

    kind: Literal["bt"] = Field(description="bt: a behavior tree.")
    leaves: dict[Name, LeafDef] = Field(
        default_factory=dict, description="Leaves defined once by name, referenced from the tree."
    )
    tree: Node = Field(description="The root node.")


Composite.model_rebuild()
Decorator.model_rebuild()
Repeat.model_rebuild()
Timeout.model_rebuild()
BtSpec.model_rebuild()
