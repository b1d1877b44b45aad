"""The one contract between a compiled tick and the two hosts that run it: the simulator's
fused loop (``sim.runner``) and the generic ``engine.runtime.Controller``.

A host pastes ``CompiledBehavior.init`` and ``.tick`` into one function of its own and
keeps every name below a local of that function:

=============  =====  =========================================================
name           dir    meaning
=============  =====  =========================================================
sensors        in     one local per sensor of ``library.SENSORS`` (``bumper``, ``x``, ...),
                      set before every tick (the ones the behavior reads, at least)
``time_``      in     simulated time in seconds, set before every tick when
                      ``reads_time`` (cooldown nodes and `time` in expressions)
``v``, ``w``   out    the velocity command after the tick (kept when nothing drives)
active         out    ``compiled.active_local``: index into ``names`` of what ran last
status         out    ``compiled.status_local`` (BT: the root's 0 RUNNING, 1 SUCCESS,
                      2 FAILURE; an FSM has none)
``entries``    out    list, entries by name index (the host creates it)
``nev``        out    count of transitions fired / leaves finished
``EV``         out    list of event codes of this tick, with ``events=True`` (the host
                      empties it when it has read it)
``fn_*``       in     the library functions, bound by ``bind_functions`` as globals
=============  =====  =========================================================

``setup_lines`` writes the part of the set-up both hosts share; each host adds its own
sensor values first.
"""

from __future__ import annotations

from ..compose import Origin
from ..library import BUILTIN_SENSORS, SIM_TIME_LOCAL
from .base import DRIVE_LOCAL, CompiledBehavior, drive_origin

COMMAND = ("v", "w")
TIME = SIM_TIME_LOCAL
ENTRIES, EVENTS, EVENT_LIST = "entries", "nev", "EV"

# Values of the built-in sensor locals before a host has read anything. Extension
# sensors have no neutral value: each host reads them before the behavior's init.
SENSOR_DEFAULTS: dict[str, str] = {
    "x": "0.0",
    "y": "0.0",
    "theta": "0.0",
    "bumper": "False",
    "bumper_left": "False",
    "bumper_right": "False",
    "wall_distance": "fn_inf",
}
assert set(SENSOR_DEFAULTS) == set(BUILTIN_SENSORS)


def setup_lines(compiled: CompiledBehavior) -> list[str]:
    """Command, counters, time and outputs at their start values, then the behavior's init
    (which may read sensors and ``time_``, and may fail like any tick)."""
    lines = [
        f"{COMMAND[0]} = 0.0",
        f"{COMMAND[1]} = 0.0",
        f"{EVENTS} = 0",
        f"{EVENT_LIST} = []",
        f"{ENTRIES} = [0] * {len(compiled.names)}",
        f"{TIME} = 0.0",
        f"{compiled.active_local} = -1",
    ]
    lines += compiled.init
    return lines


# CPython's tokenizer refuses a line indented 100 levels deep ("too many levels of
# indentation"), and a chain of trees and machine leaves nests its code a level per node.
# The hosts indent the init at most INIT_INDENT levels (sim.runner: def run, try) and the
# tick at most TICK_INDENT (and two loops); engine.compile.compile_behavior checks the
# code against these, so that a behavior that validates compiles in every host.
PYTHON_MAX_INDENT = 99
INIT_INDENT, TICK_INDENT = 2, 4


def too_deep(compiled: CompiledBehavior) -> bool:
    """Whether a host's compile of the behavior would pass PYTHON_MAX_INDENT."""
    for lines, host in ((compiled.init, INIT_INDENT), (compiled.tick, TICK_INDENT)):
        # A line of more levels starts with more spaces than this (four spaces a level);
        # one search of the joined text (a 5,000-state machine's tick: 124,000 lines).
        deeper = "\n" + "    " * (PYTHON_MAX_INDENT - host) + " "
        if deeper in "\n" + "\n".join(lines):
            return True
    return False


def outputs(compiled: CompiledBehavior) -> tuple[str, str]:
    """The locals a host reads after a tick: what is active, and the status (an FSM's
    is its top-level final state's outcome once it has entered one, else ``0``)."""
    return compiled.active_local, compiled.status_local or compiled.finished_local or "0"


# -- hosting: the source registered for tracebacks, and failures located in the YAML ------


def register_source(filename: str, source: str) -> None:
    """Make a traceback from inside the generated code show its lines."""
    import linecache

    linecache.cache[filename] = (len(source), None, source.splitlines(True), filename)


def failure_message(exc: BaseException) -> str:
    """What an expression's run-time failure says: a behavior's, and a spec's
    (sim.specs.runner), in the same words. The library's functions fail in the product's
    words already (engine.library); a ZeroDivisionError can only be an operator's, ``/``,
    ``//`` or ``%``, which CPython words its own way ("float modulo"), per version."""
    if isinstance(exc, ZeroDivisionError):
        return "modulo by zero" if "modulo" in str(exc) else "division by zero"
    return str(exc) or type(exc).__name__


# The hosts' function that stops a command that is not a number: its call, on a line
# after the tick (sim.kernel's clamp lines), names no expression of its own.
NAN_CHECK = "fn_nan"


def _nan_drive(lines: list[str], values: dict) -> Origin | None:
    """The origin of the drive that set the command the host found not a number (the
    linear one is checked first), from the number its code left in ``DRIVE_LOCAL``."""
    number = values.get(DRIVE_LOCAL)
    if number is None:
        return None
    linear = values.get(COMMAND[0])
    return drive_origin(lines, number, COMMAND[0] if linear != linear else COMMAND[1])


def runtime_error(
    compiled: CompiledBehavior,
    filename: str,
    time: float,
    active: int,
    exc: BaseException,
    step: int | None = None,
):
    """A failure inside the tick as a SimulationError located at the expression that
    raised it (the generated line's ``where`` comment), else at the running state or leaf."""
    import linecache

    from ..errors import Diagnostic, SimulationError
    from .base import origin_in

    behavior, names = compiled.behavior, compiled.names
    where = names[active] if 0 <= active < len(names) else "the start"
    message = failure_message(exc)
    when = f"at t = {time:.3f} s" + (f" (step {step})" if step is not None else "")
    text = f"{when}, in {where}: {message}"
    lineno, frame = None, None
    tb = exc.__traceback__
    while tb is not None:
        if tb.tb_frame.f_code.co_filename == filename:
            lineno, frame = tb.tb_lineno, tb.tb_frame
        tb = tb.tb_next
    found = None
    if lineno and frame is not None:
        lines = linecache.getlines(filename)
        if NAN_CHECK + "(" in lines[lineno - 1]:  # after the tick: at the drive that set it
            found = _nan_drive(lines, frame.f_locals)
        else:
            found = origin_in(lines, lineno)
    if found is not None:
        file = found.file or behavior.source.file
        diagnostic = Diagnostic(file, found.line, found.col, found.text, text, chain=found.chain)
    else:
        path: tuple = ()
        if 0 <= active < len(names):
            if behavior.fsm is not None:
                path = behavior.fsm.states[active].path
            elif active < len(behavior.nodes()):  # past them: a machine leaf's states
                node = behavior.nodes()[active]
                path = node.definition_path or node.yaml_path
        diagnostic = behavior.source.diagnostic(path, text)
    return SimulationError(diagnostic, time=time, active=where)
