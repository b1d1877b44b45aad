"""CSV and JSONL sinks: every step, streamed to a file as it happens.

Columns are exactly ``step,t,x,y,theta,v,w,bumper,active``. A JSONL trace starts with one
header line (behavior, seed, dt, names, event labels, robot radius, world) so that
``roombactl trace run.jsonl`` and ``roombactl plot run.jsonl`` can use it later; every other
line is one step with exactly those keys, and ``"events": [i, ...]`` (indices into the
header's ``event_labels``) on a step that fired any (the header says ``"row_events": true``;
false in the replay of an older trace, whose rows name none).
The last line is a trailer: ``{"roombactl_trace_end": 1, "interrupted": false,
"finished": true, "steps": N, "x": ..., "y": ..., "theta": ...}``: whether Ctrl-C cut the
run short, whether a final state (or the tree's end) stopped it, the steps run, and the
pose after the last step. Older traces are read too: no ``events`` (a replay infers the
transitions from the states), and a trailer only when cut short, without ``finished`` or
pose. A replay writes the trailer every trace now has, with ``null`` for what its source
does not say: an older complete trace's is ``{"roombactl_trace_end": 1, "interrupted":
false, "finished": null, "steps": N, "x": null, "y": null, "theta": null}``.

A trace read back is input like any other: ``read_jsonl`` checks the header and every row
and reports the first problem as ``FILE:LINE:COL: message`` (TraceError).
"""

from __future__ import annotations

import csv
import json
import math
import re
from typing import IO, Any

from ..compare import counted
from .records import COLUMNS, RunEnd, Sink, TraceInfo, value_text

TRAILER_KEY = "roombactl_trace_end"
POSE_KEYS = ("x", "y", "theta")  # the trailer's final pose
# Ranges a trace's numbers must lie in (wider than any behavior file allows).
DT_RANGE = (1e-6, 10.0)  # seconds
RADIUS_RANGE = (1e-4, 10.0)  # metres
MAX_COORD = 1e6  # metres: |x|, |y|; and m/s, rad/s for |v|, |w|
MAX_THETA = 1e12  # radians (headings are not wrapped)
MAX_STEPS = 10**12


class CsvSink(Sink):
    def __init__(self, stream: IO[str]) -> None:
        self.stream = stream
        self.written = 0  # rows written so far (a run cut short says how many)

    def start(self, info: TraceInfo) -> None:
        super().start(info)
        self.writer = csv.writer(self.stream, lineterminator="\n")
        self.writer.writerow((*COLUMNS, *info.variables))
        self.names, self.dt, self.values = info.names, info.dt, info.values

    def step(self, k, x, y, theta, v, w, bumper, active, events) -> None:
        row = (
            k,
            repr(k * self.dt),
            repr(x),
            repr(y),
            repr(theta),
            repr(v),
            repr(w),
            "true" if bumper else "false",
            self.names[active] if active >= 0 else "",
            *(value_text(value) for value in self.values),
        )
        self.writer.writerow(row)
        self.written = k + 1


class JsonlSink(Sink):
    def __init__(self, stream: IO[str]) -> None:
        self.stream = stream
        self.written = 0

    def start(self, info: TraceInfo) -> None:
        super().start(info)
        self.stream.write(json.dumps(info.header()) + "\n")
        self.names, self.dt, self.write = info.names, info.dt, self.stream.write
        self.written = 0
        self.keys = [json.dumps(name) for name in info.variables]
        self.values = info.values
        # Events the rows did not record (an older trace replayed) are not written as if
        # they had been: a replay's inferred ones are a guess.
        self.events = _events if info.row_events else lambda events: ""

    def finish(self, end: RunEnd) -> None:
        """The trailer: how the run ended and where (a row holds its step's start pose);
        null where a replayed trace does not say."""
        pose = end.pose or (None, None, None)
        trailer = {TRAILER_KEY: 1, "interrupted": end.interrupted, "finished": end.finished,
                   "steps": self.written, **dict(zip(POSE_KEYS, pose, strict=True))}  # fmt: skip
        self.stream.write(json.dumps(trailer) + "\n")

    def step(self, k, x, y, theta, v, w, bumper, active, events) -> None:
        name = json.dumps(self.names[active] if active >= 0 else "")
        self.written = k + 1
        self.write(
            f'{{"step": {k}, "t": {k * self.dt!r}, "x": {x!r}, "y": {y!r}, "theta": {theta!r}, '
            f'"v": {v!r}, "w": {w!r}, "bumper": {"true" if bumper else "false"}, '
            f'"active": {name}{self._variables()}{self.events(events)}}}\n'
        )

    def _variables(self) -> str:
        """--vars: the variables' values after the nine keys."""
        pairs = zip(self.keys, self.values, strict=True)
        return "".join(f", {key}: {json.dumps(value)}" for key, value in pairs)


