"""FSM tick rules: first firing transition in declared order, at most one per tick; the
target is entered (t = 0, on_enter) and its timer does not advance on that tick, otherwise
t += dt; then the current state's drive runs (the just-entered state's, if one fired)."""

from __future__ import annotations

from roombactl.sim.api import run, trace_records

DT = 1 / 60


def fsm(states: str, extra: str = "") -> str:
    return f"kind: fsm\nname: t\ninitial: A\nsim: {{duration: 1}}\n{extra}states:\n{states}"


def actives(rows):
    return [r[8] for r in rows]


def test_transitions_checked_in_declared_order(write):
    path = write(
        fsm("""\
  A:
    transitions:
      - {when: t >= 0, to: B}
      - {when: t >= 0, to: C}
  B: {drive: {linear: 0.1}}
  C: {drive: {linear: 0.2}}
""")
    )
    rows = trace_records(path, duration=0.1)
    assert set(actives(rows)) == {"B"}
    assert rows[0][5] == 0.1  # B's drive ran in the tick it was entered


def test_at_most_one_transition_per_tick(write):
    path = write(
        fsm("""\
  A:
    transitions: [{when: true, to: B}]
  B:
    transitions: [{when: true, to: C}]
  C:
    transitions: [{when: true, to: A}]
""")
    )
    assert actives(trace_records(path, duration=6 * DT)) == ["B", "C", "A", "B", "C", "A"]


def test_entered_state_timer_does_not_advance_on_its_entry_tick(write):
    # B's drive exposes its timer (v = t). A enters B on tick 0 and on every tick it runs.
    path = write(
        fsm("""\
  A:
    transitions: [{when: true, to: B}]
  B:
    drive: {linear: t, angular: 0}
    transitions: [{when: t > 0.06, to: A}]
""")
    )
    rows = trace_records(path, duration=8 * DT)
    # Tick 0: B entered, its drive sees t = 0 and the timer stays 0. Its checks then see
    # 0, dt, 2dt, 3dt (no), 4dt = 0.067 > 0.06 on tick 5, which enters A (no drive: the
    # command stays). Tick 6: A enters B again.
    assert actives(rows) == ["B", "B", "B", "B", "B", "A", "B", "B"]
    four = DT + DT + DT + DT
    assert [r[5] for r in rows] == [0.0, DT, DT + DT, DT + DT + DT, four, four, 0.0, DT]


def test_first_check_after_entry_sees_t_zero(write):
    # `t == 0` holds at the first check of every state: the initial state's on tick 0,
    # a state entered by a transition on the tick after its entry tick.
    path = write(
        fsm("""\
  A:
    transitions: [{when: t == 0, to: B}]
  B:
    transitions: [{when: t == 0, to: C}]
  C:
    drive: {linear: t, angular: 0}
""")
    )
    rows = trace_records(path, duration=4 * DT)
    assert actives(rows) == ["B", "C", "C", "C"]
    assert [r[5] for r in rows] == [0.0, 0.0, DT, DT + DT]


def test_initial_state_is_entered_before_the_first_tick(write):
    # On tick 0 the initial state's check sees t = 0, then the timer advances, so its
    # drive sees t = dt.
    path = write(
        fsm("""\
  A:
    drive: {linear: t, angular: 0}
    transitions: [{when: t > 0.02, to: B}]
  B: {}
""")
    )
    rows = trace_records(path, duration=4 * DT)
    assert actives(rows) == ["A", "A", "B", "B"]
    assert [r[5] for r in rows] == [DT, DT + DT, DT + DT, DT + DT]


