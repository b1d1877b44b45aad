"""Colours: one colourblind-safe palette (Okabe & Ito) shared by every picture and the live
view, so that a state or leaf of one behavior has the same colour in all of them."""

from __future__ import annotations

# Okabe-Ito, reordered so that the first four (the lab's four states) contrast best on
# white and on a dark terminal. Its yellow is left out: on the light grey floor it can
# hardly be seen (contrast 1.2:1; tests/test_plot.py asks every colour for 2:1). Black is
# left out too: the pictures use it for the robot and the bumps. Behaviors with more than
# six states or leaves go on with Paul Tol's "muted" scheme, also colourblind-safe, less
# its faint sand and pale cyan; then with Tol's darker colours, so that a behavior of up
# to eighteen states (boustrophedon.yaml has sixteen) never shows one colour twice.
OKABE_ITO = (
    "#0072B2",  # blue
    "#E69F00",  # orange
    "#D55E00",  # vermillion
    "#009E73",  # bluish green
    "#CC79A7",  # reddish purple
    "#56B4E9",  # sky blue
)
TOL_MUTED = ("#332288", "#882255", "#999933", "#44AA99", "#CC6677", "#117733", "#AA4499")
# ... the dark yellow of Tol's medium-contrast scheme, the magenta of his "vibrant" one and
# three of his "dark" scheme (its dark blue and green are too near indigo and green above).
TOL_EXTRA = ("#997700", "#EE3377", "#663333", "#225555", "#666633")
PALETTE = OKABE_ITO + TOL_MUTED + TOL_EXTRA
BUMP_COLOR = "#D55E00"
NEUTRAL = "#999999"
FLOOR = "#f7f7f7"  # the room's floor in pictures
UNSWEPT = "#e4e4e4"  # coverage: floor never swept


def short_name(name: str) -> str:
    """A leaf's own name without its tree path: ``root/node1/MoveForward`` -> ``MoveForward``."""
    return name.rsplit("/", 1)[-1]


def unique_names(names) -> dict[str, str]:
    """Each name's shortest path suffix that no other of ``names`` shares, for legends and
    rows: ``MoveForward`` for the only one, but ``escape/GoBack`` and ``escape_home/GoBack``
    when a composed behavior includes the same part twice."""
    names = list(names)
    parts = {name: name.split("/") for name in names}
    out: dict[str, str] = {}
    for name in names:
        own = parts[name]
        for k in range(1, len(own) + 1):
            suffix = own[-k:]
            if all(other == name or parts[other][-k:] != suffix for other in names):
                break
        out[name] = "/".join(suffix)
    return out


def leaves(names) -> list[bool]:
    """Which names can be active: for a BT, the tree paths that no other path extends
    (composites are never active); every FSM state."""
    prefixes = {name.rsplit("/", 1)[0] for name in names if "/" in name}
    return [name not in prefixes for name in names]


def state_colors(names, is_leaf=None) -> dict[str, str]:
    """Colour of every name that can be active (full names as keys), by its order among
    them: no two share one up to len(PALETTE), and an FSM and a BT whose states and leaves
    come in the same order (the lab's fsm.yaml and bt.yaml) colour them alike."""
    names = list(names)
    if is_leaf is None:
        is_leaf = leaves(names)
    active = [name for name, leaf in zip(names, is_leaf, strict=True) if leaf]
    return {name: PALETTE[i % len(PALETTE)] for i, name in enumerate(active)}
