"""Run diagnostics on the compiled path: ``sim.diagnostics.RunDiagnostics`` fed every block
of a compiled run, in one compiled pass over the block arrays the loop filled.

Replaying blocks into the Python detector costs a Python call per block (2,400 for a
600 s run): more than the compiled run itself. ``scan`` is the detector's ``__call__``,
statement for statement, on arrays; what it finds (closed windows in order, and the
windows still open at the end) goes back into a RunDiagnostics, whose ``finish`` closes
and renders them as always. tests/test_fastpath.py checks both give the same findings.

The scan itself is compiled in sim.fastpath.scan, into every loop module (ahead of time
or by numba), so that it runs without importing numba when the loop does.
"""

from __future__ import annotations

from ..diagnostics import RunDiagnostics, _Window

# Window kinds (column 0 of a row of ``scan``'s output)
PRESS, STILL, CHATTER, LOOP = 0, 1, 2, 3
# Columns: kind, start, end, active (state or leaf index), peak (chattering), open at end
FIELDS = 6


def detector_after(detector: RunDiagnostics, scan, bk_f, bk_i, nblocks: int) -> RunDiagnostics:
    """``detector`` (fresh) as it would be after being called on every block; ``scan`` is
    the loop module's compiled sim.fastpath.scan.scan."""
    d = detector
    # Typed as aot.SCAN_ARGS say (an extension converts scalars, never checks them).
    rows = scan(
        bk_f, bk_i, int(nblocks), float(d.dt), bool(d.is_bt), float(d.press_steps),
        int(d.still_steps), float(d.near2), float(d.min_command), int(d.rate_steps),
        float(d.th.chatter_rate), float(d.th.chatter_window), float(d.th.chatter_sustain),
        float(d.loop_span),
    )  # fmt: skip
    # what the hook records at every block: the active state or leaf, which names an episode
    d.block_done = bk_i[:nblocks, 0].tolist()
    d.block_active = bk_i[:nblocks, 7].tolist()
    for kind, start, end, active, peak, is_open in rows.tolist():
        where = d.where(int(active))
        if kind in (PRESS, STILL):
            window = _Window("stuck", start, end, where, {"press": kind == PRESS})
        elif kind == CHATTER:
            window = _Window("chattering", start, end, where, {"peak": peak})
        else:
            window = _Window("restart-loop", start, end, where, {})
        if not is_open:
            d.found.append(window)
        elif kind == PRESS:
            d.press = window
        elif kind == STILL:
            d.still = window
        elif kind == CHATTER:
            d.hot = window
        else:
            d.loop = window
    return d
