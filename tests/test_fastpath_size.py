"""Loops too big to compile (sim.fastpath.MAX_FAST_LINES) are never compiled: ``--engine
fast`` is a usage error, ``auto`` runs them on CPython and leaves no build behind; and a
build child never outlives the process waiting for it, nor a detached build its bounds.

The behaviors here are small FSMs (benchmarks/big_fsm.py) made too big by a smaller limit:
nothing is compiled (``codegen.load`` and the background build are stubbed to say so).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("numba")

from bench_files import big_fsm_text  # tests/ is on sys.path
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.engine.compile import compile_behavior
from roombactl.engine.errors import UsageError
from roombactl.sim import fastpath
from roombactl.sim.api import prepare, run
from roombactl.sim.fastpath import aot, codegen
from roombactl.sim.fastpath import engine as fast

STATES = 10  # 261 lines of compiled code
LIMIT = 100


@pytest.fixture
def big(tmp_path, monkeypatch) -> Path:
    """A behavior over a (lowered) limit, with a cache of its own; compiling it, or
    starting its background build, fails the test."""
    monkeypatch.setenv("ROOMBACTL_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(fastpath, "MAX_FAST_LINES", LIMIT)

    def compiled(source: str):
        raise AssertionError("a loop too big was compiled")

    monkeypatch.setattr(codegen, "load", compiled)
    path = tmp_path / "big.yaml"
    path.write_text(big_fsm_text(STATES))
    return path


@pytest.fixture
def builds(monkeypatch) -> list[str]:
    """The background builds started (recorded, not run)."""
    started: list[str] = []

    def record(source: str) -> bool:
        started.append(source)
        return True

    monkeypatch.setattr(codegen, "build_detached", record)
    return started


def _lines(path: Path) -> int:
    compiled = compile_behavior(prepare(str(path)).behavior, events=True)
    return len(compiled.init) + len(compiled.tick)


def test_the_limit_counts_the_loop_s_code_with_events_on(big):
    lines = _lines(big)
    assert lines > LIMIT
    events_off = compile_behavior(prepare(str(big)).behavior)
    assert len(events_off.init) + len(events_off.tick) < lines  # what the loop would hold
    reason = fastpath.too_big(events_off)
    assert reason == (
        f"big-fsm-{STATES} is too big for the fast path: {lines:,} lines of compiled code,"
        f" over its limit of {LIMIT:,}"
    )
    fastpath.MAX_FAST_LINES = lines  # (monkeypatched: restored after the test)
    assert fastpath.too_big(events_off) is None


def test_engine_fast_is_a_one_line_usage_error_naming_the_size_and_the_limit(big):
    result = CliRunner().invoke(
        main, ["run", str(big), "--duration", "5", "--engine", "fast", "--no-coverage"]
    )
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output and isinstance(result.exception, SystemExit)
    (error,) = [line for line in result.output.splitlines() if line.startswith("Error:")]
    lines = f"{_lines(big):,}"
    assert error == (
        f"Error: --engine fast: big-fsm-{STATES} is too big for the fast path: {lines} lines"
        f" of compiled code, over its limit of {LIMIT} (use --engine python)"
    )


@pytest.mark.parametrize("steps", ["short", "long"])
def test_auto_runs_it_on_cpython_and_starts_no_build(big, builds, monkeypatch, steps):
    """Long enough for a background build (AUTO_CACHED_STEPS), or for compiling it at once
    (AUTO_STEPS, lowered): CPython all the same, and nothing left building."""
    monkeypatch.setattr(fastpath, "AUTO_CACHED_STEPS", 60)
    if steps == "long":
        monkeypatch.setattr(fastpath, "AUTO_STEPS", 60)
    args = ["run", str(big), "--duration", "5", "--no-coverage", "--json"]  # 300 steps
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    assert builds == []
    monkeypatch.setattr(fastpath, "MAX_FAST_LINES", 10**6)  # the same run, a loop that fits
    if steps == "short":
        assert CliRunner().invoke(main, args).exit_code == 0
        assert len(builds) == 1  # so the run above went as far as the trigger


def test_auto_chooses_python_for_it_however_long_the_work(big):
    prepared = prepare(str(big))
    several = [prepare("behaviors/fsm.yaml"), prepared]
    for batch, asked, sized in (
        (False, lambda: fastpath.compiled_already(prepared), lambda: fastpath.check_size([prepared])),
        (True, lambda: fastpath.compiled_all(several), lambda: fastpath.check_size(several)),
    ):  # fmt: skip
        steps = fastpath.threshold(batch)
        assert fastpath.choose("auto", steps, batch=batch, compiled=asked) == "python"
        with pytest.raises(UsageError, match="too big for the fast path"):
            fastpath.choose("fast", steps, batch=batch, compiled=asked, sized=sized)
    fastpath.MAX_FAST_LINES = 10**6  # a loop that fits goes fast (monkeypatched)
    assert fastpath.choose("auto", fastpath.AUTO_STEPS, compiled=asked) == "fast"


def test_engine_fast_checks_only_the_size_never_the_loop_or_its_cache(monkeypatch):
    """--engine fast needs no cache lookup: choosing it generates no loop source (which
    cost 40-130 ms a command), while auto does, to learn whether the loop is built."""
    from roombactl.cli import _engine

    looked: list[str] = []
    monkeypatch.setattr(
        codegen, "loop_template", lambda *a, **k: looked.append("source") or ("", ())
    )
    monkeypatch.setattr(codegen, "cached_as", lambda source: looked.append("cache") or "")
    several = [prepare("behaviors/fsm.yaml"), prepare("behaviors/bt.yaml")]
    steps = fastpath.threshold(True)
    assert _engine("fast", steps, batch=True, prepared=several) == "fast"
    assert looked == []
    assert _engine("auto", steps, batch=True, prepared=several) == "fast"
    assert looked == ["source", "cache"] * 2


def test_build_later_starts_nothing_for_it(big, builds):
    prepared = prepare(str(big))
    assert fastpath.build_later(prepared, fastpath.AUTO_CACHED_STEPS) is False
    assert builds == []
    fastpath.MAX_FAST_LINES = 10**6  # (monkeypatched)
    assert fastpath.build_later(prepared, fastpath.AUTO_CACHED_STEPS) is True


@pytest.mark.parametrize("sinks", [False, True])
def test_the_api_raises_the_same_usage_error_in_its_words(big, sinks):
    """The CLI's error, naming the API's parameter (it said --engine fast)."""
    from roombactl.sim.observe.plot import PathRecorder

    lines = f"{_lines(big):,}"
    given = [PathRecorder()] if sinks else []
    with pytest.raises(UsageError) as raised:
        run(str(big), duration=5, engine="fast", sinks=given)
    assert str(raised.value) == (
        f"engine='fast': big-fsm-{STATES} is too big for the fast path: {lines} lines of"
        f" compiled code, over its limit of {LIMIT} (use engine='python')"
    )
    assert run(str(big), duration=5, engine="auto").steps == 300  # CPython's


def test_the_fast_engine_itself_refuses_it(big):
    prepared = prepare(str(big))
    compiled = compile_behavior(prepared.behavior)
    robot = prepared.behavior.robot
    assert "too big" in (fast.unsupported(compiled, prepared.world, robot) or "")
    with pytest.raises(fastpath.TooBig):
        fast.simulate(compiled, prepared.world, robot, steps=10, seed=0)
    with pytest.raises(fastpath.TooBig):
        fastpath.compiled_already(prepared)


# -- build children --------------------------------------------------------------------------
def _alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie waiting for init to reap it has ended)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")


def _wait_for(path: Path, seconds: float = 120) -> str:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if path.is_file() and path.read_text().endswith("\n"):
            return path.read_text()
        time.sleep(0.1)
    raise AssertionError(f"{path} never came")


def _source(tmp_path: Path, body: str) -> Path:
    """A "loop module" whose import, in the build child, does ``body``."""
    source = tmp_path / "loop.py"
    source.write_text(f"import os, resource, sys, time\n{body}\n")
    return source


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_build_child_dies_with_the_process_that_waits_for_it(tmp_path):
    """The parent killed outright (SIGKILL: no clean-up, as `timeout` or the OOM killer
    do it) takes the build child with it, instead of leaving it compiling for no one."""
    marker = tmp_path / "child.pid"
    source = _source(tmp_path, f"open({str(marker)!r}, 'w').write(f'{{os.getpid()}}\\n')\n"
                               "time.sleep(120)")  # fmt: skip
    folder = tmp_path / "cache"
    folder.mkdir()
    code = (
        "from pathlib import Path; from roombactl.sim.fastpath import aot;"
        f" aot.build(Path({str(source)!r}), 'k', Path({str(folder)!r}))"
    )
    parent = subprocess.Popen([sys.executable, "-c", code], env={**os.environ})
    child = None
    try:
        child = int(_wait_for(marker))
        assert _alive(child)
        parent.kill()
        parent.wait()
        deadline = time.monotonic() + 20
        while _alive(child) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not _alive(child)
    finally:
        parent.kill()
        parent.wait()
        if child is not None and _alive(child):
            os.kill(child, signal.SIGKILL)


def test_the_child_s_parent_is_never_inherited_by_a_detached_builder(monkeypatch):
    monkeypatch.setenv(aot.PARENT_ENV, "1")
    assert aot.PARENT_ENV not in aot._child_env()
    assert aot._child_env({aot.PARENT_ENV: "7"})[aot.PARENT_ENV] == "7"


@pytest.mark.skipif(os.name != "posix", reason="rlimits")
def test_a_detached_build_runs_within_its_memory_limit(tmp_path):
    """The detached builder caps its address space, and its build child (the compiler)
    inherits the cap: seen from inside the build, as the loop module is imported."""
    import resource

    marker = tmp_path / "limit"
    source = _source(
        tmp_path,
        f"open({str(marker)!r}, 'w').write(f'{{resource.getrlimit(resource.RLIMIT_AS)[0]}}\\n')",
    )
    folder = tmp_path / "cache"
    folder.mkdir()
    assert aot.build_detached(source, "k", folder) is True
    soft = int(_wait_for(marker))
    hard = resource.getrlimit(resource.RLIMIT_AS)[1]
    assert soft == (aot.DETACHED_MEMORY if hard == resource.RLIM_INFINITY else min(
        aot.DETACHED_MEMORY, hard))  # fmt: skip
    deadline = time.monotonic() + 60  # the build fails (no loop in it) and lets go
    while aot.building_path(folder, "k").exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert aot.failed_recently(folder, "k")
    soft_here = resource.getrlimit(resource.RLIMIT_AS)[0]
    assert soft_here != aot.DETACHED_MEMORY  # this process is not bounded by it


def test_limit_memory_never_raises_a_lower_limit(tmp_path):
    code = (
        "import resource; from roombactl.sim.fastpath import aot;"
        " resource.setrlimit(resource.RLIMIT_AS, (2**40, resource.RLIM_INFINITY));"
        " aot.limit_memory(2**41); a = resource.getrlimit(resource.RLIMIT_AS)[0];"
        " aot.limit_memory(2**39); print(a, resource.getrlimit(resource.RLIMIT_AS)[0])"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.stdout.split() == [str(2**40), str(2**39)], done.stderr
