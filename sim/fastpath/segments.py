"""Coverage marking by segments of poses: what the compiled loop calls once a second.

The loop keeps the poses since its last marking (CV_PX, CV_PY, repeats too: ``cov_batch``
drops them) and hands them here at every flush. Marking a pose at a time costs a pass over
the disc's ~36 rows per step (``lib.cov_add``); here a run of poses along a line or an arc
costs one pass over the rows the whole run sweeps, about one row per pose, and most of
those rows are skipped unread once the floor there is done.

A run of poses is a *segment*:
- a **line**: every step has the first step's heading (``_run_end``);
- an **arc**: every step turns the same way (``_turn_end``), and the poses lie within
  ``DEVMAX`` of a circle about the centre O of the one through the first, middle and last
  pose (its radius rho halfway between the poses' nearest and farthest distances from O),
  their angles about O increasing, spanning under a right angle (``_arc`` checks all of it
  and declines otherwise, and a run it declines is halved).
Runs shorter than ``KMIN`` poses, and the poses no segment takes, go to ``lib.cov_add``.

Per row a segment gives two sets of cells, from its geometry (cell units, PAD of slack
toward the safe side everywhere, far above rounding and far below a cell):
- **outer**: every cell any pose covers lies in it. A line's poses lie within ``dev`` of
  the chord between the end poses (and ``over`` past its ends), so their discs lie in the
  chord's stadium of radius r + dev + over. An arc's poses lie within ``dev`` of the
  circle (centre O, radius rho) at angles between the end poses', so their discs lie in
  the annular sector rho -+ (r + dev) between the rays through the end poses, together
  with the end poses' discs of radius r + 2 dev.
- **certain**: every cell in it is covered. The end poses' discs of radius r - PAD, and
  the inner band (line: radius sqrt(r^2 - dmax^2 / 4) - dev; arc: the sector rho -+ R_in):
  a point of it lies within half a step (dmax / 2, along the path) of some pose and within
  the band's radius of the path, so within r of that pose (for the arc the step's chord is
  dmax + 2 dev, and the sector's outer side stretches it by 1 + r / rho).
A row whose outer cells are all done already is skipped (``lib.all_done``: the grid keeps a
bit per cell, so a row's hull is a word or two to test); a segment whose box is done, at
once; a whole buffer whose poses' box is, before any run is sought (once the floor is
mostly done, most buffers are). A box here has round corners: the cells within a radius of
the poses' bounding box (``_box_done``; its square corners, which no disc reaches, are
often floor not yet done). Otherwise the certain cells are filled and the rest of the
outer cells still undone take the cell test against every pose of the segment
(``_settle``: a row's sets as masks, a word at a time), so the cells are exactly the
definition's: the bounds decide only how much is tested, never what is marked. Most rows
need no test: their certain intervals join into one that holds the whole outer hull.

The arc's certain radius, worked out: a point z of the sector lies at angle within half an
angular step of some pose's (poses are within ``dev`` of the circle, at increasing angles);
the ideal point p on the circle at that pose's angle is at most ``cmax / 2`` along the
circle's chord from z's foot, where cmax = the longest step + 2 dev bounds a step's chord on
the circle. Then |z - p|^2 <= e^2 + (1 + e / rho) cmax^2 / 4 / (1 - g^2) for z at e from the
circle (g = cmax / (2 (rho - dev)): the 1 / (1 - g^2) covers cos^2 of the quarter step),
and |z - pose| <= |z - p| + dev <= r holds for |e| <= R_in with
R_in^2 = (r - dev)^2 - (1 + r / rho) cmax^2 / 4 / (1 - g^2).

Rounding: coordinates are cell indices (up to ~1e4) and rows are worked out about the
circle's centre, so rounding stays near 1e-16 (1e4 + rho) cells, far below PAD while
rho <= RHOMAX. The wedge's rays carry no PAD of their own: near a ray, the end pose's disc
(radius r + 2 dev + PAD in the outer bound, r - PAD in the certain one) reaches past the
ray's sector segment by about sqrt(2 r PAD) sideways, which covers the rays' rounding.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .layout import LAST, WORD
from .lib import JIT, _fill, _words, all_done, cov_add, popcount

PAD = 1e-6  # cells
KMIN = 4  # poses: a shorter run goes a pose at a time (a run of 4 costs a pass over about
# the disc's rows, against one a pose: 3 to 8 measured within a few per cent)
# cells: an arc fitting worse is halved. An arc's outer and certain bounds lie about 2 dev
# apart: a larger DEVMAX leaves more rows to settle, and cuts a spiral into fewer, longer
# segments (fewer rows worked out twice). 0.2 marked the bench's poses fastest of 0.05,
# 0.1, 0.2 and 0.4.
DEVMAX = 0.2
# cells: a circle wider is declined. Its rows are worked out about its centre, with
# rounding of about 1e-16 rho, which must stay far below PAD (a run of poses along a row
# bulging by ulps fits a circle of 1e14 cells: rounded by 0.016 cells, found by fuzzing).
RHOMAX = 1e6
DECLINED = -1  # a kernel's answer when it does not take the run (nothing written)
STRAIGHT = -2  # _arc's when the circle is too wide: the run is a line's
INF = math.inf
# CV_H's rows, per row of a segment: 0, 1 the outer hull; 2-9 up to four outer intervals
# (a line: the hull alone); 10-17 up to four certain ones. Empty intervals have lo > hi.
OUTER = 2
CERTAIN = 10


@njit(**JIT, inline="always")
def _span(lo, hi, base):
    """The mask of cells lo..hi (floats: an empty span has lo > hi) in the word of cells
    base..base + 63."""
    top = base + 63.0
    if (lo > hi) | (hi < base) | (lo > top):
        return np.int64(0)
    _, _, m0, m1 = _words(int(max(lo, base)) - base, int(min(hi, top)) - base)
    return m0 & m1  # (both within the one word)


@njit(**JIT)
def _settle(done, j, H, q, c, nout, X, Y, a, b, cell, r2):
    """Row j (row q of the segment, its certain intervals in column c of H), word by word
    over its hull: the certain cells are filled, and the outer cells neither certain nor
    done take the cell test against poses a..b-1 (few: the gaps between the bounds are
    narrow)."""
    new = 0
    yc = (j + 0.5) * cell
    for w in range(int(H[0, q]) >> 6, (int(H[1, q]) >> 6) + 1):
        base = w << 6
        sure = np.int64(0)
        for i in range(4):
            sure |= _span(H[CERTAIN + 2 * i, c], H[CERTAIN + 2 * i + 1, c], base)
        outer = np.int64(0)
        for i in range(nout):
            outer |= _span(H[OUTER + 2 * i, q], H[OUTER + 2 * i + 1, q], base)
        old = done[j, w]
        test = outer & ~sure & ~old
        while test != 0:
            bit = test & -test
            xc = (base + popcount(bit - 1) + 0.5) * cell
            near = INF
            for k in range(a, b):  # (no early exit: the loop vectorizes)
                u = xc - X[k]
                v = yc - Y[k]
                near = min(near, u * u + v * v)
            if near <= r2:
                sure |= bit
            test ^= bit
        done[j, w] = old | sure
        new += popcount(sure & ~old)
    return new


@njit(**JIT)
def _mark_open(done, H, R, n, j0, q0, nout, X, Y, a, b, cell, r2):
    """The open rows (R[:n], offsets from row j0; row q's certain intervals in column
    q - q0): a row whose certain intervals join into one holding its hull is filled at
    once; the others are settled (``_settle``)."""
    new = 0
    for p in range(n):
        q = R[p]
        c = q - q0
        j = j0 + q
        lo, hi = H[0, q], H[1, q]
        one = False  # one certain interval holds the hull (most rows): no merging
        for i in range(4):
            one |= (H[CERTAIN + 2 * i, c] <= lo) & (H[CERTAIN + 2 * i + 1, c] >= hi)
        cur = lo  # else: do they join into one holding it? (from lo, up to four sweeps)
        for _ in range(0 if one else 4):
            for i in range(4):
                s = H[CERTAIN + 2 * i, c]
                t = H[CERTAIN + 2 * i + 1, c]
                cur = max(cur, t + 1.0) if (s <= cur) & (t >= cur) else cur
            if cur > hi:  # (most rows join in a sweep or two)
                break
        if one or cur > hi:
            new += _fill(done, j, int(lo), int(hi))
        else:
            new += _settle(done, j, H, q, c, nout, X, Y, a, b, cell, r2)
    return new


@njit(**JIT, inline="always")
def _box_done(done, u0, u1, v0, v1, rad, vf):
    """Whether every cell within ``rad`` of the box [u0, u1] x [v0, v1] is done (the box
    with rounded corners: it holds the disc of radius ``rad`` about any point of the box,
    and its corners often hold floor not yet done that no such disc reaches). The rows go
    out from row vf (the last pose's: new floor lies ahead of the robot, so a box that is
    not done mostly shows it there, at once), each tested over the square box's width first
    (its bounds are the same for every row), and past the box's rows, if that fails, over
    the rounded box's."""
    i0 = math.ceil(u0 - rad)
    i1 = math.floor(u1 + rad)
    j0 = max(math.ceil(v0 - rad), 0)
    j1 = min(math.floor(v1 + rad), done.shape[0] - 1)
    jf = min(max(int(vf), j0), j1 + 1)
    for j in range(jf, j1 + 1):
        if not all_done(done, j, i0, i1) and not _corner_done(done, j, u0, u1, v0, v1, rad):
            return False
    for j in range(jf - 1, j0 - 1, -1):
        if not all_done(done, j, i0, i1) and not _corner_done(done, j, u0, u1, v0, v1, rad):
            return False
    return True


