"""roombactl: declarative FSMs and behavior trees for mobile robots, run on a Roomba simulator.

Exit codes: 0 success, 1 invalid behavior file or failed run, 2 usage error.
Heavy modules are imported inside the commands so that start-up stays small.
"""

from __future__ import annotations

import contextlib
import functools
import math
import sys
from typing import NoReturn

import click
from roombactl.engine import options as accepted  # (what options accept, shared with the API)

EXAMPLES = {
    "validate": "roombactl validate behaviors/fsm.yaml behaviors/bt.yaml",
    "run": "roombactl run behaviors/fsm.yaml --duration 600 --seed 3 --set FORWARD_SPEED=0.4",
    "trace": "roombactl trace behaviors/fsm.yaml --duration 10 --format csv -o run.csv",
    "graph": "roombactl graph behaviors/bt.yaml --format mermaid -o bt.mmd\n"
    "  roombactl graph behaviors/bt.yaml --format btcpp -o bt.xml   # for Groot2",
    "schema": "roombactl schema --kind fsm > docs/schema/fsm.schema.json",
    "plot": "roombactl plot behaviors/fsm.yaml --seed 0 --window 0:23 -o path.png",
    "compare": "roombactl compare behaviors/fsm.yaml behaviors/bt.yaml --seeds 0-9 --plot cmp.png",
    "sweep": "roombactl sweep behaviors/fsm.yaml --vary MOVE_FORWARD_TIME=1:5:5 --seeds 0-19",
    "test": "roombactl test behaviors/ --junit report.xml",
    "compile": "roombactl compile behaviors/bt.yaml --world apartment -o loop.py",
}


def _example(name: str) -> str:
    return f"\n\n\b\nExample:\n  {EXAMPLES[name]}"


def _fail_files(diagnostics) -> None:
    for d in diagnostics:
        click.echo(d.render(), err=True)
    sys.exit(1)


def _check_output_dir(path: str | None, hint: str) -> None:
    """Fail before a long run, not after it, when an output cannot be written, or is a
    file the command reads (checked as each input is read: see sim.outputs.claim)."""
    from roombactl.sim.outputs import OutputError, check_writable, claim

    if path:
        try:
            check_writable(path)
        except OutputError as exc:
            raise click.BadParameter(str(exc), param_hint=hint) from None
        claim(path, functools.partial(_refuse, hint))


def _refuse(hint: str, why: str) -> NoReturn:
    raise click.BadParameter(why, param_hint=hint)


def _print_rich(renderable, file=None) -> None:
    from roombactl.sim.observe.terminal import print_rich

    print_rich(renderable, file)


def _console():
    """Something with ``print(renderable)`` that prints the one safe way (no markup, no
    hard wrap off a terminal): see sim.observe.terminal."""
    from roombactl.sim.observe.terminal import Printer

    return Printer()


def _print_version(ctx, value) -> None:
    if value and not ctx.resilient_parsing:
        import roombactl

        click.echo(f"roombactl, version {roombactl.__version__}")
        ctx.exit()


