"""Behavior-tree rules: memory composites resume their running child and hand over within
the tick; finished composites forget their position; reactive composites halt the child
they switch away from; decorators transform outcomes."""

from __future__ import annotations

from roombactl.sim.api import run, trace_records

DT = 1 / 60


def bt(tree: str, leaves: str = "") -> str:
    return f"kind: bt\nname: t\nrobot: {{max_linear_speed: 100}}\nleaves:\n{leaves}tree:\n{tree}"


LEAVES = """\
  Quick: {drive: {linear: 1}, success: true}
  Short: {drive: {linear: 2}, success: t > 0.02}
  Long: {drive: {linear: t}, success: t > 100}
"""


def names(rows):
    return [r[8].rsplit("/", 1)[-1] for r in rows]


def entries(result, leaf):
    return sum(e for n, e in zip(result.names, result.entries, strict=True) if n.endswith(leaf))


def test_sequence_hands_over_within_the_same_tick(write):
    path = write(bt("  {type: sequence, name: s, children: [Quick, Long]}\n", LEAVES))
    rows = trace_records(path, duration=3 * DT)
    # Quick succeeds at once, so Long is entered and drives in tick 0 already.
    assert names(rows) == ["Long"] * 3
    assert [r[5] for r in rows] == [0.0, DT, DT + DT]


def test_memory_sequence_resumes_running_child_and_restarts(write):
    path = write(
        bt(
            "  {type: sequence, name: s, children: [Short, Short2]}\n",
            LEAVES + "  Short2: {drive: {linear: 3}, success: t > 0.02}\n",
        )
    )
    rows = trace_records(path, duration=9 * DT)
    # Short runs 2 ticks, succeeds on the 3rd and hands over to Short2 (same tick);
    # Short2 succeeds on its 3rd tick, so does the sequence; the next tick restarts Short.
    assert names(rows) == [
        "Short",
        "Short",
        "Short2",
        "Short2",
        "Short2",
        "Short",
        "Short",
        "Short2",
        "Short2",
    ]
    result = run(path, duration=9 * DT)
    assert entries(result, "/Short") == 2 and entries(result, "/Short2") == 2


def test_selector_moves_on_failure_and_remembers(write):
    leaves = LEAVES + "  Fail: {drive: {linear: 5}, failure: true}\n"
    path = write(bt("  {type: selector, name: s, children: [Fail, Long]}\n", leaves))
    rows = trace_records(path, duration=4 * DT)
    assert names(rows) == ["Long"] * 4
    result = run(path, duration=4 * DT)
    assert entries(result, "/Fail") == 1  # memory: Fail is not re-ticked while Long runs


def test_leaf_checks_failure_before_success(write):
    leaves = "  Both: {drive: {linear: 1}, failure: true, success: true}\n"
    tree = "  {type: selector, name: s, children: [{type: inverter, child: Both}, Long]}\n"
    path = write(bt(tree, leaves + LEAVES))
    # Both fails -> inverter succeeds -> selector succeeds: Long never runs.
    assert set(names(trace_records(path, duration=3 * DT))) == {"Both"}


def test_tick_without_a_running_leaf_keeps_command(write):
    leaves = "  Go: {drive: {linear: 0.5, angular: 0.25}, success: t > 0.01}\n"
    path = write(bt("  {type: sequence, name: s, children: [Go]}\n", leaves))
    rows = trace_records(path, duration=4 * DT)
    # tick 0 drives; tick 1 Go succeeds (no drive, command kept); tick 2 restarts.
    assert all((r[5], r[6]) == (0.5, 0.25) for r in rows)


REACTIVE = """\
  type: {kind}
  name: r
  children:
    - {{type: condition, name: Window, when: time < 0.05 or time > 0.1}}
    - Long
"""


