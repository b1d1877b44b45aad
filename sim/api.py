"""The Python API, mirroring the CLI: validate, prepare, run, trace, compare, plot (sweep,
graph, test and compile: sim.api_commands).

``import roombactl`` gives these functions directly:

>>> import roombactl
>>> result = roombactl.run("behaviors/fsm.yaml", seed=1, duration=60)
>>> result.bumps
1
"""

from __future__ import annotations

import functools
import math
import numbers
import os
from collections.abc import Callable, Iterable, Mapping, Sequence, Sized
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn, ParamSpec, TypeVar, cast

from roombactl.engine import inputs, ir, options, reads
from roombactl.engine.compile import CompiledBehavior, compile_behavior
from roombactl.engine.errors import BehaviorFileError, Diagnostic
from roombactl.engine.inputs import InputError, Naming, api_names
from roombactl.engine.loader import Loaded, load_file
from roombactl.engine.validate import validate_loaded

from .observe.records import RunEnd, Sink, TraceInfo, fan_out
from .runner import BlockHook, RunResult, simulate, steps_for
from .trace_rows import TraceRow, row_type
from .world import World, check_start, load_world, world_file_diagnostics

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .compare import Aggregate, Outcome, Settings
    from .diagnostics import Thresholds
    from .observe.plot import PlotData
    from .variables import StateVariable

__all__ = [
    "Comparison",
    "Prepared",
    "RunResult",
    "TraceRow",
    "analyze",
    "compare",
    "plot",
    "plot_data",
    "plot_data_from_trace",
    "prepare",
    "run",
    "trace",
    "trace_records",
    "validate",
]


STDIN = "-"  # a behavior read from standard input ...
# A behavior file: a path as text or a path object (pathlib.Path).
PathArg = str | os.PathLike[str]
# Constants to override: their values as text (as --set NAME=VALUE) or as numbers.
Overrides = Mapping[str, str | float]
# A time span to draw: (START, END) in seconds, or --window's text "START:END".
Window = tuple[float, float] | str


def _input(parameter: str, value: object, *, folders: bool = False) -> str:
    """An input file parameter as text, that exists and can be read as a file (or, with
    ``folders``, a folder), as the CLI's FILE arguments check it before any work: else a
    UsageError naming the parameter (``path='nope.yaml': no such file``), not a located
    diagnostic at ``0:0``, which is no location. ``-`` (standard input) passes."""
    from roombactl.engine.errors import UsageError
    from roombactl.engine.loader import file_problem

    path = options.path(parameter, value)
    if path == STDIN:
        return path
    if not os.path.exists(path):
        missing = "no such file or folder" if folders else "no such file"
        raise UsageError(f"{parameter}={value!r}: {missing}")
    problem = "" if folders and os.path.isdir(path) else file_problem(path)
    if problem:
        raise UsageError(f"{parameter}={value!r}: {problem}")
    return path


def _paths(
    paths: PathArg | Sequence[PathArg],
    *,
    parameter: str = "paths",
    required: bool = True,
    folders: bool = False,
) -> list[str]:
    """One path is one file: a string is a sequence too, of one-letter "files". At least
    one if ``required``, as the CLI's FILES... (each an input as ``_input`` checks it, else
    a UsageError naming it: ``paths[1]``)."""
    from roombactl.engine.errors import UsageError

    if isinstance(paths, str | os.PathLike):
        return [_input(parameter, paths, folders=folders)]
    if not isinstance(paths, Sequence):
        options.path(parameter, paths)  # (raises: not a path, nor a list of them)
    files = [_input(f"{parameter}[{i}]", path, folders=folders) for i, path in enumerate(paths)]
    if not files and required:
        raise UsageError(f"{parameter}={paths!r}: no files given")
    return files


# seeds= given as an iterable: at most as many as one --seeds range (a comparison of more
# is refused anyway, compare.MAX_RUNS; seeds=range(10**9) was read whole first, and hung).
MAX_SEED_LIST = 1_000_001


def _seed_list(seeds: Iterable[int] | str) -> list[int]:
    """Sorted unique seeds from ``"0-9"`` or any iterable of whole numbers (numpy's too),
    each checked as ``seed=`` is, at most MAX_SEED_LIST of them: a UsageError otherwise."""
    from roombactl.engine.errors import UsageError

    from .compare import parse_seeds

    too_many = f"seeds={seeds!r}: more than {MAX_SEED_LIST:,} seeds"
    if isinstance(seeds, Sized) and not isinstance(seeds, str) and len(seeds) > MAX_SEED_LIST:
        raise UsageError(too_many)

    if isinstance(seeds, str):
        try:
            return parse_seeds(seeds)
        except ValueError as exc:
            raise UsageError(f"seeds={seeds!r}: {exc}") from None
    if not isinstance(seeds, Iterable):
        raise UsageError(f"seeds={seeds!r}: expected seeds as text ('0-9') or a list of them")
    found = set()
    for seed in seeds:
        found.add(options.seed(seed))
        if len(found) > MAX_SEED_LIST:  # (an iterator of no length)
            raise UsageError(too_many)
    if not found:  # (the CLI's --seeds: "no seeds given")
        raise UsageError(f"seeds={seeds!r}: no seeds given")
    return sorted(found)


def _check_checkpoints(checkpoints: Sequence[float]) -> tuple[float, ...]:
    """The times ``--coverage-at`` accepts (coverage_options.checkpoint_problem), as
    floats."""
    from roombactl.engine.errors import UsageError

    from .coverage_options import checkpoint_problem

    for i, at in enumerate(options.items("checkpoints", checkpoints, "seconds")):
        real = isinstance(at, numbers.Real) and not isinstance(at, bool)
        problem = checkpoint_problem(at) if real else "must be a number of seconds"
        if problem:
            raise UsageError(f"checkpoints[{i}]={at!r}: {problem}")
    return tuple(float(at) for at in checkpoints)


