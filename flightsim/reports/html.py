"""``DIR/report.html``: one static page of a batch run that needs no network.

The tally, a table of the cases (status, model, checks passed, time), then a section per case:
its answer sentence, every check's numbers (got, expected or bounds, tolerance, excess) and its
figures as thumbnails linking to the PNGs in the case's folder (relative links, so the folder
can be archived or served as it is). The style sheet is inline; the page has no script.
"""

from __future__ import annotations

import html
from pathlib import Path
from urllib.parse import quote

from flightsim.output import atomic_write

WORD = {"passed": "PASS", "failed": "FAIL", "invalid": "INVALID", "error": "ERROR", "skipped": "SKIP"}

STYLE = """
body { font: 14px/1.4 system-ui, sans-serif; margin: 2em; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1em; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.6em; text-align: left; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
.passed { color: #176117; } .failed, .invalid, .error { color: #a11; font-weight: bold; }
.skipped { color: #777; }
figure { display: inline-block; margin: 0 1em 1em 0; }
figure img { width: 240px; border: 1px solid #ccc; }
"""


def _e(x: object) -> str:
    return html.escape("" if x is None else str(x))


def _num(x: object) -> str:
    if x is None:
        return ""
    return f"{x:.10g}" if isinstance(x, float) else _e(x)


def page(index: dict) -> str:
    """The page of ``index`` (:func:`flightsim.suite.index`)."""
    cases = index["cases"]
    rows = [
        f'<tr id="row-{_e(c["name"])}"><td><a href="#case-{_e(c["name"])}">{_e(c["name"])}</a></td>'
        f'<td>{_e(c["model"])}</td><td class="{c["status"]}">{WORD[c["status"]]}</td>'
        f'<td class="num">{sum(k["passed"] for k in c["checks"])}/{len(c["checks"])}</td>'
        f'<td class="num">{c["wall_time_s"]:.2f}</td></tr>'
        for c in cases
    ]
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>flightsim run: {index['n_passed']}/{index['n_cases']} cases passed</title>",
        f"<style>{STYLE}</style></head><body>",
        f'<h1>flightsim run</h1><p id="tally">{index["n_passed"]}/{index["n_cases"]} cases passed '
        f"(flightsim {_e(index['flightsim_version'])})</p>",
        '<table id="cases"><thead><tr><th>case</th><th>model</th><th>status</th><th>checks</th>'
        "<th>time (s)</th></tr></thead><tbody>",
        *rows,
        "</tbody></table>",
        *(_section(c) for c in cases),
        "</body></html>",
    ]
    return "\n".join(parts) + "\n"


def _section(case: dict) -> str:
    name = case["name"]
    out = [
        f'<section id="case-{_e(name)}"><h2>{_e(name)} <span class="{case["status"]}">'
        f"{WORD[case['status']]}</span></h2>",
        f'<p>{_e(case["file"])}</p><p class="answer">{_e(case["line"])}</p>',
    ]
    out += [f'<p class="failed">{_e(f)}</p>' for f in case["study_failures"]]
    if case["checks"]:
        out.append(
            '<table class="checks"><thead><tr><th>check</th><th>got</th><th>expected</th><th>min</th>'
            "<th>max</th><th>tol</th><th>excess</th><th>verdict</th></tr></thead><tbody>"
        )
        for c in case["checks"]:
            cells = [c.get(k) for k in ("got", "expected", "min", "max", "tol", "excess")]
            verdict = "passed" if c["passed"] else "failed"
            out.append(
                f"<tr><td><code>{_e(c['key'])}</code></td>"
                + "".join(f'<td class="num">{_num(x)}</td>' for x in cells)
                + f'<td class="{verdict}">{"pass" if c["passed"] else "FAIL"}</td></tr>'
            )
        out.append("</tbody></table>")
    folder = quote(Path(case["out_dir"]).name) if case["out_dir"] else ""
    for file in case.get("files", []):
        if file.endswith(".png"):
            href = f"{folder}/{quote(file)}"
            out.append(
                f'<figure><a href="{href}"><img src="{href}" alt="{_e(name)}: {_e(file)}"></a>'
                f"<figcaption>{_e(file)}</figcaption></figure>"
            )
    out.append("</section>")
    return "\n".join(out)


def write(out_root: Path, index: dict) -> Path:
    """Write ``out_root/report.html``, atomically."""
    path = Path(out_root) / "report.html"
    atomic_write(path, page(index).encode("utf-8"))
    return path
