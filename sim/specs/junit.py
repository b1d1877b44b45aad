"""JUnit XML for CI systems: one testsuite per spec file, one testcase per expectation; for
invalid specs (nothing runs then), one testsuite per invalid spec holding an ``<error>``."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence

from roombactl.engine.errors import Diagnostic

from .report import errored, figure
from .runner import Verdict

ROOT_NAME = "roombactl test"


def junit_xml(verdicts: list[Verdict], counterexamples: dict) -> str:
    root = ET.Element("testsuites", name=ROOT_NAME)
    suites: dict[str, ET.Element] = {}
    totals = {"tests": 0, "failures": 0, "errors": 0}
    for v in verdicts:
        suite = suites.get(v.spec.file)
        if suite is None:
            suite = suites[v.spec.file] = ET.SubElement(
                root, "testsuite", name=v.spec.file, tests="0", failures="0", errors="0"
            )
        suite.set("tests", str(int(suite.get("tests")) + 1))
        totals["tests"] += 1
        case = ET.SubElement(
            suite,
            "testcase",
            name=v.exp.name,
            classname=_classname(v.spec.file),
            file=v.spec.file,
            line=str(v.exp.line),
        )
        if not v.passed:
            # An expression that failed at run time is an <error> (the spec's mistake, as
            # a test that raised), a property that does not hold a <failure>.
            kind = "errors" if errored(v) else "failures"
            suite.set(kind, str(int(suite.get(kind)) + 1))
            totals[kind] += 1
            failure = ET.SubElement(case, kind[:-1], message=f"{v.exp.name}: {figure(v)}")
            if errored(v):
                failure.set("type", "run-time error")
            lines = [figure(v)]
            for cx in counterexamples.get(id(v), []):
                lines += [f"seed {cx.seed}: {cx.message}", f"replay: {cx.trace_command}"]
            failure.text = "\n".join(lines)
        else:
            ET.SubElement(case, "system-out").text = figure(v)
    root.set("tests", str(totals["tests"]))
    root.set("failures", str(totals["failures"]))
    root.set("errors", str(totals["errors"]))
    return _document(root)


def junit_invalid(invalid: Mapping[str, Sequence[Diagnostic]]) -> str:
    """Invalid specs, as a CI system reads a test file that does not load (pytest's
    collection error): per spec file a testsuite with one testcase named after the file,
    whose ``<error>`` holds its diagnostics, one line each as the report prints them."""
    root = ET.Element("testsuites", name=ROOT_NAME, tests=str(len(invalid)), failures="0")
    root.set("errors", str(len(invalid)))
    for file, found in invalid.items():
        suite = ET.SubElement(root, "testsuite", name=file, tests="1", failures="0", errors="1")
        case = ET.SubElement(suite, "testcase", name=file, classname=_classname(file), file=file)
        n = len(found)
        error = ET.SubElement(
            case, "error", message=f"invalid spec: {n} error{'s' * (n != 1)}", type="invalid spec"
        )
        error.text = "\n".join(d.render() for d in found)
    return _document(root)


def _classname(file: str) -> str:
    return file.replace("/", ".").removesuffix(".yaml")


def _document(root: ET.Element) -> str:
    ET.indent(root)
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
