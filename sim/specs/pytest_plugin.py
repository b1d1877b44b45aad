"""pytest plugin (entry point ``pytest11``): ``pytest`` collects ``*.spec.yaml`` files and
behavior files' ``expect:`` blocks, one test item per expectation. A file's runs are made
once, when its first item runs, and serve all its items; a failing item shows the
counterexample and its replay command."""

from __future__ import annotations

import os

import pytest
from roombactl.engine.errors import BehaviorFileError

from .collect import collected


def pytest_collect_file(parent, file_path):
    """The files ``roombactl test`` takes (collect.collected): a file named on the
    command line by the named rule, else pytest would stop the session at it, "not
    found"."""
    if collected(file_path, named=parent.session.isinitpath(file_path)):
        return SpecFile.from_parent(parent, path=file_path)
    return None


class SpecFailure(Exception):
    """An expectation does not hold; its text is the report's."""


class SpecFile(pytest.File):
    def collect(self):
        from .validate import cached_spec

        # By its path from here, as the files it names are (a spec's behavior, its parts)
        # and as `roombactl test` names it: not pytest's absolute one.
        self.spec = cached_spec(os.path.relpath(self.path))  # (the one its runs here use)
        self._session = None
        for exp in self.spec.expectations:
            yield SpecItem.from_parent(self, name=exp.name, exp=exp)

    def session_results(self):
        if self._session is None:
            from .session import Session, run_specs

            self._session = run_specs(Session([self.spec]))
        return self._session

    def repr_failure(self, excinfo):
        if isinstance(excinfo.value, BehaviorFileError):
            return str(excinfo.value)
        return super().repr_failure(excinfo)


class SpecItem(pytest.Item):
    def __init__(self, *, exp, **kwargs) -> None:
        super().__init__(**kwargs)
        self.exp = exp

    def runtest(self) -> None:
        from .report import figure

        session = self.parent.session_results()
        verdict = next(v for v in session.verdicts if v.exp.index == self.exp.index)
        if verdict.passed:
            return
        lines = [f"{self.exp.name}: {figure(verdict)}"]
        for cx in session.counterexamples.get(id(verdict), []):
            lines.append(f"seed {cx.seed}: {cx.message}")
            lines.append(f"replay: {cx.trace_command}")
            lines.append(f"see it: {cx.plot_command}")
        raise SpecFailure("\n".join(lines))

    def repr_failure(self, excinfo, style=None):
        if isinstance(excinfo.value, SpecFailure):
            return str(excinfo.value)
        return super().repr_failure(excinfo)

    def reportinfo(self):
        return self.path, self.exp.line - 1, f"spec: {self.exp.name}"
