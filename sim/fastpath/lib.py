"""What the compiled (numba) loop calls: the expression library, CPython's random draws,
CPython's ``math.hypot``, the world's collision and wall-sensor queries on arrays, and
in-loop coverage marking.

Everything here reproduces the CPython engine bit for bit:

- draws run CPython's own MT19937 (``random.Random``), seeded from the run's
  ``random.Random(seed).getstate()``: ``random()`` is ``genrand_res53``,
  ``uniform(a, b) = a + (b - a) * random()`` and ``gauss`` is CPython's Box-Muller with its
  cached second value;
- ``hypot`` is CPython 3.11's ``vector_norm`` for two coordinates (not libm's hypot);
- geometry is ``sim.geometry``'s own functions compiled, primitives as rows of a float array;
- every library function raises where CPython's ``math`` raises (domain errors,
  overflow), so that a run that fails on CPython fails here too: the engine then re-runs
  it on CPython for the located message.

This module imports numba: import it only through ``sim.fastpath``.
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit, types, uint64
from numba.extending import intrinsic

from .. import geometry as _geo
from . import DRAW_FUNCTIONS, VARIADIC_FUNCTIONS

# The layout's constants are globals of the compiled code; its helpers stay reachable as
# lib.* (the host side, tests).
from .layout import (  # noqa: F401
    BANDS,
    BLOCK,
    EPS,
    P_BAND,
    START,
    WORD,
    done_cells,
    done_words,
    params,
    poses,
    rng_state,
    row_centres,
    scratch,
    segment_scratch,
    unions,
)

# Every function here takes arrays but never allocates one, so none needs numba's reference
# counting, which would otherwise cost two atomic operations per array argument per call
# (a third of the time of coverage marking, a fifth of a run in a world with obstacles).
JIT = {"cache": True, "nogil": True, "_nrt": False}

# -- CPython's Mersenne Twister (Modules/_randommodule.c) ---------------------------------
MT_N, MT_M = 624, 397


@njit(**JIT)
def _mt_twist(mt):
    for kk in range(MT_N - MT_M):
        y = (mt[kk] & 0x80000000) | (mt[kk + 1] & 0x7FFFFFFF)
        mt[kk] = mt[kk + MT_M] ^ (y >> 1) ^ (0x9908B0DF if y & 1 else 0)
    for kk in range(MT_N - MT_M, MT_N - 1):
        y = (mt[kk] & 0x80000000) | (mt[kk + 1] & 0x7FFFFFFF)
        mt[kk] = mt[kk + (MT_M - MT_N)] ^ (y >> 1) ^ (0x9908B0DF if y & 1 else 0)
    y = (mt[MT_N - 1] & 0x80000000) | (mt[0] & 0x7FFFFFFF)
    mt[MT_N - 1] = mt[MT_M - 1] ^ (y >> 1) ^ (0x9908B0DF if y & 1 else 0)


@njit(**JIT)
def _mt_word(mt):
    """genrand_uint32: ``mt`` holds the 624 words then the position (int64 each)."""
    i = mt[MT_N]
    if i >= MT_N:
        _mt_twist(mt)
        i = 0
    y = mt[i]
    mt[MT_N] = i + 1
    y ^= y >> 11
    y ^= (y << 7) & 0x9D2C5680
    y ^= (y << 15) & 0xEFC60000
    y ^= y >> 18
    return y


@njit(**JIT)
def mt_random(mt):
    """random.Random.random: genrand_res53."""
    a = _mt_word(mt) >> 5
    b = _mt_word(mt) >> 6
    return (a * 67108864.0 + b) * (1.0 / 9007199254740992.0)


@njit(**JIT)
def fn_uniform(mt, gs, a, b):
    return a + (b - a) * mt_random(mt)


@njit(**JIT)
def fn_normal(mt, gs, mu, sigma):
    """random.Random.gauss; ``gs`` = [has a cached value, the cached value]."""
    if gs[0] != 0.0:
        gs[0] = 0.0
        z = gs[1]
    else:
        x2pi = mt_random(mt) * (2.0 * math.pi)
        g2rad = math.sqrt(-2.0 * math.log(1.0 - mt_random(mt)))
        z = math.cos(x2pi) * g2rad
        gs[0] = 1.0
        gs[1] = math.sin(x2pi) * g2rad
    return mu + z * sigma


# -- CPython 3.11's math.hypot for two coordinates (Modules/mathmodule.c, vector_norm) ----
@njit(**JIT)
def _two_product(a, b):
    """(fl(a*b), exact error): Veltkamp-Dekker; exact like CPython's dl_mul."""
    p = a * b
    c = 134217729.0 * a
    ah = c - (c - a)
    al = a - ah
    c = 134217729.0 * b
    bh = c - (c - b)
    bl = b - bh
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


