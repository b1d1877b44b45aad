"""Compile a loop module ahead of time: numba's ``pycc`` turns the loop's ``run`` and the
fault ``scan`` into a C extension that loads without importing numba.

Loading numba and setting up its cached machine code costs about 0.7 s a process: more
than a 20,000 s run itself takes compiled (0.14 s), and as much as a tuned hand-written
CPython loop takes for the whole run. An extension module loads in milliseconds, so a
behavior run a second time pays neither.

The build runs in a child process (``python -m roombactl.sim.fastpath.aot``), so that
the compiler's output never reaches the run's own stdout and stderr, and so that the
parent never imports numba. It needs a C compiler; without one (or should the build fail
for any other reason) the loop is compiled by numba in the process, as before, and a
note beside the module says why.

The exported signatures are fixed here. A compiled extension does not check its
arguments' element types, only their number of dimensions, so the engine builds every
array with the dtype written here, and ``check`` makes sure of it before every call.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import platform
import shutil
import signal
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path

import numpy as np

from ..lifetime import die_with_parent


def _specs(text: str) -> tuple[str, ...]:
    return tuple(text.split())


# Arguments of the loop's run (codegen.loop_source), in order: "i8"/"f8" for int64 and
# float64 scalars, "b" for booleans, "i8[:]", "f8[:,:]"... for C-contiguous arrays.
RUN_ARGS = _specs(
    "i8 b b i8[:] f8[:] "  # steps, TRACE, COVER, mt, gs
    "f8[:,:] i8[:] i8[:] i8[:] i8[:] i8[:] "  # W_P, W_ALL, W_GS, W_GI, W_SS, W_SI
    "i8[:,:] f8[:] f8[:] f8[:,:] f8[:] f8[:] f8[:] i8[:] i8[:] "  # CV_D .. CV_REC
    "f8[:] f8[:] f8[:,:] i8[:] "  # CV_PX, CV_PY, CV_H, CV_R
    "f8[:,:] i8[:,:] f8[:,:] i8[:,:] "  # TR_F, TR_I, BK_F, BK_I
    "f8[:]"  # KF: the float literals of a parametrized loop (codegen.parametrize)
)
# done, x, y, theta, vc, wc, entries, occupancy, events, bumps, distance, changes,
# cleaned cells, event list, finished, active
RUN_RETURNS = _specs("i8 f8 f8 f8 f8 f8 i8[:] i8[:] i8 i8 f8 i8 i8 i8[:] i8 i8")
# faults.detector_after's call of scan.scan
SCAN_ARGS = _specs("f8[:,:] i8[:,:] i8 f8 b f8 i8 f8 f8 i8 f8 f8 f8 f8")
SCAN_RETURNS = "f8[:,:]"

SUFFIX = sysconfig.get_config_var("EXT_SUFFIX") or ".so"
_DTYPES = {"i8": np.dtype(np.int64), "f8": np.dtype(np.float64)}
_SCALARS = {"b": (bool, np.bool_), "i8": (int, np.integer), "f8": (float, np.floating)}


def _parse(spec: str) -> tuple[str, int | None]:
    """A spec's element type ("i8", "f8", "b") and dimensions (None: a scalar)."""
    return (spec.split("[")[0], spec.count(":")) if "[" in spec else (spec, None)


def check(specs: tuple[str, ...], values: tuple) -> None:
    """Raise TypeError unless ``values`` type as ``specs`` say (an extension would read an
    int64 array as float64 without a word). Python ints, floats and bools pass as scalars."""
    for n, (spec, value) in enumerate(zip(specs, values, strict=True)):
        base, dims = _parse(spec)
        if dims is None:
            ok = isinstance(value, _SCALARS[base])
        else:
            ok = (
                isinstance(value, np.ndarray)
                and value.ndim == dims
                and value.dtype == _DTYPES[base]
                and value.flags.c_contiguous
            )
        if not ok:
            shown = getattr(value, "dtype", type(value).__name__)
            raise TypeError(f"argument {n} of a compiled loop: {shown} where {spec} is due")


