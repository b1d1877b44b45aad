"""Run diagnostics: behavior faults seen while a simulation runs, each with its time window.

- stuck: the bumper stays pressed for 2 s or more, or the robot stays within 1 cm for
  5 s while it is commanded to move: every pose sampled at a block end in the last 5 s
  is within 1 cm of the first of them (a robot that drives a circle and comes back is
  not stuck), and |v| was above min_command at every one of them;
- chattering: 5 or more transitions per simulated second, sustained for a second;
- restart-loop: a BT root that finishes on every tick for 1 s or more (two ticks at least);
- never-entered: states or leaves the run never entered.

never-entered is about the whole run (WHOLE_RUN): it has no time of its own, where the
others each have a window. Windows of one check that overlap or touch are one episode
(merged in ``finish``); an episode is "in" the states or leaves active at its block ends,
the one active at most of them first (its ``name``, and where it is located).

They cost nothing per step: the detector is a block hook (called every 0.25 s of
simulated time with the loop's counters) plus the entry counts the run keeps anyway.
Window ends are therefore known to the block (0.25 s); press starts are exact.
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from collections import Counter, deque
from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING

from roombactl.engine.errors import Diagnostic

if TYPE_CHECKING:
    from roombactl.engine.compose import Origin

    from .runner import BlockState, RunResult


# The faults that are about the whole run, not a window in it: their "start" and "end"
# are the run's, and no instant shows them (a spec's counterexample replays the whole run).
WHOLE_RUN = frozenset({"never-entered"})

MAX_NAMES = 3  # states or leaves an episode's message names (then "and N more")


@dataclass(frozen=True)
class Thresholds:
    """Every threshold, in seconds, metres and metres per second."""

    stuck_press: float = 2.0  # bumper held at least this long
    stuck_window: float = 5.0  # ... or moved less than stuck_distance in this long
    stuck_distance: float = 0.01
    min_command: float = 1e-3  # |v| above this is "commanded to move"
    chatter_rate: float = 5.0  # transitions per second ...
    chatter_window: float = 1.0  # ... measured over this window ...
    chatter_sustain: float = 1.0  # ... and holding for this long
    restart_loop: float = 1.0  # root finished on every tick for this long

    @classmethod
    def parse(cls, pairs) -> Thresholds:
        """From ``NAME=VALUE`` strings (``--threshold stuck_press=3``)."""
        known = {f.name for f in fields(cls)}
        values = {}
        for pair in pairs:
            name, _, value = pair.partition("=")
            name = name.strip().replace("-", "_")
            if name not in known:
                raise ValueError(f"unknown threshold {name!r}; known: {', '.join(sorted(known))}")
            try:
                number = float(value)
            except ValueError:
                raise ValueError(f"threshold {name} needs a number, got {value!r}") from None
            if not (number >= 0 and math.isfinite(number)):
                raise ValueError(f"threshold {name} must be a finite number >= 0")
            values[name] = number
        return cls(**values)


@dataclass
class _Window:
    check: str
    start: float
    end: float
    where: str
    detail: dict


def yaml_places(behavior) -> Callable[[str], Origin | None]:
    """Where each state or tree node a run names (by its name in traces: ``GoBack``,
    ``Clean/Spiral``, ``root/node1/MoveForward``) is written, included files and their
    chains too; None for a name of no state or node of the behavior's own (a machine
    leaf's states)."""
    from roombactl.engine.compose import origin

    places: dict[str, tuple] = {}

    def build() -> None:  # (on the first fault: most runs of a sweep have none)
        for s in behavior.fsm.states if behavior.fsm is not None else ():
            places[s.display] = (behavior.source, s.path)
            if s.tree is not None:  # a state's tree: its leaves are named below the state
                for n in s.tree.nodes():
                    places[f"{s.display}/{n.path}"] = (s.tree.source, n.yaml_path)
        places.update((n.path, (behavior.source, n.yaml_path)) for n in behavior.nodes())

    def place(name: str) -> Origin | None:
        if not places:
            build()
        found = places.get(name)
        return origin(*found) if found is not None else None

    return place