@njit(**JIT)
def fn_hypot(x, y):
    x = abs(x)
    y = abs(y)
    if math.isinf(x) or math.isinf(y):
        return math.inf
    if math.isnan(x) or math.isnan(y):
        return math.nan
    mx = x if x > y else y
    if mx == 0.0:
        return mx
    max_e = math.frexp(mx)[1]
    if max_e < -1023:
        tiny = 2.2250738585072014e-308
        return tiny * fn_hypot(x / tiny, y / tiny)
    scale = math.ldexp(1.0, -max_e)
    csum = 1.0
    frac1 = 0.0
    frac2 = 0.0
    for v in (x, y):
        v *= scale
        hi, lo = _two_product(v, v)
        s = csum + hi
        frac2 += (csum - s) + hi
        csum = s
        frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _two_product(-h, h)
    s = csum + hi
    frac2 += (csum - s) + hi
    csum = s
    frac1 += lo
    v = csum - 1.0 + (frac1 + frac2)
    h += v / (2.0 * h)
    return h / scale


# -- the expression library, raising where CPython's math raises --------------------------
@njit(**JIT)
def fn_nan(which):
    if len(which) >= 0:
        raise ValueError("the speed command is not a number (nan)")
    return 0.0


@njit(**JIT)
def fn_min(a, b):
    return b if b < a else a  # min(): the first smallest


@njit(**JIT)
def fn_max(a, b):
    return b if b > a else a


@njit(**JIT)
def fn_abs(a):
    return abs(a)


@njit(**JIT)
def fn_sqrt(a):
    if a < 0.0:
        raise ValueError("math domain error")
    return math.sqrt(a)


@njit(**JIT)
def _finite_arg(a):
    if math.isinf(a):
        raise ValueError("math domain error")


@njit(**JIT)
def fn_sin(a):
    _finite_arg(a)
    return math.sin(a)


@njit(**JIT)
def fn_cos(a):
    _finite_arg(a)
    return math.cos(a)


@njit(**JIT)
def fn_tan(a):
    _finite_arg(a)
    return math.tan(a)


@njit(**JIT)
def fn_asin(a):
    if a < -1.0 or a > 1.0:
        raise ValueError("math domain error")
    return math.asin(a)


@njit(**JIT)
def fn_acos(a):
    if a < -1.0 or a > 1.0:
        raise ValueError("math domain error")
    return math.acos(a)


@njit(**JIT)
def fn_atan(a):
    return math.atan(a)


@njit(**JIT)
def fn_atan2(a, b):
    return math.atan2(a, b)


@njit(**JIT)
def fn_exp(a):
    r = math.exp(a)
    if math.isinf(r) and not math.isinf(a):
        raise OverflowError("math range error")
    return r


@njit(**JIT)
def _log(a):
    if a <= 0.0:
        raise ValueError("math domain error")
    return math.log(a)


@njit(**JIT)
def fn_log(a, base=math.e):
    if base == math.e:
        return _log(a)
    num = _log(a)
    den = _log(base)
    if den == 0.0:
        raise ZeroDivisionError("float division by zero")
    return num / den


@njit(**JIT)
def _integral(a):
    if math.isnan(a):
        raise ValueError("cannot convert float NaN to integer")
    if math.isinf(a):
        raise OverflowError("cannot convert float infinity to integer")


@njit(**JIT)
def fn_floor(a):
    _integral(a)
    return np.floor(a)


@njit(**JIT)
def fn_ceil(a):
    _integral(a)
    return np.ceil(a)


@njit(**JIT)
def fn_clamp(value, low, high):
    return low if value < low else high if value > high else value


@njit(**JIT)
def fn_sign(value):
    return 1.0 if value > 0 else -1.0 if value < 0 else 0.0


@njit(**JIT)
def fn_wrap_angle(angle):
    return (angle + math.pi) % math.tau - math.pi


