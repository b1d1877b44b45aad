"""Pictures of a run: the path coloured by state or leaf, the coverage heat map and curve,
and a Gantt-style timeline. matplotlib is imported only here, and only when drawing.
Figures are matplotlib's object-oriented ``Figure``, never pyplot's: drawing switches no
global backend, so a notebook's own plots and ``plt.show()`` are untouched. Pictures are
written through ``sim.outputs.atomic_output``: never half a file.

``PathRecorder`` is the sink that keeps what the pictures need (every step's pose, active
name and bumper); ``draw(kind, data, output)`` writes one picture to a PNG or SVG file.
"""

from __future__ import annotations

import math
import textwrap
from array import array
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
from roombactl.engine import options
from roombactl.engine.limits import run_length_problem

from .palette import FLOOR, NEUTRAL, PALETTE, UNSWEPT, state_colors, unique_names
from .records import Sink, TraceInfo

KINDS = options.PLOT_KINDS
FORMATS = (".png", ".svg")
DPI = 150
STILL = 0.01  # metres: a stretch of one state that travels less ...
STILL_TIME = 0.2  # seconds: ... while lasting longer ...
STILL_TURN = 0.02  # radians: ... and turning more is drawn as a turn on the spot (an arc)
LABEL_CHARS = 32  # a legend entry or timeline row longer than this is cut in its middle
TITLE_CHARS = {"path": 56, "coverage": 110, "timeline": 90}  # a line of a title, at most


class PathRecorder(Sink):
    """Keeps every step's start pose, active code and bumper reading (compact arrays)."""

    def start(self, info: TraceInfo) -> None:
        super().start(info)
        self.x, self.y, self.theta = array("d"), array("d"), array("d")
        self.active, self.bumper = array("i"), array("b")

    def step(self, k, x, y, theta, v, w, bumper, active, events) -> None:
        self.x.append(x)
        self.y.append(y)
        self.theta.append(theta)
        self.active.append(active)
        self.bumper.append(1 if bumper else 0)


