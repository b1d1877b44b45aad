"""The live view's frames, rendered to strings without a terminal, and the progress bars'
silence off a terminal."""

from __future__ import annotations

import io
import json

import numpy as np
from click.testing import CliRunner
from rich.console import Console
from roombactl.cli import main
from roombactl.sim.api import prepare, run, trace_records
from roombactl.sim.observe.live import FrameState, LiveView, render_frame
from roombactl.sim.observe.progress import RunProgress, on_terminal
from roombactl.sim.runner import BlockState
from roombactl.sim.world import load_world

BRAILLE = range(0x2801, 0x2900)  # any braille pattern with at least one dot


def text_of(renderable, width=80, height=24) -> list[str]:
    out = io.StringIO()
    Console(file=out, width=width, height=height, color_system=None).print(renderable)
    return out.getvalue().splitlines()


def frame(**kw) -> FrameState:
    base = dict(
        world=load_world("lab"),
        radius=0.17,
        x=3.2,
        y=2.4,
        theta=0.0,
        t=12.5,
        duration=600,
        active="MoveInSpiral",
        v=0.5,
        w=1.25,
        bumper=False,
        bumps=3,
        transitions=7,
        coverage=18.25,
        speed=2,
        title="roomba-lab-fsm · seed 0",
        recent=["  3.00 t > MOVE_FORWARD_TIME → MoveInSpiral"],
    )
    base.update(kw)
    return FrameState(**base)


def map_dots(lines: list[str]) -> list[tuple[int, int]]:
    """(row, column) of every braille character inside the map panel, walls excluded."""
    inner = [line[1 : line.index("│", 1)] for line in lines[1:] if line.startswith("│")]
    inner = inner[1:-1]  # the top and bottom walls
    return [
        (r, c)
        for r, line in enumerate(inner)
        for c, ch in enumerate(line[1:-1])  # the left and right walls
        if ord(ch) in BRAILLE
    ]


def test_frame_fits_80x24_and_shows_the_panel():
    lines = text_of(render_frame(frame(), 80, 24))
    assert len(lines) <= 23  # never scrolls the terminal
    assert max(len(line) for line in lines) <= 80
    text = "\n".join(lines)
    for shown in ("roomba-lab-fsm · seed 0", "12.50 / 600 s", "×2", "MoveInSpiral", "+0.50 m/s",
                  "+1.25 rad/s", "free", "18.2 %", "transitions", "7", "MOVE_FORWARD_T"):  # fmt: skip
        assert shown in text, shown
    assert any(ord(ch) in BRAILLE for ch in text)
    pressed = "\n".join(text_of(render_frame(frame(bumper=True), 80, 24)))
    assert "PRESSED" in pressed


def test_robot_is_drawn_where_it_is():
    left = map_dots(text_of(render_frame(frame(x=0.6, y=0.6), 80, 24)))
    right = map_dots(text_of(render_frame(frame(x=5.8, y=4.2), 80, 24)))
    assert left and right
    # map rows grow downwards: y = 0.6 is near the bottom, x = 0.6 near the left
    assert min(r for r, _ in left) > 10 and max(c for _, c in left) < 10
    assert max(r for r, _ in right) < 6 and min(c for _, c in right) > 35


def test_trail_and_heading():
    xs = np.linspace(0.5, 5.9, 300)
    trail = frame(
        x=5.9, y=2.4, trail_x=xs, trail_y=np.full(300, 2.4), trail_age=np.linspace(30, 0, 300),
        trail_active=["MoveForward"] * 300, colors={"MoveForward": "#0072B2"},
    )  # fmt: skip
    dots = map_dots(text_of(render_frame(trail, 80, 24)))
    columns = {c for _, c in dots}
    assert len(columns) > 35  # the trail spans the room
    # heading: the robot facing up has dots above its centre row, facing down below
    up = map_dots(text_of(render_frame(frame(x=3.2, y=2.4, theta=np.pi / 2), 80, 24)))
    down = map_dots(text_of(render_frame(frame(x=3.2, y=2.4, theta=-np.pi / 2), 80, 24)))
    assert sum(r for r, _ in up) / len(up) < sum(r for r, _ in down) / len(down)


def test_frame_scales_with_the_terminal():
    small = text_of(render_frame(frame(), 80, 24), 80, 24)
    big = text_of(render_frame(frame(), 160, 50), 160, 50)
    assert len(big) > len(small) and len(big) <= 49
    assert max(len(line) for line in big) > 120


def test_obstacles_are_drawn():
    furnished = load_world("furnished-lab")
    empty = map_dots(text_of(render_frame(frame(), 80, 24)))
    full = map_dots(text_of(render_frame(frame(world=furnished), 80, 24)))
    assert len(full) > len(empty) + 10