class _Main(click.Group):
    """The command group, with one policy for what ends every command (see entry()):
    Ctrl-C at any moment exits 130 without a traceback or click's "Aborted!", an output
    that cannot be written (a full disk, standard output on /dev/full) is one clean line,
    and a standard output whose reader has gone (`| head`) ends the command quietly, 1."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        prog_name = prog_name or "roombactl"  # also for `python -m roombactl`: one name
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, False, **extra)
        from roombactl.sim.interrupts import EXIT_INTERRUPTED, caused_by_interrupt, requested

        try:
            code = _run_command(super().main, args, prog_name, complete_var, extra)
        except KeyboardInterrupt:
            code = EXIT_INTERRUPTED
        except click.exceptions.Abort as exc:
            code = EXIT_INTERRUPTED if caused_by_interrupt(exc) else 1
        except Exception as exc:  # e.g. a RuntimeError CPython made of a KeyboardInterrupt
            # or that a library raised while a Ctrl-C unwound it (numba, interrupted while
            # caching a compiled loop: "no compiled object yet")
            if not (caused_by_interrupt(exc) or requested()):
                raise
            code = EXIT_INTERRUPTED
        if requested():  # a Ctrl-C whose KeyboardInterrupt Python lost (sim.interrupts)
            code = EXIT_INTERRUPTED
        sys.exit(code)


def _run_command(call, args, prog_name, complete_var, extra) -> int:
    from roombactl.engine import reads
    from roombactl.sim.outputs import WRITE_ERRNOS, OutputError, flush_stdout

    try:
        try:
            with reads.command():
                returned = call(args, prog_name, complete_var, False, **extra)
            code = returned if isinstance(returned, int) else 0
        except SystemExit as exc:
            if isinstance(exc.code, str):
                click.echo(exc.code, err=True)
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        except click.ClickException as exc:
            exc.show()
            code = exc.exit_code
        flush_stdout()
    except OutputError as exc:
        if not isinstance(exc.__context__, BrokenPipeError):  # (a closed pipe: quietly)
            click.echo(str(exc), err=True)
        code = 1
    except BrokenPipeError:  # (click ends a command so itself: here if it did not)
        from roombactl.sim.outputs import silence_stdout

        silence_stdout()
        code = 1
    except OSError as exc:
        if exc.errno not in WRITE_ERRNOS:
            raise
        # Raised by a write to standard output (rich and click flush as they go).
        from roombactl.sim.outputs import STDOUT, silence_stdout

        silence_stdout()
        click.echo(str(OutputError(exc.filename or STDOUT, exc.strerror or str(exc))), err=True)
        code = 1
    return code


def _complete_yaml(ctx, param, incomplete):
    """Shell completion of behavior, world and trace files (and folders to go into)."""
    from roombactl.sim.completion import complete_files

    return complete_files(incomplete, (".yaml", ".yml", ".jsonl"))


def _complete_world(ctx, param, incomplete):
    """Shell completion of --world: shipped world names, then world files."""
    from roombactl.sim.completion import complete_worlds

    return complete_worlds(incomplete)


class _Input(click.Path):
    """An input path as click.Path checks it, and no FIFO, socket or device either (a usage
    error like a folder): reading one waits forever for a writer, or never ends."""

    def convert(self, value, param, ctx):
        path = super().convert(value, param, ctx)
        if path != "-":
            import os

            from roombactl.engine.loader import file_problem

            problem = file_problem(path)
            if problem and not (self.dir_okay and os.path.isdir(path)):
                self.fail(
                    f"{self.name.title()} {click.format_filename(path)!r} {problem}.", param, ctx
                )
        return path


# An input file: a missing one is a usage error (exit 2), like a folder; - reads standard input.
_INPUT = _Input(exists=True, dir_okay=False, allow_dash=True)  # -: standard input


def _run_options(f):
    options = [
        click.option(
            "--duration",
            type=float,
            help="Simulated seconds (default: the file's sim.duration, else 60).",
        ),
        click.option(
            "--seed",
            type=int,
            callback=_seed_in_range,
            help="Seed of the run's random numbers (default: the file's sim.seed, else 0).",
        ),
        click.option(
            "--set",
            "overrides",
            multiple=True,
            metavar="NAME=VALUE",
            help="Override a constant; repeatable.",
        ),
        click.option(
            "--world",
            metavar="NAME|FILE",
            help="World to run in (default: the file's, else lab).",
            shell_complete=_complete_world,
        ),
    ]
    for option in reversed(options):
        f = option(f)
    return f


def _usage(exc: Exception, file: str = "") -> click.UsageError:
    """A usage error as the command line says it (``FILE: `` first if given): a mistake in
    an input names its option (``--set NAME``), though the API that found it names its
    parameter (engine.inputs)."""
    from roombactl.engine.inputs import InputError, Naming

    if isinstance(exc, InputError):
        exc = exc.renamed(Naming.CLI)
    return click.UsageError(f"{file}: {exc}" if file else str(exc))


def _prepare(path: str, overrides, world, call=None):
    """The API's ``prepare`` (or ``call``, taking the same three) of FILE, --set and
    --world: a usage error, or every problem of the file and exit 1."""
    from roombactl.engine.errors import BehaviorFileError, UsageError
    from roombactl.engine.validate import parse_overrides
    from roombactl.sim.api import prepare

    try:
        return (call or prepare)(path, overrides=parse_overrides(overrides), world=world)
    except UsageError as exc:
        raise _usage(exc) from None
    except BehaviorFileError as exc:
        _fail_files(exc.diagnostics)


def _note_static_warnings(prepared, file: str, overrides) -> None:
    """After a run that showed faults, one line on standard error if the static checks
    warn about the file: a student who only runs saw "stuck" and "restart loop" but never
    the warning that explains them (the checks take about a millisecond). The checks see
    the run's --set values; validate, which takes none, the file's own."""
    import shlex

    from roombactl.engine.errors import printable
    from roombactl.sim.api import analyze

    found = analyze(prepared)
    if found:
        checks = ", ".join(dict.fromkeys(d.check for d in found if d.check))
        shown = "-" if file == "-" else shlex.quote(printable(file))
        own = " (with the file's own constants)" if overrides else ""
        click.echo(
            f"note: {len(found)} warning{'s' if len(found) > 1 else ''} from the static "
            f"checks ({checks}): `roombactl validate {shown}` shows them{own}",
            err=True,
        )


def _check_duration(duration, dt=None, *, option="--duration", what=""):
    """--duration (or what else ends a run: plot's --window END) in the range of a file's
    sim.duration (engine.limits); with the file's ``dt``, at most MAX_STEPS steps and at
    least one. Checked before any file is read, then again once its dt is known."""
    from roombactl.engine.limits import run_length_problem

    problem = run_length_problem(duration, dt) if duration is not None else ""
    if problem:
        raise click.BadParameter(f"{what}{problem}", param_hint=option)


def _seed_in_range(ctx, param, seed):
    from roombactl.engine.limits import seed_problem

    if seed is not None and seed_problem(seed):
        raise click.BadParameter(seed_problem(seed), param_hint="--seed")
    return seed


def _threshold_option(f):
    return click.option(
        "--threshold",
        "thresholds",
        multiple=True,
        metavar="NAME=VALUE",
        help="Tune a run diagnostic, e.g. --threshold stuck_press=3 (see docs/checks.md); "
        "repeatable.",
    )(f)


def _engine_option(f):
    return click.option(
        "--engine",
        type=click.Choice(accepted.ENGINES),
        default="auto",
        show_default=True,
        help="python: CPython; fast: compiled with numba (pip install 'roombactl[fast]'), "
        "same results; auto: fast when numba is installed and the run is long (from 10,000 "
        "steps once its loop is built).",
    )(f)


_LIVE_NEEDS_PYTHON = "--live animates the run as it goes: use --engine python"


def _engine(
    engine: str,
    steps: int,
    *,
    live: bool = False,
    streams: bool = False,
    batch: bool = False,
    prepared=None,
) -> str:
    """The engine a command runs on: python or fast (a usage error if fast cannot be).
    A compiled run hands its steps over only when it ends and cannot be stopped half-way,
    so ``auto`` keeps runs that stream rows as they go (a trace, --trace-out) on CPython,
    where Ctrl-C stops them between two blocks with every row so far written."""
    from roombactl.engine.errors import UsageError
    from roombactl.sim import fastpath

    if live and engine == "fast":
        raise click.UsageError(_LIVE_NEEDS_PYTHON)
    if streams and engine == "auto":
        return "python"
    try:
        from roombactl.sim.packed import Unpacking

        several = prepared if isinstance(prepared, list | tuple | Unpacking) else [prepared]
        compiled = sized = None
        if prepared is not None:
            compiled = functools.partial(fastpath.compiled_all, several)
            sized = functools.partial(fastpath.check_size, several)
        if live:
            return "python"
        return fastpath.choose(engine, steps, batch=batch, compiled=compiled, sized=sized)
    except UsageError as exc:
        raise _usage(exc) from None


def _resolve_engine(settings, engine: str, prepared, seed_count: int):
    """compare/sweep settings with --engine resolved (the install hint printed once when a
    long --engine auto sweep has no numba). Variants differing in their constants' values
    only (a sweep's points) share one compiled loop whose float literals are arguments,
    one build: auto weighs all their runs; a variant whose loop is its own pays its own
    build, and auto weighs the work of the smallest one, its runs over every seed
    (sim.compare.resolve_engine). The hint weighs the whole: what numba would save over
    the command."""
    from roombactl.engine.errors import UsageError
    from roombactl.engine.inputs import Naming
    from roombactl.sim import fastpath
    from roombactl.sim.compare import resolve_engine

    per_point = [p.steps(settings.duration) * seed_count for p in prepared]
    hint = fastpath.hint(sum(per_point), batch=True) if engine == "auto" else None
    if hint:
        click.echo(hint, err=True)
    try:  # (the choice itself is the API's: one rule for both)
        return resolve_engine(settings, engine, prepared, seed_count, naming=Naming.CLI)
    except UsageError as exc:
        raise _usage(exc) from None


def _thresholds(pairs):
    from roombactl.sim.diagnostics import Thresholds

    try:
        return Thresholds.parse(pairs)
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--threshold") from None


# What --coverage-at does differs by command (compare.default_checkpoints for the tables):
# each help says exactly that, so that none promises an addition that is a replacement.
_AT_RUN = "Also report coverage at these times in seconds (each from 0 to 1e6), e.g. 60,300."
_AT_PLOT = (
    "Mark the coverage at these times on the curve (--kind coverage only), in seconds "
    "(each from 0 to 1e6), e.g. 60,300."
)
_AT_TABLE = (
    "Report coverage at these times in seconds (each from 0 to 1e6) instead of the "
    "default 60,300; the run's end is always reported. E.g. 120,600."
)


def _coverage_options(at_help: str):
    """--cell and --coverage-at (run, plot, compare, sweep), with --coverage-at's help."""
    return lambda f: _cell_and_at(f, at_help)


def _cell_and_at(f, at_help: str):
    f = click.option("--coverage-at", metavar="S,S,...", help=at_help)(f)
    return click.option(
        "--cell",
        type=click.FloatRange(min=accepted.CELL.low, max=accepted.CELL.high),
        callback=_in_range(accepted.CELL),
        default=0.01,
        show_default=False,  # (the help says it: 1 cm unless the room is too large)
        help="Side of a floor-coverage cell, in metres. Left out: 1 cm, or for a room too "
        "large for it, the finest of 2 cm, 5 cm, 10 cm, 20 cm, ... that fits.",
    )(f)


def _in_range(allowed):
    """A callback checking a FloatRange option against the shared range too: click's
    FloatRange lets NaN through (it compares False with both ends), which then failed as
    'cannot convert float NaN to integer' (--cell) or reached the live view (--speed)."""

    def check(ctx, param, value):
        problem = allowed.problem(value) if value is not None else ""
        if problem:
            raise click.BadParameter(problem, param_hint=param.opts[0])
        return value

    return check


def _check_cell(prepared, cell) -> None:
    _check_grid(prepared.world, prepared.behavior.robot.radius, cell)


def _check_grid(world, radius: float, cell) -> None:
    """A --cell the user gave too fine for the room is a usage error; left to its default,
    the grid fits a coarser cell itself (coverage_options.fitted_cell)."""
    from roombactl.sim.coverage_options import check_size

    if not _given("cell"):
        return
    try:
        check_size(world.width, world.height, radius, cell)
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--cell") from None


def _warn_late_checkpoints(checkpoints, seconds: float) -> None:
    """Say so when --coverage-at asks for a time the run does not reach (it has no figure:
    null in --json)."""
    late = [c for c in checkpoints if c > seconds + 1e-9]
    if late:
        listed = ", ".join(f"{c:g}" for c in late)
        click.echo(
            f"warning: --coverage-at {listed}: after the run's end ({seconds:g} s), no figure",
            err=True,
        )


def _checkpoints(text):
    from roombactl.sim.coverage_options import parse_checkpoints

    try:
        return parse_checkpoints(text)
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--coverage-at") from None


def _simulate(prepared, **kwargs):
    """Run; Ctrl-C stops the run between two blocks of steps, so that a streamed trace
    holds whole rows only (sim.interrupts.deferred), and the result says so."""
    from roombactl.engine.errors import SimulationError, UsageError
    from roombactl.sim.api import run_fitted
    from roombactl.sim.diagnostics import chain_hooks
    from roombactl.sim.interrupts import deferred, requested, stop_hook

    compiled = kwargs.get("engine") == "fast"
    if not compiled:  # a compiled run cannot be stopped half-way
        kwargs["hook"] = chain_hooks(kwargs.get("hook"), stop_hook)
    try:
        with deferred():
            result = run_fitted(prepared, **kwargs)
        if compiled and requested():
            # Ctrl-C came while the compiled loop ran, which looks at no signal: it takes
            # effect now, before anything is shown (not a whole run next to exit code 130).
            raise KeyboardInterrupt
        return result
    except UsageError as exc:  # --engine fast for what only CPython runs
        raise _usage(exc) from None
    except SimulationError as exc:
        click.echo(str(exc), err=True)  # already FILE:LINE:COL: ...
        sys.exit(1)


@click.group(cls=_Main, context_settings={"help_option_names": ["-h", "--help"]})
@click.option(
    "--version",
    is_flag=True,
    expose_value=False,
    is_eager=True,
    callback=lambda ctx, param, value: _print_version(ctx, value),
    help="Show the version and exit.",
)
def main() -> None:
    """Validate, run and trace robot behaviors declared in YAML.

    \b
    Quick start:
      roombactl validate behaviors/fsm.yaml
      roombactl run behaviors/fsm.yaml --duration 120 --seed 1
      roombactl trace behaviors/bt.yaml --duration 10
    """


@main.command(
    help="Check behavior files and report every mistake, located. FILE may be - for "
    "standard input." + _example("validate")
)
@click.argument(
    "files",
    nargs=-1,
    required=True,
    type=_INPUT,
    shell_complete=_complete_yaml,
)
@click.option("--json", "as_json", is_flag=True, help="Print diagnostics as JSON.")
@click.option("--strict", is_flag=True, help="Treat static-analysis warnings as errors (exit 1).")
@click.option(
    "--ignore",
    "ignored",
    multiple=True,
    metavar="CHECK",
    help="Silence a static check, e.g. --ignore unused-constant; repeatable.",
)
def validate(files, as_json, strict, ignored) -> None:
    from roombactl.engine import reads
    from roombactl.engine.errors import UsageError, printable
    from roombactl.sim.api import STDIN, STDIN_NAME
    from roombactl.sim.api import validate as check
    from roombactl.sim.outputs import display_name

    if list(files).count(STDIN) > 1:
        raise click.BadParameter("standard input (-) can be read only once", param_hint="FILES")
    found, failed, read = [], False, {}
    said: set[str] = set()  # (a world file given beside a behavior using it: once)
    for f in files:
        try:
            with reads.recording() as noted:
                diagnostics = check([f], strict=strict, ignore=ignored)
        except UsageError as exc:
            raise _usage(exc) from None
        read.update({printable(p): p for p in [f, *noted] if p != STDIN})
        errors = [d for d in diagnostics if d.severity == "error"]
        failed = failed or bool(errors)
        new = [d for d in diagnostics if d.render() not in said]
        said.update(d.render() for d in new)
        found += new
        if as_json:
            continue
        for d in new:
            click.echo(d.render(), err=True)
        if not errors:  # errors in a file it uses (its world file) count as its own
            n = sum(1 for d in diagnostics if d.severity == "warning")
            name = STDIN_NAME if f == STDIN else display_name(f)
            click.echo(f"{name}: ok" + (f" ({n} warning{'s' * (n > 1)})" if n else ""))
    if as_json:
        import json

        click.echo(json.dumps([_real_file(d.to_json(), read) for d in found], indent=2))
    sys.exit(1 if failed else 0)


def _real_file(found: dict, read: dict[str, str]) -> dict:
    """A diagnostic's JSON with the real path of the file it is in (a Diagnostic holds it
    escaped, for one-line rendering; JSON escapes control characters itself, and a script
    must be able to open the file), as ``run --json`` gives it. ``read``: the files the
    command read, by their escaped names."""
    return {**found, "file": read.get(found["file"], found["file"])}


@main.command(help="Run a behavior in the simulator and print a summary." + _example("run"))
@click.argument("file", type=_INPUT, shell_complete=_complete_yaml)
@_run_options
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
@click.option(
    "--trace-out",
    type=click.Path(dir_okay=False),
    help="Also write every step as JSONL to this file.",
)
@_threshold_option
@_coverage_options(_AT_RUN)
@click.option("--coverage/--no-coverage", default=True, help="Measure floor coverage (default on).")
@click.option("--live", is_flag=True, help="Animate the run in the terminal (Ctrl-C stops it).")
@click.option(
    "--speed",
    type=click.FloatRange(min=accepted.SPEED.low, max=accepted.SPEED.high),
    callback=_in_range(accepted.SPEED),
    default=1.0,
    show_default=True,
    help="With --live: times real time.",
)
@click.option(
    "--vars",
    "variables",
    metavar="NAME,...",
    help="Show these variables (behavior-wide, or a state's own) or sensors the behavior "
    "reads in the --live side panel and --trace-out.",
)
@_engine_option
def run(
    file,
    duration,
    seed,
    overrides,
    world,
    as_json,
    trace_out,
    thresholds,
    cell,
    coverage_at,
    coverage,
    live,
    speed,
    variables,
    engine,
) -> None:
    import contextlib

    from roombactl.sim.observe.summary import render_summary, summarize
    from roombactl.sim.observe.watch import Watch
    from roombactl.sim.outputs import atomic_output

    _check_duration(duration)
    _needs_coverage(coverage)
    checkpoints = _checkpoints(coverage_at)
    if trace_out == "-":
        raise click.BadParameter(
            "standard output holds the summary: name a .jsonl file, or write the trace "
            "alone with 'trace FILE --format jsonl -o -'",
            param_hint="--trace-out",
        )
    if trace_out and not trace_out.endswith(".jsonl"):
        raise click.BadParameter("writes JSONL: name it *.jsonl", param_hint="--trace-out")
    _check_output_dir(trace_out, "--trace-out")
    if not live and _given("speed"):
        click.echo("warning: --speed applies to --live only; ignored", err=True)
    if live and engine == "fast":  # a usage error, terminal or not
        raise click.UsageError(_LIVE_NEEDS_PYTHON)
    if live and not sys.stdout.isatty():
        click.echo("warning: --live needs a terminal; running without it", err=True)
        live = False
    prepared = _prepare(file, overrides, world)
    _check_steps(prepared, duration)
    if coverage:
        _check_cell(prepared, cell)
        _warn_late_checkpoints(checkpoints, prepared.steps(duration) * prepared.behavior.dt)
    watched = _watched(prepared, variables)
    if watched and not (live or trace_out):
        click.echo("warning: --vars shows in --live and --trace-out only; ignored", err=True)
    asked = engine
    engine = _engine(
        engine, prepared.steps(duration), live=live, streams=bool(trace_out), prepared=prepared
    )
    fast = engine == "fast"
    watch = Watch(
        prepared,
        steps=prepared.steps(duration),
        cell=cell,
        checkpoints=checkpoints,
        coverage=coverage and not fast,  # the compiled loop marks coverage itself
        live=live,
        speed=speed,
        progress=not fast,
    )
    sinks, jsonl = list(watch.sinks), None
    with contextlib.ExitStack() as outputs:
        if trace_out:
            from roombactl.sim.observe.files import JsonlSink

            jsonl = JsonlSink(outputs.enter_context(atomic_output(trace_out)))
            sinks.append(jsonl)
        with watch:
            result = _simulate(
                prepared,
                duration=duration,
                seed=seed,
                sinks=sinks,
                diagnostics=_thresholds(thresholds),
                hook=watch.hook,
                record_poses=watch.record_poses,
                **({"variables": watched} if watched and (live or trace_out) else {}),
                **(
                    {"engine": "fast", "coverage": cell, "checkpoints": checkpoints} if fast else {}
                ),
            )
    watch.finish(result)
    if asked == "auto" and not (fast or live or trace_out or result.interrupted):
        from roombactl.sim import fastpath

        fastpath.build_later(prepared, prepared.steps(duration))
    summary = summarize(result)
    if jsonl is not None:
        done = not result.interrupted
        summary["trace_out"] = {"path": trace_out, "complete": done, "steps": jsonl.written}
    if as_json:
        import json

        click.echo(json.dumps(summary, indent=2))
    else:
        _print_rich(render_summary(summary))
    if result.extras.get("diagnostics"):
        _note_static_warnings(prepared, file, overrides)
    if result.interrupted:
        if jsonl is not None:
            _say_partial(trace_out, jsonl.written, "valid JSONL, its last line marks it partial")
        sys.exit(130)  # Ctrl-C: the summary so far, and the shell's usual code


def _given(name: str) -> bool:
    """Whether an option was given on the command line (not left to its default)."""
    from click.core import ParameterSource

    source = click.get_current_context().get_parameter_source(name)
    return source not in (None, ParameterSource.DEFAULT)


def _needs_coverage(coverage: bool) -> None:
    """--coverage-at and --cell only say how coverage is measured: given with --no-coverage
    they are a usage error, never silently ignored."""
    if coverage:
        return
    if _given("coverage_at"):
        raise click.UsageError("--coverage-at reports coverage: it needs coverage on")
    if _given("cell"):
        raise click.UsageError("--cell sizes coverage's cells: it needs coverage on")


def _check_steps(prepared, duration, file: str = "") -> None:
    """A run of zero steps says nothing, and one of more than MAX_STEPS may not end in the
    day: refuse them, as for a file's sim.duration. ``file``: which of several files
    (compare, sweep) the --duration does not fit."""
    dt = prepared.behavior.dt
    if duration is not None:
        _check_duration(duration, dt, what=f"{file}: " if file else "")
        return
    if prepared.steps(duration) >= 1:
        return
    behavior = prepared.behavior
    where = ("sim", "duration") if ("sim", "duration") in behavior.source.values else ("sim",)
    message = f"the run is shorter than one step ({behavior.duration:g} s, dt = {dt:g} s)"
    _fail_files([behavior.source.diagnostic(where, message)])


def _say_partial(path: str, steps: int, what: str) -> None:
    from roombactl.sim.compare import counted
    from roombactl.sim.outputs import display_name

    click.echo(
        f"interrupted: {display_name(path)} holds the {counted(steps, 'step')} run so far ({what})",
        err=True,
    )


@main.command(
    help="Show what happened, step by step: a table of events, or every step "
    "as CSV/JSONL. FILE may also be a JSONL trace written by 'run --trace-out'." + _example("trace")
)
@click.argument("file", type=_INPUT, shell_complete=_complete_yaml)
@_run_options
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["table", "csv", "jsonl"]),
    default="table",
    show_default=True,
)
@click.option(
    "--every",
    type=float,
    metavar="S",
    help="Table: one row every S seconds instead of one per event.",
)
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False, allow_dash=True),
    help="Write to this file instead of standard output (- is standard output).",
)
@click.option(
    "--vars",
    "variables",
    metavar="NAME,...",
    help="Add these variables (behavior-wide, or a state's or leaf's own: empty until it is "
    "first entered) or sensors the behavior reads as columns after the nine.",
)
@_threshold_option
@_engine_option
def trace(
    file, duration, seed, overrides, world, fmt, every, output, variables, thresholds, engine
) -> None:
    from roombactl.sim.observe.files import CsvSink, JsonlSink
    from roombactl.sim.observe.table import TableSink
    from roombactl.sim.outputs import STDOUT, atomic_output, display_name

    _check_duration(duration)
    if every is not None and not (every > 0 and every < 1e9):
        raise click.BadParameter(
            "must be a positive number of seconds, below 1e9", param_hint="--every"
        )
    if every is not None and fmt != "table":  # never silently ignored
        raise click.UsageError("--every spaces the table's rows: it applies to --format table only")
    output = output or STDOUT
    _check_output_dir(output, "--output")
    replay = file.endswith(".jsonl")
    if replay:
        if duration is not None or seed is not None or overrides or world or variables:
            raise click.UsageError(
                "a saved trace is replayed as it was: --duration, --seed, --set, --world "
                "and --vars apply to behavior files only"
            )
        header, rows = _read_trace(file)
    else:
        prepared = _prepare(file, overrides, world)
        _check_steps(prepared, duration)
        watched = _watched(prepared, variables)
    result = None
    with atomic_output(output, newline="") as stream:
        sink = {"csv": CsvSink, "jsonl": JsonlSink}.get(fmt)
        sink = sink(stream) if sink else TableSink(every)
        if replay:
            _replay(file, header, rows, sink)
            title, found = display_name(file), []
            if header.get("interrupted"):
                title += " · interrupted: partial"
        else:
            result = _simulate(
                prepared,
                duration=duration,
                seed=seed,
                sinks=[sink],
                diagnostics=_thresholds(thresholds),
                engine=_engine(engine, prepared.steps(duration), streams=True),
                variables=watched,
            )
            title = f"{result.behavior} · seed {result.seed} · {result.sim_time:g} s"
            if result.interrupted:
                title += " · interrupted: partial"
            found = result.extras.get("diagnostics", [])
        from roombactl.sim.observe.summary import located_lines, warning_lines

        key = "leaves" if result is not None and result.kind != "fsm" else "states"
        if isinstance(sink, TableSink):
            from rich.text import Text

            _print_rich(sink.render(title), stream)
            for _, message in warning_lines(found, key):
                _print_rich(Text(f"⚠ {message}", style="yellow"), stream)
        else:
            for line in located_lines(found, key):
                click.echo(line, err=True)
    if result is not None and result.interrupted:
        if fmt != "table":
            extra = ", its last line marks it partial" if fmt == "jsonl" else ""
            _say_partial(output, sink.written, f"valid {fmt.upper()}{extra}")
        sys.exit(130)


