"""Colours: one colourblind-safe palette (Okabe & Ito) shared by every picture and the live
view, so that a state or leaf has the same colour everywhere."""

from __future__ import annotations

# Okabe-Ito, reordered so that the first four (the lab's four states) contrast best on
# white and on a dark terminal. Its yellow is left out: on the light grey floor it can
# hardly be seen (contrast 1.2:1; tests/test_plot.py asks every colour for 2:1). Black is
# left out too: the pictures use it for the robot and the bumps. Behaviors with more than
# six states or leaves go on with Paul Tol's "muted" scheme, also colourblind-safe, less
# its faint sand and pale cyan.
OKABE_ITO = (
    "#0072B2",  # blue
    "#E69F00",  # orange
    "#D55E00",  # vermillion
    "#009E73",  # bluish green
    "#CC79A7",  # reddish purple
    "#56B4E9",  # sky blue
)
TOL_MUTED = ("#332288", "#882255", "#999933", "#44AA99", "#CC6677", "#117733", "#AA4499")
# ... and, fourteenth, the dark yellow of Tol's medium-contrast scheme.
TOL_EXTRA = ("#997700",)
PALETTE = OKABE_ITO + TOL_MUTED + TOL_EXTRA
BUMP_COLOR = "#D55E00"
NEUTRAL = "#999999"
FLOOR = "#f7f7f7"  # the room's floor in pictures
UNSWEPT = "#e4e4e4"  # coverage: floor never swept


def short_name(name: str) -> str:
    """A leaf's own name without its tree path: ``root/node1/MoveForward`` -> ``MoveForward``.
    Colours are keyed by it, so an FSM state and the BT leaf of the same name match."""
    return name.rsplit("/", 1)[-1]


def leaves(names) -> list[bool]:
    """Which names can be active: for a BT, the tree paths that no other path extends
    (composites are never active); every FSM state."""
    prefixes = {name.rsplit("/", 1)[0] for name in names if "/" in name}
    return [name not in prefixes for name in names]


def state_colors(names, is_leaf=None) -> dict[str, str]:
    """Colour of every name that can be active (full names as keys), by order of first
    appearance of its short name."""
    names = list(names)
    if is_leaf is None:
        is_leaf = leaves(names)
    order: dict[str, int] = {}
    out: dict[str, str] = {}
    for i, name in enumerate(names):
        if not is_leaf[i]:
            continue
        key = short_name(name)
        index = order.setdefault(key, len(order))
        out[name] = PALETTE[index % len(PALETTE)]
    return out