def _events(events) -> str:
    """The events a step fired (indices into the header's event_labels), if any."""
    return f', "events": [{", ".join(map(str, events))}]' if events else ""


class TraceError(ValueError):
    """A JSONL trace that cannot be read back; ``str()`` is ``FILE:LINE:COL: message``."""

    def __init__(self, path: str, line: int, col: int, message: str) -> None:
        from roombactl.engine.errors import Diagnostic

        super().__init__(Diagnostic(path, line, col, "", message).render())


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _strings(value: Any) -> bool:
    return isinstance(value, list) and all(isinstance(v, str) for v in value)


def _header_problem(header: dict) -> tuple[str, str] | None:
    """(key, problem) of the first thing wrong with a trace header, or None."""
    dt, radius, steps = header.get("dt"), header.get("radius", 0.17), header.get("steps")
    names = header.get("names")
    checks = [
        ("behavior", isinstance(header.get("behavior"), str), "must be a string"),
        ("kind", header.get("kind") in ("fsm", "bt"), "must be fsm or bt"),
        ("seed", isinstance(header.get("seed"), int) and not isinstance(header.get("seed"), bool)
         and header.get("seed") >= 0, "must be a whole number >= 0"),
        ("dt", _number(dt) and DT_RANGE[0] <= dt <= DT_RANGE[1],
         f"must be a number of seconds in [{DT_RANGE[0]:g}, {DT_RANGE[1]:g}]"),
        ("radius", _number(radius) and RADIUS_RANGE[0] <= radius <= RADIUS_RANGE[1],
         f"must be a number of metres in [{RADIUS_RANGE[0]:g}, {RADIUS_RANGE[1]:g}]"),
        ("steps", isinstance(steps, int) and not isinstance(steps, bool)
         and 0 <= steps <= MAX_STEPS, "must be a whole number >= 0"),
        ("names", _strings(names) and len(names) > 0, "must be a non-empty list of strings"),
        ("event_labels", _strings(header.get("event_labels", [])), "must be a list of strings"),
        ("world", isinstance(header.get("world", ""), str), "must be a string"),
        ("world_ref", header.get("world_ref") is None
         or isinstance(header.get("world_ref"), str | dict), "must name a world"),
        ("row_events", isinstance(header.get("row_events", False), bool),
         "must be true or false"),
    ]  # fmt: skip
    for key, ok, problem in checks:
        if not ok:
            return key, problem
    edges = header.get("event_edges", [])
    good = isinstance(edges, list) and all(
        isinstance(e, list) and len(e) == 2 and all(isinstance(n, str) for n in e) for e in edges
    )
    if not good:
        return "event_edges", "must be a list of [from, to] pairs of names"
    return None