def _read_trace(path: str):
    """A JSONL trace's header and (lazily checked) rows, or exit 1 with a located error."""
    from roombactl.sim.observe.files import TraceError, read_jsonl

    try:
        return read_jsonl(path)
    except TraceError as exc:
        click.echo(str(exc), err=True)
        sys.exit(1)


def _replay(path: str, header, rows, sink) -> None:
    from roombactl.sim.observe.files import TraceError
    from roombactl.sim.observe.table import replay_jsonl

    try:
        replay_jsonl(header, rows, sink)
    except TraceError as exc:
        click.echo(str(exc), err=True)
        sys.exit(1)


@main.command(
    help="Draw a behavior: an FSM's states and numbered transitions, or a tree with its "
    "leaves' conditions, as Mermaid, Graphviz DOT or a terminal tree." + _example("graph")
)
@click.argument("file", type=_INPUT, shell_complete=_complete_yaml)
@click.option(
    "--format",
    "fmt",
    type=click.Choice(accepted.GRAPH_FORMATS),
    default="mermaid",
    show_default=True,
    help="btcpp: BehaviorTree.CPP v4 XML, which Groot2 opens (behavior trees only).",
)
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False, allow_dash=True),
    help="Write to this file instead of standard output (- is standard output).",
)
def graph(file, fmt, output) -> None:
    from roombactl.engine.errors import BehaviorFileError, UsageError
    from roombactl.sim.api_commands import graph as draw

    try:
        drawn = draw(file, format=fmt)
    except BehaviorFileError as exc:
        _fail_files(exc.diagnostics)
    except UsageError as exc:  # a format that needs a tree, given an FSM
        raise _usage(exc) from None
    from roombactl.sim.outputs import STDOUT, atomic_output

    _check_output_dir(output, "--output")
    with atomic_output(output or STDOUT) as stream:
        stream.write(drawn.text)
    for d in drawn.warnings:  # what the format cannot carry, located (btcpp)
        click.echo(d.render(), err=True)


