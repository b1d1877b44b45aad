"""Loops compiled ahead of time (sim.fastpath.aot): a C extension built once per behavior
and world, that later processes load without importing numba, giving numba's results
exactly; and numba in the process whenever the extension cannot be built.

Each test compiles into a cache of its own (a first build: 5-15 s).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("numba")

from own_loops import own_lab_fsm  # (tests/ is on sys.path)
from roombactl.sim.api import prepare, run
from roombactl.sim.fastpath import aot, codegen

ROOT = Path(__file__).resolve().parent.parent

# A run's figures, printed as JSON by a child process (with whether it imported numba).
CHILD = """
import json, sys
from roombactl.sim.api import prepare, run
p = prepare(sys.argv[1], world=sys.argv[2] or None)
r = run(p, duration=float(sys.argv[3]), seed=int(sys.argv[4]), engine=sys.argv[5],
        coverage=True, checkpoints=(60, 300), diagnostics=True)
print(json.dumps({
    "pose": r.final_pose, "steps": r.steps, "bumps": r.bumps, "distance": r.distance,
    "entries": r.entries, "occupancy": r.occupancy, "events": r.events,
    "coverage": r.extras["coverage"], "diagnostics": repr(r.extras["diagnostics"]),
    "wall": r.wall_time, "numba": "numba" in sys.modules,
}))
"""


def _child(cache: Path, path: str, world: str = "", *, engine="fast", seed=3, duration=600,
           **env_extra) -> dict:  # fmt: skip
    env = {**os.environ, "ROOMBACTL_CACHE_DIR": str(cache), **env_extra}
    out = subprocess.run(
        [sys.executable, "-c", CHILD, path, world, str(duration), str(seed), engine],
        capture_output=True, text=True, env=env, timeout=600, cwd=ROOT,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    figures = json.loads(out.stdout)
    figures.pop("wall")
    return figures


@pytest.mark.parametrize(
    ("path", "world"), [("behaviors/fsm.yaml", ""), ("behaviors/roomba-bt.yaml", "furnished-lab")]
)
def test_a_second_process_runs_the_extension_without_numba_and_as_numba_does(tmp_path, path, world):
    cache = tmp_path / "cache"
    first = _child(cache, path, world)  # builds the extension
    assert list(cache.glob(f"loop_*{aot.SUFFIX}")), "no extension was built"
    second = _child(cache, path, world)
    assert second.pop("numba") is False  # loaded without importing numba
    first.pop("numba")
    by_numba = _child(tmp_path / "jit", path, world, ROOMBACTL_NO_AOT="1")
    assert by_numba.pop("numba") is True
    assert not list((tmp_path / "jit").glob(f"loop_*{aot.SUFFIX}"))
    on_cpython = _child(tmp_path / "py", path, world, engine="python")
    on_cpython.pop("numba")
    assert second == first == by_numba == on_cpython


def test_a_build_that_fails_falls_back_to_numba_and_says_why_once(tmp_path):
    """No working C compiler (CC names a missing one): numba compiles the loop in the
    process, the same results; the reason is kept, and later runs do not try again."""
    cache = tmp_path / "cache"
    missing = str(tmp_path / "no-such-cc")
    first = _child(cache, "behaviors/fsm.yaml", CC=missing, duration=60)
    assert first.pop("numba") is True
    assert not list(cache.glob(f"loop_*{aot.SUFFIX}"))
    (reason,) = cache.glob("loop_*.aot-failed")
    assert "compiler" in reason.read_text()
    reason.write_text("kept")
    again = _child(cache, "behaviors/fsm.yaml", duration=60)  # a compiler now, but no retry
    assert again.pop("numba") is True and reason.read_text() == "kept"
    assert again == first
    on_cpython = _child(tmp_path / "py", "behaviors/fsm.yaml", engine="python", duration=60)
    on_cpython.pop("numba")
    assert first == on_cpython


def test_the_build_says_nothing_on_the_run_s_own_output(tmp_path):
    env = {**os.environ, "ROOMBACTL_CACHE_DIR": str(tmp_path / "cache")}
    out = subprocess.run(
        [sys.executable, "-m", "roombactl", "run", "behaviors/fsm.yaml", "--duration", "5",
         "--engine", "fast", "--json"],
        capture_output=True, text=True, env=env, timeout=600, cwd=ROOT,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert out.stderr == ""
    json.loads(out.stdout)  # nothing but the JSON document
    assert list((tmp_path / "cache").glob(f"loop_*{aot.SUFFIX}"))


def test_arguments_are_checked_against_the_exported_signature():
    """An extension reads an int64 array as float64 without a word: the engine checks."""
    good = (np.zeros(3), np.zeros((2, 2), dtype=np.int64), 5, 1.5, True)
    aot.check(("f8[:]", "i8[:,:]", "i8", "f8", "b"), good)
    bad = [
        (np.zeros(3, dtype=np.int64), "f8[:]"),
        (np.zeros((2, 2)), "i8[:,:]"),
        (np.zeros(3), "f8[:,:]"),
        (np.zeros((4, 4))[:, ::2], "f8[:,:]"),  # not contiguous
        (1.5, "i8"),
        ("1", "f8"),
    ]
    for value, spec in bad:
        with pytest.raises(TypeError, match=spec.replace("[", r"\[")):
            aot.check((spec,), (value,))


def test_every_shipped_world_binds_arrays_the_signature_accepts():
    from roombactl.engine.compile import compile_behavior
    from roombactl.sim.fastpath.engine import Loop
    from roombactl.sim.world import shipped_worlds

    for world in shipped_worlds():
        prepared = prepare("behaviors/fsm.yaml", world=world)
        compiled = compile_behavior(prepared.behavior, events=True)
        loop = Loop(compiled, prepared.world, prepared.behavior.robot, coverage=True)
        bound = tuple(loop.bind[n] for n in ("W_P", "W_ALL", "W_GS", "W_GI", "W_SS", "W_SI"))
        aot.check(aot.RUN_ARGS[5:11], bound)


def test_the_cache_key_follows_the_compiled_library_and_the_machine(monkeypatch):
    source = "def run():\n    pass\n"
    key = codegen.source_key(source)
    monkeypatch.setattr(aot, "host_id", lambda: "another cpu")
    assert codegen.source_key(source) != key
    assert {f.name for f in codegen.KERNEL_FILES} >= {"lib.py", "layout.py", "scan.py"}


def test_the_cache_key_follows_the_kernel_files_on_disk_within_a_process(tmp_path, monkeypatch):
    """The kernel files' text is read once, not on every call, yet a file edited in a
    process's life changes the key at once (a build child reads the files afresh)."""
    copies = []
    for f in codegen.KERNEL_FILES:
        copy = tmp_path / f.name
        copy.write_text(f.read_text(encoding="utf-8"), encoding="utf-8")
        copies.append(copy)
    monkeypatch.setattr(codegen, "KERNEL_FILES", tuple(copies))
    source = "def run():\n    pass\n"
    key = codegen.source_key(source)
    assert codegen.source_key(source) == key
    copies[2].write_text(copies[2].read_text(encoding="utf-8") + "# edited\n", encoding="utf-8")
    assert codegen.source_key(source) != key


