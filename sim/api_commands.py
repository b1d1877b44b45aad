"""The Python API of the commands beyond a run (sim.api has validate, run, trace, compare,
plot): ``sweep``, ``graph``, ``test`` and ``compile``. Each calls what its command calls
(the command then only prints), checks its parameters as the command checks its options
(engine.options), and names a bad one as given (``vary['X']``, ``format='svg'``).

>>> import roombactl
>>> print(roombactl.graph("behaviors/fsm.yaml", format="text").text.splitlines()[0])
roomba-lab-fsm (fsm)
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from roombactl.engine import options
from roombactl.engine.errors import Diagnostic, UsageError
from roombactl.engine.inputs import Naming, api_names, problem

from .api import (
    Overrides,
    PathArg,
    Prepared,
    _check_checkpoints,
    _check_executor,
    _input,
    _paths,
    _seed_list,
    already_read,
    cell_fits,
    check_output,
    generated_loop,
    prepared_as_given,
    validated,
    writes_outputs,
)

if TYPE_CHECKING:
    from .specs.command import TestReport
    from .sweep import Sweep, Vary

__all__ = ["Graph", "compile", "graph", "sweep", "test"]

# A varied constant's values: "FIRST:LAST:COUNT", "V1,V2,..." or a list of values.
VaryValues = str | Sequence[str | float]


def _varies(vary: Mapping[str, VaryValues]) -> list[Vary]:
    """``{"NAME": "1:5:5"}`` or ``{"NAME": [1, 2]}`` parsed as ``--vary NAME=...`` is."""
    from roombactl.engine.validate import override_text

    from .sweep import parse_vary

    if not isinstance(vary, Mapping) or not vary:
        raise UsageError(f"vary={vary!r}: give the constants to vary, e.g. {{'NAME': '1:5:5'}}")
    found = []
    for name, values in vary.items():
        if not isinstance(values, str | Sequence):
            why = "expected 'FIRST:LAST:COUNT', 'V1,V2,...' or a list of values"
            raise problem("vary", why, key=name, value=values)
        spec = values if isinstance(values, str) else ",".join(map(override_text, values))
        try:
            found.append(parse_vary(f"{name}={spec}"))
        except ValueError as exc:
            why = str(exc).removeprefix(f"{name}: ")
            raise problem("vary", why, key=name, value=values) from None
    return found


@api_names
def sweep(
    path: PathArg,
    *,
    vary: Mapping[str, VaryValues],
    seeds: Iterable[int] | str = "0-9",
    duration: float = 600.0,
    overrides: Overrides | None = None,
    world: str | None = None,
    jobs: int | None = 1,
    executor: str = "local",
    address: str | None = None,
    chunk: int | None = None,
    cell: float | None = None,
    checkpoints: Sequence[float] = (),
    engine: str = "auto",
) -> Sweep:
    """Run one behavior on every point of a grid of constant values times every seed, as
    ``roombactl sweep`` does: ``vary`` maps each varied constant to ``"FIRST:LAST:COUNT"``
    (COUNT evenly spaced values, both ends included), ``"V1,V2,..."`` or a list of
    values; several make a grid, the first changing slowest. ``overrides`` fixes other
    constants at every point. ``jobs`` processes (None: all cores), on the ``executor``
    (``local`` or ``dask``, at ``address``), ``chunk`` seeds per task; ``engine``
    ``auto`` (default, as --engine: fast when numba is there and the work is long),
    ``python`` or ``fast``: the figures are the same whatever they are. Returns a Sweep:
    a Point per grid point (coverage at the checkpoints, bumps, distance, time shares,
    faults), ``best`` the index of the point
    with the highest mean coverage at the end; ``to_json()`` is ``sweep --json``.

    >>> found = sweep("behaviors/fsm.yaml", vary={"MOVE_FORWARD_TIME": "1:5:3"},
    ...               seeds="0-3", duration=60)
    >>> [point.values["MOVE_FORWARD_TIME"] for point in found.points]
    [1.0, 3.0, 5.0]
    """
    from . import compare as cmp
    from . import sweep as sw
    from .coverage_options import DEFAULT_CELL
    from .executors import make_executor
    from .packed import Packed

    if isinstance(path, Prepared):  # (its constants are what a sweep varies and fixes)
        raise UsageError(
            f"path={path!r}: a sweep prepares every grid point from the file itself: give "
            "its path, and the constants it fixes as overrides="
        )
    file = _input("path", path)
    seed_list = _seed_list(seeds)
    # (the range only: the file's dt is checked as it runs; a float, as --duration's, for
    # to_json to say what sweep --json says)
    duration = options.duration(duration)
    _check_executor(executor, address, jobs, chunk)
    options.choice("engine", engine, options.ENGINES)
    if cell is not None:
        options.number("cell", cell, options.CELL)
    at = _check_checkpoints(checkpoints)
    varies = _varies(vary)
    grid_size = math.prod(len(v.values) for v in varies)
    too_many = cmp.runs_problem(grid_size, len(seed_list), "grid point")
    if too_many and grid_size <= sw.MAX_POINTS:  # (more points: check_names says so)
        raise UsageError(f"vary= and seeds=: {too_many}")
    fixed = options.override_texts(overrides) or {}
    size = DEFAULT_CELL if cell is None else float(cell)
    settings = cmp.Settings(duration, world, size, cmp.default_checkpoints(duration, at))
    (base,) = cmp.prepare_all([cmp.Variant(file, tuple(sorted(fixed.items())))], settings)
    if cell is not None:  # (every point is in the base's world, with its robot)
        cell_fits("cell", cell, base.world, base.behavior.robot.radius)
    sw.check_names(varies, base, fixed)
    variants, _, points = sw.points_of(file, varies, fixed)
    prepared = cmp.prepare_all(variants, settings, points, keep=Packed)  # (sim.packed)
    settings = cmp.resolve_engine(settings, engine, prepared, len(seed_list))
    chosen = make_executor(executor, jobs=jobs, address=address)
    outcome = cmp.completed(
        cmp.run_variants(variants, prepared, seed_list, settings, chosen, chunk=chunk)
    )
    return sw.Sweep.of(file, base, varies, fixed, prepared, seed_list, settings, outcome)


@dataclass(frozen=True)
class Graph:
    """A behavior drawn as ``roombactl graph`` draws it: ``text`` in ``format``, and what
    the format cannot carry (btcpp), located, in ``warnings``. ``str()`` is the text."""

    format: str
    text: str = field(repr=False)
    warnings: list[Diagnostic] = field(default_factory=list)

    def __str__(self) -> str:
        return self.text


@api_names
@writes_outputs
def graph(
    path: PathArg | Prepared, *, format: str = "mermaid", output: PathArg | None = None
) -> Graph:
    """An FSM's states and numbered transitions, or a tree with its leaves' conditions, as
    ``format``: ``mermaid``, ``dot`` (Graphviz), ``text`` (a terminal tree) or ``btcpp``
    (BehaviorTree.CPP v4 XML, which Groot2 opens; behavior trees only). Raises
    BehaviorFileError for an invalid file (``-``: standard input). ``path`` may be a
    Prepared (``prepare``): its behavior is drawn. With ``output`` (``graph -o``) the text
    is also written there, atomically, the bytes the command writes (checked first: a
    UsageError if it cannot be written or is a file the call reads).

    >>> print(graph("behaviors/bt.yaml", format="btcpp").text[:38])
    <?xml version="1.0" encoding="UTF-8"?>
    """
    from roombactl.engine.graph import render

    from .outputs import atomic_output

    options.choice("format", format, options.GRAPH_FORMATS)
    out = check_output("output", output) if output is not None else None
    if out is not None:
        already_read(path)
    behavior = path.behavior if isinstance(path, Prepared) else validated(_input("path", path))
    warnings: list[Diagnostic] = []
    text = render(behavior, format, warnings)
    if out is not None:
        with atomic_output(out) as stream:
            stream.write(text)
    return Graph(format, text, warnings)


@api_names
def compile(
    path: PathArg | Prepared, *, world: str | None = None, overrides: Overrides | None = None
) -> str:
    """The Python loop the behavior compiles to in ``world`` (default: the file's), as
    ``roombactl compile`` prints it: the tick fused with the simulator's step, with a
    ``# yaml LINE:COL path`` comment at every state, leaf and expression. ``path`` may be
    a Prepared (``prepare``), compiled in its own world with its own constants.

    >>> compile("behaviors/bt.yaml", world="apartment").startswith("# Generated by roombactl")
    True
    """
    return generated_loop(prepared_as_given(path, overrides, world))


@api_names
@writes_outputs
def test(
    paths: PathArg | Sequence[PathArg] = (),
    *,
    behavior: PathArg | Sequence[PathArg] = (),
    jobs: int | None = None,
    full: bool = False,
    coverage: bool = False,
    junit: PathArg | None = None,
) -> TestReport:
    """Check behavior specifications as ``roombactl test`` does: every ``*.spec.yaml`` and
    every behavior file with an ``expect:`` block under ``paths`` (default: the current
    folder), over their seeds, in ``jobs`` processes (None: all cores). ``full`` runs every
    run to its end; ``coverage`` adds behavior coverage; ``junit`` also writes JUnit XML
    there. ``behavior``: a behavior file, or several, each checked by every spec in place
    of the spec's ``behavior:``, as ``--behavior`` (one result per spec and behavior).
    Returns a TestReport: ``passed``, a verdict per expectation, ``to_json()`` as
    ``test --json``, ``junit()`` the XML. Raises BehaviorFileError (an InvalidSpecs) for an
    invalid spec, after every valid one ran: its ``report`` holds their results, and
    ``junit`` is written with them and an error per invalid spec, as ``--junit`` does.

    >>> report = test("behaviors/specs/fsm.spec.yaml")
    >>> report
    <TestReport: 10 of 10 expectations held>
    >>> report.to_json()["failed"]
    0
    """
    from .specs.command import NO_STDIN, InvalidSpecs, NoSpecs, run_tests, write_atomic

    targets = _paths(paths, required=False, folders=True)
    if "-" in targets:
        raise UsageError(f"paths[{targets.index('-')}]='-': {NO_STDIN}")
    behaviors = _paths(behavior, parameter="behavior", required=False)
    if "-" in behaviors:
        raise UsageError(f"behavior[{behaviors.index('-')}]='-': {NO_STDIN}")
    if jobs is not None:
        options.number("jobs", jobs, options.JOBS)
    full, coverage = options.flag("full", full), options.flag("coverage", coverage)
    out = check_output("junit", junit) if junit is not None else None  # before any run
    try:
        report = run_tests(
            targets,
            behaviors=behaviors,
            jobs=jobs,
            full=full,
            coverage=coverage,
            naming=Naming.API,
        )
    except NoSpecs as exc:
        raise UsageError(f"paths={paths!r}: {exc}") from None
    if out is not None:  # (results, and an error per invalid spec, as --junit's)
        write_atomic(out, report.junit())
    if report.invalid:
        valid = report if report.verdicts else None
        raise InvalidSpecs(report.session.errors, report.invalid, valid)
    return report


test.__test__ = False  # type: ignore[attr-defined]  # (pytest: roombactl.test is no test)
