"""The benchmarks' behavior generators, for tests: benchmarks/ is not part of the installed
package, so its files are loaded from the source tree the tests run in."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def big_fsm_text(states: int, transitions: int = 2) -> str:
    """benchmarks/big_fsm.py's FSM of ``states`` states."""
    spec = importlib.util.spec_from_file_location("big_fsm", ROOT / "benchmarks" / "big_fsm.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.big_fsm_text(states, transitions)