def _window(window: object) -> tuple[float, float] | None:
    """``window=``: (START, END) in seconds, or --window's text ``'START:END'`` (either
    side may be empty), parsed by its parser (END may be inf)."""
    from roombactl.engine.errors import UsageError

    from .observe.plot import parse_window, window_problem

    if window is None:
        return None
    if isinstance(window, str):
        try:
            return parse_window(window)
        except ValueError as exc:
            raise UsageError(f"window={window!r}: {exc}") from None
    if not isinstance(window, Sequence) or isinstance(window, str) or len(window) != 2:
        raise UsageError(f"window={window!r}: expected (START, END) in seconds")
    if not all(isinstance(t, numbers.Real) and not isinstance(t, bool) for t in window):
        raise UsageError(f"window={window!r}: START and END must be numbers of seconds")
    start, end = float(window[0]), float(window[1])
    if window_problem(start, end):
        raise UsageError(f"window={window!r}: {window_problem(start, end)}")
    return start, end


def check_output(parameter: str, path: PathArg) -> str:
    """An output file, checked before any run as the CLI checks its ``-o``: its folder
    exists and is writable, and it is no folder (sim.outputs.check_writable), else a
    UsageError naming the parameter (``output='/nonexist/x.png': cannot write: no such
    folder``), not an error from deep inside the writer once the work is done. Nor is it
    a file the call reads (its behavior, an include, its world file, a spec: the CLI's
    rule, sim.outputs.claim), which is a UsageError as soon as it is read, before any run:
    the function calling this is ``writes_outputs``."""
    from roombactl.engine.errors import UsageError

    from .outputs import OutputError, check_writable, claim

    text = options.path(parameter, path)
    try:
        check_writable(text)
    except OutputError as exc:
        raise UsageError(f"{parameter}={path!r}: cannot write: {exc.reason}") from None
    claim(text, functools.partial(_refuse_output, f"{parameter}={path!r}"))
    return text


class _OutputRefused(Exception):
    """An output that is an input, found as the input is read: deep inside what reads it,
    which takes a UsageError there for a problem of that file (a spec's behavior), so it
    travels as this to ``writes_outputs``, which makes it the call's UsageError."""


def _refuse_output(given: str, why: str) -> NoReturn:
    raise _OutputRefused(f"{given}: {why}")


_P = ParamSpec("_P")
_R = TypeVar("_R")


def writes_outputs(call: Callable[_P, _R]) -> Callable[_P, _R]:
    """An API function with output parameters runs as one command (engine.reads.command),
    as the CLI's do: the files it reads are known, so that an output naming one is refused
    (check_output)."""

    @functools.wraps(call)
    def one_command(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        from roombactl.engine.errors import UsageError

        try:
            with reads.command():
                return call(*args, **kwargs)
        except _OutputRefused as exc:
            raise UsageError(str(exc)) from None

    return one_command


def already_read(given: object) -> None:
    """A Prepared's files were read before the call that writes: they are its inputs too
    (its behavior file and its world file)."""
    if isinstance(given, Prepared):
        for path in (given.behavior.file, given.world.file):
            if path:
                reads.note(path)


STDIN_NAME = "<stdin>"  # ... is called this in diagnostics


@dataclass
class Prepared:
    """A validated behavior together with the world it will run in."""

    behavior: ir.Behavior
    world: World
    # The constants it was prepared with (--set's texts, sorted), for what reports them
    # (compare's "set"): the behavior holds their values already.
    overrides: tuple[tuple[str, str], ...] = ()
    # compile_behavior's result per events flag, made once: runs of one Prepared over many
    # seeds compiled it again each (2-3 ms a call, half of a 1 s run). Never pickled, and
    # dataclasses.replace starts it empty, so a changed behavior is compiled anew.
    _compiled: dict[bool, CompiledBehavior] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def compiled(self, *, events: bool = False) -> CompiledBehavior:
        """The behavior compiled (engine.compile_behavior), once per ``events`` flag."""
        if events not in self._compiled:
            self._compiled[events] = compile_behavior(self.behavior, events=events)
        return self._compiled[events]

    def __getstate__(self) -> dict:
        return {"behavior": self.behavior, "world": self.world, "overrides": self.overrides}

    def __repr__(self) -> str:
        # A few words, never the whole IR (several KB): it is quoted in error messages.
        from roombactl.engine.errors import printable

        behavior = self.behavior
        return f"<Prepared {behavior.name!r} ({printable(behavior.file)}) in {self.world.name!r}>"

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state, _compiled={})

    def steps(self, duration: float | None) -> int:
        return steps_for(
            duration if duration is not None else self.behavior.duration, self.behavior.dt
        )


@api_names
def prepare(
    path: PathArg, *, overrides: Overrides | None = None, world: str | None = None
) -> Prepared:
    """Load, validate and resolve the world. Raises BehaviorFileError with every problem.
    ``path`` ``-`` reads standard input (its world file, if any, is relative to here); a
    missing file is a UsageError, as the CLI's."""
    path = _input("path", path)
    return _prepared(path, loaded_behavior(path), overrides, world)


Parses = dict[str, "Loaded | BehaviorFileError"]  # a file's parse, or the error reading it


@api_names
def prepare_parsed(
    path: PathArg, parses: Parses, overrides: Overrides | None = None, world: str | None = None
) -> Prepared:
    """``prepare``, each file parsed once: ``parses`` keeps each file's parse by its path,
    filled in as files are read. A sweep's points differ in their constants only: each is
    validated anew with its own (validation leaves the parse as it was), but the file is
    read and parsed once for all (a tenth of a point's preparation)."""
    path = _input("path", path)
    if path not in parses:
        try:
            parses[path] = loaded_behavior(path)
        except BehaviorFileError as exc:
            parses[path] = exc
    loaded = parses[path]
    if isinstance(loaded, BehaviorFileError):  # (a fresh one each time: no traceback grows)
        raise BehaviorFileError(loaded.diagnostics)
    return _prepared(path, loaded, overrides, world)


