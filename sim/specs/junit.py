"""JUnit XML for CI systems: one testsuite per spec file, one testcase per expectation."""

from __future__ import annotations

import xml.etree.ElementTree as ET

from .report import figure
from .runner import Verdict


def junit_xml(verdicts: list[Verdict], counterexamples: dict) -> str:
    root = ET.Element("testsuites", name="roombactl test")
    suites: dict[str, ET.Element] = {}
    totals = {"tests": 0, "failures": 0}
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
            classname=v.spec.file.replace("/", ".").removesuffix(".yaml"),
            file=v.spec.file,
            line=str(v.exp.line),
        )
        if not v.passed:
            suite.set("failures", str(int(suite.get("failures")) + 1))
            totals["failures"] += 1
            failure = ET.SubElement(case, "failure", message=f"{v.exp.name}: {figure(v)}")
            lines = [figure(v)]
            for cx in counterexamples.get(id(v), []):
                lines += [f"seed {cx.seed}: {cx.message}", f"replay: {cx.trace_command}"]
            failure.text = "\n".join(lines)
        else:
            ET.SubElement(case, "system-out").text = figure(v)
    root.set("tests", str(totals["tests"]))
    root.set("failures", str(totals["failures"]))
    ET.indent(root)
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
