"""Generate the compiled loop's source from the same pieces as the CPython loop, and load
it through the on-disk cache.

The step is ``runner.step_body`` (the behavior's tick from engine/compile, the kinematics,
the world's contact and sensor code in array form). The scaffolding around it keeps what
hooks and sinks would have seen in arrays (per step for traces, per block for block
hooks) and marks coverage in the loop. A handful of rewrites, done on the syntax tree so
that they follow whatever the compilers generate, make the code numba's:

- a draw ``fn_uniform(a, b)`` gets the run's generator state: ``fn_uniform(mt, gs, a, b)``;
- ``fn_min(a, b, c)`` folds to ``fn_min(fn_min(a, b), c)`` (CPython's order);
- ``a ** b`` becomes ``fn_pow(a, b)`` (CPython's errors);
- the event list ``EV`` becomes one list for the whole run, ``EVL``.

The module is written to a cache directory under a name made of the hash of its source
(and of this package's and numba's versions), and imported from there: numba's own cache
sits next to it, so a second run of the same behavior loads machine code, no compile.
"""

from __future__ import annotations

import ast
import contextlib
import functools
import hashlib
import importlib.util
import os
import stat
import sys
import tempfile
import threading
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

from roombactl.engine.compile import CompiledBehavior
from roombactl.engine.expressions import function_local
from roombactl.engine.ir import RobotParams

from ..recent import Recent
from ..runner import BLOCK_SECONDS, finish_lines, resolve_start, step_body
from ..world import World
from . import Unsupported

# The compiled code besides the loop's own source: part of its cache key.
KERNEL_FILES = (
    *(
        Path(__file__).with_name(f)
        for f in ("lib.py", "layout.py", "segments.py", "scan.py", "faults.py", "aot.py")
        # (faults: scan's columns)
    ),
    Path(__file__).parent.parent / "geometry.py",  # (lib compiles its narrow phase)
)
# Names the loop may call besides the library's fn_* (bound in lib.py).
_SCAFFOLD_NAMES = {"fn_inf", "fn_nan", "fn_hypot", "fn_cos", "fn_sin", "fn_pow"}

TRACE_FLOATS = 5  # x, y, theta, vc, wc at the step's start
TRACE_INTS = 3  # bumper, active, events fired so far
BLOCK_FLOATS = 5  # x, y, theta, vc, wc at the block's end
BLOCK_INTS = 8  # done, bumper, press start, events, bumps, root finished, changes, active


# Marking the buffered poses (the loop's locals: ``cn`` poses in CV_PX, CV_PY).
_MARK = (
    "        cnew, cst = cov_batch(CV_D, CV_LO, CV_HI, CV_S, CV_Y, CV_PAR,"
    " CV_PX, CV_PY, cn, cst, CV_H, CV_R)",
    "        ccount += cnew",
    "        cn = 0",
)


def block_steps(dt: float) -> int:
    return max(1, round(BLOCK_SECONDS / dt))


def loop_source(compiled: CompiledBehavior, world: World, robot: RobotParams) -> str:
    """The module source of the compiled ``run``; raises Unsupported. One loop serves
    every run of the behavior in the world: tracing and coverage are switched per run
    (``TRACE``, ``COVER``), so they never cost a compile of their own. ``compiled`` must
    have events on (``EV``), which traces need."""
    return ast.unparse(_numba_tree(_module(compiled, world, robot), compiled)) + "\n"


def loop_template(
    compiled: CompiledBehavior, world: World, robot: RobotParams
) -> tuple[str, tuple[float, ...]]:
    """``parametrize(loop_source(...))`` in one pass over the syntax tree (a sweep makes one
    a grid point): the loop the fast path compiles, and the values of its literals."""
    tree = _numba_tree(_module(compiled, world, robot), compiled)
    values = _parametrized(tree)
    return ast.unparse(tree) + "\n", values