def test_a_run_in_process_uses_the_extension(tmp_path, monkeypatch):
    monkeypatch.setenv("ROOMBACTL_CACHE_DIR", str(tmp_path / "cache"))
    # A behavior of this test's own: no other test has loaded its loop in this process.
    text = own_lab_fsm(101)
    mine = tmp_path / "mine.yaml"
    mine.write_text(text)
    prepared = prepare(str(mine))
    fast = run(prepared, duration=30, seed=1, engine="fast", coverage=True)
    mine_loaded = [
        f for k, f in codegen._loaded.items() if (tmp_path / "cache" / f"loop_{k}.py").exists()
    ]
    (functions,) = mine_loaded
    assert functions.ahead_of_time
    slow = run(prepared, duration=30, seed=1, engine="python", coverage=True)
    assert fast.final_pose == slow.final_pose
    assert fast.extras["coverage"] == slow.extras["coverage"]


@pytest.mark.parametrize("keep", [0, 4096, 100_000, None])
def test_a_damaged_extension_is_built_again(tmp_path, keep):
    """Truncated (or not an extension at all), it is never loaded: dlopen can die of a
    truncated file (SIGBUS) instead of raising. It is removed and built again."""
    cache = tmp_path / "cache"
    first = _child(cache, "behaviors/fsm.yaml", duration=60)
    (built,) = cache.glob(f"loop_*{aot.SUFFIX}")
    whole = built.read_bytes()
    built.write_bytes(b"not a shared object" if keep is None else whole[:keep])
    again = _child(cache, "behaviors/fsm.yaml", duration=60)
    assert aot.sealed(built) and len(built.read_bytes()) > 100_000
    assert again == first  # numba-free both times, the same figures


def test_the_seal_covers_every_byte():
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "x.so"
        body = bytes(range(256)) * 10
        path.write_bytes(body + aot.SEAL + __import__("hashlib").sha256(body).digest())
        assert aot.sealed(path)
        data = bytearray(path.read_bytes())
        data[100] ^= 1
        path.write_bytes(bytes(data))
        assert not aot.sealed(path)
        path.write_bytes(body)
        assert not aot.sealed(path)


