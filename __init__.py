"""roombactl: a declarative behavior engine for mobile robots.

FSMs and behavior trees written in YAML are validated, compiled into one specialised loop,
and run on a built-in kinematic Roomba simulator. The repository's folders map onto this one
import package: ``roombactl.engine`` (load, validate, compile; never imports the simulator),
``roombactl.sim`` (the simulator, the runner that composes the two, and observers) and
``roombactl.cli`` (the command line).

The API mirrors the command line::

    import roombactl

    roombactl.validate(["behaviors/fsm.yaml"])         # -> list of Diagnostic (empty: ok)
    result = roombactl.run("behaviors/fsm.yaml", seed=1, duration=600, coverage=True)
    rows = roombactl.trace("behaviors/fsm.yaml", duration=10)
    table = roombactl.compare(["behaviors/fsm.yaml", "behaviors/bt.yaml"], seeds="0-3")
    figure = roombactl.plot("behaviors/fsm.yaml", kind="coverage")
    grid = roombactl.sweep("behaviors/fsm.yaml", vary={"MOVE_FORWARD_TIME": "1:5:5"})
    print(roombactl.graph("behaviors/bt.yaml", format="mermaid"))
    report = roombactl.test("behaviors/")                # -> TestReport (.passed, .to_json())
    source = roombactl.compile("behaviors/bt.yaml", world="apartment")
    controller = roombactl.Controller.from_file("behaviors/fsm.yaml")  # a real robot

Names are imported on first use, so ``import roombactl`` (and the command line's start-up)
stays cheap.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from roombactl.engine.errors import (
        BehaviorFileError,
        Diagnostic,
        RoombactlError,
        SimulationError,
        UsageError,
    )
    from roombactl.engine.library import ExtensionError, Function, Sensor
    from roombactl.engine.runtime import ClockWarning, Controller, ControllerFailed, Robot
    from roombactl.sim.api import (
        Comparison,
        Prepared,
        RunResult,
        TraceRow,
        analyze,
        compare,
        plot,
        prepare,
        run,
        trace,
        validate,
    )
    from roombactl.sim.api_commands import Graph, compile, graph, sweep, test
    from roombactl.sim.outputs import OutputError
    from roombactl.sim.specs.command import TestReport
    from roombactl.sim.sweep import Sweep

# name -> module that defines it (imported when the name is first used)
_LAZY = {
    **dict.fromkeys(
        ["validate", "prepare", "run", "trace", "compare", "plot", "analyze"],
        "roombactl.sim.api",
    ),
    **dict.fromkeys(["Comparison", "Prepared", "RunResult", "TraceRow"], "roombactl.sim.api"),
    **dict.fromkeys(["sweep", "graph", "test", "compile", "Graph"], "roombactl.sim.api_commands"),
    "Sweep": "roombactl.sim.sweep",
    "OutputError": "roombactl.sim.outputs",
    "TestReport": "roombactl.sim.specs.command",
    **dict.fromkeys(
        ["ClockWarning", "Controller", "ControllerFailed", "Robot"], "roombactl.engine.runtime"
    ),
    **dict.fromkeys(["ExtensionError", "Function", "Sensor"], "roombactl.engine.library"),
    **dict.fromkeys(
        ["BehaviorFileError", "Diagnostic", "RoombactlError", "SimulationError", "UsageError"],
        "roombactl.engine.errors",
    ),
}

__all__ = [  # the public API: tests/test_api.py checks it matches _LAZY
    "BehaviorFileError",
    "ClockWarning",
    "Comparison",
    "Controller",
    "ControllerFailed",
    "Diagnostic",
    "ExtensionError",
    "Function",
    "Graph",
    "OutputError",
    "Prepared",
    "Robot",
    "RoombactlError",
    "RunResult",
    "Sensor",
    "SimulationError",
    "Sweep",
    "TestReport",
    "TraceRow",
    "UsageError",
    "__version__",
    "analyze",
    "compare",
    "compile",
    "graph",
    "plot",
    "prepare",
    "run",
    "sweep",
    "test",
    "trace",
    "validate",
]


def _version() -> str:
    # The version lives in pyproject.toml only; an installed package reads it back, on
    # first use: importlib.metadata costs about 0.1-0.3 s, which every command would pay
    # at start-up (and a Ctrl-C there would be Python's, with a traceback).
    from importlib import metadata

    try:
        return metadata.version("roombactl")
    except metadata.PackageNotFoundError:  # a source tree that is not installed
        return "0+source"


def __getattr__(name: str) -> Any:
    if name == "__version__":
        globals()["__version__"] = version = _version()
        return version
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'roombactl' has no attribute {name!r}")
    value = getattr(import_module(module), name)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY) | {"__version__"})