def _module(compiled: CompiledBehavior, world: World, robot: RobotParams) -> str:
    """The loop's module source as generated, before the rewrites that make it numba's."""
    n = len(compiled.names)
    dt = compiled.behavior.dt
    active = compiled.active_local
    observe = [
        "if TRACE:",
        "    TR_F[k, 0] = x",
        "    TR_F[k, 1] = y",
        "    TR_F[k, 2] = theta",
        "    TR_F[k, 3] = vc",
        "    TR_F[k, 4] = wc",
        "    TR_I[k, 0] = bumper",
        f"    TR_I[k, 1] = {active}",
        "    TR_I[k, 2] = len(EVL)",
    ]
    body = step_body(compiled, world, robot, observe=observe, arrays=True)
    body += finish_lines(compiled)
    body = [
        # The step's pose joins the buffer (repeats too: cov_batch drops them, so a step
        # pays two stores); the buffer is marked at each flush (and when full), so the
        # count is exact at every boundary (segments.py).
        # (The next sample point is a local, cnext: the buffer's stores cannot move it.)
        "if COVER:",
        "    CV_PX[cn] = x",
        "    CV_PY[cn] = y",
        "    cn += 1",
        "    if cn == CV_NP or cnext == k + 1:",
        *_MARK,
        "        if cnext == k + 1:",
        # (Rows pending only after poses went one at a time, cov_add: most seconds have
        # none, and skip the call.)
        "            if cst[2] <= cst[3]:",
        "                cnew, cst = cov_flush(CV_D, CV_LO, CV_HI, CV_W, CV_PAR, cst)",
        "                ccount += cnew",
        "            CV_REC[cb] = ccount",
        "            cb += 1",
        "            cnext = CV_B[cb]",
        *body,
    ]
    block = block_steps(dt)
    x0, y0, th0 = resolve_start(robot, world)
    init_active = compiled.initial_active if compiled.initial_active >= 0 else n
    bind = world.array_bindings(robot.radius, robot.max_linear_speed * dt, compiled.sensors_read)
    lines = [
        f"# roombactl compiled loop: {compiled.name!r} in world {world.name!r}",
        "import math",
        "import numpy as np",
        "from numba import njit",
        "from roombactl.sim.fastpath.lib import *",
        "from roombactl.sim.fastpath.segments import cov_batch",
        "from roombactl.sim.fastpath.scan import scan",
        f"DT = {dt!r}",
        "fn_inf = math.inf",
        *(f"{name} = {bind[name]!r}" for name in ("W_NP", "W_R", "W_STEP", "W_RANGE")),
        "",
        "@njit(cache=True, nogil=True)",
        "def run(steps, TRACE, COVER, mt, gs, W_P, W_ALL, W_GS, W_GI, W_SS, W_SI,"
        " CV_D, CV_LO, CV_HI, CV_W, CV_S, CV_Y, CV_PAR, CV_B, CV_REC,"
        " CV_PX, CV_PY, CV_H, CV_R, TR_F, TR_I, BK_F, BK_I, KF):",
        f"    x = {float(x0)!r}; y = {float(y0)!r}; theta = {float(th0)!r}",
        "    bumper = False; bumper_left = False; bumper_right = False",
        "    wall_distance = fn_inf",
        "    v = 0.0; w = 0.0; vc = 0.0; wc = 0.0",
        f"    entries = np.zeros({n}, np.int64); occ = np.zeros({n + 1}, np.int64)",
        "    nev = 0; bumps = 0; dist = 0.0; free = 0.0; changes = 0; since = 0",
        "    k = 0; done = 0; rootfin = 0; bsince = 0; nb = 0; ccount = 0; cb = 0; cn = 0",
        "    CV_NP = len(CV_PX)",
        "    cnext = CV_B[0] if COVER else -1",
        "    cst = START",
        "    EVL = [0]",
        "    EVL.pop()",
    ]
    sense = world.sensor_code(robot.radius, compiled.sensors_read, arrays=True)
    lines += ["    " + line for line in sense]
    lines += [f"    {active} = -1", "    time_ = 0.0", f"    pa = {init_active}"]
    lines += ["    " + line for line in compiled.init]
    if compiled.kind == "fsm":
        lines.append("    active = s")
    lines += [
        f"    for b0 in range(0, steps, {block}):",
        f"        for k in range(b0, min(b0 + {block}, steps)):",
    ]
    lines += ["            " + line for line in body]
    lines += [
        "        done = k + 1",
        "        BK_F[nb, 0] = x; BK_F[nb, 1] = y; BK_F[nb, 2] = theta",
        "        BK_F[nb, 3] = vc; BK_F[nb, 4] = wc",
        "        BK_I[nb, 0] = done; BK_I[nb, 1] = bumper; BK_I[nb, 2] = bsince",
        "        BK_I[nb, 3] = nev; BK_I[nb, 4] = bumps; BK_I[nb, 5] = rootfin",
        f"        BK_I[nb, 6] = changes; BK_I[nb, 7] = {active}",
        "        nb += 1",
        *["        " + line for line in finish_lines(compiled)],
        "    if COVER:",
        *_MARK,
        "        cnew, cst = cov_flush(CV_D, CV_LO, CV_HI, CV_W, CV_PAR, cst)",
        "        ccount += cnew",
        "    occ[pa] += done - since",
        "    events = np.empty(len(EVL), np.int64)",
        "    for i in range(len(EVL)):",
        "        events[i] = EVL[i]",
        # Typed exactly as aot.RUN_RETURNS, whatever the behavior's locals hold.
        "    return (np.int64(done), float(x), float(y), float(theta), float(vc), float(wc),"
        " entries, occ, np.int64(nev), np.int64(bumps), float(dist + free * DT),"
        f" np.int64(changes), np.int64(ccount), events,"
        f" np.int64({compiled.finished_local or '0'}), np.int64({active}))",
    ]
    return "\n".join(lines) + "\n"