def test_reactive_sequence_halts_running_child(write):
    path = write(bt(REACTIVE.format(kind="reactive_sequence"), LEAVES))
    rows = trace_records(path, duration=12 * DT)
    result = run(path, duration=12 * DT)
    assert entries(result, "/Long") == 2  # halted while the window was closed, re-entered
    speeds = [r[5] for r in rows if r[8].endswith("Long")]
    assert speeds[0] == 0.0 and 0.0 in speeds[1:]  # its timer restarted from 0


def test_memory_sequence_does_not_recheck_condition(write):
    path = write(bt(REACTIVE.format(kind="sequence"), LEAVES))
    result = run(path, duration=12 * DT)
    assert entries(result, "/Long") == 1
    assert entries(result, "/Window") == 1


def test_reactive_selector_preempts_lower_priority_child(write):
    tree = """\
  type: reactive_selector
  name: r
  children:
    - type: sequence
      name: urgent
      children: [{type: condition, name: Late, when: time > 0.05}, Short]
    - Long
"""
    path = write(bt(tree, LEAVES))
    rows = trace_records(path, duration=8 * DT)
    assert names(rows)[:3] == ["Long", "Long", "Long"]
    assert "Short" in names(rows)


def test_decorators(write):
    leaves = LEAVES + "  Fail: {drive: {linear: 5}, failure: true}\n"
    cases = {
        "{type: force_success, child: Fail}": "Long",  # failure turned success: seq goes on
        "{type: force_failure, child: Quick}": None,  # success turned failure: seq stops
        "{type: inverter, child: Fail}": "Long",
    }
    for decorated, expected in cases.items():
        path = write(bt(f"  {{type: sequence, name: s, children: [{decorated}, Long]}}\n", leaves))
        got = set(names(trace_records(path, duration=3 * DT)))
        assert (expected in got) if expected else ("Long" not in got), decorated


def test_repeat_runs_child_n_times(write):
    tree = "  {type: sequence, name: s, children: [{type: repeat, n: 3, child: Short}, Long]}\n"
    path = write(bt(tree, LEAVES))
    result = run(path, duration=12 * DT)
    assert entries(result, "/Short") == 3 and entries(result, "/Long") == 1


def test_retry_retries_failures(write):
    leaves = LEAVES + "  Flaky: {drive: {linear: 1}, failure: t > 0.02}\n"
    tree = "  {type: selector, name: s, children: [{type: retry, n: 2, child: Flaky}, Long]}\n"
    result = run(write(bt(tree, leaves)), duration=12 * DT)
    assert entries(result, "/Flaky") == 2 and entries(result, "/Long") == 1


def test_timeout_fails_and_halts_child(write):
    timeout = "{type: timeout, seconds: 0.05, child: Long}"
    tree = f"  {{type: selector, name: s, children: [{timeout}, Short]}}\n"
    path = write(bt(tree, LEAVES))
    rows = trace_records(path, duration=8 * DT)
    assert names(rows)[:3] == ["Long"] * 3
    assert "Short" in names(rows)


def test_condition_leaf(write):
    tree = (
        "  {type: %s, name: s, children: [{type: condition, name: C, when: time > 0.03}, Long]}\n"
    )
    rows = trace_records(write(bt(tree % "reactive_selector", LEAVES)), duration=4 * DT)
    assert names(rows) == ["Long", "Long", "C", "C"]  # C fails, then succeeds from t = 0.033
    rows = trace_records(write(bt(tree % "selector", LEAVES)), duration=4 * DT)
    assert names(rows) == ["Long"] * 4  # a memory selector never looks back at C


def test_timeout_counts_whole_ticks(write):
    # 0.1 s at dt = 1/60 is 6 ticks; a float sum of dt would only cross 0.1 after 7.
    tree = "  {type: selector, name: s, children: [{type: timeout, seconds: 0.1, child: Long}, Short]}\n"
    rows = trace_records(write(bt(tree, LEAVES)), duration=12 * DT)
    assert names(rows)[:7] == ["Long"] * 6 + ["Short"]  # 7th tick: timeout, selector goes on
    assert names(rows)[7:10] == ["Short", "Short", "Long"]  # Short done: the tree restarts
    result = run(write(bt(tree, LEAVES)), duration=12 * DT)
    assert entries(result, "/Long") == 2  # halted by the timeout, entered afresh after