@njit(**JIT)
def _corner_done(done, j, u0, u1, v0, v1, rad):
    """Whether row j's cells within ``rad`` of the box [u0, u1] x [v0, v1] are done, for a
    row past the box's (``_box_done``; False for a row of the box: its test was the same)."""
    dv = max(v0 - j, j - v1)
    if dv <= 0.0:
        return False
    h = math.sqrt(max(rad * rad - dv * dv, 0.0))
    return all_done(done, j, math.ceil(u0 - h), math.floor(u1 + h))


@njit(**JIT, inline="always")
def _open_rows(done, H, R, m, j0):
    """The rows j0 .. j0 + m - 1 whose hull (H[0], H[1]) holds a cell not done: their
    offsets, into R; how many."""
    n = 0
    for q in range(m):
        lo = H[0, q]
        hi = H[1, q]
        if lo <= hi and not all_done(done, j0 + q, int(lo), int(hi)):
            R[n] = q
            n += 1
    return n


@njit(**JIT)
def _line(done, X, Y, a, b, par, H, R):
    """Poses a..b-1 as a line (any poses: the bounds hold whatever they are, and are
    tight when the poses lie near the chord): the number of new cells."""
    cell, radius, r2, inv = par[0], par[1], par[2], par[3]
    ny = done.shape[0]
    nx = done.shape[1] * WORD
    last = nx - 1.0
    rc = radius * inv
    Au = X[a] * inv - 0.5
    Av = Y[a] * inv - 0.5
    Bu = X[b - 1] * inv - 0.5
    Bv = Y[b - 1] * inv - 0.5
    Du = Bu - Au
    Dv = Bv - Av
    if Du == 0.0 and Dv == 0.0:
        return DECLINED
    L = math.sqrt(Du * Du + Dv * Dv)
    ux = Du / L
    uy = Dv / L
    dev = over = st2 = 0.0
    pu, pv = Au, Av
    for k in range(a, b):
        qu = X[k] * inv - 0.5
        qv = Y[k] * inv - 0.5
        ru = qu - Au
        rv = qv - Av
        tau = ux * ru + uy * rv
        dev = max(dev, abs(ux * rv - uy * ru))
        over = max(over, -tau, tau - L)
        st2 = max(st2, (qu - pu) ** 2 + (qv - pv) ** 2)
        pu, pv = qu, qv
    dmax = math.sqrt(st2) + PAD
    Rout = rc + dev + over + PAD
    vlo, vhi = min(Av, Bv), max(Av, Bv)
    if _box_done(done, min(Au, Bu), max(Au, Bu), vlo, vhi, Rout, Bv):
        return 0
    rin2 = rc * rc - 0.25 * dmax * dmax
    Rin = (math.sqrt(rin2) if rin2 > 0.0 else 0.0) - dev - PAD
    j0 = max(0, math.ceil(vlo - Rout))
    m = min(ny - 1, math.floor(vhi + Rout)) + 1 - j0
    # The band's bounds are affine in the row: perpendicular |-uy X + ux V| <= R and along
    # 0 <= ux X + uy V <= L, with X = u - Au and V = j - Av.
    # (Along a row, uy = 0: the perpendicular bound is |V| <= R whatever X; along a column,
    # ux = 0: the along bound is 0 <= uy V <= L whatever X.)
    kx = ux / uy if uy != 0.0 else 0.0
    wo = abs(Rout / uy) if uy != 0.0 else INF
    wi = (abs(Rin / uy) if uy != 0.0 else INF) if Rin > 0.0 else -INF
    ky = uy / ux if ux != 0.0 else 0.0
    e0 = min(0.0, L / ux) if ux != 0.0 else -INF
    e1 = max(0.0, L / ux) if ux != 0.0 else INF
    R2 = Rout * Rout
    I2 = Rin * Rin if Rin > 0.0 else -1.0
    C2 = (rc - PAD) ** 2  # the end poses' discs, a little smaller: certain
    for q in range(m):  # the outer bounds: vectorized, no branches
        V = (j0 + q) - Av
        W = (j0 + q) - Bv
        along = (ux != 0.0) | ((uy * V >= 0.0) & (uy * V <= L))
        ra = R2 - V * V
        rb = R2 - W * W
        ha = np.sqrt(max(ra, 0.0))  # the outer end discs' half chords
        hb = np.sqrt(max(rb, 0.0))
        lo = min(Au - ha if ra >= 0.0 else INF, Bu - hb if rb >= 0.0 else INF)
        hi = max(Au + ha if ra >= 0.0 else -INF, Bu + hb if rb >= 0.0 else -INF)
        bl = max(kx * V - wo, e0 - ky * V)
        bh = min(kx * V + wo, e1 - ky * V)
        ok = (bl <= bh) & along & ((uy != 0.0) | (ra >= 0.0))
        lo = min(lo, Au + bl if ok else INF)
        hi = max(hi, Au + bh if ok else -INF)
        lo = max(np.ceil(lo - PAD), 0.0)
        hi = min(np.floor(hi + PAD), last)
        H[0, q] = H[OUTER, q] = lo  # (a line has the one outer interval: OUTER + 2.. unused)
        H[1, q] = H[OUTER + 1, q] = hi
    n = _open_rows(done, H, R, m, j0)
    q0 = R[0] if n else 0  # the certain bounds of row q0 + t go in column t of H
    for t in range((R[n - 1] + 1 - q0) if n else 0):  # (from 0: no wraparound, vectorized)
        q = q0 + t
        V = (j0 + q) - Av
        W = (j0 + q) - Bv
        along = (ux != 0.0) | ((uy * V >= 0.0) & (uy * V <= L))
        ca = C2 - V * V
        cb = C2 - W * W
        ha = np.sqrt(max(ca, 0.0))  # the certain end discs' half chords
        hb = np.sqrt(max(cb, 0.0))
        il = max(kx * V - wi, e0 - ky * V)
        ih = min(kx * V + wi, e1 - ky * V)
        ok = (il <= ih) & along & ((uy != 0.0) | (V * V <= I2))
        H[CERTAIN, t] = np.ceil(Au + il + PAD) if ok else INF
        H[CERTAIN + 1, t] = np.floor(Au + ih - PAD) if ok else -INF
        H[CERTAIN + 2, t] = np.ceil(Au - ha) if ca >= 0.0 else INF
        H[CERTAIN + 3, t] = np.floor(Au + ha)
        H[CERTAIN + 4, t] = np.ceil(Bu - hb) if cb >= 0.0 else INF
        H[CERTAIN + 5, t] = np.floor(Bu + hb)
        H[CERTAIN + 6, t] = INF
        H[CERTAIN + 7, t] = -INF
    return _mark_open(done, H, R, n, j0, q0, 1, X, Y, a, b, cell, r2)