@main.command(
    help="Print the JSON Schema of behavior files (for editors such as yaml-language-server; "
    "see the README)." + _example("schema")
)
@click.option(
    "--kind",
    type=click.Choice(["fsm", "bt"]),
    default="fsm",
    show_default=True,
    help="Which kind of behavior file.",
)
def schema(kind) -> None:
    from roombactl.engine.schema import schema_text

    click.echo(schema_text(kind), nl=False)


@main.command(
    help="Draw a run: its path coloured by state or leaf (default), the coverage heat map "
    "and curve, or a timeline of the active state or leaf. Writes PNG or SVG. FILE may also "
    "be a JSONL trace written by 'run --trace-out'." + _example("plot")
)
@click.argument("file", type=_INPUT, shell_complete=_complete_yaml)
@_run_options
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False),
    help="Picture to write, .png or .svg, or - for PNG on standard output (default: "
    "STEM-KIND.png here, STEM being FILE's name without its extension).",
)
@click.option(
    "--kind",
    type=click.Choice(accepted.PLOT_KINDS),
    default="path",
    show_default=True,
)
@click.option("--window", metavar="START:END", help="Draw only this time span, in seconds.")
@click.option(
    "--zoom/--no-zoom",
    default=None,
    help="Path: frame the drawn path instead of the whole room (default: with --window).",
)
@_coverage_options(_AT_PLOT)
def plot(
    file, duration, seed, overrides, world, output, kind, window, zoom, cell, coverage_at
) -> None:
    import math
    from pathlib import Path

    from roombactl.engine.errors import SimulationError
    from roombactl.engine.inputs import Naming
    from roombactl.sim import api
    from roombactl.sim.observe import plot as plotting
    from roombactl.sim.observe.files import TraceError
    from roombactl.sim.outputs import display_name

    _check_duration(duration)
    if _given("coverage_at") and kind != "coverage":  # never silently ignored
        raise click.UsageError(
            "--coverage-at marks checkpoints on the coverage curve: it applies to "
            "--kind coverage only"
        )
    checkpoints = _checkpoints(coverage_at)
    try:
        span = plotting.parse_window(window)
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--window") from None
    # Without --duration the window's END is the run's end: the same range applies.
    window_end = span[1] if span and duration is None and math.isfinite(span[1]) else None
    _check_duration(window_end, option="--window", what="END ")
    output = output or f"{'stdin' if file == '-' else Path(file).stem}-{kind}.png"
    if plotting.picture_format(output) is None:
        raise click.BadParameter("must end in .png or .svg, or be -", param_hint="--output")
    _check_output_dir(output, "--output")
    if file.endswith(".jsonl"):  # a trace written by 'run --trace-out'
        if duration is not None or seed is not None or overrides:
            raise click.UsageError(
                "a saved trace is drawn as it was: --duration, --seed and --set apply to "
                "behavior files only"
            )
        try:
            data = api.plot_data_from_trace(
                file,
                world=world,
                cell=cell,
                checkpoints=checkpoints,
                window=span,
                track_first=kind == "coverage",
                zoom=zoom,
                naming=Naming.CLI,
            )
        except TraceError as exc:
            click.echo(str(exc), err=True)
            sys.exit(1)
        _check_grid(data.world, data.radius, cell)  # (the trace's room: known once read)
    else:
        prepared = _prepare(file, overrides, world)
        _check_cell(prepared, cell)
        if window_end is None:
            _check_steps(prepared, duration)
        else:
            _check_duration(window_end, prepared.behavior.dt, option="--window", what="END ")
        try:
            data = api.plot_data(
                prepared,
                duration=duration,
                seed=seed,
                cell=cell,
                checkpoints=checkpoints,
                window=span,
                track_first=kind == "coverage",
                zoom=zoom,
            )
        except SimulationError as exc:
            click.echo(str(exc), err=True)  # already FILE:LINE:COL: ...
            sys.exit(1)
    late = data.late_window()
    if late:
        raise click.BadParameter(late, param_hint="--window")
    plotting.draw(kind, data, output)  # atomic: a picture is never left half-written
    if output != "-":  # (else standard output holds the picture itself)
        click.echo(display_name(output))