@njit(**JIT)
def fn_lerp(a, b, fraction):
    return a + (b - a) * fraction


@intrinsic
def _opaque(typingctx, x):
    """A float64 the optimizer cannot see the value of (an empty inline asm on its bits).
    LLVM rewrites a power whose operand it knows (x ** 2.0 as x * x, 2.0 ** x as exp2(x),
    8.0 ** x as exp2(3.0 * x)), which differ from libm's pow, CPython's, in the last bits;
    an operand known through a local (a variable set once) is rewritten as well."""
    sig = types.float64(types.float64)

    def codegen(context, builder, signature, args):
        bits = ir.IntType(64)
        hidden = builder.asm(
            ir.FunctionType(bits, [bits]), "", "=r,0", [builder.bitcast(args[0], bits)], False
        )
        return builder.bitcast(hidden, ir.DoubleType())

    return sig, codegen


@njit(**JIT)
def fn_pow(a, b):
    """``a ** b`` as CPython's float power: errors where it raises (or goes complex); libm's
    pow whatever the operands (``_opaque``)."""
    a = _opaque(float(a))
    b = _opaque(float(b))
    if a == 0.0 and b < 0.0:
        raise ZeroDivisionError("0.0 cannot be raised to a negative power")
    if a < 0.0 and math.isfinite(b) and b != np.floor(b):
        raise ValueError("negative number to a fractional power")
    r = a**b
    if math.isinf(r) and math.isfinite(a) and math.isfinite(b):
        raise OverflowError("Numerical result out of range")
    return r


# Library name -> compiled function: a behavior using a function missing here runs on
# CPython only (the engine says so). Variadic ones are folded pairwise by the code
# generator (min(a, b, c) == min(min(a, b), c), CPython's order of comparisons).
FUNCTIONS = {
    "min": fn_min,
    "max": fn_max,
    "abs": fn_abs,
    "sqrt": fn_sqrt,
    "hypot": fn_hypot,
    "sin": fn_sin,
    "cos": fn_cos,
    "tan": fn_tan,
    "asin": fn_asin,
    "acos": fn_acos,
    "atan": fn_atan,
    "atan2": fn_atan2,
    "exp": fn_exp,
    "log": fn_log,
    "floor": fn_floor,
    "ceil": fn_ceil,
    "clamp": fn_clamp,
    "sign": fn_sign,
    "wrap_angle": fn_wrap_angle,
    "lerp": fn_lerp,
    "uniform": fn_uniform,
    "normal": fn_normal,
}
VARIADIC = VARIADIC_FUNCTIONS
DRAWS = DRAW_FUNCTIONS


# -- world geometry: sim.geometry's own functions, compiled ------------------------------
# The loop's contact and wall-sensor code calls the very functions the CPython engine
# calls, compiled here from their one source. Their primitives are rows of one float
# array (``World.array_bindings``: kind, then the tuple's fields) where CPython has tuples,
# and a grid cell's members are a slice of an int64 array where CPython has a tuple; both
# are read alike (``prims[n][0]`` the kind, then the fields). Only ``hypot`` is swapped,
# for CPython's algorithm (numba's math.hypot is libm's); the functions' calls of each
# other go to the compiled forms.


def _compiled(f, **names):
    """``f`` compiled with numba, over its own globals but ``names``."""
    scope = {**f.__globals__, "hypot": fn_hypot, **names}
    return njit(**JIT)(type(f)(f.__code__, scope, f.__name__, f.__defaults__))


_side_bits = _compiled(_geo._side_bits)
_resolve_once = _compiled(_geo._resolve_once, _side_bits=_side_bits)
W_resolve = _compiled(_geo.resolve, _resolve_once=_resolve_once)
W_wall = _compiled(_geo.wall_reading, ray_among=_compiled(_geo.ray_among))