class _Numba(ast.NodeTransformer):
    def __init__(self) -> None:
        # The package's name lists, not lib's: generating a loop imports no numba.
        from . import COMPILED_FUNCTIONS, DRAW_FUNCTIONS, VARIADIC_FUNCTIONS

        self.draws = {function_local(n) for n in DRAW_FUNCTIONS}
        self.variadic = {function_local(n) for n in VARIADIC_FUNCTIONS}
        self.known = {function_local(n) for n in COMPILED_FUNCTIONS} | _SCAFFOLD_NAMES
        self.unknown: set[str] = set()

    def visit_Call(self, node: ast.Call) -> ast.AST:
        self.generic_visit(node)
        if not isinstance(node.func, ast.Name):
            return node
        name = node.func.id
        if name.startswith("fn_") and name not in self.known:
            self.unknown.add(name)
        if name in self.draws:
            node.args = [ast.Name("mt", ast.Load()), ast.Name("gs", ast.Load()), *node.args]
        elif name in self.variadic and len(node.args) > 2:
            folded: ast.expr = node.args[0]
            for arg in node.args[1:]:
                folded = ast.Call(ast.Name(name, ast.Load()), [folded, arg], [])
            return folded
        return node

    def visit_BinOp(self, node: ast.BinOp) -> ast.AST:
        self.generic_visit(node)
        if isinstance(node.op, ast.Pow):
            return ast.Call(ast.Name("fn_pow", ast.Load()), [node.left, node.right], [])
        return node

    def visit_Name(self, node: ast.Name) -> ast.AST:
        if node.id == "EV":
            return ast.copy_location(ast.Name("EVL", node.ctx), node)
        if node.id.startswith("fn_") and node.id not in self.known:
            self.unknown.add(node.id)
        return node


class _Literals(ast.NodeTransformer):
    """Each float literal of the loop becomes a parameter, ``KF<i>`` (``parametrize``)."""

    def __init__(self) -> None:
        self.values: list[float] = []

    def _parameter(self, value: float) -> ast.Name:
        self.values.append(value)
        return ast.Name(f"KF{len(self.values) - 1}", ast.Load())

    def visit_Constant(self, node: ast.Constant) -> ast.AST:
        # 0.0 stays: a third of a loop's literals (the state's set-up), each a local and a
        # line for numba to compile; a constant that is 0.0 at a sweep's point makes that
        # point a template of its own, one build more.
        value = node.value
        return self._parameter(value) if type(value) is float and value != 0.0 else node

    def visit_UnaryOp(self, node: ast.UnaryOp) -> ast.AST:
        # -0.5 is one parameter, so that a value changing sign changes no code.
        operand = node.operand
        negative = isinstance(node.op, ast.USub) and isinstance(operand, ast.Constant)
        if negative and type(operand.value) is float:
            return self._parameter(-operand.value)
        return self.generic_visit(node)


def parametrize(source: str) -> tuple[str, tuple[float, ...]]:
    """A loop source whose float literals are parameters: (the template, the values). The
    template reads each value from its argument ``KF`` once, into a local, before
    anything else, so that it computes what the source does, bit for bit (IEEE arithmetic
    on a local is the arithmetic on the literal it holds; a power's operands too: fn_pow
    hides them from LLVM, which would rewrite a power of a known operand, in the literal
    loop as in the template). The grid points of a sweep
    differ in their constants' values only, which the compiler folds into literals: their
    loops share one template, compiled once, instead of one loop each."""
    tree = ast.parse(source)
    values = _parametrized(tree)
    return ast.unparse(tree) + "\n", values


