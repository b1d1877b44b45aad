"""CSV and JSONL sinks: every step, streamed to a file as it happens.

Columns are exactly ``step,t,x,y,theta,v,w,bumper,active``. A JSONL trace starts with one
header line (behavior, seed, dt, names, event labels) so that ``roombactl trace run.jsonl``
can render it later; every other line is one step with exactly those keys.
"""

from __future__ import annotations

import csv
import json
from typing import IO

from .records import COLUMNS, Sink, TraceInfo, value_text


class CsvSink(Sink):
    def __init__(self, stream: IO[str]) -> None:
        self.stream = stream

    def start(self, info: TraceInfo) -> None:
        super().start(info)
        self.writer = csv.writer(self.stream, lineterminator="\n")
        self.writer.writerow((*COLUMNS, *info.variables))
        self.names, self.dt, self.values = info.names, info.dt, info.values

    def step(self, k, x, y, theta, v, w, bumper, active, events) -> None:
        self.writer.writerow(
            (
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
        )


class JsonlSink(Sink):
    def __init__(self, stream: IO[str]) -> None:
        self.stream = stream

    def start(self, info: TraceInfo) -> None:
        super().start(info)
        self.stream.write(json.dumps(info.header()) + "\n")
        self.names, self.dt, self.write = info.names, info.dt, self.stream.write
        self.keys = [json.dumps(name) for name in info.variables]
        self.values = info.values

    def step(self, k, x, y, theta, v, w, bumper, active, events) -> None:
        name = json.dumps(self.names[active] if active >= 0 else "")
        self.write(
            f'{{"step": {k}, "t": {k * self.dt!r}, "x": {x!r}, "y": {y!r}, "theta": {theta!r}, '
            f'"v": {v!r}, "w": {w!r}, "bumper": {"true" if bumper else "false"}, '
            f'"active": {name}{self._variables()}}}\n'
        )

    def _variables(self) -> str:
        return "".join(
            f", {key}: {json.dumps(value)}"
            for key, value in zip(self.keys, self.values, strict=True)
        )


def read_jsonl(path: str):
    """Read a JSONL trace back: (header, iterator of step dicts). Raises ValueError."""
    stream = open(path, encoding="utf-8")  # noqa: SIM115 - closed by the generator
    first = stream.readline()
    try:
        header = json.loads(first)
    except json.JSONDecodeError as exc:
        stream.close()
        raise ValueError(f"{path}:1:{exc.colno}: not a roombactl JSONL trace: {exc.msg}") from None
    if not isinstance(header, dict) or header.get("roombactl_trace") != 1:
        stream.close()
        raise ValueError(f"{path}:1:1: not a roombactl JSONL trace (no header line)")

    variables = header.get("variables", [])
    keys = {*COLUMNS, *(variables if isinstance(variables, list) else [])}

    def rows():
        with stream:
            for number, line in enumerate(stream, start=2):
                if not line.strip():
                    continue
                try:
                    row = json.loads(line)
                except json.JSONDecodeError as exc:
                    raise ValueError(f"{path}:{number}:{exc.colno}: bad JSON: {exc.msg}") from None
                if not isinstance(row, dict) or set(row) != keys:
                    raise ValueError(f"{path}:{number}:1: expected keys {', '.join(keys)}")
                yield row

    return header, rows()
