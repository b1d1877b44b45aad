"""The logic of ``roombactl test`` (cli.py only declares its options)."""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from roombactl.engine.errors import BehaviorFileError, Diagnostic, UsageError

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
    """Some specs are invalid, so nothing ran: every diagnostic (``diagnostics``), and
    ``by_file`` the diagnostics of each invalid spec (``--junit`` gives each an error)."""

    by_file: dict[str, list[Diagnostic]] = field(default_factory=dict)


@dataclass
class TestReport:
    """What ``roombactl test`` found: a verdict per expectation (``verdicts``), the
    counterexample of each failure, and with ``coverage`` the behavior coverage."""

    session: Session = field(repr=False)
    coverage: list[bc.BehaviorCoverage] | None = field(default=None, repr=False)

    __test__ = False  # (pytest: not a test class)

    @property
    def passed(self) -> bool:
        """Every expectation held."""
        return self.session.passed

    @property
    def verdicts(self) -> list[Verdict]:
        return self.session.verdicts

    def to_json(self) -> dict:
        """What ``roombactl test --json`` prints."""
        from .report import to_json

        payload = to_json(self.session.verdicts, self.session.counterexamples)
        if self.coverage is not None:
            payload["coverage"] = [c.to_json() for c in self.coverage]
        return payload

    def junit(self) -> str:
        """The JUnit XML ``roombactl test --junit FILE`` writes."""
        from .junit import junit_xml

        return junit_xml(self.session.verdicts, self.session.counterexamples)

    def __repr__(self) -> str:
        held = sum(v.passed for v in self.verdicts)
        return f"<TestReport: {held} of {len(self.verdicts)} expectations held>"


def run_tests(
    paths: Sequence[str],
    *,
    jobs: int | None = None,
    full: bool = False,
    coverage: bool = False,
    progress=None,
) -> TestReport:
    """Every spec under ``paths`` (default: the current folder), run. Raises
    BehaviorFileError for invalid specs (before running anything), NoSpecs when there is
    none, SimulationError for a run that failed."""
    from .session import run_session

    targets = list(paths) or ["."]
    session = run_session(
        targets, jobs=jobs, full=full, behavior_coverage=coverage, progress=progress
    )
    if session.invalid:
        raise InvalidSpecs(session.errors, session.invalid)
    if not session.specs:
        raise NoSpecs(
            f"no specs found under {', '.join(targets)} (*.spec.yaml files, or behavior "
            "files with an expect: block)"
        )
    coverages = None
    if coverage:
        behavior_of = {s.file: s.behavior_file for s in session.specs}
        coverages = bc.behavior_coverage(session.records, behavior_of.__getitem__)
    return TestReport(session, coverages)


def test_command(
    paths: Sequence[str],
    *,
    jobs: int | None,
    full: bool,
    junit: str | None,
    as_json: bool,
    coverage: bool,
    console,
    progress=None,
    real_file: Callable[[dict, dict[str, str]], dict] | None = None,
) -> int:
    """``roombactl test``: its outputs, and its exit code. ``real_file`` gives a
    diagnostic's JSON the real path of its file, as ``validate --json`` does (cli.py)."""
    from roombactl.engine.errors import SimulationError, printable

    from .report import render

    try:
        report = run_tests(paths, jobs=jobs, full=full, coverage=coverage, progress=progress)
    except SimulationError as exc:
        print(str(exc), file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except InvalidSpecs as exc:
        # (the real names of the spec files; a behavior's or a part's stays as escaped)
        read = {printable(p): p for p in exc.by_file}
        _invalid(exc, junit=junit, as_json=as_json, real_file=real_file, read=read)
        return EXIT_USAGE
    except NoSpecs as exc:
        print(str(exc), file=sys.stderr)
        return EXIT_USAGE
    if junit:
        write_atomic(junit, report.junit())
    if as_json:
        print(json.dumps(report.to_json(), indent=2))
    else:
        session = report.session
        rendered = render(
            session.verdicts,
            counterexamples=session.counterexamples,
            coverage=bc.render(report.coverage) if report.coverage is not None else None,
        )
        for item in rendered:
            console.print(item)
    return EXIT_OK if report.passed else EXIT_FAILED


def _invalid(exc: InvalidSpecs, *, junit, as_json, real_file, read: dict[str, str]) -> None:
    """Invalid specs (nothing ran): the diagnostics on standard error, or with ``--json``
    as its ``errors`` (each as ``validate --json`` gives it); with ``--junit`` an error
    per invalid spec, so that CI sees why there are no results."""
    from .junit import junit_invalid
    from .report import to_json

    if junit:
        write_atomic(junit, junit_invalid(exc.by_file))
    if as_json:
        found = [d.to_json() for d in exc.diagnostics]
        errors = [real_file(d, read) for d in found] if real_file is not None else found
        payload = {**to_json([], {}), "errors": errors}  # (the document, with no results)
        print(json.dumps(payload, indent=2))
        return
    for d in exc.diagnostics:
        print(d.render(), file=sys.stderr)
