"""Checked specifications: plain data handed from validation to the runner and the report.

A spec names a behavior file and lists expectations. Each expectation has one temporal
form, the settings its runs use (seeds, world, duration, constant overrides) and how its
per-run outcomes combine over the seeds (``for: all | {fraction: F} | mean``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from roombactl.engine.expressions import Expr
from roombactl.engine.loader import PathKey

# The temporal forms, in the order a spec lists its keys (the catalogue: temporal.FORMS).
FORMS = ("always", "never", "eventually", "after", "at", "no_faults")
FAULTS = ("stuck", "chattering", "restart-loop", "never-entered")


@dataclass(frozen=True)
class RunSettings:
    """What one simulator run needs besides its seed; expectations that share these (and a
    seed) share one run."""

    world: str | None  # None: the behavior's own world
    duration: float
    overrides: tuple[tuple[str, str], ...] = ()

    def world_label(self, default: str) -> str:
        return self.world if self.world is not None else default


@dataclass
class Comparison:
    """``LHS op number``: what ``for: mean`` averages (and what the report shows)."""

    lhs: Expr
    op: str  # one of < <= > >= == !=
    rhs: float
    lhs_first: bool = True  # False: written `number op LHS` (op already flipped)


@dataclass
class Expectation:
    index: int  # position in its spec
    name: str
    form: str  # one of FORMS
    text: str  # the expectation as written, one line
    path: PathKey  # where it sits in the spec file
    line: int
    settings: RunSettings
    seeds: tuple[int, ...]
    quantifier: str = "all"  # all, fraction, mean
    fraction: float = 1.0
    condition: Expr | None = None  # always/never/eventually; `after:` of a response
    then: Expr | None = None  # response
    within: float | None = None  # seconds (eventually, response)
    at: float | None = None
    expect: Expr | None = None  # at: the condition
    comparison: Comparison | None = None  # at: when `expect` is `LHS op number`
    faults: tuple[str, ...] = ()
    reads_coverage: bool = False
    # always/never: (name, loop local) of each variable or sensor the condition reads,
    # whose values at the first failing row the report shows (`turn_time = 161.3`).
    shown: tuple[tuple[str, str], ...] = ()
    # (line, col) of each expression's key in the spec (always, after, then, expect...):
    # where an expression that fails at run time is reported.
    places: dict[str, tuple[int, int]] = field(default_factory=dict)

    def __repr__(self) -> str:  # (its compiled expressions are no reading)
        return f"<Expectation {self.index} {self.name!r} ({self.form}), line {self.line}>"


@dataclass
class Spec:
    file: str  # the spec file (or the behavior file holding the expect: block)
    behavior_file: str
    behavior_name: str
    kind: str  # fsm or bt
    default_world: str  # the behavior's own world, for labels
    expectations: list[Expectation] = field(default_factory=list)
    # True: ``behavior_file`` was given in place of the spec's ``behavior:`` (``roombactl
    # test --behavior FILE``): one spec grades many behaviors, each pair its own result.
    given: bool = False

    @property
    def label(self) -> str:
        """What names this spec's results (a JUnit testsuite, a report's group)."""
        return spec_label(self.file, self.behavior_file if self.given else None)

    def __repr__(self) -> str:
        return (
            f"<Spec {self.label} on {self.behavior_name} ({self.kind}, {self.behavior_file}): "
            f"{len(self.expectations)} expectations>"
        )


def spec_label(file: str, behavior: str | None) -> str:
    """A spec's name in a report: its file, and with ``--behavior FILE`` that file too
    (``rubric.spec.yaml [alice.yaml]``), so that each student's results are told apart."""
    return file if behavior is None else f"{file} [{behavior}]"
