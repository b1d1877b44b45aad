"""The compiled half of sim.fastpath.faults: ``scan``, RunDiagnostics' ``__call__`` on the
block arrays of a run. Every loop module binds it (sim.fastpath.codegen), so that a loop
compiled ahead of time carries its own copy.

This module imports numba: import it only through ``sim.fastpath``.
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np
from numba import njit, types

from .faults import CHATTER, FIELDS, LOOP, PRESS, STILL


def _pow_symbol() -> str:
    """CPython's ``d ** 2`` is libm's pow(d, 2.0), which is not always d * d (it can be
    off by an ulp), and LLVM turns a call named ``pow`` with a constant 2 into d * d.
    glibc's alias ``powf64`` is the same function under a name LLVM does not know, so it
    is called as is. Without it (not glibc), ``pow``: d * d, which can differ from CPython
    only for a displacement within an ulp of the stuck threshold."""
    import ctypes
    import ctypes.util

    try:
        libm = ctypes.CDLL(ctypes.util.find_library("m") or "libm.so.6")
        return "powf64" if hasattr(libm, "powf64") and sys.platform != "darwin" else "pow"
    except OSError:
        return "pow"


_pow: Any = types.ExternalFunction(_pow_symbol(), types.float64(types.float64, types.float64))


@njit(cache=True, nogil=True)
def _within(bk_f, head, n, x0, y0, near2):
    """Every block-end pose head..n within the stuck distance of (x0, y0)."""
    for k in range(head, n + 1):
        if not _pow(bk_f[k, 0] - x0, 2.0) + _pow(bk_f[k, 1] - y0, 2.0) < near2:
            return False
    return True


@njit(cache=True, nogil=True)
def scan(bk_f, bk_i, nblocks, dt, is_bt, press_steps, still_steps, near2, min_command,
         rate_steps, chatter_rate, chatter_window, chatter_sustain, restart_loop):  # fmt: skip
    """The windows RunDiagnostics would hold after seeing blocks 0..nblocks-1: the closed
    ones in the order it found them, then those still open (column 5 set). ``restart_loop``
    is the detector's ``loop_span``, the shortest restart loop reported."""
    out = np.zeros((2 * nblocks + 4, FIELDS))
    nout = 0
    # stuck: bumper
    press_open = False
    press_at = -1
    p_start = p_end = 0.0
    p_act = 0
    # stuck: no motion (the deque of block-end poses is blocks head..n)
    head = 0
    idle_at = 0
    still_open = False
    s_start = s_end = 0.0
    s_act = 0
    # chattering: (done, count) at every block where the count changed
    c_done = np.zeros(nblocks + 1, np.int64)
    c_count = np.zeros(nblocks + 1, np.int64)
    c_head = 0
    c_len = 1  # [(0, 0)]
    last_count = 0
    hot_open = False
    h_start = h_end = h_peak = 0.0
    h_act = 0
    window = rate_steps * dt
    # restart loop
    loop_open = False
    l_start = l_end = 0.0
    l_act = 0
    prev_finished = 0
    prev_done = 0
    for n in range(nblocks):
        x = bk_f[n, 0]
        y = bk_f[n, 1]
        v = bk_f[n, 3]
        done = bk_i[n, 0]
        bumper = bk_i[n, 1] != 0
        press_start = bk_i[n, 2]
        active = bk_i[n, 7]
        # _bumper
        if bumper or press_open:
            if press_open and (not bumper or press_start != press_at):
                out[nout, 0] = PRESS
                out[nout, 1] = p_start
                out[nout, 2] = p_end
                out[nout, 3] = p_act
                nout += 1
                press_open = False
            if bumper and done - press_start >= press_steps - 1e-9:
                now = done * dt
                if not press_open:
                    press_at = press_start
                    press_open = True
                    p_start = press_start * dt
                    p_act = active
                p_end = now
        # stuck still
        start = done - still_steps
        if bk_i[head, 0] < start and head + 1 <= n and bk_i[head + 1, 0] <= start:
            head += 1
        if not abs(v) > min_command:
            idle_at = done
        then = bk_i[head, 0]
        x0 = bk_f[head, 0]
        y0 = bk_f[head, 1]
        if (
            then <= start
            and then >= idle_at
            and _pow(x - x0, 2.0) + _pow(y - y0, 2.0) < near2
            and _within(bk_f, head, n, x0, y0, near2)
        ):
            now = done * dt
            if not still_open:
                still_open = True
                s_start = then * dt
                s_act = active
            s_end = now
        elif still_open:
            out[nout, 0] = STILL
            out[nout, 1] = s_start
            out[nout, 2] = s_end
            out[nout, 3] = s_act
            nout += 1
            still_open = False
        # chattering
        count = bk_i[n, 6] if is_bt else bk_i[n, 3]
        if count != last_count or hot_open:
            if count != last_count:
                c_done[c_head + c_len] = done
                c_count[c_head + c_len] = count
                c_len += 1
                last_count = count
            while c_len > 1 and c_done[c_head + 1] <= done - rate_steps:
                c_head += 1
                c_len -= 1
            before = c_count[c_head] if c_done[c_head] <= done - rate_steps else 0
            rate = (count - before) / window
            if done >= rate_steps and rate >= chatter_rate:
                now = done * dt
                if not hot_open:
                    hot_open = True
                    h_start = (done - rate_steps) * dt
                    h_act = active
                    h_peak = rate
                h_end = now
                h_peak = max(h_peak, rate)
            elif hot_open:
                if h_end - (h_start + chatter_window) >= chatter_sustain - 1e-9:
                    out[nout, 0] = CHATTER
                    out[nout, 1] = h_start
                    out[nout, 2] = h_end
                    out[nout, 3] = h_act
                    out[nout, 4] = h_peak
                    nout += 1
                hot_open = False
        # restart loop
        if is_bt:
            steps = done - prev_done
            rootfin = bk_i[n, 5]
            full = steps > 0 and rootfin - prev_finished == steps
            prev_finished = rootfin
            if full:
                now = done * dt
                if not loop_open:
                    loop_open = True
                    l_start = prev_done * dt
                    l_act = active
                l_end = now
            elif loop_open:
                if l_end - l_start >= restart_loop - 1e-9:
                    out[nout, 0] = LOOP
                    out[nout, 1] = l_start
                    out[nout, 2] = l_end
                    out[nout, 3] = l_act
                    nout += 1
                loop_open = False
        prev_done = done
    for kind, is_open, a, b, act, peak in (
        (PRESS, press_open, p_start, p_end, p_act, 0.0),
        (STILL, still_open, s_start, s_end, s_act, 0.0),
        (CHATTER, hot_open, h_start, h_end, h_act, h_peak),
        (LOOP, loop_open, l_start, l_end, l_act, 0.0),
    ):
        if is_open:
            out[nout, 0] = kind
            out[nout, 1] = a
            out[nout, 2] = b
            out[nout, 3] = act
            out[nout, 4] = peak
            out[nout, 5] = 1.0
            nout += 1
    return out[:nout]
