"""The trace table: one row per event (each transition fired or leaf finished, as the
compiled code records them, and each change of the active name, plus the first step and
the end), or one row every ``every`` seconds. Rendered with rich. A condition's outcome
is no event, and a leaf entered again right after it finished keeps the active name:
neither makes a row (README, ``roombactl trace``).

A row is a step: its time, the pose at its start (θ in radians, not wrapped) and the
command applied during it. The last row, ``end``, is where the run ended, at steps·dt:
the summary's final pose, with the last step's command and bumper."""

from __future__ import annotations

from dataclasses import dataclass, replace

from .records import RunEnd, Sink, TraceInfo, value_text


@dataclass
class Row:
    step: int
    t: float
    active: str
    event: str
    x: float
    y: float
    theta: float
    v: float
    w: float
    bumper: bool
    values: tuple = ()  # the --vars variables, in order


def stride(every: float, dt: float) -> int:
    """The steps between two rows of ``--every S`` (``every=``): every round(S/dt)-th step
    from t = 0, at least every step."""
    return max(1, round(every / dt))


class TableSink(Sink):
    def __init__(self, every: float | None = None) -> None:
        self.every = every
        self.rows: list[Row] = []
        self.last: Row | None = None
        self.previous = -2

    def start(self, info: TraceInfo) -> None:
        super().start(info)
        self.names, self.labels, self.dt = info.names, info.event_labels, info.dt
        self.values = info.values
        self.stride = stride(self.every, info.dt) if self.every else 0

    def step(self, k, x, y, theta, v, w, bumper, active, events) -> None:
        name = self.names[active] if active >= 0 else ""
        if self.stride:
            keep = k % self.stride == 0
            event = "; ".join(self.labels[e] for e in events)
        else:
            keep = bool(events) or active != self.previous or k == 0
            event = "; ".join(self.labels[e] for e in events)
            if not event and k > 0 and active != self.previous:
                event = f"→ {name}"
            if k == 0 and not event:
                event = "start"
        row = Row(k, k * self.dt, name, event, x, y, theta, v, w, bool(bumper), tuple(self.values))
        if keep:
            self.rows.append(row)
        self.last = row
        self.previous = active

    def finish(self, end: RunEnd) -> None:
        last = self.last
        if last is None:
            return
        if end.pose is not None:
            # Where the run ended (the summary's final pose), after its last step, with
            # the command and bumper reading of that step.
            x, y, theta = end.pose
            self.rows.append(replace(last, step=end.steps, t=end.steps * self.dt,
                                     event="end", x=x, y=y, theta=theta))  # fmt: skip
        elif not self.rows or self.rows[-1].step != last.step:  # an older trace: no pose
            if not self.stride:
                last.event = last.event or "end"
            self.rows.append(last)

    def render(self, title: str = ""):
        from rich import box
        from rich.table import Table
        from rich.text import Text

        kind = "leaf" if self.info.kind == "bt" else "state"
        table = Table(
            title=Text(title) if title else None, box=box.SIMPLE_HEAD, header_style="bold"
        )
        table.add_column("time", justify="right", no_wrap=True)
        table.add_column(kind, no_wrap=True, style="bold")
        table.add_column("event", no_wrap=True)
        for col in ("x", "y", "θ (rad)", "v", "w"):
            table.add_column(col, justify="right", no_wrap=True)
        table.add_column("bumper", justify="center")
        for name in self.info.variables:
            table.add_column(name, justify="right", no_wrap=True)
        whole = [
            all(_whole(r.values[i]) for r in self.rows) for i in range(len(self.info.variables))
        ]
        for r in self.rows:
            table.add_row(
                f"{r.t:.3f}",
                Text(r.active),  # names and labels from files are text, never markup
                Text(r.event),
                f"{r.x:.3f}",
                f"{r.y:.3f}",
                f"{r.theta:.3f}",
                f"{r.v:.3f}",
                f"{r.w:.3f}",
                "●" if r.bumper else "·",
                *(_short(value, w) for value, w in zip(r.values, whole, strict=True)),
            )
        return table


def replay_jsonl(header: dict, rows, sink: Sink) -> None:
    """Feed a JSONL trace read back from disk into a sink, as if it were running."""
    names = list(header["names"])
    index = {name: i for i, name in enumerate(names)}
    labels = list(header.get("event_labels", []))
    # A state change with exactly one transition between the two states is explained
    # by that transition; anything else is shown as a bare change.
    by_edge: dict[tuple[str, str], list[int]] = {}
    for i, edge in enumerate(header.get("event_edges", [])):
        by_edge.setdefault((edge[0], edge[1]), []).append(i)
    info = TraceInfo(
        behavior=header.get("behavior", "?"),
        kind=header.get("kind", "fsm"),
        file=header.get("file", ""),
        world=header.get("world", ""),
        seed=header.get("seed", 0),
        dt=float(header.get("dt", 1 / 60)),
        steps=int(header.get("steps", 0)),
        names=names,
        event_labels=labels,
        event_edges=[(edge[0], edge[1]) for edge in header.get("event_edges", [])],
        radius=float(header.get("radius", 0.17)),
        world_ref=header.get("world_ref"),
        variables=tuple(header.get("variables", [])),
        values=[0.0] * len(header.get("variables", [])),
        row_events=header.get("row_events") is True,  # else an older trace: inferred
    )  # everything the header holds: a replay written as JSONL keeps it
    sink.start(info)
    previous = None
    for row in rows:
        name = row["active"]
        events: tuple[int, ...] = ()
        if info.row_events:
            events = tuple(row.get("events", ()))
        elif previous is not None and name != previous:
            candidates = by_edge.get((previous, name), [])
            events = tuple(candidates) if len(candidates) == 1 else ()
        previous = name
        info.values[:] = [row[v] for v in info.variables]
        sink.step(row["step"], row["x"], row["y"], row["theta"], row["v"], row["w"],
                  row["bumper"], index.get(name, -1), events)  # fmt: skip
    sink.finish(_end(header))


def _end(header: dict) -> RunEnd:
    """How the replayed run ended, as the reader found it once the rows were read: from
    the trailer, or what an older complete trace (no trailer) says."""
    return RunEnd(
        steps=header["steps_run"],
        finished=header["finished"],
        interrupted=header["interrupted"],
        pose=header.get("final_pose"),
    )


def _short(value, whole: bool) -> str:
    """A variable's value in its column: true/false; a count (a column of whole numbers
    only, such as `laps: 0` that only ever adds 1) without decimals; else 3 decimals;
    nothing without a value (None: value_text)."""
    if isinstance(value, bool) or value is None:
        return value_text(value)
    return str(int(value)) if whole else f"{value:.3f}"


def _whole(value) -> bool:
    # Below 2**53 a whole float is an exact integer (int() also makes -0.0 a plain 0).
    # A missing value (None) says nothing about the column.
    return (
        isinstance(value, bool)
        or value is None
        or (float(value).is_integer() and abs(value) < 2**53)
    )