def _row_problem(row: dict, expected: int, names: set[str]) -> tuple[str, str] | None:
    if row.get("step") != expected or isinstance(row.get("step"), bool):
        return "step", f"expected step {expected} (steps are numbered 0, 1, 2, ... in order)"
    for key, bound in (("t", math.inf), ("x", MAX_COORD), ("y", MAX_COORD),
                       ("theta", MAX_THETA), ("v", MAX_COORD), ("w", MAX_COORD)):  # fmt: skip
        value = row.get(key)
        if not (_number(value) and abs(value) <= bound):
            return key, "must be a finite number" + (f" within ±{bound:g}" if bound < 1e300 else "")
    if not isinstance(row.get("bumper"), bool):
        return "bumper", "must be true or false"
    if row.get("active") != "" and row.get("active") not in names:
        return "active", "must be one of the header's names (or empty)"
    return None


def _column(line: str, key: str) -> int:
    """Where ``key`` is written as a key (``"key":``), not as a value that spells it."""
    found = re.search(re.escape(json.dumps(key)) + r"\s*:", line)
    return found.start() + 1 if found else 1


def _decoded(path: str, number: int, raw: bytes) -> str:
    """Line ``number`` as text, or a TraceError at its first byte that is not UTF-8."""
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        col = len(raw[: exc.start].decode("utf-8")) + 1
        raise TraceError(path, number, col, f"not UTF-8 text: {exc.reason}") from None


def _keys_problem(row: dict, keys: list[str], optional: tuple[str, ...]) -> tuple[str, str] | None:
    """(key, message) for the first key a row lacks or has too many, in the file's order."""
    for key in keys:
        if key not in row:
            return "", f"missing key {key!r} (a row has {', '.join(keys)})"
    for key in row:
        if key not in keys and key not in optional:
            return key, f"unknown key {key!r} (a row has {', '.join(keys)})"
    return None


def _events_problem(row: dict, labels: int) -> tuple[str, str] | None:
    """A row's ``events``: a non-empty list of indices into the header's event_labels."""
    if "events" not in row:
        return None
    events = row["events"]
    good = (
        isinstance(events, list)
        and len(events) > 0
        and all(isinstance(e, int) and not isinstance(e, bool) and 0 <= e < labels for e in events)
    )
    if good:
        return None
    return "events", f"must be a non-empty list of event_labels indices (0 to {labels - 1})"


def _trailer_problem(trailer: dict, header: dict) -> tuple[str, str] | None:
    """(key, problem) of the first thing wrong with a trailer whose steps are right."""
    if not isinstance(trailer.get("interrupted", False), bool):
        return "interrupted", "must be true or false"
    if trailer.get("finished") not in (True, False, None):  # null: the trace does not say
        return "finished", "must be true, false or null"
    for key, bound in zip(POSE_KEYS, (MAX_COORD, MAX_COORD, MAX_THETA), strict=True):
        value = trailer.get(key)
        if not (value is None or (_number(value) and abs(value) <= bound)):
            return key, f"must be a finite number within ±{bound:g}, or null"
    ended = trailer.get("interrupted", True) or trailer.get("finished", False)
    if not ended and trailer["steps"] != header["steps"]:
        return "steps", (
            f"a run neither finished nor interrupted has all its {counted(header['steps'], 'step')}"
        )
    return None


def _ending(trailer: dict) -> dict:
    """What a trailer tells the header: interrupted (an older trailer always was),
    finished (None: not said, as by an older trailer), and the pose after the last step
    when it has one."""
    ending = {
        "interrupted": trailer.get("interrupted", True),
        "finished": trailer.get("finished"),
        "steps_run": trailer["steps"],
    }
    pose = tuple(trailer.get(key) for key in POSE_KEYS)
    if None not in pose:
        ending["final_pose"] = pose
    return ending