@njit(**JIT)
def _arc_row(j, Ova, Av, Bv, E2):
    """Row j about an arc: its offset from the centre, its squared offsets from the end
    poses, and the half chords there of the end discs of squared radius E2 (0 if none)."""
    ta = (j - Av) * (j - Av)
    tb = (j - Bv) * (j - Bv)
    return j - Ova, ta, tb, np.sqrt(max(E2 - ta, 0.0)), np.sqrt(max(E2 - tb, 0.0))


@njit(**JIT)
def _arc(done, X, Y, a, b, par, H, R):
    """Poses a..b-1 along an arc: the number of new cells, else DECLINED, or STRAIGHT for
    a circle wider than RHOMAX (nothing written either way)."""
    cell, radius, r2, inv = par[0], par[1], par[2], par[3]
    ny = done.shape[0]
    nx = done.shape[1] * WORD
    last = nx - 1.0
    rc = radius * inv
    mid = (a + b - 1) // 2
    Au = X[a] * inv - 0.5
    Av = Y[a] * inv - 0.5
    # The circle through the first, middle and last pose (relative to the first).
    Mu = X[mid] * inv - 0.5 - Au
    Mv = Y[mid] * inv - 0.5 - Av
    Cu = X[b - 1] * inv - 0.5 - Au
    Cv = Y[b - 1] * inv - 0.5 - Av
    d = 2.0 * (Mu * Cv - Mv * Cu)
    if abs(d) < 1e-9:
        return STRAIGHT
    m2 = Mu * Mu + Mv * Mv
    c2 = Cu * Cu + Cv * Cv
    Ou = (Cv * m2 - Mv * c2) / d
    Ov = (Mu * c2 - Cu * m2) / d
    sgn = 1.0 if d > 0.0 else -1.0  # +1: counter-clockwise about O
    lo2, hi2, st2 = INF, 0.0, 0.0
    pu, pv = -Ou, -Ov
    umin = umax = Au
    vmin = vmax = Av
    for k in range(a, b):
        u = X[k] * inv - 0.5
        v = Y[k] * inv - 0.5
        qu = u - Au - Ou
        qv = v - Av - Ov
        lo2 = min(lo2, qu * qu + qv * qv)
        hi2 = max(hi2, qu * qu + qv * qv)
        umin, umax = min(umin, u), max(umax, u)
        vmin, vmax = min(vmin, v), max(vmax, v)
        if k > a:
            if sgn * (pu * qv - pv * qu) <= 0.0:  # the angle must keep increasing
                return DECLINED
            st2 = max(st2, (qu - pu) ** 2 + (qv - pv) ** 2)
        pu, pv = qu, qv
    rlo = math.sqrt(lo2)
    rhi = math.sqrt(hi2)
    rho = 0.5 * (rlo + rhi)
    dev = 0.5 * (rhi - rlo) + PAD
    if rho > RHOMAX:
        return STRAIGHT
    if dev > DEVMAX:
        return DECLINED
    au, av = -Ou, -Ov  # the rays through the end poses
    bu, bv = Cu - Ou, Cv - Ov
    smax = math.sqrt(st2)
    if av == 0.0 or bv == 0.0 or sgn * (au * bv - av * bu) <= 0.0 or au * bu + av * bv <= 0.0:
        return DECLINED  # a ray along a row, or a span of a right angle or more
    Rout = rc + dev + PAD
    Rend = rc + 2.0 * dev + PAD
    cmax = smax + 2.0 * dev + PAD
    g = cmax / (2.0 * (rho - dev))
    if (b - a) * smax > rho or rho <= Rout + 1.0 or g >= 0.5:
        return DECLINED  # loops, turns tighter than the disc, or steps too long
    if _box_done(done, umin, umax, vmin, vmax, Rend, Av + Cv):
        return 0
    rin2 = (rc - dev) ** 2 - 0.25 * cmax * cmax / (1.0 - g * g) * (1.0 + rc / rho)
    Rin = math.sqrt(rin2) - PAD if rin2 > 0.0 else -INF
    # The wedge: sgn (a x z) >= 0 and sgn (z x b) >= 0 for z = (X, dv) about O, i.e.
    # (-sgn av) X >= (-sgn au) dv and (sgn bv) X >= (sgn bu) dv: X >= or <= s dv per ray.
    sa = au / av
    sb = bu / bv
    la = -sgn * av > 0.0
    lb = sgn * bv > 0.0
    Oua = Au + Ou
    Ova = Av + Ov
    Bu = Au + Cu
    Bv = Av + Cv
    j0 = max(0, math.ceil(vmin - Rend))
    m = min(ny - 1, math.floor(vmax + Rend)) + 1 - j0
    E2 = Rend * Rend
    C2 = (rc - PAD) ** 2  # the end poses' discs, a little smaller: certain
    A2o, B2o = (rho + Rout) ** 2, (rho - Rout) ** 2
    A2i, B2i = (rho + Rin) ** 2, (rho - Rin) ** 2
    # Two passes, each vectorized (one storing all 18 rows of H is not: too many streams
    # for the vectorizer's overlap checks): the outer bounds and the hull of every row,
    # then the certain bounds of the rows from the first open one to the last.
    for q in range(m):
        dv, ta, tb, s1, s2 = _arc_row(j0 + q, Ova, Av, Bv, E2)
        dal = np.ceil(Au - s1 - PAD) if ta <= E2 else INF
        dah = np.floor(Au + s1 + PAD) if ta <= E2 else -INF
        dbl = np.ceil(Bu - s2 - PAD) if tb <= E2 else INF
        dbh = np.floor(Bu + s2 + PAD) if tb <= E2 else -INF
        wl = max(sa * dv if la else -INF, sb * dv if lb else -INF)
        wh = min(INF if la else sa * dv, INF if lb else sb * dv)
        A2 = A2o - dv * dv
        ao = np.sqrt(max(A2, 0.0))
        bi = np.sqrt(max(B2o - dv * dv, 0.0))
        o1l = np.ceil(Oua + max(-ao, wl) - PAD) if A2 >= 0.0 else INF
        o1h = np.floor(Oua + min(-bi, wh) + PAD)
        o2l = np.ceil(Oua + max(bi, wl) - PAD) if A2 >= 0.0 else INF
        o2h = np.floor(Oua + min(ao, wh) + PAD)
        H[OUTER, q], H[OUTER + 1, q], H[OUTER + 2, q], H[OUTER + 3, q] = o1l, o1h, o2l, o2h
        H[OUTER + 4, q], H[OUTER + 5, q], H[OUTER + 6, q], H[OUTER + 7, q] = dal, dah, dbl, dbh
        lo = min(min(o1l if o1l <= o1h else INF, o2l if o2l <= o2h else INF), min(dal, dbl))
        hi = max(max(o1h if o1l <= o1h else -INF, o2h if o2l <= o2h else -INF), max(dah, dbh))
        H[0, q] = max(lo, 0.0)
        H[1, q] = min(hi, last)
    n = _open_rows(done, H, R, m, j0)
    q0 = R[0] if n else 0  # the certain bounds of row q0 + t go in column t of H
    for t in range((R[n - 1] + 1 - q0) if n else 0):  # (from 0: no wraparound, vectorized)
        dv, ta, tb, s1, s2 = _arc_row(j0 + q0 + t, Ova, Av, Bv, C2)
        H[CERTAIN + 4, t] = np.ceil(Au - s1) if ta <= C2 else INF
        H[CERTAIN + 5, t] = np.floor(Au + s1)
        H[CERTAIN + 6, t] = np.ceil(Bu - s2) if tb <= C2 else INF
        H[CERTAIN + 7, t] = np.floor(Bu + s2)
        wl = max(sa * dv if la else -INF, sb * dv if lb else -INF)
        wh = min(INF if la else sa * dv, INF if lb else sb * dv)
        A2 = A2i - dv * dv
        ao = np.sqrt(max(A2, 0.0))
        bi = np.sqrt(max(B2i - dv * dv, 0.0))
        inner = (A2 >= 0.0) & (Rin > 0.0)
        H[CERTAIN, t] = np.ceil(Oua + max(-ao, wl) + PAD) if inner else INF
        H[CERTAIN + 1, t] = np.floor(Oua + min(-bi, wh) - PAD)
        H[CERTAIN + 2, t] = np.ceil(Oua + max(bi, wl) + PAD) if inner else INF
        H[CERTAIN + 3, t] = np.floor(Oua + min(ao, wh) - PAD)
    return _mark_open(done, H, R, n, j0, q0, 4, X, Y, a, b, cell, r2)