def _prepared(
    path: str, loaded: Loaded, overrides: Overrides | None, world: str | None
) -> Prepared:
    """What ``prepare`` makes of ``path`` (checked by ``_input``) once it is parsed."""
    behavior = validated(path, overrides, loaded)
    base = Path(".") if path == STDIN else Path(path).parent
    resolved = load_world(
        world if world is not None else behavior.world,
        base_dir=base,
        radius=behavior.robot.radius,
        source=behavior.source,
        from_option=world is not None,
    )
    if ("robot", "start") not in behavior.source.values and "default" in resolved.start_poses:
        # No start given: the world's own default pose (a copy: the checked IR stays as is).
        behavior = replace(behavior, robot=replace(behavior.robot, start="default"))
    check_start(resolved, behavior.robot, behavior.source)
    texts = options.override_texts(overrides) or {}
    prepared = Prepared(behavior, resolved, tuple(sorted(texts.items())))
    # Compiled now, so that a behavior whose code is past its limit fails validation,
    # located, as every command that prepares it does (its runs use this compile).
    prepared.compiled()
    return prepared


def prepared_as_given(
    path: PathArg | Prepared,
    overrides: Overrides | None = None,
    world: str | None = None,
    *,
    parameter: str = "path",
) -> Prepared:
    """``path`` prepared with ``overrides`` in ``world``, or a Prepared as it is: it holds
    its constants and its world already, so giving either with one is a UsageError (they
    were silently ignored)."""
    if not isinstance(path, Prepared):
        return prepare(path, overrides=overrides, world=world)
    given = [name for name, value in (("overrides", overrides), ("world", world)) if value]
    if given:
        from roombactl.engine.errors import UsageError

        raise UsageError(
            f"{parameter}={path!r}: a Prepared has its constants and world already; "
            f"give {' and '.join(f'{name}=' for name in given)} to prepare() instead"
        )
    return path


def validated(
    path: PathArg, overrides: Overrides | None = None, loaded: Loaded | None = None
) -> ir.Behavior:
    """Load and validate a behavior file, without its world (``-``: standard input;
    ``loaded``: its parse, made already). Raises BehaviorFileError with every problem."""
    path, texts = options.path("path", path), options.override_texts(overrides)
    return validate_loaded(loaded if loaded is not None else loaded_behavior(path), texts)


def loaded_behavior(path: str) -> Loaded:
    """A behavior file read and parsed (``-``: standard input, read once), not validated.
    Raises BehaviorFileError (an unreadable file; what does not parse is kept for
    validation to report with the rest)."""
    if path == STDIN:
        return load_file(_stdin_path(), name=STDIN_NAME, salvage=True)
    return load_file(path, salvage=True)


_stdin_copy: str | None = None


def _stdin_path() -> str:
    """Standard input, read once into a private temporary file: every later read in this
    process (validate's check of an ``expect:`` block, a spec's runs under other settings)
    sees the same text. If it cannot be read, the device itself, for load_file's located
    error."""
    global _stdin_copy
    import os

    device = "/dev/stdin" if os.path.exists("/dev/stdin") else "/proc/self/fd/0"
    if _stdin_copy is None:
        import atexit
        import tempfile

        from roombactl.engine.loader import MAX_BYTES

        try:
            with open(device, "rb") as stream:
                data = stream.read(MAX_BYTES + 1)  # load_file then says "larger than"
        except OSError:
            return device
        fd, name = tempfile.mkstemp(prefix="roombactl-stdin-", suffix=".yaml")
        with os.fdopen(fd, "wb") as out:
            out.write(data)
        atexit.register(_remove_quietly, name)
        _stdin_copy = name
    return _stdin_copy


def _remove_quietly(path: str) -> None:
    import contextlib
    import os

    with contextlib.suppress(OSError):
        os.unlink(path)


@api_names
def validate(
    paths: PathArg | Sequence[PathArg],
    *,
    warnings: bool = True,
    strict: bool = False,
    ignore: Sequence[str] = (),
) -> list[Diagnostic]:
    """Every diagnostic of every file: errors, then (for valid files) the static-analysis
    warnings unless ``warnings=False``; ``strict`` makes the warnings errors. A behavior's
    ``expect:`` block and a ``*.spec.yaml`` file are checked as ``roombactl test`` checks
    them (sim.specs), without running anything. ``paths``: one file, or several."""
    from .specs import is_spec_file

    warnings, strict = options.flag("warnings", warnings), options.flag("strict", strict)
    ignore = options.items("ignore", ignore, "check names")
    found: list[Diagnostic] = []
    for path in _paths(paths):
        if path != STDIN and is_spec_file(path):
            from .specs.validate import check_spec

            found.extend(check_spec(path))
            continue
        try:
            prepared = prepare(path)
        except BehaviorFileError as exc:
            # No behavior: a world file (`kind: world`, parsed) is checked as a world, with
            # no behavior to analyse. Asked only here, so a valid behavior is parsed once.
            given = (_stdin_path(), STDIN_NAME) if path == STDIN else (path, None)
            world = world_file_diagnostics(*given)
            found.extend(exc.diagnostics if world is None else world)
            continue
        if warnings:
            found.extend(analyze(prepared, ignore=ignore, strict=strict))
        if ("expect",) in prepared.behavior.source.keys:
            from .specs.validate import check_spec

            found.extend(check_spec(path, prepared))
    return found


@api_names
def analyze(
    path: PathArg | Prepared, *, ignore: Sequence[str] = (), strict: bool = False
) -> list[Diagnostic]:
    """The static checks' warnings for one behavior (see engine.analysis)."""
    from dataclasses import replace

    from roombactl.engine.analysis import analyze as static_checks
    from roombactl.engine.analysis import check_names

    ignore = options.items("ignore", ignore, "check names")
    strict = options.flag("strict", strict)
    check_names(ignore)
    behavior = path.behavior if isinstance(path, Prepared) else prepare(path).behavior
    found = static_checks(behavior, ignore=ignore)
    return [replace(d, severity="error") for d in found] if strict else found