def item_kinds(behavior) -> Callable[[str], str]:
    """What each name a run can be active in is, as never-entered calls it: ``state`` (an
    FSM's, a machine leaf's: ``lab/GoBack``) or ``leaf`` (a tree's, a state's tree's too:
    ``Session/Cleaning/clean/escape/GoBack``), by the names the compiled code gives them
    (a state's tree's nodes below the state, a machine's states below its leaf)."""
    kinds: dict[str, str] = {}

    def build(behavior, prefix: str) -> None:
        for s in behavior.fsm.states if behavior.fsm is not None else ():
            kinds[prefix + s.display] = "state"
            if s.tree is not None:
                build(s.tree, f"{prefix}{s.display}/")
        for n in behavior.nodes():
            machine = n.params.get("machine")
            if machine is not None:
                build(machine, f"{prefix}{n.path}/")
            elif n.is_leaf:
                kinds[prefix + n.path] = "leaf"

    def kind(name: str) -> str:
        if not kinds:  # (on the first never-entered name: most runs have none)
            build(behavior, "")
        return kinds.get(name, "state" if behavior.kind == "fsm" else "leaf")

    return kind


def detector_for(behavior, compiled, diagnostics, places=None) -> RunDiagnostics | None:
    """The detector of a run asked for ``diagnostics`` (True, or its Thresholds), both
    engines alike; None when not asked. ``places``: the behavior's ``yaml_places``, made
    once for many runs (else made here)."""
    if not diagnostics:
        return None
    return RunDiagnostics(
        kind=behavior.kind,
        names=compiled.names,
        dt=behavior.dt,
        thresholds=diagnostics if isinstance(diagnostics, Thresholds) else None,
        places=places or yaml_places(behavior),
        kinds=item_kinds(behavior),
    )


