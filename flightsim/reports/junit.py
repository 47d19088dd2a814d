"""JUnit XML of a batch run: one ``<testcase>`` per case, valid against the common (Jenkins) schema.

Like pytest's ``--junitxml``: a ``<testsuites>`` root holding one ``<testsuite name="flightsim">``;
each case a ``<testcase classname="<model>" name="<case>" time=...>``. A failed
``expect:`` check is a ``<failure>`` whose message gives the key, the value got, the expected
value or bounds, the tolerance and by how much it missed; a model's own verdict (a spec not met)
is a ``<failure type="study">``; an INVALID case (bad input) and an ERROR (numerical failure)
are an ``<error>``; a case ``--fail-fast`` never ran is ``<skipped>``. The case file and the
case's one-line answer are its ``<system-out>`` (the schema has no ``file`` attribute).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from datetime import UTC, datetime
from pathlib import Path

from flightsim.output import atomic_write
from flightsim.reports import check_message, number

STATUS_COUNT = {"failed": "failures", "invalid": "errors", "error": "errors", "skipped": "skipped"}


def document(index: dict, *, timestamp: datetime | None = None) -> ET.Element:
    """The ``<testsuites>`` element of ``index`` (:func:`flightsim.suite.index`)."""
    cases = index["cases"]
    counts = {"tests": len(cases), "failures": 0, "errors": 0, "skipped": 0}
    for case in cases:
        if case["status"] in STATUS_COUNT:
            counts[STATUS_COUNT[case["status"]]] += 1
    time_s = f"{index['wall_time_s']:.3f}"
    totals = {k: str(counts[k]) for k in ("tests", "failures", "errors")}  # the schema has no `skipped` here
    root = ET.Element("testsuites", name="flightsim", time=time_s, **totals)
    stamp = (timestamp or datetime.now(UTC)).replace(microsecond=0, tzinfo=None).isoformat()
    suite = ET.SubElement(
        root, "testsuite", name="flightsim", **{k: str(v) for k, v in counts.items()}, time=time_s
    )
    suite.set("timestamp", stamp)
    for case in cases:
        _testcase(suite, case)
    return root


def _testcase(suite: ET.Element, case: dict) -> None:
    element = ET.SubElement(
        suite,
        "testcase",
        classname=case["model"] or "invalid",
        name=case["name"],
        time=f"{case['wall_time_s']:.3f}",
    )
    status = case["status"]
    if status in ("invalid", "error"):
        kind = "InvalidCase" if status == "invalid" else "NumericalFailure"
        ET.SubElement(element, "error", message=case["error"] or "", type=kind).text = case["error"]
    elif status == "skipped":
        ET.SubElement(element, "skipped", message=case["line"])
    for failure in case["study_failures"]:
        ET.SubElement(element, "failure", message=failure, type="study").text = failure
    for check in case["checks"]:
        if not check["passed"]:
            body = "\n".join(f"{k}: {number(check[k])}" for k in check if k != "passed")
            ET.SubElement(element, "failure", message=check_message(check), type="expect").text = body
    answer = f"\n{case['line']}" if case["line"] and status != "skipped" else ""
    ET.SubElement(element, "system-out").text = f"file: {case['file']}{answer}"


def write(path: Path, index: dict) -> Path:
    """Write the JUnit XML of ``index`` to ``path``, atomically, making its folders (as pytest's
    ``--junitxml`` does)."""
    root = document(index)
    ET.indent(root)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    atomic_write(Path(path), ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n")
    return Path(path)