def test_on_enter_runs_on_each_entry_and_draws_in_order(write):
    path = write(
        fsm(
            """\
  A:
    on_enter:
      speed: uniform(0, 1)
    drive: {linear: speed, angular: 0}
    transitions: [{when: t > 0.02, to: A}]
""",
            "robot: {max_linear_speed: 1}\n",
        )
    )
    import random

    rng = random.Random(7)
    rows = trace_records(path, duration=8 * DT, seed=7)
    d1, d2, d3 = (rng.uniform(0, 1) for _ in range(3))
    # Entered before tick 0 (checks see 0, dt, 2dt > 0.02 on tick 2), then re-entered on
    # ticks 2 and 5: each entry tick keeps t = 0, so checks see 0, dt, 2dt after it.
    assert [r[5] for r in rows] == [d1, d1, d2, d2, d2, d3, d3, d3]


def test_state_without_drive_keeps_command(write):
    path = write(
        fsm("""\
  A:
    drive: {linear: 0.3, angular: 0.4}
    transitions: [{when: t > 0.04, to: B}]
  B: {}
""")
    )
    rows = trace_records(path, duration=10 * DT)
    assert all((r[5], r[6]) == (0.3, 0.4) for r in rows)
    assert actives(rows)[-1] == "B"


def test_summary_counts_entries_and_time(write):
    path = write(
        fsm("""\
  A:
    transitions: [{when: t > 0.5, to: B}]
  B:
    transitions: [{when: t > 0.25, to: A}]
""")
    )
    result = run(path, duration=2)
    steps_a = sum(1 for r in trace_records(path, duration=2) if r[8] == "A")
    assert result.occupancy[0] == steps_a
    assert sum(result.occupancy) == result.steps == 120
    assert result.transitions == result.entries[0] - 1 + result.entries[1]


def test_on_enter_drive_sets_the_command_once_per_entry(write):
    # A state without its own drive commands the robot from its on_enter: evaluated once
    # on entry, after the assignments (which it may read), and kept while the state runs.
    path = write(
        fsm(
            """\
  A:
    on_enter:
      drive: {linear: speed, angular: 0}
      speed: uniform(0, 1)
    transitions: [{when: t > 0.02, to: A}]
""",
            "robot: {max_linear_speed: 1}\n",
        )
    )
    import random

    rng = random.Random(3)
    rows = trace_records(path, duration=8 * DT, seed=3)
    d1, d2, d3 = (rng.uniform(0, 1) for _ in range(3))
    assert [r[5] for r in rows] == [d1, d1, d2, d2, d2, d3, d3, d3]


def test_lab_fsm_timed_exits_count_whole_ticks(write):
    """The lab's machine under the rule: MoveForward lasts 181 ticks from the start and 182
    after a transition, the spiral 1,201, GoBack 32, Rotate n + 1 ticks where n is the
    number of its checks (t = 0, dt, 2dt, ...) at which t > turn_time is still false."""
    import random
    from itertools import groupby
    from pathlib import Path

    lab = str(Path(__file__).resolve().parent.parent / "behaviors" / "fsm.yaml")
    rows = trace_records(lab, duration=600, seed=2)
    runs = [(name, len(list(group))) for name, group in groupby(actives(rows))]
    runs = runs[:-1]  # the last run is cut by the end of the simulation
    rng = random.Random(2)
    seen = set()
    for i, (name, ticks) in enumerate(runs):
        after = runs[i + 1][0] if i + 1 < len(runs) else None
        if name == "MoveForward" and after == "MoveInSpiral":
            assert ticks == (181 if i == 0 else 182), (i, ticks)
        elif name == "MoveInSpiral" and after == "MoveForward":
            assert ticks == 1201, (i, ticks)
        elif name == "GoBack":
            assert ticks == 32, (i, ticks)
        elif name == "Rotate":
            turn_time = rng.uniform(-2 * 3.141592653589793, 2 * 3.141592653589793)
            t, n = 0.0, 0
            while not t > turn_time:
                t, n = t + DT, n + 1
            assert ticks == n + 1, (i, ticks, turn_time)
            seen.add("negative" if turn_time < 0 else "positive")
        else:
            continue
        seen.add(name)
    assert seen >= {"MoveForward", "MoveInSpiral", "GoBack", "Rotate", "negative", "positive"}