@dataclass
class PlotData:
    """One run, ready to draw."""

    behavior: str
    seed: int
    dt: float
    names: list[str]
    is_leaf: list[bool]
    world: object
    radius: float
    x: np.ndarray  # start pose of every step, plus the final pose at the end
    y: np.ndarray
    theta: np.ndarray
    active: np.ndarray  # per step
    bumper: np.ndarray  # per step: what the behavior saw
    duration: float
    coverage: dict | None = None  # result.extras["coverage"]
    first: np.ndarray | None = None  # coverage grid: second first swept, -1 never
    floor: np.ndarray | None = None
    cell: float = 0.01
    window: tuple[float, float] | None = None
    zoom: bool | None = None  # path: frame the window's path, not the room (None: if window)
    origin: float = 0.0  # coverage: the time it was measured from (a window's start)
    of_window: bool = False  # coverage: counted from the window's start, not the run's
    kind: str = ""  # the behavior's: "fsm" (states are active) or "bt" (leaves are)

    @classmethod
    def from_run(cls, result, recorder: PathRecorder, world, radius, tracker=None, window=None):
        fx, fy, ft = result.final_pose
        n = result.steps
        grid = tracker.grid if tracker is not None else None
        return cls(
            behavior=result.behavior,
            seed=result.seed,
            dt=result.dt,
            names=list(result.names),
            is_leaf=list(result.is_leaf),
            world=world,
            radius=radius,
            x=np.append(np.frombuffer(recorder.x, dtype=float)[:n], fx),
            y=np.append(np.frombuffer(recorder.y, dtype=float)[:n], fy),
            theta=np.append(np.frombuffer(recorder.theta, dtype=float)[:n], ft),
            active=np.frombuffer(recorder.active, dtype=np.int32)[:n].copy(),
            bumper=np.frombuffer(recorder.bumper, dtype=np.int8)[:n].astype(bool),
            duration=result.sim_time,
            coverage=result.extras.get("coverage"),
            first=None if grid is None or grid.first is None else grid.first.copy(),
            floor=None if grid is None else grid.floor,
            cell=grid.cell if grid is not None else 0.01,
            window=window,
            kind=result.kind,
        )

    def late_window(self) -> str:
        """Why the window cannot be drawn: it starts at or after the run's end ('' when it
        can, or there is none): the one rule of --window and the API's window=."""
        if self.window is not None and self.window[0] >= self.duration:
            return f"starts at {self.window[0]:g} s, after the run's end ({self.duration:g} s)"
        return ""

    def span(self) -> tuple[int, int]:
        """Steps [k0, k1] of the window (k1 may be the final pose's index)."""
        n = len(self.active)
        if self.window is None:
            return 0, n
        t0, t1 = self.window
        k0 = max(0, min(n, math.ceil(t0 / self.dt - 1e-9)))
        k1 = n if math.isinf(t1) else max(k0, min(n, math.floor(t1 / self.dt + 1e-9)))
        return k0, k1

    def window_coverage(self, checkpoints=()) -> None:
        """Coverage of the window only: the floor swept from the window's start (what was
        swept before it does not count), in ``coverage``, ``first`` and ``origin``."""
        from ..coverage import CoverageGrid, CoverageTracker, _key

        if self.window is None:
            return
        k0, k1 = self.span()
        k1 = max(k1, k0 + 1)
        t0 = k0 * self.dt
        inside = [c for c in checkpoints if t0 <= c]
        grid = CoverageGrid.for_world(self.world, self.radius, self.cell, track_first=True)
        tracker = CoverageTracker(grid, self.dt, [c - t0 for c in inside])
        tracker.feed(self.x[k0:k1].tolist(), self.y[k0:k1].tolist())
        coverage = tracker.finish(k1 - k0)
        shifted = coverage["checkpoints"]
        coverage["checkpoints"] = {_key(c): shifted.get(_key(c - t0)) for c in inside}
        self.coverage, self.first, self.floor = coverage, grid.first.copy(), grid.floor
        self.origin = t0
        self.of_window = True

    def colors(self) -> dict[str, str]:
        return state_colors(self.names, self.is_leaf)

    def labels(self) -> dict[str, str]:
        """What legends and rows call each state or leaf: its shortest unambiguous path
        suffix (see palette.unique_names), cut in the middle if too long to fit."""
        active = [name for name, leaf in zip(self.names, self.is_leaf, strict=True) if leaf]
        return {name: ellipsize(label) for name, label in unique_names(active).items()}

    def seconds(self, t: float) -> str:
        """A time of this run, to as many decimals as tell one step from the next (the same
        for the duration and the window's ends: 10.02 s, window 10–10.02 s)."""
        digits = max(0, math.ceil(-math.log10(self.dt) - 1e-9))
        text = f"{t:.{digits}f}"
        return text.rstrip("0").rstrip(".") if "." in text else text

    def title(self, what: str = "", width: int = TITLE_CHARS["coverage"]) -> str:
        """The behavior, seed, duration and coverage (saying whether it counts from the
        window's start), then the window; lines wrapped at ``width`` characters."""
        name = f"{what}: {self.behavior}" if what else self.behavior
        parts = [name, f"seed {self.seed}", f"{self.seconds(self.duration)} s"]
        if self.coverage is not None:
            where = " in the window" if self.of_window else ""
            parts.append(f"coverage {self.coverage['percent']:.1f} %{where}")
        lines = _wrap(parts, width)
        if self.window is not None:
            k0, k1 = self.span()
            lines.append(f"window {self.seconds(k0 * self.dt)}–{self.seconds(k1 * self.dt)} s")
        return "\n".join(lines)


def ellipsize(text: str, most: int = LABEL_CHARS) -> str:
    """``text`` cut in its middle to ``most`` characters: both ends tell names apart."""
    if len(text) <= most:
        return text
    head = (most - 1) // 2
    return text[:head] + "…" + text[len(text) - (most - 1 - head) :]


def _wrap(parts: list[str], width: int) -> list[str]:
    """Lines of ``parts`` joined by " · ", broken between parts where it can be (a part
    longer than a line, a long name, is broken itself)."""
    lines: list[str] = []
    for part in parts:
        if lines and len(lines[-1]) + 3 + len(part) <= width:
            lines[-1] += " · " + part
        else:
            lines += textwrap.wrap(part, width) or [part]
    return lines