def test_a_killed_build_is_no_verdict_but_a_failed_one_holds_a_day(tmp_path, monkeypatch):
    import subprocess as sp
    import time

    source = tmp_path / "loop.py"
    source.write_text("")
    outcome = {"rc": -9}

    def fake_run(command, **kw):
        return sp.CompletedProcess(command, outcome["rc"], "", "the reason")

    monkeypatch.setattr(aot, "_run_child", fake_run)
    assert aot.build(source, "k", tmp_path) is None
    assert not aot.failure_path(tmp_path, "k").exists()  # killed (the OOM killer): try again
    outcome["rc"] = 1
    assert aot.build(source, "k", tmp_path) is None
    note = aot.failure_path(tmp_path, "k")
    assert "the reason" in note.read_text() and aot.failed_recently(tmp_path, "k")
    old = time.time() - aot.FAILURE_HOLDS - 1
    os.utime(note, (old, old))
    assert not aot.failed_recently(tmp_path, "k")  # a day on, the next run tries again


def test_builds_killed_half_way_leave_nothing_for_long(tmp_path, monkeypatch):
    import subprocess as sp
    import time

    stale, fresh = tmp_path / ".aot-stale", tmp_path / ".aot-fresh"
    stale.mkdir()
    fresh.mkdir()  # a build running right now
    old = time.time() - aot.STALE_BUILD - 1
    os.utime(stale, (old, old))
    monkeypatch.setattr(aot, "_run_child", lambda c, **kw: sp.CompletedProcess(c, 1, "", ""))
    aot.build(tmp_path / "loop.py", "k", tmp_path)
    assert not stale.exists() and fresh.exists()


def test_no_aot_takes_0_as_off(monkeypatch):
    for value, off in (("1", True), ("yes", True), ("0", False), ("", False)):
        monkeypatch.setenv("ROOMBACTL_NO_AOT", value)
        assert aot.disabled() is off


def test_a_read_only_cache_builds_into_a_private_temporary_one_that_auto_sees(
    tmp_path, monkeypatch
):
    import tempfile

    from roombactl.sim import fastpath

    afile = tmp_path / "a-file"
    afile.write_text("")
    monkeypatch.setenv("ROOMBACTL_CACHE_DIR", str(afile / "cache"))  # cannot be made
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    text = own_lab_fsm(102)
    mine = tmp_path / "mine.yaml"
    mine.write_text(text)
    prepared = prepare(str(mine))
    private = tmp_path / "tmp" / f"roombactl-fast-{os.getuid()}"
    run(prepared, duration=5, engine="fast")
    assert list(private.glob(f"loop_*{aot.SUFFIX}"))
    assert private.stat().st_mode & 0o077 == 0
    codegen._loaded.clear()  # as a new process would find it
    assert fastpath.compiled_already(prepared) == fastpath.EXTENSION


def test_a_temporary_cache_others_can_write_is_never_loaded(tmp_path, monkeypatch):
    import tempfile

    afile = tmp_path / "a-file"
    afile.write_text("")
    monkeypatch.setenv("ROOMBACTL_CACHE_DIR", str(afile / "cache"))
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    shared = tmp_path / "tmp" / f"roombactl-fast-{os.getuid()}"
    shared.mkdir(parents=True)
    shared.chmod(0o777)  # anyone could have put code there
    assert codegen._readable() == [afile / "cache"]
    folder = codegen._folder()
    assert folder != shared and folder.parent == tmp_path / "tmp"
    assert folder.stat().st_mode & 0o077 == 0


