"""`trace --vars` (and ``trace(variables=)``) beyond ``variables:``: a state's own
``on_enter`` variable, empty until its state is first entered, and the sensors the
behavior reads, as it saw them at each step; unknown names stay a one-line usage error.

The expectations are computed here independently of the trace's own code: the lab FSM's
``turn_time`` is its run's only random draw (``uniform(-2π, 2π)`` from the run's
``random.Random(seed)``), drawn each time Rotate is entered; a sensor equals what the
behavior copied from it, or the trace's own bumper column, or the extension's formula.
"""

from __future__ import annotations

import math
import random
from importlib.metadata import EntryPoint

import pytest
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.engine import library
from roombactl.engine.library import Sensor
from roombactl.sim.api import trace

LAB_FSM = "behaviors/fsm.yaml"
ANGULAR_SPEED = 0.5  # the lab FSM's constant: turn_time ~ uniform(±pi / ANGULAR_SPEED)

# An extension sensor (this module is importable by its name: pytest puts tests/ on
# sys.path), whose reading is a plain function of the pose the robot is at.
PROBE = Sensor("probe", "number", "x + 2y", lambda world, radius: lambda x, y, th: x + 2 * y)

WALL = """\
kind: bt
name: watch-wall
variables: {seen: 0.0}
robot: {sensors: [wall_distance]}
leaves:
  Arc:
    each_tick: {seen: wall_distance}
    drive: {linear: 0.5, angular: 0.25}
tree: {type: sequence, name: root, children: [Arc]}
"""


def test_turn_time_is_empty_until_rotate_then_each_entrys_draw():
    rows = trace(LAB_FSM, duration=120, variables=["turn_time"])
    rng = random.Random(0)  # the lab FSM's seed
    entries = [r.step for r in rows if r.active == "Rotate" and rows[r.step - 1].active != "Rotate"]
    assert len(entries) >= 2, "the run should rotate more than once"
    draws = [rng.uniform(-math.pi / ANGULAR_SPEED, math.pi / ANGULAR_SPEED) for _ in entries]
    expected: list[float | None] = [None] * len(rows)
    for n, k in enumerate(entries):
        expected[k:] = [draws[n]] * (len(rows) - k)  # kept after Rotate is left
    assert [r.turn_time for r in rows] == expected


def test_turn_time_in_csv_is_empty_before_rotate_and_the_table_renders(tmp_path):
    runner = CliRunner()
    args = ["trace", LAB_FSM, "--duration", "45", "--vars", "turn_time"]
    csv = runner.invoke(main, [*args, "--format", "csv"])
    assert csv.exit_code == 0, csv.output
    lines = csv.output.splitlines()
    assert lines[0].endswith(",active,turn_time")
    assert lines[1] == "0,0.0,3.2,2.4,0.0,0.5,0.0,false,MoveForward,"
    rotate = [line.split(",") for line in lines[1:] if line.split(",")[8] == "Rotate"]
    assert rotate and all(-2 * math.pi <= float(cells[9]) <= 2 * math.pi for cells in rotate)
    table = runner.invoke(main, args)
    assert table.exit_code == 0, table.output
    # The table's Rotate row shows the value, the start row nothing after its bumper dot.
    start = next(line for line in table.output.splitlines() if " start " in line)
    assert start.rstrip().endswith("·")
    entered = next(line for line in table.output.splitlines() if "→ Rotate" in line)
    assert float(entered.split()[-1]) == pytest.approx(float(rotate[0][9]), abs=5e-4)
    # A JSONL trace writes null before Rotate, and reads back.
    saved = tmp_path / "t.jsonl"
    assert runner.invoke(main, [*args, "--format", "jsonl", "-o", str(saved)]).exit_code == 0
    assert '"turn_time": null' in saved.read_text().splitlines()[1]
    back = runner.invoke(main, ["trace", str(saved)])
    assert back.exit_code == 0 and _rows(table.stdout)
    assert _rows(back.stdout) == _rows(table.stdout)


def _rows(table: str) -> list[str]:
    """A trace table's rows (each starts with its time), without title or warnings."""
    return [line for line in table.splitlines() if line[:9].strip().replace(".", "").isdigit()]


def test_the_bumper_is_a_column_not_traced_again(tmp_path):
    """--vars bumper repeated the column: a key twice in JSONL, which plot refused, and
    a row field named _9 (review 108)."""
    from roombactl.engine.inputs import InputError

    with pytest.raises(InputError, match="'bumper' is a column of every trace already"):
        trace(LAB_FSM, duration=1, variables=["bumper"])


def test_wall_distance_traced_is_what_the_behavior_read(write):
    rows = trace(write(WALL), duration=30, variables=["seen", "wall_distance"])
    assert [r.wall_distance for r in rows] == [r.seen for r in rows]
    assert sum(math.isfinite(r.wall_distance) for r in rows) > 100  # near a wall a while