def parse_window(text: str | None) -> tuple[float, float] | None:
    """``"3:25"`` -> (3.0, 25.0); either side may be empty. Raises ValueError."""
    if not text:
        return None
    start, sep, end = text.partition(":")
    if not sep:
        raise ValueError("expected START:END in seconds, e.g. 3:25")
    t0 = float(start) if start.strip() else 0.0
    t1 = float(end) if end.strip() else math.inf
    if end.strip() and math.isinf(t1):  # (an open end is written as none: 3:)
        raise ValueError(f"END {run_length_problem(t1)}; leave END out for the run's end")
    if window_problem(t0, t1):
        raise ValueError(window_problem(t0, t1))
    return t0, t1


def window_problem(t0: float, t1: float) -> str:
    """Why (START, END) is no window, or '' (--window's and the API's window= rule): END
    ends a run, so it has --duration's range (engine.limits.run_length_problem), unless
    it is inf, the run's end."""
    if not (t0 >= 0 and t1 > t0 and not math.isnan(t1)):
        return "the window needs 0 <= START < END"
    if t1 != math.inf and run_length_problem(t1):
        return f"END {run_length_problem(t1)}"
    return ""


@contextmanager
def literal_text() -> Iterator[None]:
    """Every text made inside (titles, legends, axis and colorbar labels, tick labels,
    annotations) is drawn as written: names come from files, and matplotlib would read
    ``$...$`` in them as mathtext (a traceback, or a mangled title) and a TeX setting in
    the user's matplotlibrc would send them through LaTeX. A Text keeps the setting it
    was made with, so figures are built, and saved, inside this."""
    import matplotlib as mpl

    with mpl.rc_context({"text.parse_math": False, "text.usetex": False}):
        yield


def _figure(size: tuple[float, float], layout: str):
    """A figure of its own (no pyplot, no global backend): see the module doc. Build it
    inside ``literal_text``."""
    from matplotlib.figure import Figure

    return Figure(figsize=size, dpi=DPI, layout=layout)


def picture_format(output: str) -> str | None:
    """What a picture written to ``output`` is: "png" or "svg" by its name's ending, PNG
    on standard output (``-``); None for any other name."""
    from ..outputs import STDOUT

    if output == STDOUT:
        return "png"
    return output.rsplit(".", 1)[-1].lower() if output.lower().endswith(FORMATS) else None


def save(fig, output: str) -> str:
    """Write a figure to ``output`` (.png or .svg, or ``-``: PNG on standard output)
    atomically; raises OutputError."""
    from ..outputs import atomic_output

    fmt = picture_format(output)
    if fmt is None:
        raise ValueError("the output file must end in .png or .svg")
    with literal_text(), atomic_output(output, binary=True) as stream:
        fig.savefig(stream, format=fmt, dpi=DPI)
    return output


# World labels: small, on a translucent box so that they read over a path or a heat map.
LABEL_STYLE = {
    "fontsize": 7,
    "color": "#222222",
    "ha": "center",
    "va": "center",
    "zorder": 6,
    "bbox": {"boxstyle": "round,pad=0.15", "facecolor": "white", "edgecolor": "none", "alpha": 0.6},
}