# -- in-loop coverage ------------------------------------------------------------------------
# The exact definition (sim.coverage): floor cell (i, j) is cleaned once
# ((i + 0.5) * cell - x) ** 2 + ((j + 0.5) * cell - y) ** 2 <= radius * radius for the start
# pose (x, y) of some step.
#
# The loop hands its poses over once a second (segments.cov_batch): runs of them along a
# line or an arc are marked there, a segment at a time. The rest come here one by one
# (``cov_add``), and so does every pose when the marking is driven a pose at a time.
#
# The grid holds a bit per cell, 64 to a word (``layout.done_words``), so a row's chord is a
# word or two: a fill is a mask, a popcount and a store per word (``_fill``), and "are these
# cells all done?" a mask and a compare (``all_done``). Nothing else is kept: segments skip
# rows, whole segments and whole buffers whose cells are done by reading the grid itself.
#
# Per step, each row of the disc is one interval of cells, its chord. Writing cells per step
# is what costs, so a step only widens, row by row, the union of the chords of the poses
# since that row's cells were last written (``UL``, ``UH``, float64 cell indices; empty:
# +inf, -inf): the robot moves less than a cell or two per step, so one row's chords
# overlap and their union is one interval. ``cov_flush`` (at every whole second and
# checkpoint, and at the end) writes the unions of the rows touched since the last flush
# into the grid, a word of 64 cells at a time, and returns the number of new cells: the
# count is exact at every boundary, and nothing ever rescans the grid. A union then shrinks
# to the cells near the last pose added, so that a row keeps growing from where it is
# without the next flush rewriting its past.
#
# Each row's union holds the chord of the last pose added (Q). For the next pose P, most
# rows (the band: rows far enough inside both discs) need no square root:
# - their chords are long, so P's chord overlaps Q's and the union stays one interval;
# - each chord end moves less than two cells from Q to P (|du| plus |dw| times the largest
#   slope |b| / h of the chord end inside the band), so an end grows by at most two cells,
#   and the exact cell test on those two cells says by how many (``_ends``).
# The band comes from a table (``params``): half-heights B with the shortest chord
# half-length H inside them and the slope bound B / H; a step takes the widest band whose
# bound holds. The few rows outside it (near the top and bottom of the discs) take the
# exact way one by one (``_exact_rows``: sqrt, then the cell test itself where an end lies
# within rounding of a cell centre; a chord that would leave a gap in its union writes the
# union out at once). A step with no band (the first pose, a jump) takes one vectorized
# pass over all its rows (``_grow``: sqrt, floor, a merge), and the exact way for the rows
# it flags.
#
# A pose standing still adds nothing. A pose in a BLOCK x BLOCK square of cells around
# which every cell within reach is done adds nothing either; that verdict is kept until
# the pose leaves the square or the grid is next written (the grid holds what is written).
#
# The scalar state travels in a tuple the loop keeps in locals (``START``): the last pose
# added (Q), the rows touched since the last flush, the square and its verdict, and a count
# of writes (part of the verdict's key).
#
# Loops index with unsigned integers, so that no negative-index fix-up stops them from
# vectorizing, and read row centres from a table rather than convert integers.
#
# CV_PAR (``params``): cell, radius, radius * radius, 1 / cell, slack of the neighbourhood
# test, then the band table. CV_S: the row flags (``scratch``). CV_Y: the y of each row's
# cell centres (``row_centres``).


@njit(**JIT)
def _covers(i, j, x, y, cell, r2):
    a = (i + 0.5) * cell - x
    b = (j + 0.5) * cell - y
    return a * a + b * b <= r2


@njit(**JIT)
def _settle(lo, hi, j, x, y, cell, r2):
    """The exact test's interval of row j near the sqrt estimate [lo, hi]."""
    while _covers(lo - 1, j, x, y, cell, r2):
        lo -= 1
    while lo <= hi and not _covers(lo, j, x, y, cell, r2):
        lo += 1
    while _covers(hi + 1, j, x, y, cell, r2):
        hi += 1
    while hi >= lo and not _covers(hi, j, x, y, cell, r2):
        hi -= 1
    return lo, hi


@intrinsic
def popcount(typingctx, x):
    """The number of set bits of an int64 (LLVM's ctpop: one instruction where the CPU has
    it)."""
    sig = types.int64(types.int64)

    def codegen(context, builder, signature, args):
        return builder.ctpop(args[0])

    return sig, codegen


@njit(**JIT, inline="always")
def _words(lo, hi):
    """Cells lo..hi as words: (first word, last word, the first's mask, the last's). In a
    single word both masks apply. (2 << 63 wraps to 0: the last mask is then all ones.)"""
    return lo >> 6, hi >> 6, np.int64(-1) << (lo & 63), (np.int64(2) << (hi & 63)) - 1