def host_id() -> str:
    """What the machine code depends on besides its source: the CPU it is tuned for (a
    cache shared by machines, a cluster's home directory, never loads another's)."""
    return _cpu()


@functools.lru_cache(maxsize=1)
def _cpu() -> str:  # (read once per process)
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            lines = [ln for ln in f if ln.startswith(("model name", "flags", "Features"))]
        return "".join(sorted(set(lines)))
    except OSError:
        return f"{platform.machine()} {platform.processor()}"


def module_name(key: str) -> str:
    return f"roombactl_fast_loop_{key}"


def extension_path(folder: Path, key: str) -> Path:
    return folder / f"loop_{key}{SUFFIX}"


def failure_path(folder: Path, key: str) -> Path:
    """Where a failed build leaves its reason, so that later runs go straight to numba."""
    return folder / f"loop_{key}.aot-failed"


def disabled() -> bool:
    """$ROOMBACTL_NO_AOT (set, and not 0: compile with numba in the process, never ahead of
    time)."""
    return os.environ.get("ROOMBACTL_NO_AOT", "").strip() not in ("", "0")


# A failed build's note holds for this long; then the next run tries again (a compiler
# installed since, a build killed once).
FAILURE_HOLDS = 86_400.0
# A build taking longer than this is stopped (a hung compiler) and counts as failed.
BUILD_TIMEOUT = 600.0
# The address space a detached build (and the compiler it runs) may take: past it the
# build fails (MemoryError, noted for a day) instead of taking the machine down. Loops
# within MAX_FAST_LINES (sim.fastpath) build in at most about 1 GB of RSS (1.3 GB of
# address space); this leaves room for a bigger machine's compiler, never a runaway one.
DETACHED_MEMORY = 4 * 2**30
# The build child is told its parent's process id this way, and dies when that is gone.
PARENT_ENV = "ROOMBACTL_AOT_PARENT"
# A build's temporary folder older than this was left by a build that was killed.
STALE_BUILD = 3_600.0
# The seal appended to a built extension: a truncated or damaged file must never reach
# dlopen, which can die of it (SIGBUS) instead of raising. The dynamic loader reads only
# what the ELF headers point at, so trailing bytes change nothing.
SEAL = b"roombactl-aot-sha256:"
SEAL_SIZE = len(SEAL) + 32


def sealed(path: Path) -> bool:
    """Whether the extension at ``path`` is whole: it ends with the seal of its content."""
    try:
        data = path.read_bytes()
    except OSError:
        return False
    body, seal = data[:-SEAL_SIZE], data[-SEAL_SIZE:]
    return len(data) > SEAL_SIZE and seal == SEAL + hashlib.sha256(body).digest()


def note_failure(folder: Path, key: str, why: str) -> None:
    """Leave the reason a loop could not be built (or loaded) beside it, for a day."""
    from ..outputs import OutputError, atomic_output

    with (
        contextlib.suppress(OSError, OutputError),
        atomic_output(str(failure_path(folder, key))) as f,
    ):
        f.write(why)


def failed_recently(folder: Path, key: str) -> bool:
    note = failure_path(folder, key)
    try:
        return time.time() - note.stat().st_mtime < FAILURE_HOLDS
    except OSError:
        return False