def _room(ax, world) -> None:
    """Floor, walls and obstacles, to scale."""
    from matplotlib.patches import Polygon

    outline = list(getattr(world, "outline", ()) or ())
    if not outline:
        w, h = float(world.width), float(world.height)
        outline = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]
    ax.add_patch(Polygon(outline, closed=True, facecolor=FLOOR, edgecolor="none", zorder=0))
    ax.add_patch(Polygon(outline, closed=True, fill=False, edgecolor="#222222", lw=2.5, zorder=3))
    for shape in getattr(world, "obstacles", ()) or ():
        style = {"facecolor": "#c8c8c8", "edgecolor": "#555555", "lw": 1.0, "zorder": 2}
        patch = getattr(shape, "patch", None)
        if callable(patch):
            ax.add_patch(patch(**style))
        elif hasattr(shape, "boundary"):
            ax.add_patch(Polygon(shape.boundary(), closed=True, **style))
    for text, x, y in getattr(world, "labels", ()) or ():
        ax.text(x, y, text, clip_on=True, **LABEL_STYLE)
    xs = [p[0] for p in outline]
    ys = [p[1] for p in outline]
    pad = 0.05 * max(max(xs) - min(xs), max(ys) - min(ys))
    ax.set_xlim(min(xs) - pad, max(xs) + pad)
    ax.set_ylim(min(ys) - pad, max(ys) + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def _runs(active: np.ndarray):
    """(start, end, code) of each run of equal values, end exclusive."""
    if len(active) == 0:
        return []
    cuts = np.flatnonzero(np.diff(active)) + 1
    starts = np.concatenate([[0], cuts])
    ends = np.concatenate([cuts, [len(active)]])
    return [(int(s), int(e), int(active[s])) for s, e in zip(starts, ends, strict=True)]


def _robot(ax, x, y, theta, r, color="#000000", ls="-", lw=1.6, z=3.5) -> None:
    from matplotlib.patches import Circle

    ax.add_patch(Circle((x, y), r, fill=False, edgecolor=color, lw=lw, ls=ls, zorder=z))
    ax.plot(
        [x, x + r * math.cos(theta)], [y, y + r * math.sin(theta)], color=color, lw=lw, zorder=z
    )


def _frame(ax, xs, ys, radius: float, least: float = 0.5) -> None:
    """Zoom onto a stretch of path (same scale both ways), never past the room's frame."""
    x0, x1, y0, y1 = xs.min(), xs.max(), ys.min(), ys.max()
    pad = 1.6 * radius
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    half = max((x1 - x0) / 2 + pad, (y1 - y0) / 2 + pad, least / 2)
    (lx0, lx1), (ly0, ly1) = ax.get_xlim(), ax.get_ylim()
    hx = min(half * 1.25, (lx1 - lx0) / 2)  # a little wider than tall, like the room
    hy = min(half, (ly1 - ly0) / 2)
    cx = min(max(cx, lx0 + hx), lx1 - hx)
    cy = min(max(cy, ly0 + hy), ly1 - hy)
    ax.set_xlim(cx - hx, cx + hx)
    ax.set_ylim(cy - hy, cy + hy)


def _turn(ax, x, y, start, end, rho, color) -> None:
    """An arc from heading ``start`` to ``end`` (at most one turn shown), arrow at the end."""
    sweep = max(-2 * math.pi * 0.97, min(2 * math.pi * 0.97, end - start))
    a = np.linspace(start, start + sweep, 60)
    ax.plot(x + rho * np.cos(a), y + rho * np.sin(a), color=color, lw=1.8, zorder=5)
    ax.scatter([x], [y], s=12, color=color, zorder=5)
    if abs(sweep) > 1e-3:
        ax.annotate(
            "",
            xy=(x + rho * math.cos(a[-1]), y + rho * math.sin(a[-1])),
            xytext=(x + rho * math.cos(a[-4]), y + rho * math.sin(a[-4])),
            arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.5, "mutation_scale": 10},
            zorder=5,
        )


def _on_the_spot(px, py, theta, seconds: float) -> bool:
    """Whether a stretch of one state turned on the spot: long enough, it went nowhere but
    its heading changed (pinned against a wall with its heading kept, it did not turn)."""
    if seconds < STILL_TIME or np.hypot(np.diff(px), np.diff(py)).sum() >= STILL:
        return False
    turns = np.angle(np.exp(1j * np.diff(theta)))  # each step's turn, wrapped to (-pi, pi]
    return bool(np.abs(turns).sum() >= STILL_TURN)


