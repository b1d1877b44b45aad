"""The logic of ``roombactl test`` (cli.py only declares its options)."""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field

from roombactl.engine.errors import UsageError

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
    from roombactl.engine.errors import BehaviorFileError

    from .session import run_session

    targets = list(paths) or ["."]
    session = run_session(
        targets, jobs=jobs, full=full, behavior_coverage=coverage, progress=progress
    )
    if session.errors:
        raise BehaviorFileError(list(session.errors))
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
) -> int:
    from roombactl.engine.errors import BehaviorFileError, SimulationError

    from .report import render

    try:
        report = run_tests(paths, jobs=jobs, full=full, coverage=coverage, progress=progress)
    except SimulationError as exc:
        print(str(exc), file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BehaviorFileError as exc:
        for d in exc.diagnostics:
            print(d.render(), file=sys.stderr)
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
