"""Simulator rules: exact arc integration, command clamping, the lab wall rule, step order,
step count and reproducibility."""

from __future__ import annotations

import itertools
import math

from roombactl.sim.api import run, trace_records

DT = 1 / 60


def drive(write, linear, angular, extra=""):
    return write(
        f"kind: fsm\nname: d\ninitial: S\n{extra}"
        f"states:\n  S: {{drive: {{linear: {linear}, angular: {angular}}}}}\n"
    )


def test_straight_motion_formula(write):
    rows = trace_records(drive(write, 0.5, 0.0005), duration=2 * DT)
    (_, _, x0, y0, th0, v, w, _, _), (_, _, x1, y1, th1, *_) = rows
    assert x1 == x0 + v * DT * math.cos(th0 + w * DT / 2)
    assert y1 == y0 + v * DT * math.sin(th0 + w * DT / 2)
    assert th1 == th0 + w * DT


def test_arc_motion_formula(write):
    rows = trace_records(drive(write, 0.5, 1.5), duration=3 * DT)
    for (_, _, x0, y0, th0, v, w, _, _), (_, _, x1, y1, th1, *_) in itertools.pairwise(rows):
        assert x1 == x0 + (2 * v / w) * math.cos(th0 + w * DT / 2) * math.sin(w * DT / 2)
        assert y1 == y0 + (2 * v / w) * math.sin(th0 + w * DT / 2) * math.sin(w * DT / 2)
        assert th1 == th0 + w * DT


def test_commands_are_clamped(write):
    rows = trace_records(drive(write, 5, -9), duration=DT)
    assert rows[0][5:7] == (1.0, -2.0)
    limits = "robot: {max_linear_speed: 0.3, max_angular_speed: 0.7}\n"
    rows = trace_records(drive(write, 5, 9, limits), duration=DT)
    assert rows[0][5:7] == (0.3, 0.7)


def test_wall_clamps_position_sets_bumper_keeps_heading(write):
    path = drive(write, 1.0, 0, "robot: {start: {x: 6.2, y: 2.4, theta: 0}}\n")
    rows = trace_records(path, duration=30 * DT)
    assert rows[0][7] is False  # bumper is false at step 0
    first_bump = next(i for i, r in enumerate(rows) if r[7])
    # Step before: the move crossed x + r >= 6.4, so the position was clamped to 6.4 - r.
    assert rows[first_bump][2] == 6.4 - 0.17
    assert all(r[4] == 0.0 for r in rows)  # heading unchanged
    assert all(r[7] for r in rows[first_bump:])  # pinned: the bumper stays pressed
    assert run(path, duration=30 * DT).bumps == 1  # one rising edge


def test_corner_clamps_both_axes(write):
    path = drive(write, 1.0, 0, "robot: {start: {x: 0.3, y: 0.3, theta: -2.356194490192345}}\n")
    rows = trace_records(path, duration=20 * DT)
    assert (rows[-1][2], rows[-1][3]) == (0.17, 0.17)


def test_number_of_steps_is_rounded_duration_over_dt(write):
    path = drive(write, 0.1, 0)
    assert len(trace_records(path, duration=1.0)) == 60
    assert len(trace_records(path, duration=0.99)) == round(0.99 / DT)
    assert run(path).steps == 3600  # default duration: 60 s
    assert run(drive(write, 0.1, 0, "sim: {duration: 2, dt: 0.1}\n")).steps == 20


def test_same_seed_same_trace_other_seed_differs():
    a = trace_records("behaviors/fsm.yaml", duration=120, seed=5)
    b = trace_records("behaviors/fsm.yaml", duration=120, seed=5)
    c = trace_records("behaviors/fsm.yaml", duration=120, seed=6)
    assert a == b
    assert a != c


def test_runtime_error_is_reported_with_time_and_state(write):
    import pytest
    from roombactl.engine.errors import SimulationError

    path = write(
        "kind: fsm\nname: z\ninitial: S\nstates:\n"
        "  S: {drive: {linear: 1 / (t - 0.05), angular: 0}}\n"
    )
    with pytest.raises(SimulationError, match=r"in S: division by zero") as info:
        run(path, duration=1)
    # Located at the expression that raised, and carried as data.
    assert str(info.value).startswith(f"{path}:5:23: states.S.drive.linear: at t = ")
    error = info.value
    assert (error.diagnostic.line, error.diagnostic.col) == (5, 23)
    assert error.diagnostic.path == "states.S.drive.linear" and error.active == "S"
    assert error.time == pytest.approx(2 / 60)  # the drive sees t = dt on the first tick