def draw_path(data: PlotData, fig) -> None:
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    ax = fig.add_subplot(1, 1, 1)
    _room(ax, data.world)
    colors = data.colors()
    k0, k1 = data.span()
    xs, ys = data.x, data.y
    active = data.active[k0:k1]
    seen: list[str] = []
    still_names: set[str] = set()
    for s, e, code in _runs(active):
        name = data.names[code] if 0 <= code < len(data.names) else ""
        color = colors.get(name, NEUTRAL)
        a, b = k0 + s, k0 + e  # steps a..b-1 move from pose a to pose b
        px, py = xs[a : b + 1], ys[a : b + 1]
        if name not in seen:
            seen.append(name)
        if _on_the_spot(px, py, data.theta[a : b + 1], (e - s) * data.dt):
            # Turning on the spot draws no line: an arc arrow shows the turn instead.
            _turn(ax, px[0], py[0], data.theta[a], data.theta[b], 0.6 * data.radius, color)
            still_names.add(name)
            continue
        segs = np.stack([np.column_stack([px[:-1], py[:-1]]), np.column_stack([px[1:], py[1:]])], 1)
        ax.add_collection(LineCollection(segs, colors=color, lw=1.8, zorder=4, capstyle="round"))
    # Bumps: rising edges of the bumper as the behavior saw it.
    bump = data.bumper[k0:k1]
    prev = np.concatenate([[data.bumper[k0 - 1] if k0 > 0 else False], bump[:-1]])
    hits = k0 + np.flatnonzero(bump & ~prev)
    if len(hits):
        ax.scatter(xs[hits], ys[hits], marker="X", s=45, color="#000000", zorder=7, lw=0.5)
    # Start and end poses.
    _robot(ax, xs[k0], ys[k0], data.theta[k0], data.radius, color="#777777", ls="--", lw=1.2)
    ax.scatter([xs[k0]], [ys[k0]], marker="s", s=30, color="#777777", zorder=7)
    _robot(ax, xs[k1], ys[k1], data.theta[k1], data.radius)
    ax.scatter([xs[k1]], [ys[k1]], marker="o", s=25, color="#000000", zorder=7)
    handles = []
    order = [n for n in data.names if n in seen]
    labels = data.labels()
    for name in order:
        label = labels.get(name, ellipsize(name))
        if name in still_names:
            label += " (turning on the spot: arc)"
        handles.append(Line2D([], [], color=colors.get(name, NEUTRAL), lw=2.5, label=label))
    handles += [
        Line2D(
            [],
            [],
            color="#777777",
            marker="s",
            ls="--",
            lw=1.2,
            label="start of window" if data.window is not None else "start",
        ),
        Line2D([], [], color="#000000", marker="o", lw=1.6, label="end (robot, heading)"),
    ]
    if len(hits):
        handles.append(
            Line2D(
                [], [], color="#000000", marker="X", ls="none", ms=8, label=f"bump ({len(hits)})"
            )
        )
    ax.legend(
        handles=handles,
        loc="upper left",
        bbox_to_anchor=(1.02, 1.0),
        borderaxespad=0,
        frameon=False,
    )
    if data.zoom if data.zoom is not None else data.window is not None:
        _frame(ax, xs[k0 : k1 + 1], ys[k0 : k1 + 1], data.radius)
    ax.set_title(data.title(width=TITLE_CHARS["path"]), fontsize=11)
    ax.grid(True, color="#dddddd", lw=0.5, zorder=1)