def test_live_view_runs_a_simulation_without_a_tty():
    prepared = prepare("behaviors/fsm.yaml")
    out = io.StringIO()
    console = Console(file=out, width=80, height=24, force_terminal=True, color_system="truecolor")
    view = LiveView(prepared.world, 0.17, speed=1e5, duration=5, console=console)
    with view:
        result = run(prepared, duration=5, seed=0, sinks=[view], hook=view.hook, record_poses=True)
    assert result.steps == 300
    assert view.frames >= 1
    assert "roomba-lab-fsm" in out.getvalue()


def test_run_live_off_a_terminal_falls_back_to_the_summary():
    result = CliRunner().invoke(main, ["run", "behaviors/fsm.yaml", "--duration", "2", "--live"])
    assert result.exit_code == 0
    assert "--live needs a terminal" in result.stderr
    assert "coverage" in result.stdout


class FakeTTY(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bar_is_silent_off_a_terminal():
    stream = io.StringIO()
    assert not on_terminal(stream)
    bar = RunProgress(3600, delay=0.0, stream=stream)
    for done in range(0, 3601, 15):
        bar(BlockState(done=done))
    bar.close()
    assert stream.getvalue() == ""
    tty = FakeTTY()
    bar = RunProgress(3600, delay=0.0, stream=tty)
    for done in range(0, 3601, 15):
        bar(BlockState(done=done))
    bar.close()
    assert tty.getvalue() != ""


def test_cli_prints_no_progress_off_a_terminal():
    result = CliRunner().invoke(
        main, ["compare", "behaviors/fsm.yaml", "--seeds", "0-1", "--duration", "5", "--jobs", "1"]
    )
    assert result.exit_code == 0
    assert result.stderr == ""
    result = CliRunner().invoke(main, ["run", "behaviors/fsm.yaml", "--duration", "5"])
    assert result.stderr == ""


def test_live_view_colours_and_counts_match_the_summary():
    from roombactl.sim.observe.palette import OKABE_ITO

    prepared = prepare("behaviors/bt.yaml")
    console = Console(file=io.StringIO(), width=80, height=24, force_terminal=True)
    view = LiveView(prepared.world, 0.17, speed=1e6, duration=30, console=console)
    with view:
        result = run(prepared, duration=30, seed=1, sinks=[view], hook=view.hook, record_poses=True)
    assert view.colors["root/node1/MoveForward"] == OKABE_ITO[0]  # as in the pictures
    assert "root" not in view.colors  # composites are never active
    assert view._transitions == result.transitions
    assert view._bumps == result.bumps


def test_side_panel_shows_the_watched_variables():
    lines = "\n".join(text_of(render_frame(frame(variables=[("turns", "4"), ("on_wall", "true")]))))
    assert "turns" in lines and "on_wall" in lines and "true" in lines
    assert "on_wall" not in "\n".join(text_of(render_frame(frame())))


def test_live_view_reads_the_values_of_each_step(tmp_path):
    """`run --live --vars`: the panel shows a variable's value at the step it draws."""
    path = tmp_path / "count.yaml"
    path.write_text(COUNT)
    prepared = prepare(str(path))
    out = io.StringIO()
    console = Console(file=out, width=80, height=24, force_terminal=True, color_system=None)
    view = LiveView(prepared.world, 0.17, speed=1e5, duration=1, console=console)
    with view:
        run(prepared, duration=1, seed=0, sinks=[view], hook=view.hook, variables=["n"])
    panel = [line.split("│") for line in out.getvalue().splitlines()]
    shown = [cells[-2].split() for cells in panel if len(cells) > 2]
    shown = [cells[1] for cells in shown if cells[:1] == ["n"]]
    last = trace_records(str(path), duration=1, variables=["n"])[-1][9]
    assert last > 2 and shown[-1] == repr(last)  # the last frame: the last step's value
    assert len(set(shown)) > 1  # earlier frames showed earlier values


COUNT = (
    "kind: fsm\nname: count\nvariables: {n: 0}\ninitial: A\nstates:\n"
    "  A: {drive: {linear: 0.1}, transitions: [{when: t >= 0.05, to: B, do: {n: n + 1}}]}\n"
    "  B: {transitions: [{when: t >= 0.05, to: A}]}\n"
)


def test_run_vars_reach_the_trace_out_file(tmp_path):
    path, saved = tmp_path / "count.yaml", tmp_path / "run.jsonl"
    path.write_text(COUNT)
    runner = CliRunner()
    args = ["run", str(path), "--duration", "1", "--trace-out", str(saved), "--vars", "n"]
    assert runner.invoke(main, args).exit_code == 0
    rows = [json.loads(line) for line in saved.read_text().splitlines()]
    assert rows[0]["variables"] == ["n"]
    expected = trace_records(str(path), duration=1, variables=["n"])
    assert [r["n"] for r in rows[1:-1]] == [r[9] for r in expected]  # header, trailer
    bad = runner.invoke(main, [*args[:-1], "nn"])
    assert bad.exit_code == 2 and "did you mean 'n'?" in bad.output
    ignored = runner.invoke(main, ["run", str(path), "--duration", "1", "--vars", "n"])
    assert (
        ignored.exit_code == 0 and "--vars shows in --live and --trace-out only" in ignored.stderr
    )