@njit(**JIT)
def _run_end(X, Y, k, n):
    """The last pose of the run of steps with pose k's heading."""
    if k + 1 >= n:
        return k
    du = X[k + 1] - X[k]
    dv = Y[k + 1] - Y[k]
    n1 = du * du + dv * dv
    j = k + 1
    while j + 1 < n:
        eu = X[j + 1] - X[j]
        ev = Y[j + 1] - Y[j]
        c = du * ev - dv * eu
        if du * eu + dv * ev <= 0.0 or c * c > 1e-18 * n1 * (eu * eu + ev * ev):
            break
        j += 1
    return j


@njit(**JIT)
def _turn_end(X, Y, k, n):
    """The last pose of the run of steps turning the way pose k's next step turns."""
    if k + 2 >= n:
        return k
    du = X[k + 1] - X[k]
    dv = Y[k + 1] - Y[k]
    eu = X[k + 2] - X[k + 1]
    ev = Y[k + 2] - Y[k + 1]
    turn = du * ev - dv * eu
    if turn == 0.0 or du * eu + dv * ev <= 0.0:
        return k
    j = k + 2
    while j + 1 < n:
        du, dv = eu, ev
        eu = X[j + 1] - X[j]
        ev = Y[j + 1] - Y[j]
        if (du * ev - dv * eu) * turn <= 0.0 or du * eu + dv * ev <= 0.0:
            break
        j += 1
    return j