@api_names
def run(
    path: PathArg | Prepared,
    *,
    duration: float | None = None,
    seed: int | None = None,
    overrides: Overrides | None = None,
    world: str | None = None,
    sinks: Sequence[Sink] = (),
    hook: BlockHook | None = None,
    record_poses: bool = False,
    diagnostics: bool | Thresholds = False,
    coverage: bool | float = False,
    checkpoints: Sequence[float] = (),
    engine: str = "python",
    variables: Sequence[str] = (),
) -> RunResult:
    """Run a behavior file in the simulator; ``sinks`` receive every step if given.
    With ``diagnostics`` (True or a Thresholds), run faults (stuck, chattering, restart
    loop, never entered) land in ``result.extras["diagnostics"]``. With ``coverage``
    (True: 1 cm cells, or for a room too large for them the finest round cell that fits,
    which the summary's ``cell`` says; or a cell size in metres, an InputError if too fine
    for the room, as --cell), floor coverage, also at
    ``checkpoints`` (seconds), lands in ``result.extras["coverage"]``. ``engine``:
    ``python``, ``fast`` (compiled with numba: same results; hooks and sinks see the run
    after it, and cannot stop it) or ``auto`` (fast for long runs when numba is there)."""
    from roombactl.engine.errors import UsageError

    from .diagnostics import Thresholds

    options.choice("engine", engine, options.ENGINES)
    given_cell = coverage is not True and coverage is not False
    given_cell = given_cell and not isinstance(coverage, _FittedCell)
    if given_cell:  # a cell size, as --cell's
        options.number("coverage", coverage, options.CELL)
    checkpoints = _check_checkpoints(checkpoints)
    sinks = options.items("sinks", sinks, "sinks (roombactl.sim.observe.records.Sink)")
    variables = options.items("variables", variables, "variable names")
    record_poses = options.flag("record_poses", record_poses)
    if not isinstance(diagnostics, bool | Thresholds):
        raise UsageError(f"diagnostics={diagnostics!r}: expected True, False or a Thresholds")
    if hook is not None and not callable(hook):
        raise UsageError(f"hook={hook!r}: expected a function (a BlockHook) or None")
    if seed is not None:
        seed = options.seed(seed)
    prepared = prepared_as_given(path, overrides, world)
    behavior = prepared.behavior
    if given_cell:
        cell_fits("coverage", coverage, prepared.world, behavior.robot.radius)
    if duration is not None:
        duration = options.duration(duration, behavior.dt)
    compiled: CompiledBehavior = prepared.compiled(events=bool(sinks))
    seed = behavior.seed if seed is None else seed
    steps = prepared.steps(duration)
    fast: Any = None  # the fast engine module, when it runs this
    if engine != "python":
        from . import fastpath

        # (Asked for auto only: fast checks below, without generating the loop's source.)
        asked = sized = None
        if engine == "auto":
            asked = functools.partial(fastpath.compiled_already, prepared)
            sized = functools.partial(fastpath.check_size, [prepared])
        if fastpath.choose(engine, steps, compiled=asked, sized=sized, naming=Naming.API) == "fast":
            from .fastpath import engine as fast

            reason, other = fast.unsupported(compiled, prepared.world, behavior.robot), None
            if variables and not reason:
                reason, other = "needs the Python engine", "vars"
            if reason and engine == "fast":
                raise fastpath.refusal(reason, other)
            if reason:
                fast = None
    info = TraceInfo(
        behavior.name,
        behavior.kind,
        behavior.file,
        prepared.world.name,
        seed,
        behavior.dt,
        steps,
        compiled.names,
        compiled.event_labels,
        compiled.event_edges,
        behavior.robot.radius,
        world_reference(prepared),
        variables=tuple(variables),
        values=[0.0] * len(variables),
    )
    watch = watched_locals(behavior, variables)
    for sink in sinks:
        sink.start(info)
    from .diagnostics import chain_hooks, detector_for

    detector = detector_for(behavior, compiled, diagnostics)
    if detector is not None and fast is None:  # (the compiled loop's blocks: in one pass)
        hook = chain_hooks(hook, detector)
    tracker = None
    cell = None
    if coverage:
        from .coverage import DEFAULT_CELL, tracker_for
        from .diagnostics import chain_hooks

        cell = DEFAULT_CELL if coverage is True else float(coverage)
        if fast is None:  # the compiled loop marks coverage itself
            tracker = tracker_for(prepared, cell=cell, checkpoints=checkpoints)
            hook, record_poses = chain_hooks(tracker, hook), True
    if fast is not None:
        result = fast.simulate(
            compiled,
            prepared.world,
            behavior.robot,
            steps=steps,
            seed=seed,
            sink=fan_out(list(sinks)) if sinks else None,
            hook=hook,
            record_poses=record_poses,
            coverage=cell,
            checkpoints=checkpoints,
            detector=detector,
        )
    else:
        result = simulate(
            compiled,
            prepared.world,
            behavior.robot,
            steps=steps,
            seed=seed,
            sink=fan_out(list(sinks)) if sinks else None,
            hook=hook,
            record_poses=record_poses,
            watch=watch,
            values=info.values,
        )
    end = RunEnd.of(result)
    for sink in sinks:
        sink.finish(end)
    if detector is not None:
        result.extras["diagnostics"] = detector.finish(result)
    if tracker is not None:
        tracker.attach(result)
    elif "coverage" in result.extras:  # the compiled loop's: same place as a tracker's
        result.extras["coverage"] = result.extras.pop("coverage")
    if engine == "auto" and fast is None and not variables and not result.interrupted:
        from . import fastpath

        fastpath.build_later(prepared, steps)
    return result