@njit(**JIT, inline="always")
def all_done(done, j, lo, hi):
    """Whether cells lo..hi of row j (clipped to the grid) are all done."""
    lo = max(lo, 0)
    hi = min(hi, done.shape[1] * WORD - 1)
    if lo > hi:
        return True
    w0, w1, m0, m1 = _words(lo, hi)
    if w0 == w1:
        m0 &= m1
        return (done[j, w0] & m0) == m0
    if (done[j, w0] & m0) != m0 or (done[j, w1] & m1) != m1:
        return False
    for w in range(w0 + 1, w1):  # noqa: SIM110 (compiled code: no generators)
        if done[j, w] != -1:
            return False
    return True


@njit(**JIT, inline="always")
def _fill(done, j, lo, hi):
    """Mark cells lo..hi of row j (in the grid); the number of them that were new: a mask,
    a popcount and a store per word (a row's chord is a word or two). A union may run past
    the grid's columns: only the grid's part counts."""
    lo = max(lo, 0)
    hi = min(hi, done.shape[1] * WORD - 1)
    if lo > hi:
        return 0
    w0, w1, m0, m1 = _words(lo, hi)
    if w0 == w1:
        m0 &= m1
    old = done[j, w0]
    done[j, w0] = old | m0
    new = popcount(m0 & ~old)
    if w1 > w0:
        for w in range(w0 + 1, w1):
            new += popcount(~done[j, w])
            done[j, w] = -1
        old = done[j, w1]
        done[j, w1] = old | m1
        new += popcount(m1 & ~old)
    return new


@njit(**JIT)
def _row_interval(j, x, y, cell, r2, inv):
    """Row j's interval of the disc, exactly as the cell test says (empty: lo > hi)."""
    b = (j + 0.5) * cell - y
    rem = r2 - b * b
    if rem < 0.0:
        return 1, 0
    h = math.sqrt(rem)
    ta = (x - h) * inv - 0.5
    tb = (x + h) * inv - 0.5
    lo = math.ceil(ta)
    hi = math.floor(tb)
    # The interval from sqrt is the exact test's unless an end lies within rounding of a
    # cell centre (or the row barely touches the disc): then settle it exactly.
    fa = ta - math.floor(ta)
    fb = tb - math.floor(tb)
    if h * inv < 1e-2 or fa < 1e-6 or fa > 1.0 - 1e-6 or fb < 1e-6 or fb > 1.0 - 1e-6:
        lo, hi = _settle(lo, hi, j, x, y, cell, r2)
    return lo, hi


@njit(**JIT)
def _near_done(done, x, y, reach, inv):
    """Whether every cell whose centre lies within ``reach`` of (x, y) is done (a chord per
    row, tested word by word)."""
    u = x * inv - 0.5
    v = y * inv - 0.5
    rr = reach * inv
    j0 = max(0, math.ceil(v - rr))
    j1 = min(done.shape[0] - 1, math.floor(v + rr))
    for j in range(j0, j1 + 1):
        h = math.sqrt(max(rr * rr - (j - v) ** 2, 0.0))
        if not all_done(done, j, math.ceil(u - h), math.floor(u + h)):
            return False
    return True


@njit(**JIT)
def _grow(UL, UH, flag, Y, j0, j1, x, y, r2, inv):
    """The branch-free pass over rows j0 .. j1: each row's chord from sqrt, merged into the
    row's union; a row whose chord ends lie within rounding of a cell centre (or that barely
    touches the disc), or whose chord would leave a gap in its union, is flagged (1.0) and
    left as it is. Returns the number of flagged rows."""
    slow = 0.0
    for q in range(j1 + 1 - j0):
        j = uint64(j0 + q)
        b = Y[j] - y
        rem = r2 - b * b
        h = np.sqrt(rem if rem > 0.0 else 0.0)
        ta = (x - h) * inv - 0.5
        tb = (x + h) * inv - 0.5
        fa = np.floor(ta)
        fb = np.floor(tb)
        lo = fa + 1.0
        hi = fb
        da = ta - fa
        db = tb - fb
        # (bitwise, not ``and``/``or``: no branches)
        amb = (da < 1e-6) | (da > 1.0 - 1e-6) | (db < 1e-6) | (db > 1.0 - 1e-6) | (h * inv < 1e-2)
        a0 = UL[j]
        a1 = UH[j]
        hit = rem >= 0.0
        gap = (a0 <= a1) & ((lo > a1 + 1.0) | (hi < a0 - 1.0))
        bad = hit & (amb | gap)
        ok = hit & (lo <= hi) & (not bad)
        UL[j] = (lo if lo < a0 else a0) if ok else a0
        UH[j] = (hi if hi > a1 else a1) if ok else a1
        f = 1.0 if bad else 0.0
        flag[uint64(q)] = f
        slow += f
    return slow


