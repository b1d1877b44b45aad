"""The compiled fast path: the fused loop the runner generates, compiled by numba.

``--engine python`` runs the generated loop on CPython (``sim.runner``); ``--engine fast``
hands the same generated step (``runner.step_body``, with the world in array form) to
numba, with coverage marked inside the loop; ``--engine auto`` picks ``fast`` when numba
is installed and the work is long enough to pay for compiling it (or it is compiled
already: compiled loops are cached on disk, keyed by their source). Results are
bit-identical: same traces, summaries and coverage.

numba is optional (``pip install 'roombactl[fast]'``); without it everything runs on
CPython, and this package's ``available()`` says False.
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Callable

from roombactl.engine import options
from roombactl.engine.inputs import Bad, InputError, Naming

from ..recent import Recent

ENGINES = options.ENGINES
# auto: below this many steps loading numba and the compiled loop (about 2-3 s of CPU
# per process: numba's import and target set-up dominate; compiling, 10-30 s, happens
# once per behavior and world, then loops load from the disk cache) costs more than it
# saves.
# - A single run (``run``) keeps coverage on a spare core on CPython, about a million
#   steps a second, while the compiled loop spends most of its time marking coverage: it
#   pays from a few million steps on, so a 1.2 M-step run stays on CPython.
AUTO_STEPS = 5_000_000
# - A comparison or sweep marks coverage and watches for faults inside every run, which
#   costs CPython about 0.3 s of CPU per 600 s run against a few hundredths compiled:
#   the fast engine pays from about a million steps over all runs (measured: 10 runs of
#   600 s, CPython ahead; 30 runs, compiled about 3x ahead).
AUTO_BATCH_STEPS = 1_000_000
# - A loop compiled already (in the on-disk cache: an earlier fast run, comparison or sweep
#   of the same behavior in the same world compiled it) costs only its load. Built ahead of
#   time (sim.fastpath.aot, the usual case) that is a few milliseconds, no numba import: it
#   pays from a few thousand steps (measured, whole `run` process: 300 s, 0.50 s against
#   0.62 s on CPython; 20,000 s, 0.61 s against 1.8 s).
AUTO_BUILT_STEPS = 10_000
#   Compiled by numba in the process (no C compiler, $ROOMBACTL_NO_AOT), it costs numba's
#   import and the load, about 0.7 s, against about 1.5 us a step for a CPython run: it
#   pays from a few hundred thousand steps (measured, 1.2 M steps: 1.2 s compiled, 1.8 s
#   on CPython; 36,000 steps: CPython ahead).
AUTO_CACHED_STEPS = 200_000
# The biggest behavior the fast path compiles, in lines of its compiled step with events on
# (the tick and its set-up, engine.compile; the generated loop is that code plus about 100
# lines of scaffolding, and its size in lines or bytes follows the same count). numba's
# and pycc's compile time and memory grow faster than the code: a 5,000-state FSM (129,000
# lines) ran for 5 minutes and reached 23 GB before it was killed. Measured with
# benchmarks/big_fsm.py (25.8 lines a state), on 2 shared cores; numba in the process and
# the ahead-of-time child cost the same to within 10%:
#   states   lines    peak RSS   CPU time
#      100   2,567    0.52 GB      35 s
#      150   3,861    0.93 GB      57 s
#      250   6,381    2.46 GB     140 s
#      500  12,759    > 3.7 GB    > 420 s wall: stopped, unfinished
#    1,000  25,515    > 9.5 GB    out of a 10 GB address space after 170 s
#    2,000  51,027    > 9.5 GB    out of a 10 GB address space after 107 s (wall)
# 4,000 lines (about 150 states; 8 times the biggest shipped behavior, 477 lines) builds in
# about 1 GB and a minute; past it the cost runs away. Bigger behaviors run on CPython
# (auto), or are a usage error (--engine fast): see too_big.
MAX_FAST_LINES = 4_000
# The thresholds above are for loops of up to this many lines (the biggest shipped behavior
# has 477): a bigger loop takes longer to build (35 s at 2,567 lines, 57 s at 3,861, above)
# while CPython runs it about as fast a step as a small one (its dispatch is a binary
# search), so ``auto`` asks for proportionally more steps before it builds one (a first
# comparison of a 150-state FSM over 30 runs of 600 s took 95 s built, 7 s on CPython).
SCALE_FROM_LINES = 500
INSTALL_HINT = (
    "note: the compiled fast path would make this much faster: pip install 'roombactl[fast]'"
    " (numba)"
)

# The library functions lib.py compiles (kept here so that asking costs no numba import;
# tests/test_fastpath.py checks the two lists agree).
COMPILED_FUNCTIONS = frozenset(
    [
        "min",
        "max",
        "abs",
        "sqrt",
        "hypot",
        "sin",
        "cos",
        "tan",
        "asin",
        "acos",
        "atan",
        "atan2",
        "exp",
        "log",
        "floor",
        "ceil",
        "clamp",
        "sign",
        "wrap_angle",
        "lerp",
        "uniform",
        "normal",
    ]
)

# Of those, the random draws (which take the run's generator state) and the variadic ones
# (folded pairwise by the code generator).
DRAW_FUNCTIONS = frozenset(["uniform", "normal"])
VARIADIC_FUNCTIONS = frozenset(["min", "max"])

_available: bool | None = None


def available() -> bool:
    """Whether numba can be imported (checked once, without importing it)."""
    global _available
    if _available is None:
        if os.environ.get("ROOMBACTL_NO_NUMBA"):
            _available = False
        else:
            _available = importlib.util.find_spec("numba") is not None
    return _available


class Unsupported(Exception):
    """This behavior, world or observer cannot run on the fast path (the message says why)."""


class TooBig(Unsupported):
    """The behavior is too big to compile (MAX_FAST_LINES): the message gives its size."""


def too_big(compiled) -> str | None:
    """Why a compiled behavior (engine.compile) is too big for the fast path, or None: the
    one check of MAX_FAST_LINES, made before any loop source is generated (``choose``
    through ``compiled_already``, the fast engine's ``unsupported`` and ``Loop``, and
    ``build_later``), so that no such loop is ever compiled, in this process or another.
    It counts the code as the loop holds it, with events on (one more line per transition
    taken, and more)."""
    lines = loop_lines(compiled)
    if lines <= MAX_FAST_LINES:
        return None
    return (
        f"{compiled.name} is too big for the fast path: {lines:,} lines of compiled code,"
        f" over its limit of {MAX_FAST_LINES:,}"
    )


def loop_lines(compiled) -> int:
    """The size of a compiled behavior as the loop holds it: lines of code, events on."""
    compiled = with_events(compiled)
    return len(compiled.init) + len(compiled.tick)


def build_scale(lines: int) -> float:
    """How many times ``auto``'s build thresholds a loop of ``lines`` needs (1 up to
    SCALE_FROM_LINES, then in proportion)."""
    return max(1.0, lines / SCALE_FROM_LINES)


def with_events(compiled):
    """The compiled behavior with its events recorded (``EV``), as the compiled loop runs
    it: the same one when it has them, or nothing to record. Compiled once per compiled
    behavior (while it is among the last few asked for): ``api.run`` asks at every run."""
    if compiled.event_labels and "EV" not in "\n".join(compiled.tick):

        def make() -> tuple:
            from roombactl.engine.compile import compile_behavior

            # (It stays referenced, so that its id cannot be reused by another.)
            return (compiled, compile_behavior(compiled.behavior, events=True))

        return _with_events.get(id(compiled), make)[1]
    return compiled


_with_events: Recent[tuple] = Recent(16)


def refusal(reason: str, other: str | None = None) -> InputError:
    """The usage error of ``--engine fast`` (``engine='fast'``) for what only CPython
    runs; ``other``: the input that needs CPython (engine.inputs), named before ``reason``."""
    return InputError([Bad("engine", reason, value="fast", other=other, instead="python")])


def threshold(batch: bool = False) -> int:
    """The steps from which ``auto`` compiles: for one run, or (``batch``) for all the
    runs of a comparison or sweep together."""
    return AUTO_BATCH_STEPS if batch else AUTO_STEPS


def choose(
    engine: str,
    total_steps: int,
    *,
    batch: bool = False,
    compiled: Callable[[], str | bool] | None = None,
    sized: Callable[[], int] | None = None,
    naming: Naming = Naming.CLI,
) -> str:
    """``python`` or ``fast`` for an ``--engine`` choice and the work's size (``batch``:
    all the runs of a comparison or sweep). ``compiled`` says (when asked) whether the
    loop is compiled already, as ``compiled_already``: then ``auto`` goes fast from
    AUTO_BUILT_STEPS (an extension) or AUTO_CACHED_STEPS (numba's cache; True means that
    too). Asking it also says (raising TooBig) whether the loop is too big to compile:
    then ``auto`` stays on CPython, however long the work. ``sized`` is that size check
    alone (``check_size``: the loop's lines, or TooBig), all that ``fast`` asks: it never
    looks at the cache; ``auto`` scales its build thresholds by it (``build_scale``).
    ``fast`` without numba, or for a loop too big, is a usage error
    (engine.errors.UsageError), named as ``naming`` names its inputs."""
    from roombactl.engine.errors import UsageError

    options.choice("engine", engine, ENGINES)
    if engine == "python":
        return "python"
    if engine == "fast":
        if not available():
            fast, python = naming.of("engine", value="fast"), naming.of("engine", value="python")
            raise UsageError(f"{fast} needs numba: pip install 'roombactl[fast]' (or use {python})")
        try:
            if sized is not None:
                sized()
        except TooBig as exc:
            raise refusal(str(exc)) from None
        return "fast"
    if not available():
        return "python"
    try:
        scale = build_scale(sized()) if sized is not None else 1.0
    except TooBig:
        return "python"
    long = total_steps >= threshold(batch) * scale
    if compiled is None:
        return "fast" if long else "python"
    if not long and total_steps < AUTO_BUILT_STEPS:
        return "python"  # too short to be worth even looking at the cache
    try:
        kind = compiled()
    except TooBig:
        return "python"
    if long or kind == EXTENSION or (kind and total_steps >= AUTO_CACHED_STEPS):
        return "fast"
    return "python"


EXTENSION, NUMBA = "extension", "numba"


def compiled_already(prepared) -> str:
    """How the compiled loop of a prepared behavior (sim.api.Prepared) is in the disk
    cache: EXTENSION (built ahead of time), NUMBA (numba's cache), or "" (not at all);
    found without importing numba. Raises TooBig for a loop too big to compile. (Its
    loop is a template: an earlier run of other values of its constants built it.)"""
    from . import codegen

    source = _loop_source(prepared)
    return codegen.cached_as(source) if source is not None else ""


def _loop_source(prepared) -> str | None:
    """The source of a prepared behavior's loop (its template: codegen.loop_template);
    None if it has none (Unsupported); TooBig for one too big to compile."""
    from . import codegen

    compiled = _sized(prepared)
    try:
        return codegen.loop_template(compiled, prepared.world, prepared.behavior.robot)[0]
    except Unsupported:
        return None


# How many variants auto generates loops for to see which share a template: a loop takes
# about 20 ms to generate, while a sweep has up to 10,000 points.
TEMPLATE_SAMPLE = 64


def template_work(several, work) -> int:
    """The work auto weighs for several variants on parametric loops (``work[i]``: the
    steps of variant i): the least that one compiled template runs. Variants differing in
    their constants' values only share one template, built once (codegen.parametrize).
    Only TEMPLATE_SAMPLE variants spread over them are looked at (``spread``): when they
    all share one, so are the others taken to (a sweep's points differ in the varied
    constants only; were one not to, it would cost a build more, never a result); else
    each counts alone.
    Each variant still generates its own loop source (10-20 ms, in the parent and in the
    worker that runs it), about what CPython takes for a few thousand steps of a
    comparison's run: variants of fewer than AUTO_BUILT_STEPS steps each count alone
    too, whatever they share. Raises TooBig when a loop is too big to compile."""
    least = min(work, default=0)
    if least < AUTO_BUILT_STEPS:
        return least
    return sum(work) if _one_template(several) is not None else least


def _one_template(several) -> str | None:
    """The template TEMPLATE_SAMPLE variants spread over them all share (taken for all
    of them, as template_work says), or None."""
    seen = [_loop_source(several[i]) for i in spread(len(several))]
    return seen[0] if seen and seen[0] is not None and seen.count(seen[0]) == len(seen) else None


def spread(n: int, k: int = TEMPLATE_SAMPLE) -> list[int]:
    """``k`` indices spread evenly over ``0 .. n - 1``, both ends included (all of them when
    ``n <= k``): the points auto and the warm-up look at. A sweep's first ``--vary``
    changes slowest, so its first points all share that constant's first value: a
    constant compiled into the loop (a timeout's seconds) varied first showed them one
    template where there were several."""
    if n <= k:
        return list(range(n))
    return sorted({round(i * (n - 1) / (k - 1)) for i in range(k)})


def _sized(prepared):
    """The prepared behavior compiled as the loop holds it (events on); TooBig if it is
    too big to compile."""
    compiled = prepared.compiled(events=True)
    reason = too_big(compiled)
    if reason:
        raise TooBig(reason)
    return compiled


def check_size(several) -> int:
    """The lines of the biggest loop of several prepared behaviors (``loop_lines``); TooBig
    when one is too big for the fast path. Generates no loop source."""
    return max((loop_lines(_sized(prepared)) for prepared in several), default=0)


def build_later(prepared, steps: int) -> bool:
    """After a run of ``steps`` that ``auto`` kept on CPython: when the compiled loop, built,
    would have made it faster (from AUTO_CACHED_STEPS), leave the loop building in a process
    of its own (low priority, detached: it outlives this one), so that the next run of it
    loads it (sim.fastpath.aot). Whether a build was started: not for a shorter run, when
    numba is missing, the loop is built or being built, or it cannot be built (a failed
    build before, $ROOMBACTL_NO_AOT, an extension sensor, too big: ``unsupported`` says)."""
    if steps < AUTO_CACHED_STEPS or not available():
        return False
    from . import codegen
    from .engine import unsupported

    behavior = prepared.behavior
    try:  # best effort: the run this follows has succeeded whatever happens here
        compiled = prepared.compiled(events=True)
        if unsupported(compiled, prepared.world, behavior.robot):
            return False
        source = codegen.loop_template(compiled, prepared.world, behavior.robot)[0]
        return codegen.build_detached(source)
    except Exception:  # a full disk, numba's metadata missing, Unsupported...
        return False


def compiled_all(several) -> str:
    """compiled_already for several prepared behaviors: the least of theirs (TooBig when
    one is too big). Variants sharing one template (a sweep's points, as template_work
    takes them from TEMPLATE_SAMPLE of them) are that template's: a sweep of 10,000
    points generated 10,000 loop sources to ask (about 100 s) for the one answer."""
    from . import codegen

    shared = _one_template(several) if len(several) > TEMPLATE_SAMPLE else None
    if shared is not None:
        return codegen.cached_as(shared)
    kinds = [compiled_already(p) for p in several]
    if not all(kinds):
        return ""
    return EXTENSION if all(k == EXTENSION for k in kinds) else NUMBA


def hint(total_steps: int, *, batch: bool = False) -> str | None:
    """The one line a long sweep prints when numba is missing, else None."""
    return INSTALL_HINT if not available() and total_steps >= threshold(batch) else None


__all__ = [
    "AUTO_BATCH_STEPS",
    "AUTO_BUILT_STEPS",
    "AUTO_CACHED_STEPS",
    "AUTO_STEPS",
    "ENGINES",
    "MAX_FAST_LINES",
    "TooBig",
    "Unsupported",
    "available",
    "build_later",
    "build_scale",
    "check_size",
    "choose",
    "compiled_all",
    "compiled_already",
    "hint",
    "loop_lines",
    "spread",
    "template_work",
    "threshold",
    "too_big",
]
