"""The logic of ``roombactl test`` (cli.py only declares its options)."""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from roombactl.engine.errors import BehaviorFileError, Diagnostic, UsageError
from roombactl.engine.inputs import Naming

from . import behavior_coverage as bc
from .runner import Verdict
from .session import Session

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


def write_atomic(path: str, text: str) -> None:
    """Write through a temporary file in the same folder: a reader never sees half (the
    CLI's one helper, sim.outputs.atomic_output; a full disk is an OutputError)."""
    from ..outputs import atomic_output

    with atomic_output(path) as stream:
        stream.write(text)


# A spec names its behavior file by path, and runs it many times.
NO_STDIN = "test reads spec and behavior files, not standard input: give a path"


class NoSpecs(UsageError):
    """Nothing to check under the paths given (the CLI exits 2)."""


@dataclass
class InvalidSpecs(BehaviorFileError):
    """Some specs are invalid: every diagnostic (``diagnostics``), ``by_file`` the
    diagnostics of each invalid spec (``--junit`` gives each an error), and ``report`` the
    results of the valid ones, which ran all the same (None: there was none)."""

    by_file: dict[str, list[Diagnostic]] = field(default_factory=dict)
    report: TestReport | None = None


@dataclass
class TestReport:
    """What ``roombactl test`` found: a verdict per expectation (``verdicts``), the
    counterexample of each failure, with ``coverage`` the behavior coverage, and
    ``invalid`` the diagnostics of each invalid spec (which did not run)."""

    session: Session = field(repr=False)
    coverage: list[bc.BehaviorCoverage] | None = field(default=None, repr=False)

    __test__ = False  # (pytest: not a test class)

    @property
    def passed(self) -> bool:
        """Every expectation held, and no spec was invalid."""
        return self.session.passed

    @property
    def verdicts(self) -> list[Verdict]:
        return self.session.verdicts

    @property
    def invalid(self) -> dict[str, list[Diagnostic]]:
        return self.session.invalid

    def to_json(self) -> dict:
        """What ``roombactl test --json`` prints."""
        from .report import to_json

        session = self.session
        payload = to_json(session.verdicts, session.counterexamples)
        payload["errors"] = [
            {**d.to_json(), **_pair(*session.pair(label))}
            for label, found in session.error_groups
            for d in found
        ]
        if self.coverage is not None:
            payload["coverage"] = [c.to_json() for c in self.coverage]
        return payload

    def junit(self) -> str:
        """The JUnit XML ``roombactl test --junit FILE`` writes."""
        from .junit import junit_xml

        session = self.session
        files = {label: session.pair(label)[0] for label in session.invalid}
        return junit_xml(session.verdicts, session.counterexamples, session.invalid, files)

    def __repr__(self) -> str:
        held = sum(v.passed for v in self.verdicts)
        bad = len(self.invalid)
        invalid = f", {bad} invalid spec{'s' * (bad != 1)}" if bad else ""
        return f"<TestReport: {held} of {len(self.verdicts)} expectations held{invalid}>"


def run_tests(
    paths: Sequence[str],
    *,
    behaviors: Sequence[str] = (),
    jobs: int | None = None,
    full: bool = False,
    coverage: bool = False,
    progress=None,
    naming: Naming = Naming.CLI,
) -> TestReport:
    """Every valid spec under ``paths`` (default: the current folder) run, against each of
    ``behaviors`` in place of its own when given (``naming``: who gave them, as errors
    name them); the invalid ones are in the report's
    ``invalid``. Raises NoSpecs when there is none at all, SimulationError for a run that
    failed."""
    from .session import run_session

    targets = list(paths) or ["."]
    session = run_session(
        targets,
        behaviors=behaviors,
        jobs=jobs,
        full=full,
        behavior_coverage=coverage,
        progress=progress,
        naming=naming,
    )
    if not session.specs and not session.invalid:
        raise NoSpecs(
            f"no specs found under {', '.join(targets)} (*.spec.yaml files, or behavior "
            "files with an expect: block)"
        )
    coverages = None
    if coverage and session.specs:
        own = {s.file: s.behavior_file for s in session.specs if not s.given}
        coverages = bc.behavior_coverage(
            session.records, lambda task: task.behavior or own[task.spec_file]
        )
    return TestReport(session, coverages)


def _pair(spec: str, behavior: str | None) -> dict:
    """With ``--behavior``, whose a diagnostic in ``--json`` is: its spec and behavior
    (without, it is as ``validate --json`` gives it: the file says whose)."""
    return {} if behavior is None else {"spec": spec, "behavior": behavior}


def test_command(
    paths: Sequence[str],
    *,
    behaviors: Sequence[str] = (),
    jobs: int | None,
    full: bool,
    junit: str | None,
    as_json: bool,
    coverage: bool,
    console,
    progress=None,
    real_file: Callable[[dict, dict[str, str]], dict] | None = None,
) -> int:
    """``roombactl test``: its outputs, and its exit code (2 when a spec is invalid, after
    every valid one ran and reported). ``real_file`` gives a diagnostic's JSON the real
    path of its file, as ``validate --json`` does (cli.py)."""
    from roombactl.engine.errors import SimulationError

    try:
        report = run_tests(
            paths, behaviors=behaviors, jobs=jobs, full=full, coverage=coverage, progress=progress
        )
    except SimulationError as exc:
        print(str(exc), file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except NoSpecs as exc:
        print(str(exc), file=sys.stderr)
        return EXIT_USAGE
    if junit:
        write_atomic(junit, report.junit())
    if as_json:
        print(json.dumps(_json(report, real_file), indent=2))
    else:
        _text(report, console)
    if report.invalid:
        return EXIT_USAGE
    return EXIT_OK if report.passed else EXIT_FAILED


def _json(report: TestReport, real_file) -> dict:
    """``--json``: the report, its ``errors`` each as ``validate --json`` gives it, with the
    real names of the spec and behavior files named (an included part's stays escaped)."""
    payload = report.to_json()
    if real_file is not None and payload["errors"]:
        read = report.session.files
        payload["errors"] = [real_file(d, read) for d in payload["errors"]]
    return payload


def _text(report: TestReport, console) -> None:
    """The invalid specs' diagnostics on standard error (with ``--behavior``, each pair's
    under its label: a teacher sees whose they are), then the valid ones' results."""
    from roombactl.engine.errors import printable

    from .report import render

    session = report.session
    for label, found in session.error_groups:
        if found and session.pair(label)[1] is not None:
            print(f"{printable(label)}:", file=sys.stderr)
        for d in found:
            print(d.render(), file=sys.stderr)
    sys.stderr.flush()  # (before the results, wherever the two streams go: as a terminal)
    if not session.verdicts:  # (every spec was invalid: its errors say it all)
        return
    rendered = render(
        session.verdicts,
        counterexamples=session.counterexamples,
        coverage=bc.render(report.coverage) if report.coverage is not None else None,
        invalid=len(session.invalid),
    )
    for item in rendered:
        console.print(item)
