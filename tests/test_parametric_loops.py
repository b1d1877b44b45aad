"""A sweep's grid points share one compiled loop: its float literals become arguments.

The compiler folds a behavior's constants into the loop's source, so each grid point of a
sweep had a loop of its own, each paying its own build (about 15 s each on the fast path).
A parametric loop (``codegen.parametrize``) reads every float literal from an argument
instead: points differing in their constants' values only share one template, compiled
once, and computing on a local is computing on the literal it holds, bit for bit.

Skipped when numba is not installed.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

numba = pytest.importorskip("numba")

from click.testing import CliRunner  # noqa: E402
from roombactl.cli import main  # noqa: E402
from roombactl.sim import compare as cmp  # noqa: E402
from roombactl.sim import fastpath  # noqa: E402
from roombactl.sim.api import prepare  # noqa: E402
from roombactl.sim.fastpath import codegen  # noqa: E402
from roombactl.sim.fastpath.engine import Loop  # noqa: E402

FSM = "behaviors/fsm.yaml"
BT = "behaviors/roomba-bt.yaml"


def _source(path: str, overrides: dict | None = None, world: str | None = None) -> str:
    prepared = prepare(path, world=world, overrides=overrides or {})
    compiled = prepared.compiled(events=True)
    return codegen.loop_source(compiled, prepared.world, prepared.behavior.robot)


def test_points_differing_in_constants_share_one_template():
    slow, values_slow = codegen.parametrize(_source(FSM, {"FORWARD_SPEED": "0.3"}))
    fast, values_fast = codegen.parametrize(
        _source(FSM, {"FORWARD_SPEED": "0.7", "SPIRAL_FACTOR": "0.02"})
    )
    back, values_back = codegen.parametrize(_source(FSM, {"FORWARD_SPEED": "-0.2"}))
    assert slow == fast == back  # a value changing sign too: -0.2 is one parameter
    assert 0.3 in values_slow and 0.7 in values_fast and 0.02 in values_fast
    assert -0.2 in values_back and 0.3 not in values_back
    assert len(values_slow) == len(values_fast) == len(values_back)
    # The sources themselves differ: each point was a loop, and a build, of its own.
    assert _source(FSM, {"FORWARD_SPEED": "0.3"}) != _source(FSM, {"FORWARD_SPEED": "0.7"})


def test_a_different_structure_is_a_different_template():
    assert codegen.parametrize(_source(FSM))[0] != codegen.parametrize(_source(BT))[0]


def test_the_template_reads_each_float_literal_once_into_a_local():
    source = "def run(x, KF):\n    y = x * 0.25 - -1.5 + 0.0\n    return fn_pow(y, 2.0) + 3 * y\n"
    template, values = codegen.parametrize(source)
    assert values == (0.25, -1.5, 2.0)
    lines = template.splitlines()
    assert lines[1:4] == ["    KF0 = KF[0]", "    KF1 = KF[1]", "    KF2 = KF[2]"]
    assert "y = x * KF0 - KF1 + 0.0" in template  # (0.0 stays: a third of a loop's)
    # A power's operands too (fn_pow hides them from LLVM's rewrites); integers stay.
    assert "fn_pow(y, KF2)" in template and "3 * y" in template
    scope: dict = {"fn_pow": pow}
    exec(source, scope)
    literal = scope["run"]
    exec(template, scope)
    assert scope["run"](1.7, list(values)) == literal(1.7, None)


@pytest.mark.parametrize(("path", "world"), [(FSM, None), (BT, "furnished-lab")])
def test_a_parametric_loop_gives_the_literal_loops_results_bit_for_bit(path, world):
    prepared = prepare(path, world=world)
    compiled = prepared.compiled(events=True)
    robot = prepared.behavior.robot
    literal = Loop(compiled, prepared.world, robot, coverage=True, parametric=False)
    parametric = Loop(compiled, prepared.world, robot, coverage=True)
    assert parametric.source != literal.source and len(parametric.values) > 10
    for seed in (0, 3):
        got = [
            loop.run(steps=6_000, seed=seed, cell=0.01, checkpoints=(30, 60))
            for loop in (literal, parametric)
        ]
        (out_a, summary_a, _), (out_b, summary_b, _) = got
        assert repr(out_a) == repr(out_b)
        assert summary_a == summary_b and summary_a["cleaned_cells"] > 0


def _sweep(tmp_path: Path, engine: str) -> dict:
    result = CliRunner().invoke(
        main,
        [
            "sweep", str(tmp_path / "mine.yaml"), "--vary", "FORWARD_SPEED=0.3:0.7:3",
            "--seeds", "0-1", "--duration", "20", "--engine", engine, "--json",
        ],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def test_a_sweep_on_fast_compiles_one_loop_for_all_its_points(tmp_path, monkeypatch):
    # A behavior of this test's own, which no template loaded in this process fits (other
    # values of the lab's constants would: that is the point), so that it is built here.
    text = Path(FSM).read_text().replace("t > MOVE_FORWARD_TIME", "t >= MOVE_FORWARD_TIME")
    assert text != Path(FSM).read_text()
    (tmp_path / "mine.yaml").write_text(text)
    cache = tmp_path / "cache"
    monkeypatch.setenv("ROOMBACTL_CACHE_DIR", str(cache))
    fast = _sweep(tmp_path, "fast")
    assert len(list(cache.glob("loop_*.py"))) == 1  # three points, one loop
    assert fast == _sweep(tmp_path, "python")  # the same figures, point for point


def test_auto_weighs_the_work_of_all_the_points_sharing_a_template():
    several = [prepare(FSM, overrides={"FORWARD_SPEED": v}) for v in ("0.3", "0.5")]
    big = fastpath.AUTO_BUILT_STEPS
    assert fastpath.template_work(several, [big, 2 * big]) == 3 * big
    assert fastpath.template_work([prepare(FSM), prepare(BT)], [big, 2 * big]) == big
    # Points too small to pay for generating their own loop source count alone.
    assert fastpath.template_work(several, [big - 1, 2 * big]) == big - 1


def test_the_parent_loads_the_templates_of_the_first_variants_only(monkeypatch):
    """Before workers fork, the parent loads the loops they inherit: the templates of
    TEMPLATE_SAMPLE variants spread over all (auto's sample) are a sweep's every point's,
    and any other point would only generate its source there for nothing."""
    from roombactl.sim.fastpath import engine as fast

    warmed = []
    monkeypatch.setattr(fast, "unsupported_prepared", lambda p: None)
    monkeypatch.setattr(fast, "warm", lambda p, cell: warmed.append(p))
    points = list(range(fastpath.TEMPLATE_SAMPLE + 6))
    cmp.warm_up(points, cmp.Settings(engine="fast"))
    assert warmed == [points[i] for i in fastpath.spread(len(points))]
    assert len(warmed) == fastpath.TEMPLATE_SAMPLE and warmed[-1] == points[-1]
    warmed.clear()
    cmp.warm_up(points, cmp.Settings(engine="python"))  # nothing to load
    assert warmed == []


def _run_set(tmp_path: Path, value: str) -> str:
    result = CliRunner().invoke(
        main,
        ["run", str(tmp_path / "mine.yaml"), "--set", f"FORWARD_SPEED={value}", "--duration",
         "5", "--engine", "fast", "--json"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    return result.stdout


def test_run_and_compare_with_new_values_reuse_the_loop_a_sweep_built(tmp_path, monkeypatch):
    """Every fast loop is a template: `run --set` and `compare --set` of values no sweep
    ran build nothing once one loop of the behavior is built (trial 105: each new value
    was a build of 10-20 s, and 0.8 MB more in the cache)."""
    text = Path(FSM).read_text().replace("t > GO_BACK_TIME", "t >= GO_BACK_TIME")
    assert text != Path(FSM).read_text()
    (tmp_path / "mine.yaml").write_text(text)
    cache = tmp_path / "cache"
    monkeypatch.setenv("ROOMBACTL_CACHE_DIR", str(cache))
    one_value = CliRunner().invoke(
        main,
        ["sweep", str(tmp_path / "mine.yaml"), "--vary", "FORWARD_SPEED=0.35", "--seeds", "0",
         "--duration", "5", "--engine", "fast"],
    )  # fmt: skip
    assert one_value.exit_code == 0, one_value.output
    built = sorted(cache.glob("loop_*.py"))
    assert len(built) == 1
    first, second = _run_set(tmp_path, "0.45"), _run_set(tmp_path, "0.55")
    assert first != second  # other values, other runs
    compared = CliRunner().invoke(
        main,
        ["compare", str(tmp_path / "mine.yaml"), "--set", "FORWARD_SPEED=0.65", "--seeds",
         "0-1", "--duration", "5", "--engine", "fast"],
    )  # fmt: skip
    assert compared.exit_code == 0, compared.output
    assert sorted(cache.glob("loop_*.py")) == built  # one loop for all of them


def test_auto_asks_the_cache_once_for_a_big_grid_sharing_one_template(monkeypatch):
    """A sweep of 10,000 points generated 10,000 loop sources (about 100 s) to ask the
    disk cache the one question: its points' shared template is asked once."""
    asked, looked = [], []
    monkeypatch.setattr(fastpath, "_loop_source", lambda p: looked.append(p) or "one template")
    monkeypatch.setattr(codegen, "cached_as", lambda source: asked.append(source) or "")
    points = list(range(fastpath.TEMPLATE_SAMPLE + 100))
    assert fastpath.compiled_all(points) == ""
    assert asked == ["one template"] and looked == [points[i] for i in fastpath.spread(164)]
    # Loops of their own: each is asked about.
    made = iter(range(1_000))
    monkeypatch.setattr(fastpath, "_loop_source", lambda p: f"loop {next(made)}")
    monkeypatch.setattr(fastpath, "compiled_already", lambda p: asked.append(p) or "")
    asked.clear()
    assert fastpath.compiled_all(points) == "" and asked == points


def test_the_sample_spans_the_grid_so_a_compiled_in_constant_varied_first_is_seen(write):
    """A sweep's first --vary changes slowest: spot-bt's SPOT_TIME (a timeout's seconds,
    compiled to ticks) varied first, then 70 SPEED values, showed auto only SPOT_TIME=20's
    points, one template, where the second half of the grid has another (review 108)."""
    assert fastpath.spread(3) == [0, 1, 2]
    picks = fastpath.spread(140)
    assert len(picks) == fastpath.TEMPLATE_SAMPLE and picks[0] == 0 and picks[-1] == 139
    grid = [
        prepare("behaviors/spot-bt.yaml", overrides={"SPOT_TIME": t, "SPEED": str(0.2 + s / 200)})
        for t in ("20", "30")
        for s in range(70)
    ]
    big = fastpath.AUTO_BUILT_STEPS
    assert fastpath.template_work(grid, [big] * len(grid)) == big  # two templates: alone
    assert fastpath.template_work(grid[:70], [big] * 70) == 70 * big  # one: together


def test_threads_asking_for_one_template_at_once_load_it_once(monkeypatch):
    """A Dask worker's threads run chunks of one sweep, all on one template: loading it
    in two threads at once built or imported it twice (review 108)."""
    import threading
    import time

    loads = []

    def slow_load(source, key):
        loads.append(key)
        time.sleep(0.2)  # (a build takes seconds: the other thread asks meanwhile)
        codegen._loaded[key] = codegen.Functions(len, len, False)
        return codegen._loaded[key]

    monkeypatch.setattr(codegen, "_load", slow_load)
    source = "# a source no loop has: " + str(time.time_ns()) + "\n"
    got = []
    threads = [threading.Thread(target=lambda: got.append(codegen.load(source))) for _ in "ab"]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(loads) == 1 and len(got) == 2 and got[0] is got[1]
    codegen._loaded.pop(loads[0])
