"""Reports of a batch run for CI systems, each written from the plain data of ``index.json``.

* :mod:`.junit` — JUnit XML (``flightsim run --junit FILE``), what Jenkins, GitLab and GitHub
  test reporters read;
* :mod:`.github` — GitHub Actions: one ``::error`` annotation per failed check, on its line of
  the case file, and a Markdown table for the job's step summary;
* :mod:`.html` — ``report.html``, one self-contained page of every case, check and figure.

They know nothing of models, cases or studies: a check is its ``index.json`` entry (``key``,
``got``, ``expected`` or ``min``/``max``, ``tol``, ``passed``, ``excess``, ``line``).
"""

from __future__ import annotations


def check_message(check: dict) -> str:
    """``t_touchdown_s: got 514.4, expected 515.549 ± 0.1 (missed by 1.004)`` for a failed check."""
    got = number(check.get("got"))
    if "min" in check:
        low, high = check["min"], check["max"]
        wanted = (
            f"[{number(low) if low is not None else '-inf'}, {number(high) if high is not None else 'inf'}]"
        )
        expected = f"expected within {wanted}"
    elif check.get("tol") is not None:
        expected = f"expected {number(check['expected'])} ± {number(check['tol'])}"
    else:
        expected = f"expected {number(check.get('expected'))}"
    excess = check.get("excess")
    missed = f" (missed by {excess:.4g})" if isinstance(excess, float | int) and excess else ""
    return f"{check['key']}: got {got}, {expected}{missed}"


def number(x: object) -> str:
    import json

    if isinstance(x, float):
        return f"{x:.10g}"
    return json.dumps(x)
