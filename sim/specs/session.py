"""One ``roombactl test`` session: load specs, plan and run, judge, explain failures."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from roombactl.engine.errors import Diagnostic, printable
from roombactl.engine.inputs import Naming

from .model import Spec
from .runner import RunRecord, Verdict, plan, run_tasks, verdicts
from .validate import load_specs


@dataclass
class Session:
    specs: list[Spec]
    invalid: dict[str, list[Diagnostic]] = field(default_factory=dict)  # by spec file
    verdicts: list[Verdict] = field(default_factory=list)
    records: list[RunRecord] = field(default_factory=list)
    counterexamples: dict = field(default_factory=dict)  # id(verdict) -> [Counterexample]
    # By the label of each invalid spec: its spec file, and the behavior given (or None).
    pairs: dict[str, tuple[str, str | None]] = field(default_factory=dict)
    files: dict[str, str] = field(default_factory=dict)  # printable name -> real path

    def pair(self, label: str) -> tuple[str, str | None]:
        """The spec file an invalid spec's label names, and the behavior given (or None)."""
        return self.pairs.get(label, (label, None))

    @property
    def error_groups(self) -> list[tuple[str, list[Diagnostic]]]:
        """Each invalid spec's label and diagnostics, spec by spec. One in another file
        than the spec's (its behavior's, which every spec checking that behavior reports)
        is in the first group that has it only: a broken behavior is said once."""
        seen: set[Diagnostic] = set()
        groups = []
        for label, found in self.invalid.items():
            own = printable(self.pair(label)[0])
            shown = [d for d in found if d.file == own or d not in seen]
            seen.update(shown)
            groups.append((label, shown))
        return groups

    @property
    def errors(self) -> list[Diagnostic]:
        """Every invalid spec's diagnostics, spec by spec (see ``error_groups``)."""
        return [d for _, found in self.error_groups for d in found]

    @property
    def passed(self) -> bool:
        return not self.errors and all(v.passed for v in self.verdicts)


def run_session(
    paths: Sequence[str],
    *,
    behaviors: Sequence[str] = (),
    jobs: int | None = None,
    full: bool = False,
    behavior_coverage: bool = False,
    progress: Callable[[int, int], None] | None = None,
    naming: Naming = Naming.CLI,
) -> Session:
    """Every valid spec under ``paths`` run (against each of ``behaviors``, when given, in
    place of its own, named in errors as ``naming`` says); the invalid ones kept in
    ``invalid``. One invalid spec does not stop the others: a class graded together still
    gets every valid student's results."""
    found = load_specs(paths, behaviors, naming)
    session = Session(found.specs, found.invalid, pairs=found.pairs, files=found.files)
    return run_specs(
        session, jobs=jobs, full=full, behavior_coverage=behavior_coverage, progress=progress
    )


def run_specs(session: Session, *, jobs=None, full=False, behavior_coverage=False, progress=None):
    from .report import counterexample

    tasks = plan(session.specs, full=full, behavior_coverage=behavior_coverage)
    session.records = run_tasks(tasks, jobs=jobs, progress=progress)
    session.verdicts = verdicts(session.specs, session.records)
    for v in session.verdicts:
        if v.passed:
            continue
        # The first failing seed explains it (a mean has none of its own); the first
        # whose expression failed, if one did: that mistake is in the spec.
        failures = [o for o in v.outcomes if o.error] or [o for o in v.outcomes if not o.held]
        if failures:
            session.counterexamples[id(v)] = [counterexample(v, failures[0])]
    return session