@njit(**JIT)
def _reach_done(done, X, Y, n, par, last):
    """Whether every cell any of poses 0..n-1 reaches is done: they all are the last pose
    marked (``last``: turning on the spot), or the cells within the radius of their
    bounding box are."""
    inv = par[3]
    rc = par[1] * inv + PAD
    xlo = xhi = X[0]
    ylo = yhi = Y[0]
    for k in range(1, n):  # (no branches: the loop vectorizes)
        xlo = min(xlo, X[k])
        xhi = max(xhi, X[k])
        ylo = min(ylo, Y[k])
        yhi = max(yhi, Y[k])
    if (xlo == xhi) & (ylo == yhi) & (xlo == last[0]) & (ylo == last[1]):
        return True
    u0, u1 = xlo * inv - 0.5, xhi * inv - 0.5
    v0, v1 = ylo * inv - 0.5, yhi * inv - 0.5
    return _box_done(done, u0, u1, v0, v1, rc, Y[n - 1] * inv - 0.5)


@njit(**JIT)
def _distinct(X, Y, n):
    """Poses 0..n-1 with each repeat of the one before dropped, in place: how many are
    left. (Without a branch: each pose is stored, and kept by counting it, when it differs
    from the pose before it, which equals the last one kept.)"""
    if n == 0:
        return 0
    m = 1
    px = X[0]
    py = Y[0]
    for k in range(1, n):
        x = X[k]
        y = Y[k]
        X[m] = x
        Y[m] = y
        m += (x != px) | (y != py)
        px = x
        py = y
    return m