def build(source_path: Path, key: str, folder: Path) -> Path | None:
    """Build the extension of the loop module at ``source_path`` (in a child process); its
    path, or None when it cannot be built (the reason is left in failure_path for a day,
    unless the child was killed by a signal: that says nothing about the next try)."""
    target = extension_path(folder, key)
    if failed_recently(folder, key):
        return None
    _sweep(folder)
    if sys.stderr.isatty():
        print("roombactl: compiling this behavior's loop, once (5-15 s)...", file=sys.stderr)
    with tempfile.TemporaryDirectory(dir=folder, prefix=".aot-") as tmp:
        command = [sys.executable, "-m", "roombactl.sim.fastpath.aot", str(source_path), key, tmp]
        try:
            done = _run_child(command, timeout=BUILD_TIMEOUT, env={PARENT_ENV: str(os.getpid())})
        except OSError as exc:
            done = subprocess.CompletedProcess(command, 1, "", str(exc))
        built = Path(tmp) / target.name
        if done.returncode != 0 or not built.is_file():
            if done.returncode >= 0 or done.returncode == -1:  # -1: stopped, hung
                why = f"{' '.join(command)}\nexit {done.returncode}\n{done.stderr[-4000:]}"
                note_failure(folder, key, why)
            return None
        body = built.read_bytes()
        with open(built, "ab") as f:
            f.write(SEAL + hashlib.sha256(body).digest())
        os.replace(built, target)  # atomic: a concurrent run never loads half a file
    failure_path(folder, key).unlink(missing_ok=True)
    return target


