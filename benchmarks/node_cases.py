"""Benchmark rows for the node catalogue (issue 9): the per-tick cost of a `parallel` of 4
children, beside the same driving leaf alone. The parallel's three other children are
what a parallel is for, and all four run on every tick: two watchdogs (actions that fail
the parallel when a sensor condition holds, which never happens here) and one that counts
ticks (an action that sets a variable). All run in the empty lab room.

bench.py finds this module by its name (``*_cases.py``) and calls ``in_process``."""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from pathlib import Path

from harness import Case, Options

ALONE_LABEL = "engine: one leaf (lab)"

_LEAVES = """\
leaves:
  Drive: {drive: {linear: 0.3, angular: "0.5 if bumper else 0.0"}}
  Watch: {failure: "time > 1e9"}
  Count: {each_tick: {ticks: ticks + 1}, success: "time > 1e9"}
  Near: {failure: "x < -100"}
"""

ALONE = "kind: bt\nname: alone\nvariables: {ticks: 0}\n" + _LEAVES + "tree: Drive\n"
PARALLEL = (
    "kind: bt\nname: parallel4\nvariables: {ticks: 0}\n" + _LEAVES + "tree:\n"
    "  {type: parallel, policy: one, children: [Drive, Count, Watch, Near]}\n"
)


def _engine(text: str, opts: Options) -> Callable[[], object]:
    from roombactl.sim.api import prepare, run

    folder = Path(tempfile.mkdtemp(prefix="roombactl-bench-"))
    path = folder / "b.yaml"
    path.write_text(text, encoding="utf-8")
    prepared = prepare(str(path))  # validation is not timed
    duration = opts.steps * prepared.behavior.dt

    def go() -> object:
        result = run(prepared, duration=duration, seed=opts.seed)
        assert result.steps == opts.steps
        return None

    return go


def in_process(opts: Options) -> list[Case]:
    section = "tree nodes, in one process"
    return [
        Case(section, ALONE_LABEL, _engine(ALONE, opts), opts.steps),
        Case(
            section,
            "engine: parallel of 4 children (lab)",
            _engine(PARALLEL, opts),
            opts.steps,
            ALONE_LABEL,
        ),
    ]
