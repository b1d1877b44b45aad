"""``roombactl test``: behavior specifications checked over many seeds.

Pipeline: validate (load and check specs) -> runner (plan runs, check expectations in
the run loop) -> report (text, JSON, JUnit, counterexamples, behavior coverage).
"""

from pathlib import Path

SPEC_SUFFIXES = (".spec.yaml", ".spec.yml")


def is_spec_file(path: str) -> bool:
    """Whether ``path`` is named like a spec file (``*.spec.yaml``, ``*.spec.yml``): cheap,
    so that ``validate`` imports the spec checker only for files that need it."""
    return Path(path).name.endswith(SPEC_SUFFIXES)