MAX_JOBS = accepted.MAX_JOBS
_JOBS = click.IntRange(min=accepted.JOBS.low, max=accepted.JOBS.high)


def _executor_options(f):
    """--jobs, --executor, --address, --chunk (compare, sweep)."""
    options = [
        click.option(
            "-j",
            "--jobs",
            type=_JOBS,
            help=f"Worker processes (default: all cores; at most {MAX_JOBS}).",
        ),
        click.option(
            "--executor",
            type=click.Choice(accepted.EXECUTORS),
            default="local",
            show_default=True,
            help="Where runs go: local processes, or a Dask cluster (pip install "
            "'roombactl[dask]'; see docs/cluster.md).",
        ),
        click.option(
            "--address",
            metavar="tcp://HOST:PORT",
            help="With --executor dask: the scheduler to use (default: start a local cluster "
            "of --jobs workers).",
        ),
        click.option(
            "--chunk",
            type=click.IntRange(min=accepted.CHUNK.low, max=accepted.CHUNK.high),
            help="Seeds per task (default: automatic). The results do not depend on it.",
        ),
        click.option(
            "--out",
            "out_path",
            type=click.Path(dir_okay=False, writable=True, allow_dash=True),
            help="Also write one JSON line per run to this .jsonl file (-: to standard "
            "output, the table then to standard error).",
        ),
    ]
    for option in reversed(options):
        f = option(f)
    return f


def _batch_options(*, seeds_example: str, set_help: str, world_help: str):
    """--seeds, --duration, --set, --world (compare, sweep), with each command's wording."""
    options = [
        click.option(
            "--seeds", default="0-9", show_default=True, metavar="RANGE", help=seeds_example
        ),
        click.option(
            "--duration", type=float, default=600.0, show_default=True, help="Seconds per run."
        ),
        click.option("--set", "overrides", multiple=True, metavar="NAME=VALUE", help=set_help),
        click.option("--world", metavar="NAME|FILE", help=world_help),
    ]

    def decorate(f):
        for option in reversed(options):
            f = option(f)
        return f

    return decorate


def _seed_list(text):
    from roombactl.sim.compare import parse_seeds

    try:
        return parse_seeds(text)
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--seeds") from None