class _FittedCell(float):
    """A cell size the product chose or checked itself (run_fitted): ``run`` fits it to the
    room (coarser for one too large for it) instead of refusing it as a caller's."""


def run_fitted(prepared: Prepared, *, coverage: bool | float = False, **kwargs: Any) -> RunResult:
    """``run`` for the product's own runs, whose cell is the default or one checked already
    (--cell, compare's and sweep's ``cell=``): a room too large for it runs in the finest
    round cell that fits, where ``run`` refuses a ``coverage=`` given too fine (cell_fits)."""
    if coverage is not True and coverage is not False:
        coverage = _FittedCell(coverage)
    return run(prepared, coverage=coverage, **kwargs)


def world_reference(prepared: Prepared) -> str | dict:
    """What loads the run's world again (for a trace's header): a shipped world's name, a
    world file's absolute path, or the behavior's inline world mapping."""
    from .world import WORLDS_DIR

    world, behavior = prepared.world, prepared.behavior
    if not world.file:
        return world.name
    path = Path(world.file)
    if path.parent.resolve() == WORLDS_DIR.resolve():
        return world.name
    if world.file == behavior.file and isinstance(behavior.world, dict):
        return behavior.world
    return str(path.resolve())


def generated_loop(prepared: Prepared) -> str:
    """The loop the simulator compiles for this behavior in this world, as source: the
    tick fused with the robot's step. Every state, leaf and expression is preceded by a
    ``# yaml LINE:COL path`` comment naming where it was written."""
    from .runner import block_steps, build_loop

    behavior = prepared.behavior
    compiled = prepared.compiled()
    source = build_loop(
        compiled, prepared.world, behavior.robot, trace=False, block=block_steps(behavior.dt)
    )
    head = (
        f"# Generated by roombactl from {behavior.file} ({behavior.kind} {behavior.name!r}) "
        f"for world {prepared.world.name!r}.\n# Globals bound at run time: fn_* (library "
        "functions and the run's random draws) and the world's geometry.\n"
    )
    return head + source


def watched_locals(behavior: ir.Behavior, names: Sequence[str]) -> tuple[str, ...]:
    """What the run loop copies for --vars and ``variables=`` (sim.runner's ``watch``), one
    expression a name: a behavior-wide variable's local; a state's or leaf's own variable
    (sim.variables), None until that state or leaf is first entered (its local holds a
    placeholder 0 until then); a sensor the behavior reads (not the bumper: a column of
    every trace), as the behavior saw it at the step. Unknown names, and names that
    several included instances, states or leaves keep apart, are usage errors
    (engine.inputs.InputError)."""
    if not names:  # (every run asks: the lookups cost ~0.04 ms)
        return ()
    from roombactl.engine.library import SENSORS

    from .observe.records import COLUMNS
    from .variables import readable_variables, state_variables

    wide = readable_variables(behavior)
    own = state_variables(behavior, wide)
    # (The bumper is a column of every trace: traced again, it was a key twice in JSONL.)
    sensors = sorted(behavior.sensors_read - {"bumper"})
    known: dict[str, str] = {name: name for name in sensors}
    known.update({name: _before_entry(v) for name, v in own.found.items()})
    known.update(wide.locals)
    ambiguous = {**own.ambiguous, **wide.ambiguous}
    for i, name in enumerate(names):
        if name in COLUMNS and name not in known:
            raise inputs.problem(
                "vars",
                f"{name!r} is a column of every trace already ({', '.join(COLUMNS)})",
                key=i,
                value=name,
            )
        if name in ambiguous:
            raise inputs.problem("vars", f"{name!r} {ambiguous[name]}", key=i, value=name)
        if name not in known and name in SENSORS:  # (the loop computes only those read)
            raise inputs.problem(
                "vars",
                f"{behavior.file} reads no sensor {name!r}, so the run does not simulate "
                f"it{_listed('sensors', sensors)}",
                key=i,
                value=name,
            )
        if name not in known:
            from roombactl.engine.expressions import suggest

            groups: list[tuple[str, Iterable[str]]] = [
                ("variables", wide.locals),
                ("state variables", own.found),
            ]
            groups.append(("sensors", sensors))
            listed = "".join(_listed(kind, of) for kind, of in groups)
            raise inputs.problem(
                "vars",
                f"{behavior.file} has no variable or sensor {name!r}{suggest(name, known)}{listed}",
                key=i,
                value=name,
            )
    return tuple(known[name] for name in names)


def _listed(kind: str, names: Iterable[str]) -> str:
    """``; KIND: a, b`` for an error's list of what can be traced, nothing for none."""
    names = list(names)
    return f"; {kind}: {', '.join(names)}" if names else ""


def _before_entry(variable: StateVariable) -> str:
    """A state's own variable as the loop copies it: nothing (None, an empty cell) until
    one of its owners is first entered; ``entries`` counts each owner's entries."""
    entered = " or ".join(f"entries[{code}]" for code in variable.owners)
    return f"({variable.local} if {entered} else None)"


@api_names
def trace(
    path: PathArg | Prepared,
    *,
    duration: float | None = None,
    seed: int | None = None,
    overrides: Overrides | None = None,
    world: str | None = None,
    variables: Sequence[str] = (),
    every: float | None = None,
) -> list[TraceRow]:
    """Every step of a run, as ``roombactl trace --format csv`` writes it: row k has
    t = k*dt, the pose at the start of step k, the clamped command applied during it,
    the bumper reading the behavior saw and the state or leaf whose action ran. Collects
    in memory (the CLI streams instead). With ``variables`` (behavior-wide variable
    names), each row is a TraceRow with their values as named fields after the nine
    columns (``row.seq``); a name that repeats a column or an earlier variable is
    ``row._N``, N its index (sim.trace_rows). With ``every`` (seconds, as ``trace
    --every S``), one row every S seconds: every round(S/dt)-th step from t = 0."""
    collector = _Collector(_every(every))
    run(
        path,
        sinks=[collector],
        duration=duration,
        seed=seed,
        overrides=overrides,
        world=world,
        variables=variables,
    )
    return collector.rows


