"""The live view: ``roombactl run FILE --live`` animates the run in the terminal.

Two parts. ``render_frame(frame, width, height)`` is a pure function from a FrameState to a
rich renderable (the room in braille dots with the robot, its heading and a fading trail,
and a side panel); tests render it to a string without a terminal. ``LiveView`` is the
sink + block hook that feeds it: the sink collects each block's steps, the hook plays them
back at ``speed`` times real time. The simulation only ever waits for the clock; when
drawing falls behind, frames are dropped, never simulated time.
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from ..interrupts import requested
from .palette import NEUTRAL, state_colors
from .records import Sink, TraceInfo, value_text

SIDE_WIDTH = 30  # columns of the side panel
FPS = 20.0
TRAIL_SECONDS = 60.0  # the trail keeps this much simulated time ...
TRAIL_FRESH = 10.0  # ... drawn bright for this long, dim after
RECENT = 5  # transitions listed in the side panel

# Braille: bit of the dot at (column, row) within a 2 x 4 character cell.
_BITS = np.array([[0x01, 0x08], [0x02, 0x10], [0x04, 0x20], [0x40, 0x80]], dtype=np.int32)


@dataclass
class FrameState:
    """Everything one frame shows. Plain data: build it by hand in tests."""

    world: object  # width, height; optional outline (points) and obstacles (shapes)
    radius: float
    x: float
    y: float
    theta: float
    t: float
    duration: float
    active: str = ""
    v: float = 0.0
    w: float = 0.0
    bumper: bool = False
    bumps: int = 0
    transitions: int = 0
    coverage: float | None = None
    speed: float = 1.0
    title: str = ""
    colors: dict[str, str] = field(default_factory=dict)  # active name -> colour
    trail_x: np.ndarray | None = None  # oldest first
    trail_y: np.ndarray | None = None
    trail_age: np.ndarray | None = None  # seconds before t
    trail_active: list[str] | None = None  # active name per trail point (colour)
    recent: list[str] = field(default_factory=list)  # last transitions, oldest first
    cleaned: np.ndarray | None = None  # coverage grid (ny, nx), row 0 at y = 0
    variables: list[tuple[str, str]] = field(default_factory=list)  # --vars: name, value
    cell: float = 0.01
    interrupted: bool = False


@dataclass
class _Canvas:
    """Where the room lands in braille dots for one terminal size."""

    scale: float  # metres per dot
    cols: int  # characters
    rows: int
    x0: float
    y1: float  # top edge of the room (dot row 0)
    static: np.ndarray  # (rows*4, cols*2) bool: walls and obstacles
    floor: np.ndarray  # (rows*4, cols*2) bool: dot centres on free floor


_canvas_cache: dict[tuple, tuple[object, _Canvas]] = {}


def _bounds(world) -> tuple[float, float, float, float]:
    outline = getattr(world, "outline", None)
    if outline:
        xs = [p[0] for p in outline]
        ys = [p[1] for p in outline]
        return min(xs), min(ys), max(xs), max(ys)
    return 0.0, 0.0, float(world.width), float(world.height)


def _outline(world) -> list[tuple[float, float]]:
    outline = getattr(world, "outline", None)
    if outline:
        return list(outline)
    w, h = float(world.width), float(world.height)
    return [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]


def _canvas(world, cols: int, rows: int) -> _Canvas:
    """Fit the room in at most cols x rows characters, square dots, walls drawn."""
    key = (id(world), cols, rows)
    hit = _canvas_cache.get(key)
    if hit is not None and hit[0] is world:
        return hit[1]
    x0, y0, x1, y1 = _bounds(world)
    scale = max((x1 - x0) / (2 * cols - 1), (y1 - y0) / (4 * rows - 1))
    ncols = max(1, math.ceil((math.floor((x1 - x0) / scale + 1e-9) + 1) / 2))
    nrows = max(1, math.ceil((math.floor((y1 - y0) / scale + 1e-9) + 1) / 4))
    hd, wd = nrows * 4, ncols * 2
    static = np.zeros((hd, wd), dtype=bool)
    # Walls: dots along every edge of the outline.
    pts = _outline(world)
    for (ax, ay), (bx, by) in zip(pts, pts[1:] + pts[:1], strict=True):
        n = max(2, int(math.hypot(bx - ax, by - ay) / scale * 2) + 2)
        s = np.linspace(0.0, 1.0, n)
        _plot(static, (ax + s * (bx - ax) - x0) / scale, (y1 - (ay + s * (by - ay))) / scale)
    # Obstacles and floor: test every dot centre.
    cx = x0 + (np.arange(wd) + 0.5) * scale - 0.5 * scale
    cy = y1 - (np.arange(hd) + 0.5) * scale + 0.5 * scale
    gx, gy = np.meshgrid(cx, cy)
    mask = getattr(world, "floor_mask", None)
    if callable(mask):
        floor = np.asarray(mask(gx, gy), dtype=bool)
    else:
        floor = (gx >= x0) & (gx <= x1) & (gy >= y0) & (gy <= y1)
    for shape in getattr(world, "obstacles", ()) or ():
        contains = getattr(shape, "contains", None)
        if callable(contains):
            inside = np.asarray(contains(gx, gy), dtype=bool)
            static |= inside
            floor &= ~inside
    canvas = _Canvas(scale, ncols, nrows, x0, y1, static, floor)
    if len(_canvas_cache) > 16:
        _canvas_cache.clear()
    _canvas_cache[key] = (world, canvas)
    return canvas


def _plot(dots: np.ndarray, u, v) -> None:
    """Light the dots at fractional dot coordinates (u right, v down), clipped."""
    iu = np.rint(np.asarray(u, dtype=float)).astype(int)
    iv = np.rint(np.asarray(v, dtype=float)).astype(int)
    ok = (iu >= 0) & (iu < dots.shape[1]) & (iv >= 0) & (iv < dots.shape[0])
    dots[iv[ok], iu[ok]] = True


def _cells(dots: np.ndarray) -> np.ndarray:
    """(rows*4, cols*2) bool -> (rows, cols) braille bit patterns."""
    h, w = dots.shape
    blocks = dots.reshape(h // 4, 4, w // 2, 2)
    return np.einsum("rick,ik->rc", blocks.astype(np.int32), _BITS)


def _map(frame: FrameState, cv: _Canvas):
    from rich.text import Text

    hd, wd = cv.rows * 4, cv.cols * 2
    shape = (hd, wd)

    def to_dots(x, y):
        return (np.asarray(x) - cv.x0) / cv.scale, (cv.y1 - np.asarray(y)) / cv.scale

    # Robot: outline and a heading line.
    robot = np.zeros(shape, dtype=bool)
    rd = frame.radius / cv.scale
    n = max(8, int(2 * math.pi * rd * 1.5))
    a = np.linspace(0, 2 * math.pi, n, endpoint=False)
    _plot(robot, *to_dots(frame.x + frame.radius * np.cos(a), frame.y + frame.radius * np.sin(a)))
    s = np.linspace(0.0, 1.6 * frame.radius, max(3, int(1.6 * rd * 2) + 2))
    _plot(robot, *to_dots(frame.x + s * math.cos(frame.theta), frame.y + s * math.sin(frame.theta)))
    # Trail: per character, the youngest point decides the colour.
    trail_cell = np.full((cv.rows, cv.cols), -1, dtype=np.int64)
    trail = np.zeros(shape, dtype=bool)
    ages = None
    if frame.trail_x is not None and len(frame.trail_x):
        u, v = to_dots(frame.trail_x, frame.trail_y)
        iu, iv = np.rint(u).astype(int), np.rint(v).astype(int)
        ok = (iu >= 0) & (iu < wd) & (iv >= 0) & (iv < hd)
        idx = np.flatnonzero(ok)  # oldest first: later (younger) points overwrite
        trail[iv[idx], iu[idx]] = True
        trail_cell[iv[idx] // 4, iu[idx] // 2] = idx
        ages = frame.trail_age
    bits = _cells(cv.static | trail | robot)
    robot_cells = _cells(robot) > 0
    static_cells = _cells(cv.static) > 0
    clean_cells = None
    if frame.cleaned is not None and frame.cleaned.size:
        g = frame.cleaned
        gu = ((cv.x0 + (np.arange(wd) + 0.5) * cv.scale - 0.5 * cv.scale) / frame.cell).astype(int)
        gv = ((cv.y1 - (np.arange(hd) + 0.5) * cv.scale + 0.5 * cv.scale) / frame.cell).astype(int)
        gu = np.clip(gu, 0, g.shape[1] - 1)
        gv = np.clip(gv, 0, g.shape[0] - 1)
        swept = g[np.ix_(gv, gu)] & cv.floor
        floor_n = cv.floor.reshape(cv.rows, 4, cv.cols, 2).sum(axis=(1, 3))
        swept_n = swept.reshape(cv.rows, 4, cv.cols, 2).sum(axis=(1, 3))
        clean_cells = (floor_n > 0) & (swept_n * 2 >= floor_n)
    text = Text(no_wrap=True, overflow="crop")
    for r in range(cv.rows):
        run_style, run = None, []
        for c in range(cv.cols):
            b = int(bits[r, c])
            ch = chr(0x2800 + b) if b else " "
            if robot_cells[r, c]:
                style = "bold bright_white"
            elif trail_cell[r, c] >= 0:
                i = int(trail_cell[r, c])
                color = (
                    frame.colors.get(frame.trail_active[i], NEUTRAL)
                    if frame.trail_active
                    else NEUTRAL
                )
                fresh = ages is None or ages[i] <= TRAIL_FRESH
                style = color if fresh else f"dim {color}"
            elif static_cells[r, c]:
                style = "grey50"
            else:
                style = ""
            if clean_cells is not None and clean_cells[r, c]:
                style = f"{style} on grey15".strip()
            if style != run_style and run:
                text.append("".join(run), style=run_style or None)
                run = []
            run_style = style
            run.append(ch)
        if run:
            text.append("".join(run), style=run_style or None)
        if r < cv.rows - 1:
            text.append("\n")
    return text


def _side(frame: FrameState):
    from rich.console import Group
    from rich.table import Table
    from rich.text import Text

    grid = Table.grid(padding=(0, 1))
    grid.add_column(style="bold cyan", no_wrap=True, min_width=11)
    grid.add_column(no_wrap=True, overflow="ellipsis")
    total = f" / {frame.duration:g} s" if frame.duration else " s"
    grid.add_row("time", f"{frame.t:.2f}{total}")
    grid.add_row("speed", f"×{frame.speed:g}")
    color = frame.colors.get(frame.active, "")
    grid.add_row("active", Text(frame.active.rsplit("/", 1)[-1] or "—", style=f"bold {color}"))
    if "/" in frame.active:
        grid.add_row("", Text(frame.active.rsplit("/", 1)[0], style="dim"))
    grid.add_row("command", f"v {frame.v:+.2f} m/s")
    grid.add_row("", f"w {frame.w:+.2f} rad/s")
    grid.add_row(
        "bumper", Text("PRESSED", style="bold red") if frame.bumper else Text("free", style="green")
    )
    grid.add_row("bumps", str(frame.bumps))
    if frame.coverage is not None:
        grid.add_row("coverage", f"{frame.coverage:.1f} %")
    grid.add_row("transitions", str(frame.transitions))
    for name, value in frame.variables:
        grid.add_row(Text(name, style="bold magenta"), value)
    parts = [grid]
    if frame.recent:
        parts.append(Text("recent", style="bold cyan"))
        for line in reversed(frame.recent):  # newest first
            parts.append(Text(line, style="dim", no_wrap=True, overflow="ellipsis"))
    if frame.interrupted:
        parts.append(Text("stopped (Ctrl-C)", style="bold yellow"))
    return Group(*parts)


def render_frame(frame: FrameState, width: int = 80, height: int = 24):
    """The whole frame for a width x height terminal: room on the left, panel on the right.
    It never exceeds ``height - 1`` lines, so the terminal never scrolls (no flicker)."""
    from rich.panel import Panel
    from rich.table import Table

    width, height = max(width, 40), max(height, 8)
    side = min(SIDE_WIDTH, width // 2)
    cols, rows = width - side - 2, height - 3
    cv = _canvas(frame.world, cols, rows)
    title = frame.title or "roombactl"
    room = Panel(_map(frame, cv), title=title, title_align="left", padding=0, expand=False)
    panel = Panel(_side(frame), width=side, height=min(height - 1, cv.rows + 2), padding=(0, 1))
    layout = Table.grid()
    layout.add_column(no_wrap=True)
    layout.add_column(no_wrap=True)
    layout.add_row(room, panel)
    return layout


class LiveView(Sink):
    """Sink + block hook animating a run at ``speed`` times real time.

    Use as ``sinks=[view]`` and ``hook=view.hook``, inside ``with view:``. ``coverage`` is
    an optional CoverageTracker (run it before this hook, so the figure is current)."""

    def __init__(
        self,
        world,
        radius: float,
        *,
        speed: float = 1.0,
        duration: float = 0.0,
        coverage=None,
        console=None,
        fps: float = FPS,
    ) -> None:
        self.world, self.radius, self.speed = world, radius, speed
        self.duration, self.coverage, self.fps = duration, coverage, fps
        self.console = console
        self._live = None
        self._block: list[tuple] = []
        self._recent: deque[tuple[int, str]] = deque(maxlen=4 * RECENT)
        self._transitions = 0
        self._bumps = 0
        self._prev_bumper = False
        self._prev_active = -1
        self._next_frame = 0.0
        self._wall0: float | None = None
        self.frames = 0
        self.interrupted = False
        self.last: tuple | None = None

    # -- sink ------------------------------------------------------------------------------
    def start(self, info: TraceInfo) -> None:
        super().start(info)
        self.names, self.labels, self.dt = info.names, info.event_labels, info.dt
        self.colors = state_colors(info.names)
        cap = max(1, round(TRAIL_SECONDS / info.dt))
        self._tx = np.zeros(cap)
        self._ty = np.zeros(cap)
        self._tk = np.full(cap, -1, dtype=np.int64)
        self._ta = np.zeros(cap, dtype=np.int64)
        self._cap, self._n = cap, 0  # ring buffer of trail points, _n written so far

    def step(self, k, x, y, theta, v, w, bumper, active, events) -> None:
        for e in events:
            self._recent.append((k, f"{k * self.dt:6.2f} {self.labels[e]}"))
        # Counted as the run summary counts them: FSM transitions fired, BT leaf changes.
        if self.info.kind == "fsm":
            n_events = len(events)
        else:
            n_events = int(k > 0 and active != self._prev_active)
        self._prev_active = active
        rising = bool(bumper) and not self._prev_bumper
        self._prev_bumper = bool(bumper)
        values = tuple(self.info.values)  # --vars: the loop refreshes them before each step
        self._block.append((k, x, y, theta, v, w, bool(bumper), active, n_events, rising, values))

    # -- hook ------------------------------------------------------------------------------
    def __enter__(self) -> LiveView:
        from rich.console import Console
        from rich.live import Live

        console = self.console or Console(highlight=False, markup=False, emoji=False)
        self.console = console
        self._live = Live(
            console=console,
            auto_refresh=False,
            transient=False,
            vertical_overflow="crop",
            redirect_stdout=False,
            redirect_stderr=False,
        )
        self._live.start()
        return self

    def __exit__(self, *exc) -> None:
        if self._live is not None:
            self._flush_block()
            if self.last is not None:
                self._draw(self.last, interrupted=self.interrupted or exc[0] is KeyboardInterrupt)
            self._live.stop()
            self._live = None

    def hook(self, state) -> None:
        """Between blocks: play this block's steps back against the wall clock."""
        now = time.perf_counter()
        if self._wall0 is None:
            self._wall0 = now
        block = self._block
        if not block:
            return
        t_end = (block[-1][0] + 1) * self.dt  # simulated time at the end of the block
        if requested():  # Ctrl-C under the CLI (sim.interrupts.deferred): the run stops
            self.interrupted = True
            return
        try:
            self._play(block, t_end)
        except KeyboardInterrupt:
            self.interrupted = True  # the run loop stops and reports the summary so far
            raise
        self._flush_block()

    def _play(self, block: list[tuple], t_end: float) -> None:
        while not requested():
            now = time.perf_counter()
            shown = (now - self._wall0) * self.speed  # simulated time the clock asks for
            if shown >= t_end:
                # Behind or on time: draw the block's last step if a frame is due, go on.
                if now >= self._next_frame:
                    self._draw_upto(len(block) - 1, now)
                break
            if now >= self._next_frame:
                i = min(len(block) - 1, max(0, int(shown / self.dt) - block[0][0]))
                self._draw_upto(i, now)
            wake = min(self._next_frame, self._wall0 + t_end / self.speed)
            time.sleep(max(0.0, wake - time.perf_counter()))

    def _counts_upto(self, i: int) -> tuple[int, int]:
        tr, bu = self._transitions, self._bumps
        for rec in self._block[: i + 1]:
            tr += rec[8]
            bu += rec[9]
        return tr, bu

    def _draw_upto(self, i: int, now: float) -> None:
        rec = self._block[i]
        tr, bu = self._counts_upto(i)
        self._next_frame = now + 1.0 / self.fps
        self._draw(rec, upto=i, transitions=tr, bumps=bu)

    def _flush_block(self) -> None:
        """Move the block's steps into the trail ring and the running counts."""
        block = self._block
        if not block:
            return
        self.last = block[-1]
        tr, bu = self._counts_upto(len(block) - 1)
        self._transitions, self._bumps = tr, bu
        ks = np.fromiter((r[0] for r in block), dtype=np.int64, count=len(block))
        pos = (self._n + np.arange(len(block))) % self._cap
        self._tk[pos] = ks
        self._tx[pos] = [r[1] for r in block]
        self._ty[pos] = [r[2] for r in block]
        self._ta[pos] = [r[7] for r in block]
        self._n += len(block)
        self._block = []

    def _trail(self, extra: list[tuple], k_now: int):
        n = min(self._n, self._cap)
        start = self._n - n
        order = (start + np.arange(n)) % self._cap
        xs = np.concatenate([self._tx[order], [r[1] for r in extra]])
        ys = np.concatenate([self._ty[order], [r[2] for r in extra]])
        ks = np.concatenate([self._tk[order], [r[0] for r in extra]])
        acts = np.concatenate([self._ta[order], [r[7] for r in extra]]).astype(int)
        age = (k_now - ks) * self.dt
        keep = age <= TRAIL_SECONDS
        names = self.names
        active = [names[a] if 0 <= a < len(names) else "" for a in acts[keep]]
        return xs[keep], ys[keep], age[keep], active

    def _draw(self, rec, *, upto=None, transitions=None, bumps=None, interrupted=False) -> None:
        if self._live is None:
            return
        k, x, y, theta, v, w, bumper, active, _, _, values = rec
        extra = self._block[: upto + 1] if upto is not None else []
        tx, ty, age, tact = self._trail(extra, k)
        cov = self.coverage
        frame = FrameState(
            world=self.world,
            radius=self.radius,
            x=x,
            y=y,
            theta=theta,
            t=k * self.dt,
            duration=self.duration,
            active=self.names[active] if 0 <= active < len(self.names) else "",
            v=v,
            w=w,
            bumper=bumper,
            bumps=self._bumps if bumps is None else bumps,
            transitions=self._transitions if transitions is None else transitions,
            coverage=cov.grid.percent if cov is not None else None,
            speed=self.speed,
            title=f"{self.info.behavior} · seed {self.info.seed}",
            colors=self.colors,
            trail_x=tx,
            trail_y=ty,
            trail_age=age,
            trail_active=tact,
            recent=[label for kk, label in self._recent if kk <= k][-RECENT:],
            cleaned=cov.grid.cleaned if cov is not None else None,
            cell=cov.grid.cell if cov is not None else 0.01,
            interrupted=interrupted,
            variables=[
                (n, value_text(val)) for n, val in zip(self.info.variables, values, strict=True)
            ],
        )
        size = self.console.size
        self._live.update(render_frame(frame, size.width, size.height), refresh=True)
        self.frames += 1
