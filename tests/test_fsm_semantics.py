"""FSM tick rules: first firing transition in declared order, at most one per tick, timer
reset on entry, the entered state's drive runs in the same tick, then t += dt."""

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


def test_timer_resets_on_entry_and_advances_after_drive(write):
    # B's drive exposes its timer: v = t. Entered at step 0, so v at step k is k*dt summed.
    path = write(
        fsm("""\
  A:
    transitions: [{when: true, to: B}]
  B:
    drive: {linear: t, angular: 0}
    transitions: [{when: t > 0.05, to: A}]
""")
    )
    rows = trace_records(path, duration=10 * DT)
    t, expected = 0.0, []
    state = "B"
    for _ in range(10):
        if state == "B" and t > 0.05:
            state, t = "A", 0.0
        elif state == "A":
            state, t = "B", 0.0
        expected.append((state, t if state == "B" else None))
        t += DT
    assert actives(rows) == [s for s, _ in expected]
    b_speeds = [r[5] for r in rows if r[8] == "B"]
    assert b_speeds[:4] == [0.0, DT, DT + DT, DT + DT + DT]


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
    draws = [rng.uniform(0, 1) for _ in range(4)]
    # Entered at start, then re-entered every third tick (t > 0.02 after 2 increments).
    assert [r[5] for r in rows] == [d for d in draws for _ in range(2)]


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