def trace_records(path: PathArg | Prepared, **options: Any) -> list[TraceRow]:
    """``trace`` under its older name."""
    return trace(path, **options)


@dataclass
class Comparison:
    """What ``compare`` found: one Aggregate per behavior, over the seeds."""

    rows: list[Aggregate]
    seeds: list[int]
    duration: float
    settings: Settings = field(repr=False)
    outcome: Outcome = field(repr=False)

    def to_json(self) -> dict:
        """What ``roombactl compare --json`` prints (``json.dumps(..., indent=2)`` gives
        the same text): the figures per behavior, and the settings they were run with."""
        from .compare import json_payload

        return json_payload(self.outcome, self.seeds, self.settings)

    def table(self) -> Any:
        """The rich table ``roombactl compare`` prints."""
        from .compare import render_table, title_text

        return render_table(self.rows, title_text(self.seeds, self.duration, self.rows))

    def __repr__(self) -> str:
        names = ", ".join(row.behavior for row in self.rows)
        return f"<Comparison of {names} over {len(self.seeds)} seeds, {self.duration:g} s each>"

    def _repr_html_(self) -> str:
        from .observe.notebook import rich_html

        return rich_html(self.table(), width=140)


def _check_executor(executor: object, address: object, jobs: object, chunk: object) -> None:
    """compare's and sweep's ``executor=``, ``address=``, ``jobs=`` and ``chunk=``, as
    their options are checked (a UsageError naming the parameter), before any file is
    read or any executor made."""
    from roombactl.engine.errors import UsageError

    from .executors import address_problem

    for name, value, allowed in (("jobs", jobs, options.JOBS), ("chunk", chunk, options.CHUNK)):
        if value is not None:
            options.number(name, value, allowed)
    options.choice("executor", executor, options.EXECUTORS)
    if address is not None:
        given = options.text("address", address)
        problem = "is for executor='dask'" if executor != "dask" else address_problem(given)
        if problem:
            raise UsageError(f"address={address!r}: {problem}")


def _behaviors(paths: PathArg | Prepared | Sequence[PathArg | Prepared]) -> list[str | Prepared]:
    """compare's ``paths``: one or several, each a file (checked as ``_paths`` checks it)
    or a Prepared, which runs as it was prepared."""
    if isinstance(paths, Prepared):
        return [paths]
    if isinstance(paths, str | os.PathLike) or not isinstance(paths, Sequence) or not paths:
        return list(_paths(paths))  # type: ignore[arg-type]  # (refuses a non-path; none)
    return [p if isinstance(p, Prepared) else _input(f"paths[{i}]", p) for i, p in enumerate(paths)]


def cell_fits(input: str, cell: float, world: World, radius: float) -> None:
    """A cell the caller gave (``cell=``, run's ``coverage=``) too fine for the room's grid
    is an InputError naming it, as --cell is a usage error (coverage_options.check_size):
    only a cell left out is fitted to the room (a coarser one, which the result says)."""
    from .coverage_options import check_size

    try:
        check_size(world.width, world.height, radius, cell)
    except ValueError as exc:
        raise inputs.problem(input, str(exc), value=cell) from None


def _needs_coverage(coverage: bool, cell: float | None, checkpoints: Sequence[float]) -> None:
    """``cell=`` and ``checkpoints=`` only say how coverage is measured: given with
    ``coverage=False`` they are a usage error (as --cell and --coverage-at with
    --no-coverage), never silently ignored."""
    from roombactl.engine.errors import UsageError

    if coverage:
        return
    if checkpoints:
        raise UsageError(f"checkpoints={checkpoints!r}: reports coverage: it needs coverage=True")
    if cell is not None:
        raise UsageError(f"cell={cell!r}: sizes coverage's cells: it needs coverage=True")


@api_names
def compare(
    paths: PathArg | Prepared | Sequence[PathArg | Prepared],
    *,
    seeds: Iterable[int] | str = range(10),
    duration: float = 600.0,
    overrides: Overrides | None = None,
    world: str | None = None,
    jobs: int | None = 1,
    executor: str = "local",
    address: str | None = None,
    chunk: int | None = None,
    cell: float | None = None,
    checkpoints: Sequence[float] = (),
    coverage: bool = True,
    engine: str = "auto",
) -> Comparison:
    """Every behavior on every seed (``"0-9"`` or any iterable of seeds), like
    ``roombactl compare``: coverage at the checkpoints (default 60 s, 300 s and the end),
    bumps, distance, time shares and run faults. ``paths``: files, or Prepared behaviors
    (``prepare``), which run with their own constants and world (``overrides`` and
    ``world`` apply to files). ``coverage=False`` skips floor coverage (--no-coverage:
    much faster). ``engine``: ``auto`` (default, as --engine: fast when numba is there
    and the work is long), ``python`` or ``fast``; the figures are the same on each.
    ``jobs`` processes (None: all cores), on the ``executor`` (``local`` or ``dask``, at
    ``address``), ``chunk`` seeds per task: the figures are the same whatever they are.
    ``cell``: coverage's cell size (None: 1 cm, coarser for a room too large for it; one
    given too fine for a room is an InputError, as --cell). Raises BehaviorFileError for a
    bad file."""
    from . import compare as cmp
    from .coverage_options import DEFAULT_CELL
    from .executors import make_executor

    seed_list = _seed_list(seeds)
    given = _behaviors(paths)
    for i, item in enumerate(given):
        if isinstance(item, Prepared):
            where = "paths" if isinstance(paths, Prepared) else f"paths[{i}]"
            prepared_as_given(item, overrides, world, parameter=where)
    too_many = cmp.runs_problem(len(given), len(seed_list), "file")
    if too_many:
        from roombactl.engine.errors import UsageError

        raise UsageError(f"paths= and seeds=: {too_many}")
    duration = options.duration(duration)  # (the range only: each file has its dt)
    _check_executor(executor, address, jobs, chunk)
    options.choice("engine", engine, options.ENGINES)
    coverage = options.flag("coverage", coverage)
    _needs_coverage(coverage, cell, checkpoints)
    if cell is not None:
        options.number("cell", cell, options.CELL)
    settings = cmp.Settings(
        duration,
        world,
        (DEFAULT_CELL if cell is None else float(cell)) if coverage else None,
        cmp.default_checkpoints(duration, _check_checkpoints(checkpoints)),
    )
    variants, prepared = cmp.variants_of(given, settings, options.override_texts(overrides))
    if cell is not None and coverage:
        for each in prepared:
            cell_fits("cell", cell, each.world, each.behavior.robot.radius)
    settings = cmp.resolve_engine(settings, engine, prepared, len(seed_list))
    chosen = make_executor(executor, jobs=jobs, address=address)
    outcome = cmp.completed(
        cmp.run_variants(variants, prepared, seed_list, settings, chosen, chunk=chunk)
    )
    return Comparison(list(outcome.aggregates), seed_list, duration, settings, outcome)


