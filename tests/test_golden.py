"""Golden tests: the engine's traces of the shipped FSM and BT, step by step and bit for bit,
against the independent plain-Python reference in tests/reference.py (never against saved
engine output). The reference is organised like the lab's code (state objects whose
check_transition advances their own timer; leaves with enter and execute), so the tick
rules come from that structure. (The comparison with the report author's own published
code is a separate harness, outside the repository: see the README.)"""

from __future__ import annotations

import sys
from array import array
from itertools import pairwise
from pathlib import Path

import pytest
import reference as ref  # tests/ is on sys.path: pytest's default (prepend) import mode
from roombactl.sim.api import trace_records

ROOT = Path(__file__).resolve().parent.parent
FSM = str(ROOT / "behaviors" / "fsm.yaml")
BT = str(ROOT / "behaviors" / "bt.yaml")
ALL_SEQUENCES = str(ROOT / "tests" / "fixtures" / "bt_all_sequences.yaml")

STEPS = 36_000  # 600 s of simulated time, five times the 7,200 steps asked for
DURATION = STEPS / 60
SEEDS = [0, 1, 2, 3, 4]
FIELDS = ("step", "t", "x", "y", "theta", "v", "w", "bumper", "active")


def _bits(value):
    # float.hex tells 0.0 from -0.0 and never rounds: equal hex means identical bits.
    return value.hex() if isinstance(value, float) else value


def _float_bytes(rows: list[tuple]) -> bytes:
    return array("d", (value for row in rows for value in row[1:7])).tobytes()


def assert_same_trace(engine: list[tuple], reference: list[tuple]) -> None:
    """Exact equality, floats bit for bit; on failure name the first differing step and
    field."""
    assert len(engine) == len(reference), f"{len(engine)} engine rows, {len(reference)} reference"
    if engine == reference and _float_bytes(engine) == _float_bytes(reference):
        return
    for got, want in zip(engine, reference, strict=True):
        for name, g, w in zip(FIELDS, got, want, strict=True):
            if _bits(g) != _bits(w):
                pytest.fail(
                    f"first difference at step {want[0]}, field {name}: engine {g!r}, "
                    f"reference {w!r}\n  engine:    {got}\n  reference: {want}"
                )
    pytest.fail("traces differ in a non-float field type")  # e.g. 1 vs True


@pytest.fixture(scope="module", params=SEEDS, ids=lambda s: f"seed{s}")
def seed(request) -> int:
    return request.param


def test_fsm_matches_reference(seed):
    reference = ref.fsm_rows(seed, STEPS)
    assert_same_trace(trace_records(FSM, duration=DURATION, seed=seed), reference)
    # Not vacuous: every state ran, and the robot bumped (and drew turn times) many times.
    assert {row[8] for row in reference} == {"MoveForward", "MoveInSpiral", "GoBack", "Rotate"}
    assert _rising_edges(reference) >= 20


def test_bt_matches_reference(seed):
    reference = ref.bt_rows(seed, STEPS)
    assert_same_trace(trace_records(BT, duration=DURATION, seed=seed), reference)
    leaves = {"MoveForward", "MoveInSpiral", "GoBack", "Rotate"}
    paths = {f"root/node{1 if leaf.startswith('Move') else 2}/{leaf}" for leaf in leaves}
    assert {row[8] for row in reference} == paths
    assert _rising_edges(reference) >= 20


def test_seeds_give_different_runs():
    finals = {ref.fsm_rows(s, 7_200)[-1][2:5] for s in SEEDS}
    assert len(finals) == len(SEEDS)


def test_all_sequence_tree_matches_reference_and_stays_pinned(seed):
    reference = ref.bt_rows(seed, STEPS, root="sequence")
    assert_same_trace(trace_records(ALL_SEQUENCES, duration=DURATION, seed=seed), reference)

    bumped = [k for k, row in enumerate(reference) if row[7]]
    assert bumped, "the robot never reached a wall"
    # A bump fails node1 and the root: node2 is never tried again, so GoBack never runs.
    after_first_bump = reference[bumped[0] :]
    assert not any(row[8].endswith("/GoBack") for row in after_first_bump)
    assert not any(row[8].endswith("/Rotate") for row in after_first_bump)
    # After a bump the tree restarts every tick: MoveForward is entered, commands forward
    # (its entry command, as in the report) and fails at once. So from the tick after the
    # first bump the robot pushes straight ahead for good, the bumper pressed throughout.
    straight = (ref.FORWARD_SPEED, 0.0)
    pin = bumped[0] + 1
    pinned = reference[pin:]
    assert len(pinned) > STEPS // 4
    assert all(row[7] for row in pinned)
    assert {row[8] for row in pinned} == {"root/node1/MoveForward"}
    assert {row[5:7] for row in pinned} == {straight}
    # Pressed against a wall: the position is clamped onto one of them.
    r, width, height = ref.ROOMBA_RADIUS, ref.ROOM_WIDTH, ref.ROOM_HEIGHT
    for row in pinned[1:]:
        x, y = row[2], row[3]
        assert x in (r, width - r) or y in (r, height - r)


def test_selector_root_recovers_from_bumps(seed):
    """The contrast: with the shipped selector root every bump leads to GoBack."""
    reference = ref.bt_rows(seed, STEPS)
    for k in range(1, STEPS):
        if reference[k][7] and not reference[k - 1][7]:
            assert reference[k][8] == "root/node2/GoBack"


def test_benchmark_baselines_compute_the_same_trajectory():
    """The benchmark's hand-written and py_trees twins must be faithful, or its ratios mean
    nothing: their final pose after 7,200 steps equals the reference's, bit for bit."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        import handwritten
        import pytrees_twin
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    steps = 7_200
    for s in (0, 1):
        fsm_end = _final_pose(ref.fsm_rows(s, steps + 1))
        bt_end = _final_pose(ref.bt_rows(s, steps + 1))
        assert handwritten.run_fsm(steps, s)[:3] == fsm_end
        assert handwritten.run_fsm_tuned(steps, s)[:3] == fsm_end  # the tuned baseline too
        assert handwritten.run_bt(steps, s)[:3] == bt_end
        if pytrees_twin.available() is None:
            assert pytrees_twin.run_bt(steps, s)[:3] == bt_end


def _final_pose(rows: list[tuple]) -> tuple[float, float, float]:
    # Row k holds the pose at the start of step k, i.e. after k steps.
    return rows[-1][2:5]


def _rising_edges(rows: list[tuple]) -> int:
    return sum(1 for a, b in pairwise(rows) if b[7] and not a[7])