def read_jsonl(path: str):
    """Read a JSONL trace back: (header, iterator of step dicts), each checked as it is
    read. Raises TraceError (located). Once the rows have been read, the trailer sets
    ``header["interrupted"]``, ``header["finished"]``, ``header["steps_run"]`` and
    ``header["final_pose"]`` (None where the trace does not say; no final_pose without
    one). An older complete trace has no trailer: all its steps are there, so it reads
    as the trailer its replay writes, not interrupted, finished None, no pose."""
    from roombactl.engine.loader import file_problem

    problem = file_problem(path)
    if problem:  # a FIFO would wait forever for a writer
        raise TraceError(path, 0, 0, problem)
    try:
        # Bytes, decoded line by line: a text stream decodes ahead by blocks, so a bad
        # byte on line 4 was reported on line 1.
        stream = open(path, "rb")  # noqa: SIM115 - closed below
    except OSError as exc:
        raise TraceError(path, 0, 0, f"cannot read file: {exc.strerror or exc}") from None
    try:
        first = _decoded(path, 1, stream.readline(1_000_000))
    except OSError as exc:
        stream.close()
        raise TraceError(path, 1, 1, f"cannot read the trace: {exc.strerror or exc}") from None
    except TraceError:
        stream.close()
        raise
    try:
        header = json.loads(first)
    except json.JSONDecodeError as exc:
        stream.close()
        raise TraceError(path, 1, exc.colno, f"not a roombactl JSONL trace: {exc.msg}") from None
    if not isinstance(header, dict) or header.get("roombactl_trace") != 1:
        stream.close()
        raise TraceError(path, 1, 1, "not a roombactl JSONL trace (no header line)")
    problem = _header_problem(header)
    if problem:
        stream.close()
        key, message = problem
        raise TraceError(path, 1, _column(first, key), f"header: {key}: {message}")
    names = set(header["names"])
    variables = header.get("variables", [])
    keys = [*COLUMNS, *(variables if _strings(variables) else [])]  # (in the file's order)
    for key in ("interrupted", "finished", "steps_run", "final_pose"):  # the trailer's
        header.pop(key, None)
    optional = ("events",) if header.get("row_events") is True else ()
    labels = len(header.get("event_labels", []))

    def rows():
        expected, ended = 0, False
        number = 1
        with stream:
            try:
                for number, raw in enumerate(stream, start=2):
                    line = _decoded(path, number, raw)
                    if not line.strip():
                        continue
                    if ended:
                        raise TraceError(path, number, 1, "lines after the trailer")
                    try:
                        row = json.loads(line)
                    except json.JSONDecodeError as exc:
                        raise TraceError(path, number, exc.colno, f"bad JSON: {exc.msg}") from None
                    if isinstance(row, dict) and TRAILER_KEY in row:
                        if row.get("steps") != expected:
                            raise TraceError(path, number, _column(line, "steps"),
                                             f"trailer: steps: expected {expected}, the rows "
                                             "read")  # fmt: skip
                        trailer_problem = _trailer_problem(row, header)
                        if trailer_problem:
                            key, message = trailer_problem
                            raise TraceError(path, number, _column(line, key),
                                             f"trailer: {key}: {message}")  # fmt: skip
                        header.update(_ending(row))
                        ended = True
                        continue
                    if not isinstance(row, dict):
                        raise TraceError(
                            path, number, 1, f"expected an object of {', '.join(keys)}"
                        )
                    key_problem = _keys_problem(row, keys, optional)
                    if key_problem:
                        key, message = key_problem
                        raise TraceError(path, number, _column(line, key) if key else 1, message)
                    problem = _row_problem(row, expected, names) or _events_problem(row, labels)
                    if problem:
                        key, message = problem
                        raise TraceError(path, number, _column(line, key), f"{key}: {message}")
                    expected += 1
                    yield row
            except OSError as exc:
                raise TraceError(
                    path, number + 1, 1, f"cannot read the trace: {exc.strerror or exc}"
                ) from None
        if not ended and expected != header["steps"]:
            raise TraceError(
                path, number, 1,
                f"the trace ends after {expected} of its {counted(header['steps'], 'step')}, "
                "with no trailer: the file was cut short",
            )  # fmt: skip
        if not ended:  # an older complete trace
            header.update(_ending({TRAILER_KEY: 1, "interrupted": False, "steps": expected}))

    return header, rows()