@api_names
@writes_outputs
def plot(
    path: PathArg | Prepared,
    *,
    kind: str = "path",
    output: PathArg | None = None,
    duration: float | None = None,
    seed: int | None = None,
    overrides: Overrides | None = None,
    world: str | None = None,
    window: Window | None = None,
    cell: float | None = None,
    zoom: bool | None = None,
    checkpoints: Sequence[float] = (),
) -> Figure:
    """Draw a run like ``roombactl plot``: ``kind`` is path, coverage or timeline. Returns
    the matplotlib Figure (a notebook shows it); with ``output`` (.png or .svg) it is also
    written there, atomically (checked before the run: a UsageError if its folder is
    missing or not writable). A path ending in .jsonl is a trace written by ``run
    --trace-out``. ``window``: draw only (START, END) seconds, or ``'START:END'`` as
    --window. ``zoom`` (--zoom/--no-zoom): frame the drawn path instead of the whole room
    (None: with a window). ``checkpoints`` (--coverage-at, kind coverage only): the
    times marked on the coverage curve. ``cell`` (--cell): coverage's cell size (None: 1 cm,
    coarser for a room too large for it; one given too fine for the room is an InputError)."""
    from roombactl.engine.errors import UsageError

    from .coverage_options import DEFAULT_CELL
    from .observe import plot as plotting

    options.choice("kind", kind, options.PLOT_KINDS)
    if cell is not None:
        options.number("cell", cell, options.CELL)
    if zoom is not None:
        zoom = options.flag("zoom", zoom)
    at = _check_checkpoints(checkpoints)
    if at and kind != "coverage":  # never silently ignored, as --coverage-at
        raise UsageError(
            f"checkpoints={checkpoints!r}: marks checkpoints on the coverage curve: it "
            "applies to kind='coverage' only"
        )
    if output is not None and not options.path("output", output).lower().endswith(plotting.FORMATS):
        raise UsageError(f"output={output!r}: must end in .png or .svg")
    if output is not None:
        output = check_output("output", output)
        already_read(path)
    if not isinstance(path, Prepared):
        path = _input("path", path)
    first = kind == "coverage"  # (the coverage map says where each cell was first swept)
    if isinstance(path, str) and path.endswith(".jsonl"):
        given = {"duration": duration, "seed": seed, "overrides": overrides}
        for name, value in given.items():  # (as plot FILE.jsonl refuses them: never ignored)
            if value is not None:
                raise UsageError(
                    f"{name}={value!r}: a saved trace is drawn as it was: duration=, seed= "
                    "and overrides= apply to behavior files only"
                )
        data = plot_data_from_trace(
            path, world=world, cell=DEFAULT_CELL if cell is None else cell, checkpoints=at,
            window=window, track_first=first, zoom=zoom,
        )  # fmt: skip
        if cell is not None:  # (the trace's world is known once read: checked before drawing)
            cell_fits("cell", cell, cast(World, data.world), data.radius)
    else:
        prepared = prepared_as_given(path, overrides, world)
        if cell is not None:
            cell_fits("cell", cell, prepared.world, prepared.behavior.robot.radius)
        data = plot_data(
            prepared, duration=duration, seed=seed, cell=DEFAULT_CELL if cell is None else cell,
            checkpoints=at, window=window, track_first=first, zoom=zoom,
        )  # fmt: skip
    late = data.late_window()
    if late:  # (as --window refuses it: nothing would be drawn)
        raise UsageError(f"window={window!r}: {late}")
    fig = plotting.render(kind, data)
    import sys

    if "matplotlib.pyplot" in sys.modules:  # hand the figure over: pyplot must not keep it
        sys.modules["matplotlib.pyplot"].close(fig)
    if output is not None:
        plotting.save(fig, output)  # atomic, as the CLI writes it (OutputError if it fails)
    from .observe.notebook import show_figures_inline

    show_figures_inline()
    return fig


def _every(every: object) -> float | None:
    """``every=``: seconds between two rows, as --every accepts them."""
    from roombactl.engine.errors import UsageError

    if every is None:
        return None
    real = isinstance(every, numbers.Real) and not isinstance(every, bool)
    if not (real and 0 < float(every) < 1e9):  # type: ignore[arg-type]  # (a numbers.Real)
        raise UsageError(f"every={every!r}: must be a positive number of seconds, below 1e9")
    return float(every)  # type: ignore[arg-type]


