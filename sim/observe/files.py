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

A trace read back is input like any other: ``read_jsonl`` checks the header, every row and
the trailer, and stops at the first bad line with every mistake of that line, each as
``FILE:LINE:COL: path: message`` (TraceError). A line is JSON as ``json`` reads it, with
the limits a behavior file has too: no key twice in one object, nesting at most
``MAX_DEPTH`` levels, integers of at most Python's digits limit (4300).
"""

from __future__ import annotations

import csv
import json
import math
import re
import sys
from dataclasses import dataclass, field
from typing import IO, Any

from roombactl.engine.expressions import _digits
from roombactl.engine.loader import MAX_DEPTH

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
        return "".join(f", {key}: {_json_value(value)}" for key, value in pairs)


# A variable or sensor that is not a finite number (a range sensor seeing nothing reads
# inf) is written as a string: JSON has no infinity, and "Infinity", which Python's json
# writes and reads, is refused by other tools (jq, JavaScript's JSON.parse).
NON_FINITE = {"inf": math.inf, "-inf": -math.inf, "nan": math.nan}


def _json_value(value) -> str:
    if isinstance(value, float) and not math.isfinite(value):
        return '"nan"' if value != value else ('"inf"' if value > 0 else '"-inf"')
    return json.dumps(value)


def _events(events) -> str:
    """The events a step fired (indices into the header's event_labels), if any."""
    return f', "events": [{", ".join(map(str, events))}]' if events else ""


class TraceError(ValueError):
    """A JSONL trace that cannot be read back; ``str()`` is one ``FILE:LINE:COL: path:
    message`` line per mistake, all on ``line``: ``message`` at ``col`` (its path
    ``where``: a key, ``header.KEY``, ``trailer.KEY``; by default the file as a whole,
    errors.WHOLE_FILE) and each ``(col, where, message)`` of ``more``."""

    def __init__(
        self,
        path: str,
        line: int,
        col: int,
        message: str,
        *more: tuple[int, str, str],
        where: str = "",
    ) -> None:
        from roombactl.engine.errors import Diagnostic

        found = [(col, where, message), *more]
        self.diagnostics = [Diagnostic(path, line, c, w, m) for c, w, m in found]
        super().__init__("\n".join(d.render() for d in self.diagnostics))


def _line_error(path: str, number: int, found: list[tuple[int, str, str]]) -> TraceError:
    """Every mistake ``found`` (col, where, message) on one line, in reading order."""
    (col, where, message), *more = sorted(found, key=lambda place: place[0])
    return TraceError(path, number, col, message, *more, where=where)


# The tokens of a JSON line that tell its structure: strings, numbers, brackets, commas.
_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"|-?[0-9]+(?:\.[0-9]+)?(?:[eE][-+]?[0-9]+)?|[{}\[\],]')


@dataclass
class _Open:
    """An object or array being read: where it is, the keys it has (at their columns),
    and the key or index of the value being read in it."""

    path: tuple
    is_object: bool
    keys: dict[str, int] = field(default_factory=dict)
    at: str | int = 0
    key_next: bool = False  # (an object: after "{" or ",", a string is a key)


def _structure_problem(text: str, number: int) -> tuple[int, tuple, str] | None:
    """The first (col, JSON path, message) in the line ``text`` (line ``number``) that
    ``json`` cannot read or must not: a key twice in one object, nesting deeper than
    MAX_DEPTH, an integer longer than Python reads. (``text`` is JSON but for those.)"""
    stack: list[_Open] = []
    limit = sys.get_int_max_str_digits() or math.inf
    for token in _TOKEN.finditer(text):
        word, col = token.group(), token.start() + 1
        inside = stack[-1] if stack else None
        here = (*inside.path, inside.at) if inside else ()
        if word in ("{", "["):
            if len(stack) == MAX_DEPTH:
                return col, here, f"nests deeper than {MAX_DEPTH} levels"
            stack.append(_Open(here, word == "{", key_next=word == "{"))
        elif word in ("}", "]"):
            stack.pop()
        elif word == "," and inside:
            inside.key_next = inside.is_object
            if not inside.is_object:
                inside.at = int(inside.at) + 1
        elif word[0] != '"':
            digits = word.lstrip("-")
            if digits.isdigit() and len(digits) > limit:
                sign = word[: len(word) - len(digits)]  # ("-4444444444... (5000 digits)")
                return col, here, f"number {sign}{_digits(digits)} is too large"
        elif inside and inside.key_next:
            key, inside.key_next = json.loads(word), False
            if key in inside.keys:
                first = f"{number}:{inside.keys[key]}"
                return col, (*inside.path, key), f"duplicate key {key!r} (first at {first})"
            inside.keys[key], inside.at = col, key
    return None


_JSON = json.JSONDecoder()
_UNREAD = object()  # (a line json refused: no value)


def _parsed(path: str, number: int, text: str, *, header: bool = False) -> Any:
    """Line ``number`` read as JSON, or a TraceError located where it cannot be. JSON past
    ``json``'s own limits (nesting, digits) is refused where nesting past MAX_DEPTH is,
    and so is a key twice in an object (``json`` keeps the last value silently)."""
    value: Any = _UNREAD
    try:
        value = _JSON.decode(text)
    except json.JSONDecodeError as exc:
        what = "not a roombactl JSONL trace" if header else "bad JSON"
        raise TraceError(path, number, exc.colno, f"{what}: {exc.msg}") from None
    except (RecursionError, ValueError):  # (a ValueError: an integer of too many digits)
        pass
    # Every key is followed by a colon: as many colons as the object has keys, none of
    # them is there twice, and a line of few brackets cannot nest too deep.
    flat = type(value) is dict and text.count(":") == len(value)
    if flat and text.count("[") + text.count("{") <= MAX_DEPTH:
        return value  # (the usual line, read at json's speed)
    problem = _structure_problem(text, number)
    if problem is None and value is not _UNREAD:
        return value
    col, where, message = problem or (1, (), "cannot be read")
    # The top-level key, as every other mistake names it (the column says where inside).
    key = where[0] if where and isinstance(where[0], str) else ""
    if header:
        raise TraceError(path, number, col, message, where=f"header{'.' + key if key else ''}")
    if key:
        raise TraceError(path, number, col, message, where=key)
    raise TraceError(path, number, col, f"bad JSON: {message}")


def _number(value: Any) -> bool:
    """A finite number; an integer always is (however many digits: ``math.isfinite`` would
    overflow on one of 400, and compared with a bound it is out of range)."""
    if type(value) is float:  # (the usual case first: a row has six)
        return math.isfinite(value)
    return isinstance(value, int) and not isinstance(value, bool)


def _strings(value: Any) -> bool:
    return isinstance(value, list) and all(isinstance(v, str) for v in value)


def _header_problems(header: dict) -> list[tuple[str, str]]:
    """(key, problem) of everything wrong with a trace header."""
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
    edges = header.get("event_edges", [])
    good = isinstance(edges, list) and all(
        isinstance(e, list) and len(e) == 2 and all(isinstance(n, str) for n in e) for e in edges
    )
    checks.append(("event_edges", good, "must be a list of [from, to] pairs of names"))
    return [(key, problem) for key, ok, problem in checks if not ok]


def _row_problems(
    row: dict, expected: int, names: set[str], dt: float, variables: list[str]
) -> list[tuple[str, str]]:
    """(key, problem) of everything wrong with a row that has the right keys."""
    problems = []
    if row.get("step") != expected or isinstance(row.get("step"), bool):
        problems.append(
            ("step", f"expected step {expected} (steps are numbered 0, 1, 2, ... in order)")
        )
    for key, bound in (("t", math.inf), ("x", MAX_COORD), ("y", MAX_COORD),
                       ("theta", MAX_THETA), ("v", MAX_COORD), ("w", MAX_COORD)):  # fmt: skip
        value = row.get(key)
        if not (_number(value) and abs(value) <= bound):
            within = f" within ±{bound:g}" if bound < 1e300 else ""
            problems.append((key, f"must be a finite number{within}"))
        elif key == "t" and not _on_time(value, expected, dt):
            problems.append(("t", f"expected {expected * dt!r} (row k has t = k·dt, dt {dt!r})"))
    if not isinstance(row.get("bumper"), bool):
        problems.append(("bumper", "must be true or false"))
    if row.get("active") != "" and row.get("active") not in names:
        problems.append(("active", "must be one of the header's names (or empty)"))
    # (A variable is a number or true/false, or null before it has a value; "inf", "-inf"
    # or "nan" when it is not a finite number: docs/format.md.)
    for name in variables:
        value = row.get(name)
        if isinstance(value, str) and value in NON_FINITE:
            row[name] = NON_FINITE[value]
        elif not isinstance(value, int | float | None):
            problems.append((
                name,
                'a variable\'s value must be a number, true, false, null, "inf", "-inf" or "nan"',
            ))  # fmt: skip
    return problems


def _on_time(t: float, step: int, dt: float) -> bool:
    """Whether a row's ``t`` is its step's, k·dt, as every trace writes it (up to the last
    digits, for a trace written by hand or by another program)."""
    return math.isclose(t, step * dt, rel_tol=1e-9, abs_tol=1e-9 * dt)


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


def _keys_problems(row: dict, keys: list[str], optional: tuple[str, ...]) -> list[tuple[str, str]]:
    """(key, message) for every key a row lacks or has too many."""
    if len(row) == len(keys) and all(key in row for key in keys):
        return []  # (the usual row)
    has = f"(a row has {', '.join(keys)})"
    problems = [(key, f"missing key {key!r} {has}") for key in keys if key not in row]
    unknown = [key for key in row if key not in keys and key not in optional]
    return problems + [(key, f"unknown key {key!r} {has}") for key in unknown]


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


TRAILER_KEYS = (TRAILER_KEY, "interrupted", "finished", "steps", *POSE_KEYS)


def _trailer_problems(trailer: dict, header: dict, rows: int) -> list[tuple[str, str]]:
    """(key, problem) of everything wrong with a trailer after ``rows`` rows."""
    problems = [(key, f"unknown key {key!r} (a trailer has {', '.join(TRAILER_KEYS)})")
                for key in trailer if key not in TRAILER_KEYS]  # fmt: skip
    steps = trailer.get("steps")
    if steps != rows or isinstance(steps, bool):
        problems.append(("steps", f"expected {rows}, the rows read"))
    interrupted, finished = trailer.get("interrupted", False), trailer.get("finished")
    if not isinstance(interrupted, bool):
        problems.append(("interrupted", "must be true or false"))
    if finished not in (True, False, None):  # null: the trace does not say
        problems.append(("finished", "must be true, false or null"))
    for key, bound in zip(POSE_KEYS, (MAX_COORD, MAX_COORD, MAX_THETA), strict=True):
        value = trailer.get(key)
        if not (value is None or (_number(value) and abs(value) <= bound)):
            problems.append((key, f"must be a finite number within ±{bound:g}, or null"))
    if problems:
        return problems
    ended = trailer.get("interrupted", True) or finished
    if not ended and steps != header["steps"]:
        all_steps = counted(header["steps"], "step")
        return [("steps", f"a run neither finished nor interrupted has all its {all_steps}")]
    return []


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
        header = _parsed(path, 1, first, header=True)
    except TraceError:
        stream.close()
        raise
    if not isinstance(header, dict) or header.get("roombactl_trace") != 1:
        stream.close()
        raise TraceError(path, 1, 1, "not a roombactl JSONL trace (no header line)")
    problems = _header_problems(header)
    if problems:
        stream.close()
        found = [(_column(first, key), f"header.{key}", message) for key, message in problems]
        raise _line_error(path, 1, found)
    names = set(header["names"])
    variables = header.get("variables", [])
    keys = [*COLUMNS, *(variables if _strings(variables) else [])]  # (in the file's order)
    for key in ("interrupted", "finished", "steps_run", "final_pose"):  # the trailer's
        header.pop(key, None)
    optional = ("events",) if header.get("row_events") is True else ()
    labels = len(header.get("event_labels", []))
    dt = header["dt"]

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
                    row = _parsed(path, number, line)
                    if isinstance(row, dict) and TRAILER_KEY in row:
                        found = _trailer_problems(row, header, expected)
                        if found:
                            raise _line_error(path, number, [
                                (_column(line, key), f"trailer.{key}", message)
                                for key, message in found
                            ])  # fmt: skip
                        header.update(_ending(row))
                        ended = True
                        continue
                    if not isinstance(row, dict):
                        raise TraceError(
                            path, number, 1, f"expected an object of {', '.join(keys)}"
                        )
                    found = _keys_problems(row, keys, optional) or [
                        *_row_problems(row, expected, names, dt, keys[len(COLUMNS) :]),
                        *filter(None, [_events_problem(row, labels)]),
                    ]
                    if found:
                        raise _line_error(path, number, [
                            (_column(line, key), key, message) for key, message in found
                        ])  # fmt: skip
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