def _run_child(
    command: list[str], timeout: float | None = None, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess:
    """Run the build child to its end, or until a Ctrl-C: one the command line deferred
    (sim.interrupts: a run stops between blocks, and the build is one long block) stops
    the child, and the C compiler it runs, and raises KeyboardInterrupt, as one raised here
    does. Past ``timeout`` seconds (a hung compiler) it is stopped, exit code -1. (Should
    this process die instead, SIGKILL or SIGTERM, the build child sees it: die_with_parent.)
    ``env``: more environment variables for the child."""
    from ..interrupts import requested

    deadline = None if timeout is None else time.monotonic() + timeout
    hung = False
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        # A session of its own: the terminal's Ctrl-C reaches this process, which stops
        # the whole group (pycc runs gcc as grandchildren).
        child = subprocess.Popen(
            command, stdin=subprocess.DEVNULL, stdout=out, stderr=err, env=_child_env(env),
            text=True, errors="replace", start_new_session=True, cwd=_SAFE_CWD,
        )  # fmt: skip
        try:
            while True:
                try:
                    child.wait(timeout=0.1)
                    finished = True
                except subprocess.TimeoutExpired:
                    finished = False
                if requested():  # even when it has just ended: the run stops anyway
                    raise KeyboardInterrupt
                if finished:
                    break
                if deadline is not None and time.monotonic() > deadline:
                    _stop(child)
                    err.write(f"\nstopped after {timeout:g} s\n")
                    hung = True
                    break
        except BaseException:
            _stop(child)
            raise
        out.seek(0)
        err.seek(0)
        code = -1 if hung else child.returncode
        return subprocess.CompletedProcess(command, code, out.read(), err.read())


def _stop(child: subprocess.Popen) -> None:
    with contextlib.suppress(OSError):
        os.killpg(child.pid, signal.SIGKILL)
    child.kill()
    child.wait()


def _sweep(folder: Path) -> None:
    """Remove the temporary folders of builds that were killed (SIGTERM, SIGKILL)."""
    now = time.time()
    for old in folder.glob(".aot-*"):
        with contextlib.suppress(OSError):
            if now - old.stat().st_mtime > STALE_BUILD:
                shutil.rmtree(old, ignore_errors=True)


# A build claims a behavior's loop with this file; one older than this was abandoned.
BUILDING_STALE = 900.0


def building_path(folder: Path, key: str) -> Path:
    return folder / f"loop_{key}.building"


def build_detached(source_path: Path, key: str, folder: Path) -> bool:
    """Start ``build`` in a detached process (its own session, so that a Ctrl-C in this
    terminal does not stop it, at low priority, all its output discarded), unless another
    one is building this loop already. Whether one was started."""
    claim = building_path(folder, key)
    try:
        fd = os.open(claim, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        try:
            fresh = time.time() - claim.stat().st_mtime < BUILDING_STALE
        except OSError:
            fresh = False  # it has just finished
        if fresh:
            return False
        claim.unlink(missing_ok=True)
        return build_detached(source_path, key, folder)
    except OSError:
        return False
    os.close(fd)
    try:
        subprocess.Popen(
            [sys.executable, "-m", "roombactl.sim.fastpath.aot", "--detached",
             str(source_path), key, str(folder)],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            start_new_session=True, close_fds=True, env=_child_env(), cwd=_SAFE_CWD,
        )  # fmt: skip
    except OSError:
        claim.unlink(missing_ok=True)
        return False
    return True


def _detached(source_path: str, key: str, folder: str) -> None:
    """The detached builder: nice, bounded (DETACHED_MEMORY, which its build child and the
    compiler inherit; BUILD_TIMEOUT in ``build``), build, release the claim. No one waits
    for it, so that nothing it builds can take the machine down."""
    with contextlib.suppress(OSError):
        os.nice(10)
    limit_memory(DETACHED_MEMORY)
    try:
        build(Path(source_path), key, Path(folder))
    finally:
        building_path(Path(folder), key).unlink(missing_ok=True)


# Where build children run: ``python -m`` puts its working directory first on sys.path
# (unless PYTHONSAFEPATH, set too), and a behavior's folder could hold a numba/ or
# roombactl/ of its own.
_SAFE_CWD = os.path.abspath(os.sep)


def _child_env(extra: dict[str, str] | None = None) -> dict[str, str]:
    """The child imports what this process imports, however it found the package, and
    nothing from its working directory (PYTHONSAFEPATH, Python 3.11+)."""
    path = os.pathsep.join(p for p in sys.path if p)
    env = {**os.environ, "PYTHONPATH": path, "PYTHONSAFEPATH": "1", **(extra or {})}
    if not extra or PARENT_ENV not in extra:
        env.pop(PARENT_ENV, None)  # (a detached builder is no one's child: never inherited)
    return env


def limit_memory(limit: int) -> None:
    """Cap this process's address space (and its children's: rlimits are inherited) at
    ``limit`` bytes, or lower (a hard limit already below it stays)."""
    try:
        import resource
    except ImportError:  # not POSIX
        return
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    if soft == resource.RLIM_INFINITY or soft > limit:
        with contextlib.suppress(ValueError, OSError):
            resource.setrlimit(resource.RLIMIT_AS, (limit, hard))


def _types(spec: str):
    from numba import types

    scalar = {"i8": types.int64, "f8": types.float64, "b": types.boolean}
    base, dims = _parse(spec)
    return scalar[base] if dims is None else types.Array(scalar[base], dims, "C")


def signatures():
    """The numba signatures of run and scan."""
    from numba import types

    run = types.Tuple(tuple(_types(t) for t in RUN_RETURNS))(*(_types(t) for t in RUN_ARGS))
    scan = _types(SCAN_RETURNS)(*(_types(t) for t in SCAN_ARGS))
    return run, scan


def _main(source_path: str, key: str, out: str) -> None:
    """The child: import the loop module (numba's njit, not compiled) and export it."""
    parent = os.environ.get(PARENT_ENV, "")
    if parent.isdigit():
        die_with_parent(int(parent))
    import importlib.util
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # pycc is marked for deprecation
        from numba.pycc import CC

    spec = importlib.util.spec_from_file_location(f"roombactl_aot_source_{key}", source_path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    run_sig, scan_sig = signatures()
    cc = CC(module_name(key))
    cc.output_dir = out
    cc.output_file = extension_path(Path(out), key).name
    cc.target_cpu = "host"  # host_id() is part of the cache key
    cc.verbose = False
    cc.export("run", run_sig)(module.run.py_func)
    cc.export("scan", scan_sig)(module.scan.py_func)
    from .codegen import deep_enough_for_numba

    deep_enough_for_numba()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cc.compile()


if __name__ == "__main__":
    if sys.argv[1] == "--detached":
        _detached(*sys.argv[2:5])
    else:
        _main(*sys.argv[1:4])