@njit(**JIT)
def _exact_rows(done, UL, UH, flag, j0, j1, x, y, cell, r2, inv, every):
    """The flagged rows of j0 .. j1 (``every``: all of them) the exact way: the chord from
    the cell test, merged into the row's union, or (a gap) the union written out and the
    chord starting a new one. Returns the number of new cells written."""
    new = 0
    for q in range(j1 + 1 - j0):
        if not every and flag[q] == 0.0:
            continue
        j = j0 + q
        lo, hi = _row_interval(j, x, y, cell, r2, inv)
        if lo > hi:
            continue
        a0 = UL[j]
        a1 = UH[j]
        if a0 > a1:  # nothing pending on this row
            UL[j] = lo
            UH[j] = hi
        elif lo <= a1 + 1.0 and hi >= a0 - 1.0:  # overlaps or touches: still one interval
            UL[j] = min(float(lo), a0)
            UH[j] = max(float(hi), a1)
        else:  # a gap: write the union so far out, start anew
            new += _fill(done, j, int(a0), int(a1))
            UL[j] = lo
            UH[j] = hi
    return new


@njit(**JIT)
def _rows(done, UL, UH, flag, Y, j0, j1, x, y, cell, r2, inv):
    """Rows j0 .. j1 the square-root way (none if j1 < j0): the number of new cells written."""
    if j1 >= j0 and _grow(UL, UH, flag, Y, j0, j1, x, y, r2, inv) > 0.0:
        return _exact_rows(done, UL, UH, flag, j0, j1, x, y, cell, r2, inv, False)
    return 0


@njit(**JIT)
def _ends(Y, UL, UH, j0, j1, x, y, cell, r2, right, left):
    """Band rows j0 .. j1: grow each end of each union by the next cell, and by the one
    after, where the cell test says the pose covers them. ``right`` and ``left`` are how
    many cells that end may grow (0.0, 1.0 or 2.0): a test past them counts nothing. (A cell
    beyond a covered one is covered only if the nearer one is: the chord is one interval,
    and it overlaps the union.)"""
    r1, r2nd = min(right, 1.0), max(right - 1.0, 0.0)
    l1, l2nd = min(left, 1.0), max(left - 1.0, 0.0)
    for q in range(j1 + 1 - j0):
        j = uint64(j0 + q)
        b = Y[j] - y
        b2 = b * b
        e = UH[j]
        a = (e + 1.5) * cell - x
        c = r1 if a * a + b2 <= r2 else 0.0
        a = (e + 2.5) * cell - x
        c += r2nd if a * a + b2 <= r2 else 0.0
        UH[j] = e + c
        e = UL[j]
        a = (e - 0.5) * cell - x
        c = l1 if a * a + b2 <= r2 else 0.0
        a = (e - 1.5) * cell - x
        c += l2nd if a * a + b2 <= r2 else 0.0
        UL[j] = e - c


