"""A JSONL trace read back is input: every bad line, however odd its JSON (nested deep, an
integer of thousands of digits, a key twice), is located diagnostics in the form
``FILE:LINE:COL: path: message``, never a traceback; a bad line reports all its mistakes
at once; a row's ``t`` is its step's, k·dt."""

from __future__ import annotations

import functools
import json
import re

import pytest
from click.testing import CliRunner
from roombactl.cli import main

HEADER = {
    "roombactl_trace": 1, "behavior": "x", "kind": "fsm", "file": "x.yaml", "world": "lab",
    "seed": 0, "dt": 0.5, "radius": 0.17, "steps": 3, "names": ["A"], "event_labels": [],
    "event_edges": [], "row_events": True,
}  # fmt: skip
TRAILER = '{"roombactl_trace_end": 1, "interrupted": false, "finished": false, "steps": 3, '
TRAILER += '"x": 3.0, "y": 2.0, "theta": 0.0}'
DIAGNOSTIC = re.compile(r"^.+:\d+:\d+: .+: .+$")  # FILE:LINE:COL: path: message


def row(k: int, x: str = "") -> str:
    """Row ``k`` as a trace writes it; ``x`` replaces the text of its x value."""
    return (
        f'{{"step": {k}, "t": {k * 0.5!r}, "x": {x or repr(1.0 + k)}, "y": 2.0, "theta": 0.0, '
        '"v": 0.5, "w": 0.0, "bumper": false, "active": "A"}'
    )


def column(line: str, key: str) -> int:
    """The column of ``key``'s first appearance in ``line``."""
    return line.index(f'"{key}"') + 1


def trace(tmp_path, lines: list[str]) -> str:
    path = tmp_path / "bad.jsonl"
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def errors(*args: str) -> list[str]:
    """The diagnostics of a command that must fail with exit 1 (no traceback). (CSV on
    standard output streams the rows before the bad line.)"""
    result = CliRunner().invoke(main, list(args))
    assert result.exit_code == 1 and isinstance(result.exception, SystemExit), result.output
    assert "Traceback" not in result.output and "sys.set_int_max_str_digits" not in result.output
    lines = result.stderr.splitlines()
    assert all(DIAGNOSTIC.match(line) and len(line) < 200 for line in lines), lines
    return lines


COMMANDS = {
    "trace": lambda path, tmp: ("trace", path),
    "trace csv": lambda path, tmp: ("trace", path, "--format", "csv"),
    "plot": lambda path, tmp: ("plot", path, "-o", str(tmp / "p.png")),
}


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_a_line_nested_too_deep_is_located_where_it_nests_past_64_levels(tmp_path, command):
    deep = "[" * 10_000 + "]" * 10_000  # (json alone: RecursionError)
    path = trace(tmp_path, [json.dumps(HEADER), row(0), deep, row(2), TRAILER])
    assert errors(*COMMANDS[command](path, tmp_path)) == [
        f"{path}:3:65: (file): bad JSON: nests deeper than 64 levels"
    ]
    assert not (tmp_path / "p.png").exists()
    # Inside a row, the key holding it names the mistake; 70 levels is refused too (json
    # reads it, but a behavior file may nest 64 levels at most).
    nested = row(1)[:-1] + ', "q": ' + '{"a": ' * 5 + "[" * 60 + "]" * 60 + "}" * 5 + "}"
    path = trace(tmp_path, [json.dumps(HEADER), row(0), nested, row(2), TRAILER])
    column = nested.index("[") + 59  # the 65th level: the row, 5 objects, the 59th array
    assert errors("trace", path) == [f"{path}:3:{column}: q: nests deeper than 64 levels"]


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_an_integer_of_5000_digits_is_too_large_and_shown_short(tmp_path, command):
    """Past Python's 4300 digits json raises a ValueError that advises a Python setting."""
    path = trace(tmp_path, [json.dumps(HEADER), row(0), row(1, x="1" * 5000), row(2), TRAILER])
    column = row(1).index('"x": ') + 6
    assert errors(*COMMANDS[command](path, tmp_path)) == [
        f"{path}:3:{column}: x: number 1111111111... (5000 digits) is too large"
    ]
    big_step = row(1).replace('"step": 1', '"step": -' + "4" * 5000)
    path = trace(tmp_path, [json.dumps(HEADER), row(0), big_step, row(2), TRAILER])
    assert errors("trace", path) == [
        f"{path}:3:10: step: number -4444444444... (5000 digits) is too large"
    ]


def test_an_integer_of_400_digits_is_out_of_range(tmp_path):
    """json reads it, but math.isfinite overflows on it (OverflowError)."""
    path = trace(tmp_path, [json.dumps(HEADER), row(0), row(1, x="7" * 400), row(2), TRAILER])
    column = row(1).index('"x"') + 1
    assert errors("trace", path) == [f"{path}:3:{column}: x: must be a finite number within ±1e+06"]
    header = json.dumps({**HEADER, "dt": 10**400})
    path = trace(tmp_path, [header, row(0), row(1), row(2), TRAILER])
    column = header.index('"dt"') + 1
    assert errors("trace", path) == [
        f"{path}:1:{column}: header.dt: must be a number of seconds in [1e-06, 10]"
    ]


def test_the_api_refuses_them_with_a_located_trace_error(tmp_path):
    from roombactl.sim import api
    from roombactl.sim.observe.files import TraceError

    deep = "[" * 10_000 + "]" * 10_000
    for bad in (deep, row(1, x="1" * 5000)):
        path = trace(tmp_path, [json.dumps(HEADER), row(0), bad, row(2), TRAILER])
        with pytest.raises(TraceError) as raised:
            api.plot_data_from_trace(path)
        assert str(raised.value).startswith(f"{path}:3:")