def _check_outputs(as_json, as_csv, plot_path, out_path) -> None:
    from roombactl.sim.observe.plot import picture_format
    from roombactl.sim.outputs import STDOUT

    if as_json and as_csv:
        raise click.UsageError("choose one of --json and --csv")
    if plot_path == STDOUT:
        raise click.BadParameter(
            "standard output holds the table (or --json, --csv): name a .png or .svg file",
            param_hint="--plot",
        )
    if plot_path and picture_format(plot_path) is None:
        raise click.BadParameter("must end in .png or .svg", param_hint="--plot")
    if out_path == STDOUT and (as_json or as_csv):
        flag = "--json" if as_json else "--csv"
        raise click.UsageError(
            f"--out - writes the runs to standard output, where {flag} would go too: "
            "name a .jsonl file"
        )
    if out_path and out_path != STDOUT and not out_path.endswith(".jsonl"):
        raise click.BadParameter("writes JSONL: name it *.jsonl", param_hint="--out")
    _check_output_dir(plot_path, "--plot")
    _check_output_dir(out_path, "--out")


def _table_stream(out_path: str | None):
    """Where the table goes: standard error when --out - has standard output."""
    from roombactl.sim.outputs import STDOUT

    return sys.stderr if out_path == STDOUT else None


def _prepare_variants(variants, settings, points=(), progress=None):
    """Every variant prepared (compare.prepare_all), every problem of every file reported
    before any run, then each run's length and cell checked against each file. A sweep's
    points (``points``: their labels) are kept packed (sim.packed). ``progress``: a
    _CompareProgress over the variants prepared."""
    from roombactl.engine.errors import BehaviorFileError
    from roombactl.sim.compare import prepare_all
    from roombactl.sim.packed import Packed

    try:
        prepared = prepare_all(
            variants, settings, points, usage=_usage, keep=Packed if points else None,
            progress=progress,
        )  # fmt: skip
    except BehaviorFileError as exc:
        _fail_files(exc.diagnostics)
    finally:
        if progress is not None:
            progress.close()
    for v, p in zip(variants, prepared, strict=True):  # dt is each file's own
        if isinstance(p, Packed):  # (a --duration always: its steps at the point's dt)
            _check_duration(settings.duration, p.dt, what=f"{v.file}: ")
        else:
            _check_steps(p, settings.duration, v.file)
    if settings.cell is not None:
        for p in prepared:
            radius = p.radius if isinstance(p, Packed) else p.behavior.robot.radius
            _check_grid(p.world, radius, settings.cell)
    return prepared


@contextlib.contextmanager
def _until_runs(variants: int, seeds: int, out_path: str | None, bar, noun: str):
    """What compare and sweep do before their first run (preparing ``variants`` points or
    files, choosing the engine), with Ctrl-C as in the runs: exit 130 with a line saying
    so, and ``--out`` written as an interrupted comparison's with no run in it (its
    partial trailer alone: a script reading it sees the command was cut short, not a file
    that is missing because the command failed). ``bar``: the preparation's progress."""
    from roombactl.sim import compare as cmp
    from roombactl.sim.interrupts import EXIT_INTERRUPTED, caused_by_interrupt, requested
    from roombactl.sim.outputs import atomic_output, display_name

    try:
        yield
        if not requested():
            return
    except KeyboardInterrupt:
        pass
    except Exception as exc:  # (as _Main: an error a library made of the Ctrl-C)
        if not (caused_by_interrupt(exc) or requested()):
            raise
    bar.close()
    kept = ""
    if out_path:
        outcome = cmp.Outcome([], variants * seeds, interrupted=True)
        with atomic_output(out_path) as stream:
            cmp.JsonlRuns(stream, []).finish(outcome)
        kept = f"; {display_name(out_path)} holds no run, marked partial"
    done = f" ({bar.done} of {cmp.counted(variants, noun)})" if bar.done < variants else ""
    click.echo(f"interrupted while preparing{done}: no run done{kept}", err=True)
    sys.exit(EXIT_INTERRUPTED)


def _run_variants(variants, prepared, seed_list, settings, *, jobs, executor, address, chunk,
                  sinks, out_path, points=()):  # fmt: skip
    """Run them all on the chosen executor, ``--out`` written as runs arrive (atomically:
    a failing run leaves no file; Ctrl-C or a lost executor keeps the runs so far, marked
    partial); stop cleanly on a failing run, saying which seed (and ``points[i]``: which
    grid point)."""
    import contextlib

    from roombactl.engine.errors import SimulationError, UsageError
    from roombactl.sim import compare as cmp
    from roombactl.sim.executors import make_executor
    from roombactl.sim.outputs import atomic_output, display_name

    try:
        chosen = make_executor(executor, jobs=jobs, address=address)
    except UsageError as exc:
        raise _usage(exc) from None
    bar = _CompareProgress(len(variants) * len(seed_list))
    with contextlib.ExitStack() as stack:
        runs_file = None
        if out_path:
            runs_file = cmp.JsonlRuns(stack.enter_context(atomic_output(out_path)), variants)
            sinks = [*sinks, runs_file]
        try:
            outcome = cmp.run_variants(
                variants, prepared, seed_list, settings, chosen, chunk=chunk, sinks=sinks,
                progress=bar,
            )  # fmt: skip
        except UsageError as exc:  # e.g. an unreachable --address
            raise _usage(exc) from None
        except cmp.RunFailed as exc:
            click.echo(exc.line(points), err=True)  # FILE:LINE:COL: ... (point K=1, seed 0)
            sys.exit(1)
        except SimulationError as exc:
            click.echo(str(exc), err=True)  # already FILE:LINE:COL: ...
            sys.exit(1)
        finally:
            bar.close()
        if runs_file is not None:
            runs_file.finish(outcome)
    if not outcome.complete:  # Ctrl-C, or the executor lost (the figures follow, exit 130 or 1)
        kept = f"; {display_name(out_path)} holds the runs so far" if out_path else ""
        said = "interrupted" if outcome.lost is None else f"Error: {outcome.lost}"
        click.echo(
            f"{said}: {outcome.done} of {outcome.total} runs done, figures are partial{kept}",
            err=True,
        )
    return outcome


def _exit_if_partial(outcome) -> None:
    """Exit 130 after a Ctrl-C, 1 once the executor was lost, with the partial figures out."""
    if outcome.lost is not None:
        sys.exit(1)
    if outcome.interrupted:
        sys.exit(130)