def test_an_extension_sensor_is_traced_at_the_pose_it_read(write, extensions):
    group = library.SENSOR_GROUP
    extensions({group: [EntryPoint("probe", "test_trace_vars_locals:PROBE", group)]})
    path = write(
        "kind: fsm\nname: p\nrobot: {sensors: [probe]}\ninitial: A\n"
        "states: {A: {drive: {linear: 0.2 + 0 * probe, angular: 0.3}}}\n"
    )
    rows = trace(path, duration=2, variables=["probe"])
    assert [r.probe for r in rows] == [r.x + 2 * r.y for r in rows]


TWO_STATES = """\
kind: fsm
name: two
initial: A
states:
  A: {on_enter: {n: 1}, transitions: [{when: t > 0.1, to: B}]}
  B: {on_enter: {n: 2}, transitions: [{when: t > 0.1, to: A}]}
"""


@pytest.mark.parametrize(
    ("text", "name", "message"),
    [
        (
            None,
            "turn_tim",
            "--vars turn_tim: behaviors/fsm.yaml has no variable or sensor 'turn_tim' (did "
            "you mean 'turn_time'?); state variables: turn_time",
        ),
        (
            None,
            "bumper",
            "--vars bumper: 'bumper' is a column of every trace already (step, t, x, y, "
            "theta, v, w, bumper, active)",
        ),
        (
            None,
            "wall_distance",
            "--vars wall_distance: behaviors/fsm.yaml reads no sensor 'wall_distance', so "
            "the run does not simulate it",
        ),
        (
            TWO_STATES,  # two states' own n: two variables
            "n",
            "--vars n: 'n' is a variable of each of 2 states (A, B), so the name alone is "
            "ambiguous; to read one, give them different names",
        ),
    ],
)
def test_an_unknown_name_is_one_usage_line_listing_what_can_be_traced(write, text, name, message):
    path = LAB_FSM if text is None else write(text)
    got = CliRunner().invoke(main, ["trace", path, "--vars", name, "--duration", "1"])
    assert got.exit_code == 2
    errors = [line for line in got.output.splitlines() if line.startswith("Error:")]
    assert errors == [f"Error: {message}"]
    assert "Traceback" not in got.output


def test_without_vars_the_run_and_its_loop_are_unchanged():
    from roombactl.sim.api import generated_loop, prepare
    from roombactl.sim.runner import build_loop

    plain = trace(LAB_FSM, duration=45)
    watched = trace(LAB_FSM, duration=45, variables=["turn_time"])
    assert all(len(r) == 9 for r in plain)
    assert [tuple(r) for r in plain] == [tuple(r)[:9] for r in watched]
    csv = CliRunner().invoke(main, ["trace", LAB_FSM, "--duration", "0.05", "--format", "csv"])
    assert csv.stdout.splitlines()[:2] == [
        "step,t,x,y,theta,v,w,bumper,active",
        "0,0.0,3.2,2.4,0.0,0.5,0.0,false,MoveForward",
    ]
    # Only a watched loop copies anything per step (no cost without --vars).
    prepared = prepare(LAB_FSM)
    assert "VV[" not in generated_loop(prepared)
    compiled, world, robot = prepared.compiled(events=True), prepared.world, prepared.behavior.robot
    loop = build_loop(compiled, world, robot, trace=True, block=15)
    assert "VV[" not in loop and "entries[3] else None" not in loop


def test_a_state_variable_on_the_fast_engine_still_needs_python(tmp_path):
    pytest.importorskip("numba")
    out = str(tmp_path / "t.jsonl")
    args = ["run", LAB_FSM, "--vars", "turn_time", "--trace-out", out, "--engine", "fast"]
    got = CliRunner().invoke(main, [*args, "--duration", "1"])
    assert got.exit_code == 2
    assert "--engine fast: --vars needs the Python engine (use --engine python)" in got.output


def test_an_infinite_reading_in_jsonl_is_standard_json_and_reads_back(write, tmp_path):
    """A range sensor seeing no wall reads inf: JSON has no infinity, and Python's
    "Infinity" is refused by jq and JavaScript. It is written "inf" and read back as inf."""
    import json

    out = tmp_path / "wall.jsonl"
    behavior = write(WALL)
    args = ["--duration", "30", "--vars", "wall_distance", "--format", "jsonl", "-o", str(out)]
    result = CliRunner().invoke(main, ["trace", behavior, *args])
    assert result.exit_code == 0, result.output
    lines = out.read_text().splitlines()
    assert "Infinity" not in out.read_text() and '"wall_distance": "inf"' in out.read_text()

    def strict(token):  # what a standard JSON reader does with Infinity and NaN
        raise ValueError(token)

    rows = [json.loads(line, parse_constant=strict) for line in lines]
    readings = [r["wall_distance"] for r in rows if "wall_distance" in r]
    assert "inf" in readings and any(isinstance(v, float) for v in readings)
    again = CliRunner().invoke(main, ["trace", str(out), "--format", "csv"])
    assert again.exit_code == 0, again.output
    direct = trace(behavior, duration=30, variables=["wall_distance"])
    csv_values = [line.rsplit(",", 1)[1] for line in again.output.splitlines()[1:]]
    assert csv_values == [repr(r.wall_distance) for r in direct]