def draw_coverage(data: PlotData, fig) -> None:
    import matplotlib as mpl

    if data.first is None or data.coverage is None:
        raise ValueError("this run has no coverage grid")
    ax, curve = fig.subplots(1, 2, width_ratios=[1.45, 1])
    _room(ax, data.world)
    first = data.first.astype(float)
    shown = np.where(first >= 0, first, np.nan)
    cmap = mpl.colormaps["viridis"].copy()
    x0, y0 = 0.0, 0.0
    ny, nx = first.shape
    extent = (x0, x0 + nx * data.cell, y0, y0 + ny * data.cell)
    # Floor never swept in light grey, non-floor (obstacles, outside) left as drawn.
    unswept = np.where((first < 0) & data.floor, 1.0, np.nan)
    ax.imshow(
        unswept,
        origin="lower",
        extent=extent,
        cmap=mpl.colors.ListedColormap([UNSWEPT]),
        interpolation="nearest",
        zorder=1,
    )
    t0 = data.origin  # stamps are seconds since it (a window's start)
    t1 = data.span()[1] * data.dt if data.window is not None else data.duration
    image = ax.imshow(
        shown + t0,
        origin="lower",
        extent=extent,
        cmap=cmap,
        interpolation="nearest",
        zorder=1.5,
        vmin=t0,
        vmax=max(t0 + 1.0, t1),
    )
    bar = fig.colorbar(image, ax=ax, shrink=0.8, pad=0.02)
    bar.set_label("first swept at (s)")
    from matplotlib.patches import Patch

    ax.legend(
        handles=[Patch(facecolor=UNSWEPT, edgecolor="#999999", lw=0.5, label="never swept")],
        loc="upper left",
        bbox_to_anchor=(0.0, -0.12),
        borderaxespad=0,
        frameon=False,
        fontsize=9,
    )
    ax.set_title(f"swept floor: {data.coverage['percent']:.1f} %", fontsize=11)
    over = data.coverage.get("over_time") or []
    ts = t0 + np.arange(len(over))
    curve.plot(ts, over, color=PALETTE[0], lw=2)
    curve.set_xlabel("time (s)")
    curve.set_ylabel("coverage (%)")
    curve.set_ylim(0, 100)
    curve.set_xlim(t0, max(t0 + 1, t1))
    curve.grid(True, color="#dddddd", lw=0.5)
    curve.set_title("coverage over time", fontsize=11)
    fig.suptitle(data.title(width=TITLE_CHARS["coverage"]), fontsize=12)
    checkpoints = (data.coverage.get("checkpoints") or {}).items()
    _mark_checkpoints(
        fig, curve, [(float(k), v, f"{v:.1f} % at {k} s") for k, v in checkpoints if v is not None]
    )


# Where a checkpoint's label goes, offset from its point (points): first below and right of
# it, where a coverage curve (it never decreases) cannot pass, or else above and left of it
# (nor there); only if neither fits inside the axes, the other two corners.
CHECKPOINT_PLACES = (
    ((6, -6), "left", "top"),
    ((-6, 6), "right", "bottom"),
    ((-6, -6), "right", "top"),
    ((6, 6), "left", "bottom"),
)


def _mark_checkpoints(fig, ax, points) -> None:
    """Each (time, percent, label) marked on the curve, its label inside the axes."""
    notes = []
    for t, value, text in points:
        ax.scatter([t], [value], color=PALETTE[2], zorder=5, s=25)
        note = ax.annotate(text, (t, value), xytext=(6, -6), textcoords="offset points", fontsize=9)
        note.set_in_layout(False)  # placed after the layout, which must not move for it
        notes.append(note)
    if not notes:
        return
    fig.draw_without_rendering()  # the layout, hence where the axes and labels fall
    frame = ax.get_window_extent()
    for note in notes:
        for offset, ha, va in (*CHECKPOINT_PLACES, CHECKPOINT_PLACES[0]):
            note.xyann = offset
            note.set(ha=ha, va=va)
            box = note.get_window_extent()
            inside = frame.x0 <= box.x0 and box.x1 <= frame.x1
            if inside and frame.y0 <= box.y0 and box.y1 <= frame.y1:
                break


