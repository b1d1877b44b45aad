"""The benchmarks' behavior generators, for tests: benchmarks/ is not part of the installed
package, so its files are loaded from the source tree the tests run in."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def big_fsm_text(states: int, transitions: int = 2) -> str:
    """benchmarks/big_fsm.py's FSM of ``states`` states."""
    spec = importlib.util.spec_from_file_location("big_fsm", ROOT / "benchmarks" / "big_fsm.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.big_fsm_text(states, transitions)


def harness():
    """benchmarks/harness.py, the rows' shared module (as ``bench_harness``: its
    dataclasses look their module up in sys.modules)."""
    if "bench_harness" not in sys.modules:
        path = ROOT / "benchmarks" / "harness.py"
        spec = importlib.util.spec_from_file_location("bench_harness", path)
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules["bench_harness"] = module
        spec.loader.exec_module(module)
    return sys.modules["bench_harness"]
