"""The logic of ``roombactl test`` (cli.py only declares its options)."""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


def write_atomic(path: str, text: str) -> None:
    """Write through a temporary file in the same folder: a reader never sees half (the
    CLI's one helper, sim.outputs.atomic_output; a full disk is an OutputError)."""
    from ..outputs import atomic_output

    with atomic_output(path) as stream:
        stream.write(text)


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
    from roombactl.engine.errors import SimulationError

    from . import behavior_coverage as bc
    from .report import render, to_json
    from .session import run_session

    targets = list(paths) or ["."]
    try:
        session = run_session(
            targets, jobs=jobs, full=full, behavior_coverage=coverage, progress=progress
        )
    except SimulationError as exc:
        print(str(exc), file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    if session.errors:
        for d in session.errors:
            print(d.render(), file=sys.stderr)
        return EXIT_USAGE
    if not session.specs:
        print(
            f"no specs found under {', '.join(targets)} (*.spec.yaml files, or behavior "
            "files with an expect: block)",
            file=sys.stderr,
        )
        return EXIT_USAGE
    coverages = None
    if coverage:
        behavior_of = {s.file: s.behavior_file for s in session.specs}
        coverages = bc.behavior_coverage(session.records, behavior_of.__getitem__)
    if junit:
        from .junit import junit_xml

        write_atomic(junit, junit_xml(session.verdicts, session.counterexamples))
    if as_json:
        payload = to_json(session.verdicts, session.counterexamples)
        if coverages is not None:
            payload["coverage"] = [c.to_json() for c in coverages]
        print(json.dumps(payload, indent=2))
    else:
        rendered = render(
            session.verdicts,
            counterexamples=session.counterexamples,
            coverage=bc.render(coverages) if coverages is not None else None,
        )
        for item in rendered:
            console.print(item)
    return EXIT_OK if session.passed else EXIT_FAILED