def _parametrized(tree: ast.Module) -> tuple[float, ...]:
    """Turn the float literals of the module's ``run`` into parameters, in place; their
    values. (No locations are fixed: the tree is only unparsed.)"""
    (run,) = (n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "run")
    literals = _Literals()
    body = [literals.visit(statement) for statement in run.body]
    reads = [ast.parse(f"KF{i} = KF[{i}]").body[0] for i in range(len(literals.values))]
    run.body = reads + body
    return tuple(literals.values)


def _numba_tree(source: str, compiled: CompiledBehavior) -> ast.Module:
    """The generated module's syntax tree, rewritten as numba's (the rewrites above)."""
    tree = ast.parse(source)
    rewrite = _Numba()
    tree = rewrite.visit(tree)
    if rewrite.unknown:
        names = ", ".join(sorted(n.removeprefix("fn_") for n in rewrite.unknown))
        raise Unsupported(f"{compiled.name}: no compiled form of {names}")
    return tree


# -- the on-disk cache -------------------------------------------------------------------------
def cache_dir() -> Path:
    """$ROOMBACTL_CACHE_DIR, else $XDG_CACHE_HOME/roombactl/fast, else ~/.cache/..."""
    given = os.environ.get("ROOMBACTL_CACHE_DIR")
    if given:
        return Path(given)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "roombactl" / "fast"


def _kernel_stats() -> tuple:
    """The kernel files' sizes and times. ``api.run`` asks for a key on every call: the
    files' text (``_read_kernel``, with the versions the machine code depends on; reading
    them cost ~2.5 ms) is read again only when a file's size or time changes, so that a key
    always follows the files on disk, as a build child or another process reads them."""
    stats = []
    for f in KERNEL_FILES:
        st = f.stat()
        stats.append((st.st_mtime_ns, st.st_size))
    return tuple(stats)


@functools.lru_cache(maxsize=4)
def _read_kernel(stats: tuple) -> tuple[str, ...]:
    from importlib.metadata import version

    # numba's version from its metadata: asking costs no numba import. numpy's too: an
    # extension is built against its C API.
    texts = (f.read_text(encoding="utf-8") for f in KERNEL_FILES)
    return (*texts, version("numba"), version("numpy"), sys.version)


def source_key(source: str) -> str:
    """The cache key of a loop source (its machine code's name on disk): hashed once per
    source text and state of the kernel files in a process, while it is among the last
    few (``load`` asks at every run)."""
    from . import aot

    stats, host = _kernel_stats(), aot.host_id()
    return _keys.get((source, stats, host), lambda: _hash_key(source, stats, host))


_keys: Recent[str] = Recent(16)


def _hash_key(source: str, stats: tuple, host: str) -> str:
    h = hashlib.sha256()
    for part in (source, *_read_kernel(stats), host):
        h.update(part.encode())
        h.update(b"\0")
    return h.hexdigest()[:24]


class Functions(NamedTuple):
    """A loop module's compiled functions: the loop, and the fault scan (sim.fastpath.scan)
    compiled with it."""

    run: Callable
    scan: Callable
    ahead_of_time: bool  # an extension module (aot), not numba's in-process dispatchers


_loaded: dict[str, Functions] = {}


def cached_as(source: str) -> str:
    """How this source is compiled already: "extension" (built ahead of time), "numba"
    (numba's index sits beside the module), or "" (not yet)."""
    from . import EXTENSION, NUMBA, aot

    key = source_key(source)
    if key in _loaded:
        return EXTENSION if _loaded[key].ahead_of_time else NUMBA
    folders = _readable()
    if not aot.disabled() and any(
        aot.extension_path(f, key).is_file() and not aot.failed_recently(f, key) for f in folders
    ):
        return EXTENSION
    numba_index = f"loop_{key}.*.nbi"
    return NUMBA if any(any((f / "__pycache__").glob(numba_index)) for f in folders) else ""


def _private_temp(create: bool) -> Path | None:
    """The cache used when the cache folder cannot be written: this user's own folder in
    the temporary directory, None when it is missing (and not ``create``) or is not
    private (another user's, or writable by others: its code would be loaded)."""
    folder = Path(tempfile.gettempdir()) / f"roombactl-fast-{os.getuid()}"
    try:
        if create:
            folder.mkdir(mode=0o700, exist_ok=True)
        st = os.lstat(folder)
    except OSError:
        return None
    if not stat.S_ISDIR(st.st_mode) or st.st_uid != os.getuid() or st.st_mode & 0o022:
        return None
    return folder