@njit(**JIT)
def cov_batch(done, UL, UH, flag, Yc, par, X, Y, n, state, H, R):
    """Mark poses 0..n-1 of the buffer (X, Y): (the number of new cells written, the
    per-pose marking's new state). A buffer whose poses reach only done cells is skipped
    at once (before its repeats are dropped: they change no bounding box): no run is
    sought, no segment fitted. Otherwise the repeats of a pose (turning on the spot) are
    dropped, and so is the first pose if it is the last one marked before (H[LAST]: the
    robot turned on the spot across the flush), and lines and arcs are marked here, the
    rest through ``cov_add``, whose pending unions the next ``cov_flush`` writes."""
    if n == 0:
        return 0, state
    last = H[LAST]  # the last pose marked (its disc is written, or pending in the unions)
    if _reach_done(done, X, Y, n, par, last):
        last[0], last[1] = X[n - 1], Y[n - 1]
        return 0, state  # (as cov_add's verdict: its px, py stay the last pose it added)
    n = _distinct(X, Y, n)
    new = 0
    k = 1 if (X[0] == last[0]) & (Y[0] == last[1]) else 0  # (turning on the spot)
    last[0], last[1] = X[n - 1], Y[n - 1]
    while k < n:
        j = _run_end(X, Y, k, n)
        if j + 1 - k >= KMIN:
            got = _line(done, X, Y, k, j + 1, par, H, R)
            if got >= 0:  # (always, but for a run standing still)
                new += got
                k = j + 1
                continue
        j = _turn_end(X, Y, k, n)
        got = DECLINED
        while j + 1 - k >= KMIN:
            got = _arc(done, X, Y, k, j + 1, par, H, R)
            if got == STRAIGHT:
                got = _line(done, X, Y, k, j + 1, par, H, R)
            if got >= 0:
                break
            j = k + (j - k) // 2
        if j + 1 - k >= KMIN:
            new += got
            k = j + 1
            continue
        got, state = cov_add(done, UL, UH, flag, Yc, X[k], Y[k], par, state)
        new += got
        k += 1
    return new, state