@main.command(
    help="Compare behaviors over many seeds: every FILE on every seed, in parallel, "
    "summarised in one table (coverage at checkpoints, bumps, distance, time share, "
    "faults). The output is the same whatever --jobs, --executor and --chunk are."
    + _example("compare")
)
@click.argument(
    "files",
    nargs=-1,
    required=True,
    type=_INPUT,
    shell_complete=_complete_yaml,
)
@_batch_options(
    seeds_example="e.g. 0-9, 0,3,7.",
    set_help="Override a constant in every file; repeatable.",
    world_help="World to run in (default: each file's).",
)
@_executor_options
@click.option("--json", "as_json", is_flag=True, help="Print every figure as JSON.")
@click.option("--csv", "as_csv", is_flag=True, help="Print one CSV line per run.")
@click.option(
    "--plot",
    "plot_path",
    type=click.Path(dir_okay=False, writable=True),
    help="Also draw the coverage curves (mean, min-max band) to this .png or .svg.",
)
@_coverage_options(_AT_TABLE)
@click.option(
    "--coverage/--no-coverage",
    default=True,
    help="Measure floor coverage (default on; off is much faster).",
)
@_engine_option
def compare(
    files, seeds, duration, overrides, world, jobs, executor, address, chunk, out_path,
    as_json, as_csv, plot_path, cell, coverage_at, coverage, engine,
) -> None:  # fmt: skip
    from roombactl.engine.errors import UsageError
    from roombactl.engine.validate import parse_overrides
    from roombactl.sim import compare as cmp
    from roombactl.sim.api import STDIN
    from roombactl.sim.outputs import display_name

    _check_duration(duration)
    seed_list = _seed_list(seeds)
    _check_outputs(as_json, as_csv, plot_path, out_path)
    if files.count(STDIN) > 1:
        raise click.UsageError("- (standard input) can be read once only")
    if plot_path and not coverage:
        raise click.UsageError("--plot draws coverage curves: it needs coverage on")
    _needs_coverage(coverage)
    given = _checkpoints(coverage_at)
    _warn_late_checkpoints(given, duration)
    checkpoints = cmp.default_checkpoints(duration, given)
    try:
        parsed = parse_overrides(overrides)
    except UsageError as exc:
        raise _usage(exc) from None
    settings = cmp.Settings(duration, world, cell if coverage else None, checkpoints)
    variants = [cmp.Variant(f, tuple(sorted(parsed.items()))) for f in files]
    too_many = cmp.runs_problem(len(variants), len(seed_list), "file")
    if too_many:
        raise click.UsageError(f"FILES and --seeds: {too_many}")
    bar = _CompareProgress(len(variants), label="preparing")
    with _until_runs(len(variants), len(seed_list), out_path, bar, "file"):
        prepared = _prepare_variants(variants, settings, progress=bar)
        settings = _resolve_engine(settings, engine, prepared, len(seed_list))
    sinks = []
    if as_csv:
        sinks.append(cmp.CsvRuns(sys.stdout, settings, cmp.leaf_names(prepared)))
    outcome = _run_variants(
        variants, prepared, seed_list, settings, jobs=jobs, executor=executor,
        address=address, chunk=chunk, sinks=sinks, out_path=out_path,
    )  # fmt: skip
    rows = outcome.aggregates
    title = cmp.title_text(seed_list, duration, rows)
    if plot_path and outcome.done:
        from roombactl.sim.observe.plot import draw_compare

        draw_compare(cmp.curves(rows), plot_path, title=f"coverage over time · {title}")
    if as_json:
        import json

        click.echo(json.dumps(cmp.json_payload(outcome, seed_list, settings), indent=2))
    elif not as_csv:
        caption = outcome.caption("mean, min–max so far")
        _print_rich(cmp.render_table(rows, title, caption), _table_stream(out_path))
    if plot_path and outcome.done:
        click.echo(f"wrote {display_name(plot_path)}", err=True)
    _exit_if_partial(outcome)


@main.command(
    help="Sweep constants: run FILE on every point of a grid of constant values times "
    "every seed, and tabulate coverage, bumps, distance and faults per point, the best point "
    "marked. --vary NAME=FIRST:LAST:COUNT gives COUNT evenly spaced values, "
    "--vary NAME=V1,V2,... a list; repeat --vary for a grid." + _example("sweep")
)
@click.argument(
    "file",
    type=_INPUT,
    shell_complete=_complete_yaml,
)
@click.option(
    "--vary",
    "varies",
    multiple=True,
    required=True,
    metavar="NAME=A:B:N|NAME=V1,V2",
    help="A constant and its values; repeatable (the first changes slowest).",
)
@_batch_options(
    seeds_example="e.g. 0-99, 0,3,7.",
    set_help="Fix another constant at every point; repeatable.",
    world_help="World to run in (default: the file's).",
)
@_executor_options
@click.option("--json", "as_json", is_flag=True, help="Print every grid point's figures as JSON.")
@click.option("--csv", "as_csv", is_flag=True, help="Print one CSV line per grid point.")
@click.option(
    "--plot",
    "plot_path",
    type=click.Path(dir_okay=False, writable=True),
    help="Also draw mean coverage against the varied constant (a line for one, a heat map "
    "for two) to this .png or .svg.",
)
@_coverage_options(_AT_TABLE)
@_engine_option
def sweep(
    file, varies, seeds, duration, overrides, world, jobs, executor, address, chunk, out_path,
    as_json, as_csv, plot_path, cell, coverage_at, engine,
) -> None:  # fmt: skip
    from roombactl.engine.errors import UsageError
    from roombactl.engine.validate import parse_overrides
    from roombactl.sim import compare as cmp
    from roombactl.sim import sweep as sw
    from roombactl.sim.outputs import display_name

    _check_duration(duration)
    seed_list = _seed_list(seeds)
    _check_outputs(as_json, as_csv, plot_path, out_path)
    try:
        parsed_varies = [sw.parse_vary(v) for v in varies]
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--vary") from None
    if plot_path and len(parsed_varies) > 2:
        raise click.UsageError("--plot draws one or two varied constants, not more")
    given = _checkpoints(coverage_at)
    _warn_late_checkpoints(given, duration)
    checkpoints = cmp.default_checkpoints(duration, given)
    try:
        fixed = parse_overrides(overrides)
    except UsageError as exc:
        raise _usage(exc) from None
    settings = cmp.Settings(duration, world, cell, checkpoints)
    total = math.prod(len(v.values) for v in parsed_varies)
    too_many = cmp.runs_problem(total, len(seed_list), "grid point")
    if too_many and total <= sw.MAX_POINTS:  # (more points: --vary's own error says so)
        raise click.UsageError(f"--vary and --seeds: {too_many}")
    bar = _CompareProgress(total, label="preparing")
    with _until_runs(total, len(seed_list), out_path, bar, "grid point"):
        (base,) = _prepare_variants([cmp.Variant(file, tuple(sorted(fixed.items())))], settings)
        try:
            sw.check_names(parsed_varies, base, fixed)
        except UsageError as exc:  # named like --set's: the file's constants
            raise _usage(exc, file) from None
        variants, labels, points = sw.points_of(file, parsed_varies, fixed)
        prepared = _prepare_variants(variants, settings, points, progress=bar)
        settings = _resolve_engine(settings, engine, prepared, len(seed_list))
    outcome = _run_variants(
        variants, prepared, seed_list, settings, jobs=jobs, executor=executor,
        address=address, chunk=chunk, sinks=[], out_path=out_path, points=points,
    )  # fmt: skip
    aggs = outcome.aggregates
    found = sw.Sweep.of(file, base, parsed_varies, fixed, prepared, seed_list, settings, outcome)
    key, best = sw.score_key(duration), found.best
    numbers = [point.values for point in found.points]
    names = [v.name for v in parsed_varies]
    where = f" in {aggs[0].world}" if aggs and aggs[0].world else ""
    title = (
        f"{base.behavior.name}{where}\n{cmp.counted(len(variants), 'point')} × "
        f"{cmp.counted(len(seed_list), 'seed')} ({cmp.seeds_text(seed_list)}) · {duration:g} s each"
    )
    if plot_path and outcome.done:
        from roombactl.sim.observe.sweep_plot import draw_sweep

        stats = [a.checkpoints[key].to_json() if key in a.checkpoints else
                 {"mean": None, "min": None, "max": None} for a in aggs]  # fmt: skip
        draw_sweep(names, numbers, stats, plot_path, best=best,
                   title=f"coverage at {key} s · {title}")  # fmt: skip
    keys = [f"{c:g}" for c in checkpoints]
    if as_json:
        import json

        click.echo(json.dumps(found.to_json(), indent=2))
    elif as_csv:
        sw.write_csv(sys.stdout, aggs, numbers, keys, best, cmp.leaf_names([base]))
    else:
        _print_rich(
            sw.render_table(aggs, labels, key, best, title, outcome.caption(), where),
            _table_stream(out_path),
        )
    if plot_path and outcome.done:
        click.echo(f"wrote {display_name(plot_path)}", err=True)
    _exit_if_partial(outcome)