@njit(**JIT)
def cov_add(done, UL, UH, flag, Y, x, y, par, state):
    """Add the disc of the pose at the start of a step: (the number of new cells written
    out at once, the new state). The rest are counted by the next ``cov_flush``."""
    px, py, r0, r1, key, verdict, writes = state
    if x == px and y == py:
        return 0, state  # standing still (turning on the spot): the same disc again
    cell, radius, r2, inv = par[0], par[1], par[2], par[3]
    ny = done.shape[0]
    nx = done.shape[1] * WORD
    bi = math.floor(x * inv * (1.0 / BLOCK))
    bj = math.floor(y * inv * (1.0 / BLOCK))
    wide = nx // BLOCK + 3
    square = (bj * wide + bi) * 64 + (writes & 63)
    if not (0 <= bi < wide and bj >= 0):
        square = -1  # off the grid: the key would not be unique, so keep no verdict
        key = -2
    if square != key:
        # Everything any pose in this square could reach is done (the radius plus the
        # square's half diagonal, slack for rounding)? The grid holds what has been
        # written, so pending unions only make this rarer.
        key = square
        span = BLOCK * cell
        reach = radius + span * 0.7072 + par[4]
        verdict = _near_done(done, (bi + 0.5) * span, (bj + 0.5) * span, reach, inv)
    if verdict:
        return 0, (px, py, r0, r1, key, verdict, writes)  # Q stays the last pose added
    # The disc's rows, and one more each side for rounding.
    j0 = math.ceil((y - radius) * inv - 0.5) - 1
    j1 = math.floor((y + radius) * inv - 0.5) + 1
    if j0 < 0:
        j0 = 0
    if j1 > ny - 1:
        j1 = ny - 1
    # The band: rows b0 .. b1, and how far (at most) their right and left ends grow.
    du = (x - px) * inv
    dw = abs(y - py) * inv
    ad = abs(du)
    b0, b1, gr, gl = 1, 0, 0.0, 0.0
    if ad + dw < 2.0:  # False when nothing was added yet (px is nan)
        for i in range(len(BANDS)):
            half = par[P_BAND + 3 * i]
            g = dw * par[P_BAND + 2 + 3 * i]
            if ad + g < 2.0 - EPS and par[P_BAND + 1 + 3 * i] > (1.0 + ad) * 0.5 + EPS:
                wp = y * inv - 0.5
                wq = py * inv - 0.5
                b0 = max(math.ceil(max(wp, wq) - half), j0)
                b1 = min(math.floor(min(wp, wq) + half), j1)
                gr = du + g
                gl = g - du
                break
    new = 0
    if b0 <= b1:
        # The few rows above and below the band (often outside the disc: the margins) are
        # cheaper one by one, the exact way, than through a vectorized pass.
        new += _exact_rows(done, UL, UH, flag, j0, b0 - 1, x, y, cell, r2, inv, True)
        right = 0.0 if gr <= -EPS else (1.0 if gr <= 1.0 - EPS else 2.0)
        left = 0.0 if gl <= -EPS else (1.0 if gl <= 1.0 - EPS else 2.0)
        _ends(Y, UL, UH, b0, b1, x, y, cell, r2, right, left)
        new += _exact_rows(done, UL, UH, flag, b1 + 1, j1, x, y, cell, r2, inv, True)
    else:
        new += _rows(done, UL, UH, flag, Y, j0, j1, x, y, cell, r2, inv)
    if new:
        writes += 1
    if r0 > r1:
        r0, r1 = j0, j1
    else:
        r0 = min(r0, j0)
        r1 = max(r1, j1)
    return new, (x, y, r0, r1, key, verdict, writes)


@njit(**JIT)
def cov_flush(done, UL, UH, W, par, state):
    """Write the unions of the rows touched since the last flush into the grid: (the
    number of new cells, the new state). Each union then shrinks to the cells within the
    radius (and two cells) of the column of the last pose added (so that it still holds
    that pose's chord); rows that pose's disc does not reach start empty. ``W`` (2, ny)
    keeps each row's shrunk union, cells written already: the next flush writes only what
    lies outside it."""
    px, py, r0, r1, key, verdict, writes = state
    radius, inv = par[1], par[3]
    reach = math.ceil(radius * inv) + 2.0
    posed = px == px  # a pose was added (not nan)
    m = math.floor(px * inv) if posed else 0.0
    jl = math.floor((py - radius) * inv - 0.5) - 1 if posed else 1
    jh = math.ceil((py + radius) * inv - 0.5) + 1 if posed else 0
    new = 0
    for j in range(r0, r1 + 1):
        a0 = UL[j]
        a1 = UH[j]
        if a0 <= a1:
            w0 = W[0, j]
            w1 = W[1, j]
            if w0 > a1 or w1 < a0:  # nothing of it written yet (or W empty)
                new += _fill(done, j, int(a0), int(a1))
            else:
                if a0 < w0:
                    new += _fill(done, j, int(a0), int(w0) - 1)
                if a1 > w1:
                    new += _fill(done, j, int(w1) + 1, int(a1))
            b0 = max(a0, m - reach)
            b1 = min(a1, m + reach)
            if jl <= j <= jh and b0 <= b1:
                UL[j] = W[0, j] = b0
                UH[j] = W[1, j] = b1
            else:
                UL[j] = W[0, j] = math.inf
                UH[j] = W[1, j] = -math.inf
    if new:
        writes += 1
    return new, (px, py, 1, 0, key, verdict, writes)