def _cli_run(cache: Path, path: Path, duration: float) -> dict:
    env = {**os.environ, "ROOMBACTL_CACHE_DIR": str(cache)}
    out = subprocess.run(
        [sys.executable, "-m", "roombactl", "run", str(path), "--duration", str(duration),
         "--json"],
        capture_output=True, text=True, env=env, timeout=600, cwd=ROOT,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    figures = json.loads(out.stdout)
    for timing in ("wall_time", "real_time_factor", "steps_per_second"):
        figures.pop(timing)
    return figures


def test_a_long_run_kept_on_cpython_leaves_its_loop_building_for_the_next(tmp_path):
    """`auto` keeps a first run of 200,000 steps on CPython (nothing is built yet, and
    building costs more than it saves once); it leaves the loop building in a detached
    process, so that the next run loads it. A short run leaves nothing behind."""
    import time

    from roombactl.sim import fastpath

    text = own_lab_fsm(103)
    mine = tmp_path / "mine.yaml"
    mine.write_text(text)
    cache = tmp_path / "cache"
    steps = fastpath.AUTO_CACHED_STEPS
    _cli_run(cache, mine, (steps - 600) / 60)  # one step = 1/60 s
    assert not list(cache.glob("loop_*"))
    first = _cli_run(cache, mine, steps / 60)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and (
        list(cache.glob("loop_*.building")) or not list(cache.glob(f"loop_*{aot.SUFFIX}"))
    ):
        time.sleep(0.5)
    assert list(cache.glob(f"loop_*{aot.SUFFIX}")) and not list(cache.glob("loop_*.building"))
    assert not list(cache.glob(".aot-*"))  # the build's temporary folder is gone
    code = (
        "import sys; from roombactl.sim.api import prepare; from roombactl.sim import fastpath;"
        f" print(fastpath.compiled_already(prepare({str(mine)!r})))"
    )
    env = {**os.environ, "ROOMBACTL_CACHE_DIR": str(cache)}
    kind = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert kind.stdout.strip() == "extension", kind.stderr
    assert _cli_run(cache, mine, steps / 60) == first  # now compiled: the same figures


def test_only_one_detached_build_claims_a_loop(tmp_path):
    source = tmp_path / "loop.py"
    source.write_text("")
    claim = aot.building_path(tmp_path, "k")
    claim.write_text("")
    assert aot.build_detached(source, "k", tmp_path) is False  # someone is building it
    old = claim.stat().st_mtime - aot.BUILDING_STALE - 1
    os.utime(claim, (old, old))  # an abandoned claim (its builder was killed)
    assert aot.build_detached(source, "k", tmp_path) is True


def test_a_deferred_ctrl_c_stops_the_build_child_at_once(monkeypatch):
    """The command line defers a Ctrl-C during a run (sim.interrupts), and the build is one
    long step of it: the child is stopped, and KeyboardInterrupt raised, without waiting
    for the build to end."""
    import time

    import roombactl.sim.interrupts as interrupts

    monkeypatch.setattr(interrupts, "requested", lambda: True)
    started = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        aot._run_child([sys.executable, "-c", "import time; time.sleep(60)"])
    assert time.monotonic() - started < 30


def test_the_build_child_s_output_is_kept_for_the_note():
    done = aot._run_child([sys.executable, "-c", "import sys; print('out'); sys.exit('why')"])
    assert done.returncode == 1 and done.stdout == "out\n" and "why" in done.stderr


def test_the_build_child_imports_nothing_from_the_working_directory(tmp_path, monkeypatch):
    """``python -m`` would put the working directory first on sys.path: a behavior's
    folder holding a numba/ of its own must not run (nor break the build)."""
    planted = tmp_path / "numba"
    planted.mkdir()
    marker = tmp_path / "ran"
    (planted / "__init__.py").write_text(f"open({str(marker)!r}, 'w').close()\n")
    monkeypatch.chdir(tmp_path)
    probe = "import numba, sys; print(numba.__file__)"
    done = aot._run_child([sys.executable, "-c", probe])
    assert done.returncode == 0 and not marker.exists(), done.stderr
    assert str(tmp_path) not in done.stdout


def test_a_hung_build_is_stopped_and_counts_as_failed(tmp_path):
    done = aot._run_child([sys.executable, "-c", "import time; time.sleep(60)"], timeout=0.5)
    assert done.returncode == -1 and "stopped after" in done.stderr


def test_an_extension_built_whole_that_will_not_load_is_noted_and_not_counted_on(
    tmp_path, monkeypatch
):
    from roombactl.sim import fastpath

    monkeypatch.setenv("ROOMBACTL_CACHE_DIR", str(tmp_path / "cache"))
    text = own_lab_fsm(104)
    mine = tmp_path / "mine.yaml"
    mine.write_text(text)
    prepared = prepare(str(mine))
    monkeypatch.setattr(codegen, "_import_extension", lambda name, path: None)  # noexec /tmp
    fast = run(prepared, duration=5, engine="fast")  # built, not loaded: numba runs it
    (note,) = (tmp_path / "cache").glob("loop_*.aot-failed")
    assert "does not load" in note.read_text()
    codegen._loaded.clear()
    assert fastpath.compiled_already(prepared) != fastpath.EXTENSION
    assert fast.final_pose == run(prepared, duration=5, engine="python").final_pose


def test_a_background_build_that_cannot_start_never_fails_the_run(monkeypatch):
    from roombactl.sim import fastpath

    def broken(source):
        raise OSError("no space left on device")

    monkeypatch.setattr(codegen, "build_detached", broken)
    steps = fastpath.AUTO_CACHED_STEPS  # long enough: it gets as far as starting one
    assert fastpath.build_later(prepare("behaviors/fsm.yaml"), steps) is False