def test_reactive_halt_reenters_with_fresh_timer_and_on_enter(write):
    leaves = (
        LEAVES
        + "  Counted: {on_enter: {speed: 'uniform(0, 1)'}, drive: {linear: speed}, success: t > 100}\n"
    )
    path = write(bt(REACTIVE.format(kind="reactive_sequence").replace("Long", "Counted"), leaves))
    rows = trace_records(path, duration=12 * DT, seed=4)
    import random

    rng = random.Random(4)
    first, second = rng.uniform(0, 1), rng.uniform(0, 1)
    speeds = [r[5] for r in rows if r[8].endswith("Counted")]
    assert speeds[0] == first and speeds[-1] == second  # halted, then entered afresh


def test_on_enter_drive_commands_even_when_the_leaf_finishes_at_once(write):
    # Turn's on_enter drive runs before its checks: it succeeds on its entry tick, yet the
    # robot turns for that tick (the report's Rotate with a negative turn time).
    leaves = (
        "  Back: {on_enter: {drive: {linear: -0.1}}, success: t > 0.02}\n"
        "  Turn: {on_enter: {drive: {angular: 0.5}}, success: true}\n"
    )
    path = write(bt("  {type: sequence, name: s, children: [Back, Turn]}\n", leaves))
    rows = trace_records(path, duration=5 * DT)
    # Back: entered tick 0 (checks see 0, dt, 2dt > 0.02 on tick 2), then Turn on tick 2;
    # tick 3 restarts the sequence: Back is entered again and re-commands.
    assert names(rows) == ["Back", "Back", "Turn", "Back", "Back"]
    assert [(r[5], r[6]) for r in rows] == [(-0.1, 0.0)] * 2 + [(0.0, 0.5)] + [(-0.1, 0.0)] * 2


def test_on_enter_drive_runs_before_the_per_tick_drive(write):
    # Same tick: on_enter's command first, then, if the leaf runs, its drive replaces it.
    leaves = "  Ramp: {on_enter: {drive: {linear: 9}}, drive: {linear: t}, success: t > 100}\n"
    rows = trace_records(write(bt("  Ramp\n", leaves)), duration=3 * DT)
    assert [r[5] for r in rows] == [0.0, DT, DT + DT]


def test_on_enter_drive_of_a_failing_leaf_is_applied_every_restart(write):
    # The report's all-sequence tree in small: a leaf that fails at once is entered again
    # on every tick the tree restarts, and its on_enter drive re-commands each time.
    # Its command reads `time`, so each entry leaves its mark.
    leaves = (
        "  Push: {on_enter: {drive: {linear: time}}, failure: time > 0.02}\n"
        "  Other: {drive: {linear: 0.2}, success: t > 100}\n"
    )
    tree = "  {type: sequence, name: s, children: [{type: sequence, children: [Push]}, Other]}\n"
    path = write(bt(tree, leaves))
    result = run(path, duration=6 * DT)
    rows = trace_records(path, duration=6 * DT)
    assert names(rows) == ["Push"] * 6
    # Entered on tick 0, runs on tick 1, fails on tick 2 (the same entry), then the tree
    # restarts and Push is entered again, and fails, on ticks 3, 4 and 5.
    assert [r[5] for r in rows] == [0.0, 0.0, 0.0, 3 * DT, 4 * DT, 5 * DT]
    assert entries(result, "/Push") == 1 + 3


def test_on_enter_assignments_come_before_its_drive(write):
    leaves = (
        "  Go: {on_enter: {drive: {linear: speed}, speed: 'uniform(0, 1)'}, success: t > 100}\n"
    )
    rows = trace_records(write(bt("  Go\n", leaves)), duration=2 * DT, seed=5)
    import random

    assert {r[5] for r in rows} == {random.Random(5).uniform(0, 1)}
