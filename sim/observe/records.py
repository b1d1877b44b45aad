"""One trace record per simulation step, and the fan-out that feeds several sinks."""

from __future__ import annotations

from dataclasses import dataclass, field

COLUMNS = ("step", "t", "x", "y", "theta", "v", "w", "bumper", "active")


@dataclass(frozen=True)
class TraceInfo:
    """What sinks need to know about the run besides the records themselves."""

    behavior: str
    kind: str
    file: str
    world: str
    seed: int
    dt: float
    steps: int
    names: list[str]
    event_labels: list[str]
    event_edges: list[tuple[str, str]] = field(default_factory=list)
    radius: float = 0.17  # the robot's, so that a saved trace can be drawn to scale
    # How to load the world again: a shipped name, a world file's path, or the behavior's
    # inline world mapping (so that a trace of any run can be re-plotted).
    world_ref: object = None
    # Behavior variables shown after the nine columns (--vars), and their values at the
    # step being emitted: the loop refreshes this list before every step it emits.
    variables: tuple[str, ...] = ()
    values: list = field(default_factory=list)
    # Whether the rows name the events they fired: a run's always do; a replay copies its
    # source's fact, and an older trace's rows name none (its replay infers them).
    row_events: bool = True

    def header(self) -> dict:
        return {
            "roombactl_trace": 1,
            "behavior": self.behavior,
            "kind": self.kind,
            "file": self.file,
            "world": self.world,
            "seed": self.seed,
            "dt": self.dt,
            "radius": self.radius,
            "steps": self.steps,
            "names": self.names,
            "event_labels": self.event_labels,
            "event_edges": [list(edge) for edge in self.event_edges],
            **({"variables": list(self.variables)} if self.variables else {}),
            **({"world_ref": self.world_ref} if self.world_ref is not None else {}),
            "row_events": self.row_events,
        }


@dataclass(frozen=True)
class RunEnd:
    """How a run ended, for the sinks' ``finish``: the steps it ran, whether a final state
    (or the tree's end) stopped it or Ctrl-C did, and the pose after its last step (the
    summary's final pose; a step's row holds the pose at its start). A replay copies what
    its trace says: ``finished`` and ``pose`` are None where it does not (an older trace)."""

    steps: int
    finished: bool | None = False
    interrupted: bool = False
    pose: tuple[float, float, float] | None = None

    @classmethod
    def of(cls, result) -> RunEnd:
        """A RunResult's end."""
        return cls(result.steps, result.finished is not None, result.interrupted,
                   tuple(result.final_pose))  # fmt: skip


def value_text(value) -> str:
    """A variable's value in CSV and tables: true/false, or the number's repr; nothing
    where it has no value yet (None: a state's own variable before its state is first
    entered), as the active column shows nothing while nothing is active."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)


class Sink:
    """Receives ``step(k, x, y, theta, v, w, bumper, active, events)`` for every step."""

    def start(self, info: TraceInfo) -> None:
        self.info = info

    def step(self, k, x, y, theta, v, w, bumper, active, events) -> None:  # pragma: no cover
        raise NotImplementedError

    def finish(self, end: RunEnd) -> None:
        """The run (or the replayed trace) is over; ``end`` says how."""


def fan_out(sinks: list[Sink]):
    """One callable for the loop, whatever the number of sinks."""
    if len(sinks) == 1:
        return sinks[0].step
    steps = [s.step for s in sinks]

    def emit(*record) -> None:
        for step in steps:
            step(*record)

    return emit