class RunDiagnostics:
    """Block hook collecting run diagnostics; ``finish(result)`` returns them as dicts
    ``{check, message, start, end}`` (times in simulated seconds), with ``name``, the
    state or leaf it happened in when there is one, and ``located``: the one-line
    diagnostic ``FILE:LINE:COL: warning: PATH: message [check]`` at that state's or leaf's
    place in the YAML, when ``places`` (``yaml_places``) knows it. ``kinds``
    (``item_kinds``) says which a name is (else: every name a state in an FSM, a leaf in
    a tree)."""

    def __init__(
        self,
        *,
        kind: str,
        names: list[str],
        dt: float,
        thresholds: Thresholds | None = None,
        places: Callable[[str], Origin | None] | None = None,
        kinds: Callable[[str], str] | None = None,
    ) -> None:
        self.kind, self.names, self.dt = kind, names, dt
        self.places = places
        self.kinds = kinds or (lambda _name: "state" if kind == "fsm" else "leaf")
        th = self.th = thresholds or Thresholds()
        self.found: list[_Window] = []
        self.prev_done = 0
        # stuck: bumper
        self.press: _Window | None = None
        self.press_at = -1
        self.press_steps = th.stuck_press / dt
        # stuck: no motion, every pose sampled at block ends over the last stuck_window
        # within stuck_distance of the first, while commanded on every sample since
        self.poses: deque[tuple[int, float, float]] = deque()
        self.idle_at = 0  # last block end at which the robot was not commanded to move
        self.still_steps = round(th.stuck_window / dt)
        self.near2 = th.stuck_distance**2
        self.min_command = th.min_command
        self.still: _Window | None = None
        # the active state or leaf at every block end, which names an episode
        self.block_done: list[int] = []
        self.block_active: list[int] = []
        # chattering: the count at every block where it changed, over one rate window
        self.is_bt = kind == "bt"
        self.last_count = 0
        self.counts: deque[tuple[int, int]] = deque([(0, 0)])
        self.rate_steps = round(th.chatter_window / dt)
        self.hot: _Window | None = None
        # restart loop: the shortest window reported, restart_loop long and at least two
        # ticks (at dt = 1 s, one finish is a one-tick window of 1 s, not a loop)
        self.loop: _Window | None = None
        self.prev_finished = 0
        self.loop_span = max(th.restart_loop, 2 * dt)

    def where(self, active: int) -> str:
        return self.names[active] if 0 <= active < len(self.names) else ""

    def __call__(self, s: BlockState) -> None:
        # Called every 0.25 s of simulated time: the common case (no press, moving, no
        # new transition) touches a handful of attributes and returns.
        done, x, y = s.done, s.x, s.y
        self.block_done.append(done)
        self.block_active.append(s.active)
        if s.bumper or self.press is not None:
            self._bumper(s)
        poses = self.poses
        poses.append((done, x, y))
        start = done - self.still_steps
        if poses[0][0] < start and poses[1][0] <= start:
            poses.popleft()
        if not abs(s.v) > self.min_command:
            self.idle_at = done
        then, x0, y0 = poses[0]
        near2 = self.near2
        # The net displacement first: it rules out a moving robot at no extra cost; only
        # a robot back near where it was checks the poses between.
        if (
            then <= start
            and then >= self.idle_at
            and (x - x0) ** 2 + (y - y0) ** 2 < near2
            and all((px - x0) ** 2 + (py - y0) ** 2 < near2 for _, px, py in poses)
        ):
            self._stuck_still(s, then)
        elif self.still is not None:
            self._close_still()
        count = s.changes if self.is_bt else s.events
        if count != self.last_count or self.hot is not None:
            self._chatter(s, count)
        if self.is_bt:
            self._restart(s)
        self.prev_done = done
        return None

    # -- stuck ---------------------------------------------------------------------------
    def _bumper(self, s: BlockState) -> None:
        if self.press is not None and (not s.bumper or s.press_start != self.press_at):
            self.found.append(self.press)
            self.press = None
        if s.bumper and s.done - s.press_start >= self.press_steps - 1e-9:
            now = s.done * self.dt
            if self.press is None:
                self.press_at = s.press_start
                self.press = _Window(
                    "stuck", s.press_start * self.dt, now, self.where(s.active), {"press": True}
                )
            self.press.end = now

    def _stuck_still(self, s: BlockState, since: int) -> None:
        now = s.done * self.dt
        if self.still is None:
            self.still = _Window(
                "stuck", since * self.dt, now, self.where(s.active), {"press": False}
            )
        self.still.end = now

    def _close_still(self) -> None:
        assert self.still is not None
        self.found.append(self.still)
        self.still = None

    # -- chattering ------------------------------------------------------------------------
    def _chatter(self, s: BlockState, count: int) -> None:
        # FSM: transitions fired; BT: changes of the running leaf (a leaf that fails on
        # every tick without handing over is a restart loop, not chattering).
        done, counts = s.done, self.counts
        if count != self.last_count:
            counts.append((done, count))
            self.last_count = count
        while len(counts) > 1 and counts[1][0] <= done - self.rate_steps:
            counts.popleft()
        before = counts[0][1] if counts[0][0] <= done - self.rate_steps else 0
        window = self.rate_steps * self.dt
        rate = (count - before) / window
        hot = done >= self.rate_steps and rate >= self.th.chatter_rate
        if hot:
            now = done * self.dt
            if self.hot is None:
                start = (done - self.rate_steps) * self.dt
                self.hot = _Window("chattering", start, now, self.where(s.active), {"peak": rate})
            self.hot.end = now
            self.hot.detail["peak"] = max(self.hot.detail["peak"], rate)
        elif self.hot is not None:
            self._close_chatter()

    def _close_chatter(self) -> None:
        hot = self.hot
        assert hot is not None
        # Hot since its first full window: sustained once it stayed hot that much longer.
        if hot.end - (hot.start + self.th.chatter_window) >= self.th.chatter_sustain - 1e-9:
            self.found.append(hot)
        self.hot = None

    # -- restart loop --------------------------------------------------------------------
    def _restart(self, s: BlockState) -> None:
        steps = s.done - self.prev_done
        full = steps > 0 and s.root_finished - self.prev_finished == steps
        self.prev_finished = s.root_finished
        if full:
            now = s.done * self.dt
            if self.loop is None:
                self.loop = _Window(
                    "restart-loop", self.prev_done * self.dt, now, self.where(s.active), {}
                )
            self.loop.end = now
        elif self.loop is not None:
            self._close_loop()

    def _close_loop(self) -> None:
        loop = self.loop
        assert loop is not None
        if loop.end - loop.start >= self.loop_span - 1e-9:
            self.found.append(loop)
        self.loop = None

    # -- report ----------------------------------------------------------------------------
    def finish(self, result: RunResult) -> list[dict]:
        for open_window in (self.press, self.still):
            if open_window is not None:
                open_window.detail["open"] = True
                self.found.append(open_window)
        self.press = self.still = None
        if self.hot is not None:
            self._close_chatter()
        if self.loop is not None:
            self._close_loop()
        episodes = sorted(_merged(self.found), key=lambda w: (w.start, w.check))
        out = [self._render(w) for w in episodes]
        end = round(result.sim_time, 6)
        for i, name in enumerate(result.names):
            if result.is_leaf[i] and result.entries[i] == 0:
                found = {
                    "check": "never-entered",
                    "message": f"never entered: {self.kinds(name)} {name} (in {end:g} s)",
                    "name": name,
                    "start": 0.0,
                    "end": end,
                }
                out.append(self._located(found))
        return out

    def _located(self, found: dict) -> dict:
        """``found`` with its one-line located form, where its state or leaf is known."""
        at = self.places(found["name"]) if self.places and found.get("name") else None
        if at is not None:
            line = Diagnostic(
                at.file, at.line, at.col, at.text, found["message"], "warning",
                found["check"], at.chain,
            )  # fmt: skip
            found["located"] = line.render()
        return found

    def _names(self, w: _Window) -> list[str]:
        """The states or leaves active at the block ends of ``w`` (its start's too), the
        one active at most of them first (ties: the first seen)."""
        dones = self.block_done
        lo = bisect_left(dones, round(w.start / self.dt))
        hi = bisect_right(dones, round(w.end / self.dt))
        seen = Counter(self.where(a) for a in self.block_active[lo:hi])
        names = [name for name, _ in seen.most_common() if name]
        return names or ([w.where] if w.where else [])

    def _render(self, w: _Window) -> dict:
        th, span = self.th, f"t = {w.start:.2f}–{w.end:.2f} s"
        names = self._names(w)
        shown = ", ".join(names[:MAX_NAMES])
        if len(names) > MAX_NAMES:
            shown += f" and {len(names) - MAX_NAMES} more"
        where = f" in {shown}" if names else ""
        still = " (still at the end of the run)" if w.detail.get("open") else ""
        if w.check == "stuck" and w.detail["press"]:
            text = f"stuck{where}: bumper pressed for {w.end - w.start:.2f} s{still}"
        elif w.check == "stuck":
            text = (
                f"stuck{where}: stayed within {100 * th.stuck_distance:g} cm for "
                f"{th.stuck_window:g} s while commanded to move, for {w.end - w.start:.2f} s"
                f"{still}"
            )
        elif w.check == "chattering":
            text = (
                f"chattering{where}: {th.chatter_rate:g} or more transitions per second "
                f"(up to {w.detail['peak']:.1f}/s) for {w.end - w.start:.2f} s"
            )
        else:
            span_s = w.end - w.start
            text = f"restart loop{where}: the root finished on every tick for {span_s:.2f} s"
        found = {
            "check": w.check,
            "message": f"{text}, {span}",
            **({"name": names[0]} if names else {}),
            "start": round(w.start, 6),
            "end": round(w.end, 6),
        }
        return self._located(found)


def _merged(windows: list[_Window]) -> list[_Window]:
    """``windows`` with those of one check (and, stuck, one kind: press or still) that
    overlap or touch made one episode: a window reopened before the last one of its kind
    ended (the still window slides over poses the last one saw; chattering's measures the
    second before it opens) is the same fault going on."""
    out: list[_Window] = []
    last: dict[tuple, _Window] = {}
    for w in sorted(windows, key=lambda w: w.start):
        kind = (w.check, w.detail.get("press"))
        before = last.get(kind)
        if before is not None and w.start <= before.end + 1e-9:
            before.end = max(before.end, w.end)
            if w.detail.get("open"):
                before.detail["open"] = True
            if "peak" in w.detail:
                before.detail["peak"] = max(before.detail["peak"], w.detail["peak"])
            continue
        last[kind] = w
        out.append(w)
    return out


def chain_hooks(*hooks):
    """One block hook calling several; stops the run if any asks to."""
    live = [h for h in hooks if h is not None]
    if not live:
        return None
    if len(live) == 1:
        return live[0]

    def hook(state: BlockState) -> bool:
        stop = False
        for h in live:
            stop = bool(h(state)) or stop
        return stop

    return hook