def _readable() -> list[Path]:
    """Where compiled loops are looked for: the cache folder, and the private temporary
    one should an earlier run have found the cache folder read-only."""
    temp = _private_temp(create=False)
    return [cache_dir(), *([temp] if temp is not None else [])]


def _folder() -> Path:
    """Where a loop is compiled into: the cache folder, else (read-only) the private
    temporary one, else a temporary folder of this process's own."""
    folder = cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        if os.access(folder, os.W_OK):
            return folder
    except OSError:
        pass
    temp = _private_temp(create=True)
    return temp if temp is not None else Path(tempfile.mkdtemp(prefix="roombactl-fast-"))


# numba's SSA pass recurses along the blocks of the loop: a deeply composed behavior (16
# included files of 23-level trees, within MAX_FAST_LINES) needed more than Python's
# default 1,000 frames and crashed with a RecursionError. Since Python 3.11 a call from
# Python to Python uses no C stack, so a higher limit costs nothing until it is used.
NUMBA_RECURSION_LIMIT = 50_000


def deep_enough_for_numba() -> None:
    """Raise this process's recursion limit for numba's compiler (never lower it)."""
    sys.setrecursionlimit(max(sys.getrecursionlimit(), NUMBA_RECURSION_LIMIT))


# A Dask worker runs chunks on several threads, and a sweep's points share one template:
# two threads asking for it at once would both build or import it (numba's dispatcher
# and sys.modules twice). Loads are rare and the first one of a key is slow: one lock.
_loading = threading.Lock()


def load(source: str) -> Functions:
    """The compiled functions of a loop source: from memory; from the extension module
    built ahead of time (built now when missing or damaged: no numba import in later
    processes); or, when that cannot be built (no C compiler, $ROOMBACTL_NO_AOT), from
    numba, through its own disk cache. One thread at a time loads (``_loading``)."""
    key = source_key(source)
    if key in _loaded:
        return _loaded[key]
    with _loading:
        if key in _loaded:  # (loaded by another thread while this one waited)
            return _loaded[key]
        return _load(source, key)


def _load(source: str, key: str) -> Functions:
    from . import aot

    if not aot.disabled():
        for place in _readable():
            if aot.failed_recently(place, key):
                continue
            functions = _import_extension(aot.module_name(key), aot.extension_path(place, key))
            if functions is not None:
                _loaded[key] = functions
                return functions
    folder = _folder()
    path = _write_source(folder, key, source)
    if not aot.disabled():
        built_now = aot.build(path, key, folder)
        if built_now is not None:
            functions = _import_extension(aot.module_name(key), built_now)
            if functions is not None:
                _loaded[key] = functions
                return functions
            # Built whole but it will not load (a noexec temporary folder...): say so, so
            # that later runs neither build it again nor count on it.
            aot.note_failure(folder, key, f"{built_now} was built but does not load")
    name = f"roombactl_fast_loop_{key}"
    deep_enough_for_numba()  # numba compiles it at its first call
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    _loaded[key] = Functions(module.run, module.scan, False)
    return _loaded[key]


def _write_source(folder: Path, key: str, source: str) -> Path:
    from ..outputs import atomic_output

    path = folder / f"loop_{key}.py"
    if not path.is_file() or path.read_text(encoding="utf-8") != source:
        with atomic_output(str(path)) as f:  # a concurrent run never imports half a file
            f.write(source)
    return path


def build_detached(source: str) -> bool:
    """Start building this source's extension in a process of its own, which outlives
    this one (aot.build_detached); False when there is nothing to start: built already,
    failed before, being built, or not buildable here."""
    from . import aot

    if aot.disabled() or os.name != "posix":
        return False
    key = source_key(source)
    folder = _folder()
    if folder not in _readable():
        return False  # a folder of this process's own: no later run would look in it
    if aot.extension_path(folder, key).is_file() or aot.failed_recently(folder, key):
        return False
    return aot.build_detached(_write_source(folder, key, source), key, folder)


def _import_extension(name: str, path: Path) -> Functions | None:
    """The functions of a built extension, or None: missing, or damaged (not whole, as its
    seal says: loading it could kill the process; or it will not load). A damaged one is
    removed, so that it is built again."""
    from . import aot

    if not path.is_file():
        return None
    if not aot.sealed(path):
        with contextlib.suppress(OSError):
            path.unlink()
        return None
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        return None
    try:
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    except (ImportError, RuntimeError):  # numpy's import_array raises either
        return None
    return Functions(module.run, module.scan, True)