def test_a_bad_trailer_reports_all_its_mistakes(tmp_path):
    trailer = ('{"roombactl_trace_end": 1, "interrupted": "yes", "finished": 3, "steps": -4, '
               '"x": NaN, "y": 2.0, "theta": "a", "z": 1}')  # fmt: skip
    path = trace(tmp_path, [json.dumps(HEADER), row(0), row(1), row(2), trailer])
    at = functools.partial(column, trailer)
    assert errors("trace", path) == [
        f"{path}:5:{at('interrupted')}: trailer.interrupted: must be true or false",
        f"{path}:5:{at('finished')}: trailer.finished: must be true, false or null",
        f"{path}:5:{at('steps')}: trailer.steps: expected 3, the rows read",
        f"{path}:5:{at('x')}: trailer.x: must be a finite number within ±1e+06, or null",
        f"{path}:5:{at('theta')}: trailer.theta: must be a finite number within ±1e+12, or null",
        f"{path}:5:{at('z')}: trailer.z: unknown key 'z' (a trailer has roombactl_trace_end, "
        "interrupted, finished, steps, x, y, theta)",
    ]


def test_a_bad_header_reports_all_its_mistakes(tmp_path):
    header = json.dumps({**HEADER, "kind": "x", "dt": "fast", "names": []})
    path = trace(tmp_path, [header, row(0), row(1), row(2), TRAILER])
    at = functools.partial(column, header)
    assert errors("trace", path) == [
        f"{path}:1:{at('kind')}: header.kind: must be fsm or bt",
        f"{path}:1:{at('dt')}: header.dt: must be a number of seconds in [1e-06, 10]",
        f"{path}:1:{at('names')}: header.names: must be a non-empty list of strings",
    ]


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_a_row_whose_t_is_not_its_steps_is_refused(tmp_path, command):
    """docs/format.md: row k has t = k·dt."""
    late = row(1).replace('"t": 0.5', '"t": 99.0')
    path = trace(tmp_path, [json.dumps(HEADER), row(0), late, row(2), TRAILER])
    column = late.index('"t"') + 1
    assert errors(*COMMANDS[command](path, tmp_path)) == [
        f"{path}:3:{column}: t: expected 0.5 (row k has t = k·dt, dt 0.5)"
    ]


def test_a_row_reports_all_its_mistakes(tmp_path):
    bad = row(1).replace('"t": 0.5', '"t": 99.0').replace("false", "0")
    path = trace(tmp_path, [json.dumps(HEADER), row(0), bad, row(2), TRAILER])
    assert [line.split(": ")[1] for line in errors("trace", path)] == ["t", "bumper"]
    # A row missing keys says each of them (at the line's start: they are not there).
    path = trace(tmp_path, [json.dumps(HEADER), row(0), '{"step": 1, "t": 0.5}', TRAILER])
    assert [line.split(": ", 2)[1:] for line in errors("trace", path)][:2] == [
        ["x", "missing key 'x' (a row has step, t, x, y, theta, v, w, bumper, active)"],
        ["y", "missing key 'y' (a row has step, t, x, y, theta, v, w, bumper, active)"],
    ]


def test_a_variable_holding_something_else_than_a_number_is_refused(tmp_path):
    header = json.dumps({**HEADER, "variables": ["n"]})
    rows = [row(k)[:-1] + ', "n": 1}' for k in range(3)]
    rows[1] = rows[1].replace('"n": 1', '"n": [1]')
    path = trace(tmp_path, [header, *rows, TRAILER])
    column = rows[1].index('"n"') + 1
    assert errors("trace", path) == [
        f"{path}:3:{column}: n: a variable's value must be a number, true, false, null, "
        '"inf", "-inf" or "nan"'
    ]


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_a_key_twice_is_refused_at_the_second(tmp_path, command):
    """As a behavior file refuses it: json alone keeps the last value, silently."""
    twice = row(1).replace('"x": 2.0', '"x": 3.2, "x": 9')
    path = trace(tmp_path, [json.dumps(HEADER), row(0), twice, row(2), TRAILER])
    first, second = twice.index('"x"') + 1, twice.rindex('"x"') + 1
    assert errors(*COMMANDS[command](path, tmp_path)) == [
        f"{path}:3:{second}: x: duplicate key 'x' (first at 3:{first})"
    ]
    # In the header, and inside one of its objects (the same key in two objects is fine).
    world = {"name": "w", "room": {"width": 4, "height": 3}}
    header = json.dumps({**HEADER, "world_ref": world})
    header = header.replace('"height": 3', '"height": 3, "width": 5')
    path = trace(tmp_path, [header, row(0), row(1), row(2), TRAILER])
    first, second = header.index('"width"') + 1, header.rindex('"width"') + 1
    assert errors("trace", path) == [
        f"{path}:1:{second}: header.world_ref: duplicate key 'width' (first at 1:{first})"
    ]


def test_a_good_trace_still_replays(tmp_path):
    """(The checks above refuse nothing a trace writes: a float t of 0.1 steps is k·dt.)"""
    out = tmp_path / "good.jsonl"
    run = CliRunner().invoke(
        main, ["run", "behaviors/fsm.yaml", "--duration", "3", "--trace-out", str(out)]
    )
    assert run.exit_code == 0, run.output
    again = CliRunner().invoke(main, ["trace", str(out), "--format", "jsonl"])
    assert again.exit_code == 0 and again.output == out.read_text()
