"""GitHub Actions: workflow-command annotations and the job's step summary.

Used only when the environment has ``GITHUB_ACTIONS=true`` (:func:`active`): one
``::error file=PATH,line=N,title=...::MESSAGE`` line per failed check, on the line of its key
in the case file, one per model verdict, INVALID or ERROR case (on the file's first line); and,
when ``GITHUB_STEP_SUMMARY`` names a file, a Markdown table of the cases and of the failed
checks appended to it. See GitHub's "Workflow commands" for the escaping rules followed here.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from pathlib import Path

from flightsim.reports import check_message

WORD = {"passed": "PASS", "failed": "FAIL", "invalid": "INVALID", "error": "ERROR", "skipped": "SKIP"}


def active(environ: Mapping[str, str]) -> bool:
    return environ.get("GITHUB_ACTIONS") == "true"


def _data(text: str) -> str:
    return text.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")


def _property(text: str) -> str:
    return _data(text).replace(":", "%3A").replace(",", "%2C")


def annotation(file: str, line: int | None, title: str, message: str) -> str:
    where = f"file={_property(file)}" + (f",line={line}" if line else "")
    return f"::error {where},title={_property(title)}::{_data(message)}"


def annotations(index: dict) -> Iterator[str]:
    """The ``::error`` lines of every failure in ``index`` (:func:`flightsim.suite.index`)."""
    for case in index["cases"]:
        name, file = case["name"], case["file"]
        if case["status"] in ("invalid", "error"):
            yield annotation(file, 1, f"{WORD[case['status']]} {name}", case["error"] or "")
        for failure in case["study_failures"]:
            yield annotation(file, 1, f"FAIL {name}", failure)
        for check in case["checks"]:
            if not check["passed"]:
                yield annotation(
                    file, check.get("line"), f"FAIL {name}: {check['key']}", check_message(check)
                )


def _cell(text: object) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def summary(index: dict) -> str:
    """The step summary: the tally, a table of the cases, then a table of the failed checks."""
    cases = index["cases"]
    out = [
        "## flightsim run",
        "",
        f"{index['n_passed']}/{index['n_cases']} cases passed",
        "",
        "| case | model | status | checks | time (s) |",
        "|---|---|---|---|---|",
    ]
    for case in cases:
        checks = case["checks"]
        tally = f"{sum(c['passed'] for c in checks)}/{len(checks)}" if checks else ""
        out.append(
            f"| {_cell(case['name'])} | {_cell(case['model'] or '')} | {WORD[case['status']]} | {tally} "
            f"| {case['wall_time_s']:.2f} |"
        )
    failed = [(case, c) for case in cases for c in case["checks"] if not c["passed"]]
    others = [(case, f) for case in cases for f in [*case["study_failures"], *[case["error"] or ""][:1]] if f]
    if failed or others:
        out += ["", "### Failures", "", "| case | where | what |", "|---|---|---|"]
        for case, check in failed:
            where = f"{case['file']}:{check.get('line') or 1}"
            out.append(f"| {_cell(case['name'])} | `{_cell(where)}` | {_cell(check_message(check))} |")
        for case, text in others:
            out.append(f"| {_cell(case['name'])} | `{_cell(case['file'])}` | {_cell(text)} |")
    return "\n".join(out) + "\n"


def append_summary(path: Path, index: dict) -> None:
    """Append :func:`summary` to the step-summary file (GitHub collects what each step appends)."""
    with open(path, "a", encoding="utf-8") as handle:
        handle.write(summary(index))