def test_controller_errors_are_located_too_and_tracebacks_show_the_source(write):
    import linecache
    import traceback

    import pytest
    from roombactl.engine.errors import SimulationError
    from roombactl.engine.runtime import Controller
    from roombactl.engine.validate import validate_file

    path = write("kind: bt\nname: z\nleaves:\n  Go: {drive: {angular: 'sqrt(t - 1)'}}\ntree: Go\n")

    class Robot:
        bumper = False

        def set_velocity(self, linear, angular):
            pass

    controller = Controller(validate_file(path))
    with pytest.raises(SimulationError) as info:
        controller.tick(Robot(), 0.0)
    assert info.value.diagnostic.path == "leaves.Go.drive.angular"
    # The failing line is the generated code's (the library's sqrt raising under it), and
    # it reads back from linecache.
    frame = traceback.extract_tb(info.value.__context__.__traceback__)[-2]
    assert frame.filename == controller._filename and "fn_sqrt(t_Go - 1.0)" in frame.line
    assert linecache.getlines(controller._filename)


def test_a_behaviors_loop_is_compiled_once_for_all_its_runs(write):
    """Every run of a behavior in a world generates the same loop source: the CPython
    engine compiles it once (it cost each short run most of its time), the next runs reuse
    the code object, with their own results, and an edited behavior gets its own loop."""
    import pytest
    from roombactl.engine.compile import base
    from roombactl.sim.api import prepare

    path = write("kind: fsm\nname: z\ninitial: S\nstates:\n  S: {drive: {linear: 0.25}}\n")
    prepared = prepare(path)
    first = run(prepared, duration=1, seed=0)
    before = base._compiled.cache_info()
    again = run(prepared, duration=2, seed=3)
    after = base._compiled.cache_info()
    assert (after.hits, after.misses) == (before.hits + 1, before.misses)
    assert again.steps == 2 * first.steps and again.final_pose[0] > first.final_pose[0]
    faster = write("kind: fsm\nname: z\ninitial: S\nstates:\n  S: {drive: {linear: 0.5}}\n")
    moved = run(faster, duration=1, seed=0)
    assert base._compiled.cache_info().misses == before.misses + 1
    assert moved.final_pose[0] - 3.2 == pytest.approx(2 * (first.final_pose[0] - 3.2))


def test_a_command_that_is_not_a_number_stops_the_run(write):
    import pytest
    from roombactl.engine.errors import SimulationError

    path = write("kind: fsm\nname: n\ninitial: S\nstates:\n  S: {drive: {linear: time * inf}}\n")
    with pytest.raises(SimulationError, match="linear speed command is not a number"):
        run(path, duration=1)


def test_memory_stays_flat_without_a_trace():
    import tracemalloc

    def peak(duration: float) -> int:
        run("behaviors/fsm.yaml", duration=1)  # warm caches outside the measurement
        tracemalloc.start()
        run("behaviors/fsm.yaml", duration=duration)
        _, high = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        return high

    short, long = peak(10), peak(2000)  # 600 vs 120,000 steps
    assert long < short + 64_000, (short, long)


def test_controller_runs_a_behavior_against_any_robot():
    from roombactl.engine.runtime import Controller
    from roombactl.engine.validate import validate_file

    class Robot:
        bumper, x, y, theta = False, 0.0, 0.0, 0.0

        def set_velocity(self, linear, angular):
            self.command = (linear, angular)

    robot, controller = Robot(), Controller(validate_file("behaviors/fsm.yaml"))
    assert controller.tick(robot) == "MoveForward" and robot.command == (0.5, 0.0)
    robot.bumper = True
    assert controller.tick(robot) == "GoBack" and robot.command == (-0.1, 0.0)


def test_initial_on_enter_may_read_time_and_its_errors_are_reported(write):
    import pytest
    from roombactl.engine.errors import SimulationError

    reads_time = write(
        "kind: fsm\nname: a\ninitial: A\nstates:\n  A:\n    on_enter: {t0: time}\n"
        "    drive: {linear: t0, angular: 0}\n    transitions: [{when: time - t0 > 0.5, to: A}]\n"
    )
    result = run(reads_time, duration=2)
    assert result.entries[0] == 4  # entered at the start, then every 0.5 s
    fails = write(
        "kind: fsm\nname: b\ninitial: A\nstates:\n  A:\n    on_enter: {k: sqrt(x - 10)}\n"
    )
    with pytest.raises(
        SimulationError, match=r"step 0\), in A: sqrt\(-6.8\): the argument must not be negative"
    ):
        run(fails, duration=1)
