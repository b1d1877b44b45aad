"""The world file format: pydantic models (pure data), checked like behavior files.

A world is a room (a rectangle from the origin, or a simple polygon of walls), a list of
obstacles (circles, rectangles at any angle, polygons) and named start poses. Every
number may be an expression over `pi` (e.g. ``angle: pi / 6``); lengths are metres,
angles radians, counter-clockwise from +x.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Discriminator, Field, Tag
from roombactl.engine.model.common import Expression, Name, ShownName, Spec

XY = tuple[Expression, Expression]


class RectangleRoom(Spec):
    """A width x height room with its corner at the origin (the lab's room)."""

    width: Expression = Field(description="Extent along x, metres.")
    height: Expression = Field(description="Extent along y, metres.")


class PolygonRoom(Spec):
    """A simple polygon of walls, vertices in order (either direction)."""

    points: list[XY] = Field(description="Vertices [x, y] of the walls, in order.")


def _room_tag(value: Any) -> str:
    if isinstance(value, dict):
        return "polygon" if "points" in value else "rectangle"
    return "polygon" if isinstance(value, PolygonRoom) else "rectangle"


Room = Annotated[
    Annotated[RectangleRoom, Tag("rectangle")] | Annotated[PolygonRoom, Tag("polygon")],
    Discriminator(_room_tag),
]


class CircleObstacle(Spec):
    """A chair or table leg, a bin, a plant pot."""

    type: Literal["circle"]
    name: str = ""
    center: XY
    radius: Expression


class RectangleObstacle(Spec):
    """A sofa, a bed, a cabinet: width x height centred on `center`, rotated by `angle`."""

    type: Literal["rectangle"]
    name: str = ""
    center: XY
    size: XY = Field(description="[width, height] in metres, before rotation.")
    angle: Expression = Field(0.0, description="Rotation in radians, counter-clockwise.")


class PolygonObstacle(Spec):
    type: Literal["polygon"]
    name: str = ""
    points: list[XY]


OBSTACLE_TYPES = ("circle", "rectangle", "polygon")


def _obstacle_tag(value: Any) -> str | None:
    # None (no type, an unknown one, not a mapping) is the "obstacle_type" error, which
    # engine.validate words like a tree node's unknown type; a tag chosen by a function
    # also lets validation salvage a known obstacle that has other mistakes.
    kind = value.get("type") if isinstance(value, dict) else getattr(value, "type", None)
    return kind if isinstance(kind, str) and kind in OBSTACLE_TYPES else None


Obstacle = Annotated[
    Annotated[CircleObstacle, Tag("circle")]
    | Annotated[RectangleObstacle, Tag("rectangle")]
    | Annotated[PolygonObstacle, Tag("polygon")],
    Discriminator(
        _obstacle_tag,
        custom_error_type="obstacle_type",
        custom_error_message="an obstacle is a mapping whose type is one of: "
        + ", ".join(OBSTACLE_TYPES),
        custom_error_context={"what": "obstacle", "types": OBSTACLE_TYPES},
    ),
]


class StartPoseSpec(Spec):
    x: Expression
    y: Expression
    theta: Expression = 0.0


class LabelSpec(Spec):
    """Text drawn on the floor plan in pictures (e.g. "table" in the middle of its legs)."""

    text: str = Field(max_length=40)
    at: XY = Field(description="[x, y] in metres: the middle of the text.")


class WorldSpec(Spec):
    """A world file. `kind: world` lets `roombactl validate` tell it from a behavior."""

    kind: Literal["world"] = "world"
    name: ShownName
    description: str = ""
    room: Room
    obstacles: list[Obstacle] = Field(default_factory=list)
    labels: list[LabelSpec] = Field(
        default_factory=list, description="Optional text drawn on the room in pictures."
    )
    starts: dict[Name, StartPoseSpec] = Field(
        default_factory=dict,
        description="Named start poses (robot.start: NAME); 'default' is used when a "
        "behavior gives no start.",
    )