class _Collector(Sink):
    def __init__(self, every: float | None = None) -> None:
        self.rows: list[TraceRow] = []
        self.every = every

    def start(self, info: TraceInfo) -> None:
        from .observe.table import stride

        super().start(info)
        self.names, self.dt, self.values = info.names, info.dt, info.values
        self.row = row_type(info.variables)  # the --vars values as fields after the nine
        # Every step, or one every S seconds as the trace table's --every takes them.
        self.stride = stride(self.every, info.dt) if self.every else 1

    def step(
        self,
        k: int,
        x: float,
        y: float,
        theta: float,
        v: float,
        w: float,
        bumper: bool,
        active: int,
        events: object,
    ) -> None:
        if k % self.stride:
            return
        name = self.names[active] if active >= 0 else ""
        cells = (k, k * self.dt, x, y, theta, v, w, bool(bumper), name, *self.values)
        self.rows.append(self.row._make(cells))


@api_names
def plot_data(
    prepared: Prepared,
    *,
    duration: float | None = None,
    seed: int | None = None,
    cell: float = 0.01,
    checkpoints: Sequence[float] = (),
    window: Window | None = None,
    track_first: bool = True,
    zoom: bool | None = None,
) -> PlotData:
    """Run a prepared behavior keeping what ``roombactl plot`` draws (a PlotData).
    Without a duration, a window's end is the run's."""
    from .coverage import tracker_for
    from .observe.plot import PathRecorder, PlotData

    options.number("cell", cell, options.CELL)
    checkpoints, given, window = _check_checkpoints(checkpoints), window, _window(window)
    if duration is None and window is not None and math.isfinite(window[1]):
        from roombactl.engine.errors import UsageError
        from roombactl.engine.limits import run_length_problem

        # The run ends with the window (the title's figures are its own): END is checked as
        # a duration would be, and said to be END.
        problem = run_length_problem(window[1], prepared.behavior.dt)
        if problem:
            raise UsageError(f"window={given!r}: END {problem}")
        duration = window[1]
    recorder = PathRecorder()
    tracker = tracker_for(prepared, cell=cell, checkpoints=checkpoints, track_first=track_first)
    result = run(
        prepared, duration=duration, seed=seed, sinks=[recorder], hook=tracker, record_poses=True
    )
    if result.interrupted:  # Ctrl-C: a run cut short is never drawn as if it were whole
        raise KeyboardInterrupt
    tracker.attach(result)
    radius = prepared.behavior.robot.radius
    data = PlotData.from_run(result, recorder, prepared.world, radius, tracker, window)
    data.zoom = zoom
    if window is not None and track_first:
        data.window_coverage(checkpoints)  # swept from the window's start, not the run's
    return data


def plot_data_from_trace(
    path: str,
    *,
    world: str | None = None,
    radius: float | None = None,
    cell: float = 0.01,
    checkpoints: Sequence[float] = (),
    window: Window | None = None,
    track_first: bool = True,
    zoom: bool | None = None,
    naming: Naming = Naming.API,
) -> PlotData:
    """A JSONL trace written by ``run --trace-out``, ready to draw, in the world and with
    the robot radius its header names (``world``, ``radius`` override them). Raises
    TraceError (a located ValueError) for a file that is not a valid trace, or whose
    world cannot be loaded: it says to give one, as ``naming`` names ``world``."""
    import numpy as np
    from roombactl.engine.errors import UsageError

    from .coverage import CoverageGrid, CoverageTracker
    from .observe.files import TraceError, read_jsonl
    from .observe.plot import PathRecorder, PlotData
    from .observe.table import replay_jsonl

    checkpoints, window = _check_checkpoints(checkpoints), _window(window)
    header, rows = read_jsonl(_input("path", path))
    if radius is None:
        radius = float(header.get("radius", 0.17))  # traces before 0.1 did not say
    recorder = PathRecorder()
    replay_jsonl(header, rows, recorder)
    ref = world if world is not None else header.get("world_ref", header.get("world")) or None
    try:
        room = load_world(ref, radius=radius, from_option=world is not None)
    except (BehaviorFileError, UsageError) as exc:
        name = ref.get("name", "inline") if isinstance(ref, dict) else ref
        if isinstance(exc, BehaviorFileError):
            why = exc.diagnostics[0].message
        else:
            why = (
                "; ".join(b.problem for b in exc.bads) if isinstance(exc, InputError) else str(exc)
            )
        raise TraceError(
            path,
            1,
            1,
            f"cannot load the trace's world {name!r} ({why}); give it with {naming.of('world')}",
        ) from None
    n = len(recorder.x)
    if n == 0:
        raise TraceError(path, 2, 1, "the trace has no steps")
    dt = float(header.get("dt", 1 / 60))
    names = list(header["names"])
    seen = set(np.frombuffer(recorder.active, dtype=np.int32).tolist())
    is_leaf = [header.get("kind") == "fsm" or i in seen for i in range(len(names))]
    grid = CoverageGrid.for_world(room, radius, cell, track_first=track_first)
    tracker = CoverageTracker(grid, dt, checkpoints)
    tracker.feed(recorder.x, recorder.y)
    coverage = tracker.finish(n)
    pose = np.frombuffer(recorder.x, dtype=float), np.frombuffer(recorder.y, dtype=float)
    theta = np.frombuffer(recorder.theta, dtype=float)
    data = PlotData(
        behavior=str(header.get("behavior", path)),
        seed=int(header.get("seed", 0)),
        dt=dt,
        names=names,
        is_leaf=is_leaf,
        world=room,
        radius=radius,
        # the trace holds start-of-step poses only: the last one stands for the end
        x=np.append(pose[0], pose[0][-1]),
        y=np.append(pose[1], pose[1][-1]),
        theta=np.append(theta, theta[-1]),
        active=np.frombuffer(recorder.active, dtype=np.int32).copy(),
        bumper=np.frombuffer(recorder.bumper, dtype=np.int8).astype(bool),
        duration=n * dt,
        coverage=coverage,
        first=None if grid.first is None else grid.first.copy(),
        floor=grid.floor,
        cell=cell,
        window=window,
        zoom=zoom,
        kind=str(header.get("kind", "")),
    )
    if window is not None and track_first:
        data.window_coverage(checkpoints)  # swept from the window's start, not the trace's
    return data