def draw_timeline(data: PlotData, fig) -> None:
    ax = fig.add_subplot(1, 1, 1)
    colors = data.colors()
    leaves = [n for n, leaf in zip(data.names, data.is_leaf, strict=True) if leaf]
    row = {name: i for i, name in enumerate(leaves)}
    k0, k1 = data.span()
    dt = data.dt
    bars: dict[str, list[tuple[float, float]]] = {n: [] for n in leaves}
    for s, e, code in _runs(data.active[k0:k1]):
        name = data.names[code] if 0 <= code < len(data.names) else ""
        if name in bars:
            bars[name].append(((k0 + s) * dt, (e - s) * dt))
    for name, spans in bars.items():
        if spans:
            ax.broken_barh(
                spans, (row[name] - 0.4, 0.8), facecolors=colors.get(name, NEUTRAL), lw=0
            )
    bump = data.bumper[k0:k1]
    prev = np.concatenate([[data.bumper[k0 - 1] if k0 > 0 else False], bump[:-1]])
    hits = (k0 + np.flatnonzero(bump & ~prev)) * dt
    bump_row = len(leaves)
    if len(hits):
        ax.vlines(hits, bump_row - 0.35, bump_row + 0.35, color="#000000", lw=1.2)
    labels = data.labels()
    ax.set_yticks(range(len(leaves) + 1), [labels[n] for n in leaves] + [f"bumps ({len(hits)})"])
    ax.set_ylim(len(leaves) + 0.6, -0.6)
    ax.set_xlim(k0 * dt, max(k1, k0 + 1) * dt)
    ax.set_xlabel("time (s)")
    ax.grid(True, axis="x", color="#dddddd", lw=0.5)
    ax.set_axisbelow(True)
    what = "active state" if data.kind == "fsm" else "active leaf"
    ax.set_title(data.title(what, width=TITLE_CHARS["timeline"]), fontsize=11)


SIZES = {"path": (9.0, 6.0), "coverage": (12.0, 5.0), "timeline": (10.0, 3.2)}


def figure_size(kind: str, data: PlotData | None = None) -> tuple[float, float]:
    """Inches. The timeline grows with the number of states or leaves."""
    w, h = SIZES[kind]
    if kind == "timeline" and data is not None:
        h = 1.6 + 0.4 * (sum(data.is_leaf) + 1)  # whole pixels at DPI
    return w, h


def render(kind: str, data: PlotData):
    """The matplotlib ``Figure`` of one picture (a figure of its own: nothing to close;
    in a notebook, display it as the cell's value)."""
    options.choice("kind", kind, KINDS)
    layout = "compressed" if kind == "path" else "constrained"  # fixed aspect: compressed
    with literal_text():
        fig = _figure(figure_size(kind, data), layout)
        {"path": draw_path, "coverage": draw_coverage, "timeline": draw_timeline}[kind](data, fig)
    return fig


def draw(kind: str, data: PlotData, output: str) -> str:
    """Write the picture to ``output`` (as ``save``) atomically; return the path."""
    return save(render(kind, data), output)


BAND_LABEL = "band: min–max over the seeds"


def draw_compare(curves: dict[str, dict], output: str, title: str = "") -> str:
    """Coverage over time of several behaviors: mean with a min-max band. ``curves`` maps a
    behavior's label to its curve (``mean``, ``min``, ``max``: percentages second by
    second; ``runs``: how many runs they sum up), as sim.compare.curves gives them."""
    return save(compare_figure(curves, title), output)


def compare_figure(curves: dict[str, dict], title: str = ""):
    """The ``Figure`` that draw_compare writes."""
    with literal_text():
        return _compare_figure(curves, title)


def _compare_figure(curves: dict[str, dict], title: str):
    fig = _figure((9.0, 5.0), "constrained")
    ax = fig.add_subplot(1, 1, 1)
    for i, (label, curve) in enumerate(curves.items()):
        mean = np.asarray(curve["mean"], dtype=float)
        if mean.size == 0:
            continue
        ts = np.arange(mean.size)
        color = PALETTE[i % len(PALETTE)]
        ax.fill_between(ts, curve["min"], curve["max"], color=color, alpha=0.2, lw=0)
        n = curve["runs"]
        ax.plot(ts, mean, color=color, lw=2, label=f"{label} (mean of {n})")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("coverage (%)")
    ax.set_ylim(0, 100)
    ax.set_xlim(left=0)
    ax.grid(True, color="#dddddd", lw=0.5)
    from matplotlib.patches import Patch

    # Whatever the title says, the legend says what the shaded bands are.
    band = Patch(facecolor=NEUTRAL, alpha=0.35, lw=0, label=BAND_LABEL)
    ax.legend(handles=[*ax.get_legend_handles_labels()[0], band], loc="upper left", frameon=False)
    ax.set_title(title or "coverage over time", fontsize=11)
    return fig