class _CompareProgress:
    """A progress bar over the runs, on a terminal only. It goes once every run is done:
    what a command prints next (``test``'s report, printed before it closes the bar)
    lands below it, not under a bar that redraws itself over the last lines."""

    def __init__(self, total: int, label: str = "runs") -> None:
        from roombactl.sim.observe.progress import on_terminal

        self.total, self.enabled, self.bar = total, on_terminal(), None
        self.label, self.done, self.ended = label, 0, False

    def __call__(self, done: int, total: int) -> None:
        self.done = done
        if not self.enabled or self.ended:
            return
        if self.bar is None:
            from roombactl.sim.observe.progress import make_progress

            self.bar = make_progress()
            self.bar.start()
            self.task = self.bar.add_task(self.label, total=total)
        self.bar.update(self.task, completed=done)
        if done >= total:
            self.close()

    def close(self) -> None:
        self.ended = True
        if self.bar is not None:
            self.bar.stop()


# -- roombactl test (logic in sim/specs) -------------------------------------------------------
@main.command(
    "test",
    help="Check behavior specifications: every *.spec.yaml file and every behavior file "
    "with an expect: block under PATHs (default: the current folder), over their seeds, in "
    "parallel. Prints one line per expectation (✔/✘ and its figure) and, for each failure, "
    "a counterexample with the command that replays it. Exit code 0 all hold, 1 some fail, "
    "2 usage error or invalid spec (every valid spec still runs and reports; see "
    "docs/testing.md)." + _example("test"),
)
@click.argument("paths", nargs=-1, type=_Input(exists=True, allow_dash=True))
@click.option(
    "--behavior",
    "behaviors",
    multiple=True,
    type=_Input(exists=True, dir_okay=False, allow_dash=True),
    metavar="FILE",
    help="Check FILE in place of each spec's behavior: key (repeat it to grade several "
    "behaviors with one spec: one result per spec and behavior).",
)
@click.option("--full", is_flag=True, help="Run every run to its end, even once it has failed.")
@click.option(
    "-j",
    "--jobs",
    type=_JOBS,
    help=f"Processes (default: all cores; at most {MAX_JOBS}).",
)
@click.option(
    "--junit",
    type=click.Path(dir_okay=False, allow_dash=True),
    metavar="FILE",
    help="Also write JUnit XML to FILE (- is standard output: the report then goes to "
    "standard error).",
)
@click.option("--json", "as_json", is_flag=True, help="Print the results as JSON.")
@click.option(
    "--coverage",
    is_flag=True,
    help="Also report behavior coverage: states, transitions, leaves and leaf outcomes "
    "the runs exercised, and those they never did (every run runs to its end, as with "
    "--full).",
)
def test_cmd(paths, behaviors, full, jobs, junit, as_json, coverage) -> None:
    from roombactl.sim.observe.terminal import Printer
    from roombactl.sim.outputs import STDOUT
    from roombactl.sim.specs.command import NO_STDIN, test_command

    if "-" in paths:
        raise click.BadParameter(NO_STDIN, param_hint="PATHS")
    if "-" in behaviors:
        raise click.BadParameter(NO_STDIN, param_hint="'--behavior'")
    if junit == STDOUT and as_json:  # (one output on standard output, as sweep's --out -)
        raise click.UsageError(
            "--junit - writes the XML to standard output, where --json would go too: "
            "name a .xml file"
        )
    _check_output_dir(junit, "--junit")
    bar = _CompareProgress(0)
    try:
        code = test_command(
            paths,
            behaviors=behaviors,  # (one result per file named: load_specs normalises)
            jobs=jobs,
            full=full,
            junit=junit,
            as_json=as_json,
            coverage=coverage,
            console=Printer(_table_stream(junit)),  # (the XML may hold standard output)
            progress=bar,
            real_file=_real_file,
        )
    finally:
        bar.close()
    sys.exit(code)


def _watched(prepared, variables: str | None) -> list[str]:
    """--vars NAME,...: variables and sensors read (sim.api.watched_locals); anything else is
    a usage error."""
    from roombactl.engine.errors import UsageError
    from roombactl.sim.api import watched_locals

    names = [v.strip() for v in (variables or "").split(",") if v.strip()]
    try:
        watched_locals(prepared.behavior, names)
    except UsageError as exc:
        raise _usage(exc) from None
    return names


@main.command(
    "compile",
    help="Print the Python loop a behavior compiles to in a world (the tick fused with the "
    "simulator's step), with a '# yaml LINE:COL path' comment at every state, leaf and "
    "expression." + _example("compile"),
)
@click.argument("file", type=_Input(dir_okay=False))
@click.option("--world", metavar="NAME|FILE", help="World to compile for (default: the file's).")
@click.option(
    "--set", "overrides", multiple=True, metavar="NAME=VALUE", help="Override a constant."
)
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False, allow_dash=True),
    help="Write to this file instead of standard output (- is standard output).",
)
def compile_cmd(file, world, overrides, output) -> None:
    from roombactl.sim.api_commands import compile as compiled_loop
    from roombactl.sim.outputs import STDOUT, atomic_output

    output = output or STDOUT
    _check_output_dir(output, "--output")
    source = _prepare(file, overrides, world, call=compiled_loop)
    with atomic_output(output) as stream:
        stream.write(source)


TERMINATED = "terminated (SIGTERM): unfinished outputs removed"


def _stop_on_sigterm() -> None:
    """SIGTERM (``kill``, a CI timeout, ``systemctl stop``) ends the command at once, as a
    second Ctrl-C does: the temporary files of unfinished outputs are removed (an existing
    target stays as it was), one line says so, and the exit code is 1, that of a failed
    run. At its default, SIGTERM killed the process and left its hidden ``.NAME.XXXX.part``
    files behind. Worker processes end with their parent (sim.lifetime)."""
    import contextlib
    import os
    import signal

    from roombactl.sim.interrupts import hard_exit

    if not hasattr(signal, "SIGTERM"):
        return
    owner = os.getpid()

    def terminated(signum, frame) -> None:
        if os.getpid() != owner:  # a forked worker: the files are its parent's to remove
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            os.kill(os.getpid(), signal.SIGTERM)
            return
        with contextlib.suppress(OSError):
            os.write(2, f"{TERMINATED}\n".encode())
        hard_exit(1)

    signal.signal(signal.SIGTERM, terminated)


def entry() -> None:
    """The console script. Ctrl-C exits 130 at any moment (a second one at once, see
    sim.interrupts); like other Unix tools, end quietly when the reader of a pipe stops
    reading (`roombactl trace ... | head`), but with exit code 1, a failed output (not
    killed by SIGPIPE, 141: outside the documented codes). So SIGPIPE is ignored, as
    Python starts it: such a write raises EPIPE (see _Main), and a command that runs
    worker processes stops them as for any other error."""
    import contextlib
    import signal

    from roombactl.engine.library import ExtensionError
    from roombactl.sim.interrupts import (
        EXIT_INTERRUPTED,
        caused_by_interrupt,
        finishing,
        hard_exit,
        install,
    )

    def leave_interrupted():
        # Leave with exactly 130: once a KeyboardInterrupt has passed through some C code
        # (exec of a string), CPython's own exit would re-raise SIGINT on itself at the end.
        finishing()  # the code is decided: a Ctrl-C from here on only hurries the exit
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                stream.flush()
        hard_exit(EXIT_INTERRUPTED)

    # Imported first, installed second: until install(), Ctrl-C exits 130 at once.
    if hasattr(signal, "SIGPIPE"):  # (Python's own start-up setting, whoever started us)
        signal.signal(signal.SIGPIPE, signal.SIG_IGN)
    try:
        install()
        _stop_on_sigterm()
        main()
    except ExtensionError as exc:  # an installed extension is broken: say which, exit 2
        click.echo(f"roombactl: {exc}", err=True)
        sys.exit(2)
    except SystemExit as exc:
        if exc.code == EXIT_INTERRUPTED:
            leave_interrupted()
        finishing()
        raise
    except BaseException as exc:
        if caused_by_interrupt(exc):  # before main() took it, or wrapped by C code
            leave_interrupted()
        raise


if __name__ == "__main__":
    entry()
