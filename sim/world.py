"""Worlds: the room the robot drives in. The lab's world is an empty 6.4 m x 4.8 m box."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class World:
    """An axis-aligned rectangular room (the lab's). Richer worlds subclass this."""

    name: str = "lab"
    width: float = 6.4
    height: float = 4.8
    start_poses: dict[str, tuple[float, float, float]] = field(default_factory=dict)

    @property
    def is_box(self) -> bool:
        """True when the lab's wall rule is all the collision there is."""
        return True

    def contact_code(
        self, radius: float, on_hit: list[str], on_free: list[str], sensors: frozenset[str]
    ) -> list[str]:
        """Source lines run after each move: push the robot out of walls, then run
        ``on_hit`` (the bumper is pressed) or ``on_free``. The lab's rule: each wall the
        bounding circle touches or crosses clamps the position onto it."""
        r, w, h = repr(radius), repr(self.width), repr(self.height)
        right, top = repr(self.width - radius), repr(self.height - radius)
        lines = [
            f"if x - {r} <= 0.0 or x + {r} >= {w} or y - {r} <= 0.0 or y + {r} >= {h}:",
            f"    if x - {r} <= 0.0:",
            f"        x = {r}",
            f"    elif x + {r} >= {w}:",
            f"        x = {right}",
            f"    if y - {r} <= 0.0:",
            f"        y = {r}",
            f"    elif y + {r} >= {h}:",
            f"        y = {top}",
        ]
        lines += ["    " + line for line in on_hit]
        lines.append("else:")
        lines += ["    " + line for line in on_free] or ["    pass"]
        return lines

    def sensor_code(self, radius: float, sensors: frozenset[str]) -> list[str]:
        """Source lines that update range sensors after contact (none needed yet)."""
        return []

    def bindings(self, radius: float) -> dict[str, object]:
        """Globals the contact code needs (none for the box)."""
        return {}


LAB = World()


def load_world(ref, base_dir: str | None = None) -> World:
    """Resolve a world reference: None or a shipped name, a file path, or an inline mapping."""
    if ref is None or ref == "lab":
        return LAB
    if isinstance(ref, dict):
        return World(
            name=str(ref.get("name", "inline")),
            width=float(ref["width"]),
            height=float(ref["height"]),
        )
    raise ValueError(f"unknown world {ref!r}")
