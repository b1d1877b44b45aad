"""Temporal forms on hand-made traces with known answers, independent of the simulator:
the monitors' generated lines run over columns written here (temporal.run_on_trace)."""

from __future__ import annotations

import pytest
from roombactl.sim.specs.temporal import (
    Always,
    Eventually,
    Never,
    Response,
    run_on_trace,
    window_steps,
)

T, F = True, False


def one(monitor, **columns):
    return run_on_trace([monitor], columns)[0]


# -- always / never ------------------------------------------------------------------------
def test_always_holds_on_every_row():
    assert one(Always("a_", "p"), p=[T, T, T, T]).held is True


@pytest.mark.parametrize(
    ("p", "first"),
    [([F, T, T, T], 0), ([T, T, T, F], 3), ([T, F, T, F], 1)],
    ids=["first-step", "last-step", "first-of-two"],
)
def test_always_fails_at_the_first_false_row(p, first):
    out = one(Always("a_", "p"), p=p)
    assert (out.held, out.step) == (False, first)


def test_never_is_always_not():
    assert one(Never("n_", "p"), p=[F, F, F]).held is True
    out = one(Never("n_", "p"), p=[F, F, T])
    assert (out.held, out.step) == (False, 2)
    out = one(Never("n_", "p"), p=[T, F, F])
    assert (out.held, out.step) == (False, 0)


def test_conditions_are_expressions_over_the_columns():
    out = one(Always("a_", "x < 3.0"), x=[0.0, 1.0, 2.0, 3.0])
    assert (out.held, out.step) == (False, 3)


# -- eventually ------------------------------------------------------------------------------
def test_eventually_first_and_last_step():
    out = one(Eventually("e_", "p"), p=[T, F, F])
    assert (out.held, out.step) == (True, 0)
    out = one(Eventually("e_", "p"), p=[F, F, T])
    assert (out.held, out.step) == (True, 2)
    out = one(Eventually("e_", "p"), p=[F, F, F])
    assert out.held is False
    assert out.step == 2  # the last row checked


def test_eventually_within_exactly_at_its_limit():
    # limit 2 steps: rows 0, 1, 2 count; row 3 is too late
    assert one(Eventually("e_", "p", 2), p=[F, F, T, F]).held is True
    out = one(Eventually("e_", "p", 2), p=[F, F, F, T])
    assert (out.held, out.step) == (False, 2)
    assert one(Eventually("e_", "p", 0), p=[T, F]).held is True
    assert one(Eventually("e_", "p", 0), p=[F, T]).held is False


def test_eventually_decided_once_held_or_past_its_limit():
    m = Eventually("e_", "p", 2)
    assert not m.decided([-1], 2)  # rows 0 and 1 done: row 2 may still hold
    assert m.decided([-1], 3)
    assert m.decided([1], 2)
    assert not Eventually("e_", "p").decided([-1], 10**6)


# -- after P then Q within N -------------------------------------------------------------------
def response(limit, p, q):
    return one(Response("r_", "p", "q", limit), p=p, q=q)


def test_response_answered_on_the_same_row():
    assert response(0, p=[F, T, F], q=[F, T, F]).held is True


def test_response_within_exactly_at_its_limit():
    # trigger at row 1, limit 2: an answer at row 3 counts, at row 4 it is too late
    assert response(2, p=[F, T, F, F, F], q=[F, F, F, T, F]).held is True
    out = response(2, p=[F, T, F, F, F], q=[F, F, F, F, T])
    assert (out.held, out.step, out.until) == (False, 1, 3)


def test_response_with_zero_window_fails_on_the_last_step():
    out = response(0, p=[F, F, T], q=[F, F, F])
    assert (out.held, out.step, out.until) == (False, 2, 2)


def test_response_trigger_on_the_first_step():
    out = response(1, p=[T, F, F], q=[F, F, T])
    assert (out.held, out.step, out.until) == (False, 0, 1)
    assert response(1, p=[T, F, F], q=[F, T, F]).held is True


def test_response_window_past_the_end_is_not_a_failure():
    # trigger at the last row with a window of 3: the run cannot refute it
    assert response(3, p=[F, F, T], q=[F, F, F]).held is True
    # ... but a window that ends on the last row and stays unanswered fails
    out = response(2, p=[T, F, F], q=[F, F, F])
    assert (out.held, out.step, out.until) == (False, 0, 2)


def test_response_one_answer_serves_every_open_trigger():
    assert response(3, p=[T, T, T, F, F], q=[F, F, F, T, F]).held is True
    # the oldest trigger's window ends first: it is the one reported
    out = response(2, p=[T, T, F, F, F], q=[F, F, F, T, F])
    assert (out.held, out.step, out.until) == (False, 0, 2)


def test_response_keeps_checking_after_an_answer():
    out = response(1, p=[T, F, F, T, F, F], q=[F, T, F, F, F, F])
    assert (out.held, out.step, out.until) == (False, 3, 4)


def test_response_held_vacuously_without_triggers():
    assert response(0, p=[F, F, F], q=[F, F, F]).held is True


def test_several_monitors_share_one_pass():
    a, e, r = run_on_trace(
        [Always("a_", "p"), Eventually("e_", "q"), Response("r_", "p", "q", 1)],
        {"p": [T, T, T], "q": [F, F, T]},
    )
    assert (a.held, e.held, e.step) == (True, True, 2)
    assert (r.held, r.step, r.until) == (False, 0, 1)


def test_window_steps_counts_a_whole_limit_fully():
    dt = 1 / 60
    assert window_steps(dt, dt) == 1
    assert window_steps(0.5, dt) == 30
    assert window_steps(0.0, dt) == 0
    assert window_steps(0.5 - 1e-6, dt) == 29
