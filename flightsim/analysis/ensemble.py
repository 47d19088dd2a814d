"""Statistics of many cases: a sweep's extremes, a dispersion's percentiles and probabilities."""

from __future__ import annotations

import math

import numpy as np

PERCENTILES = (1, 5, 25, 50, 75, 95, 99)
EXTREMES_KEYS = ("n_missing", "min.value", "max.value")
"""The keys of :func:`extremes` (and ``min.at.<input>``, ``max.at.<input>``)."""
DISTRIBUTION_KEYS = ("n", "n_missing", *(f"p{p}" for p in PERCENTILES), "mean", "std", "min", "max")
"""The keys of :func:`distribution`."""
PROBABILITY_KEYS = ("value", "n", "count", "ci95_low", "ci95_high")
"""The keys of :func:`probability`."""
Z_95 = 1.959963984540054  # two-sided 95 % normal quantile


def extremes(values: np.ndarray, inputs: dict[str, np.ndarray]) -> dict:
    """Smallest and largest of ``values`` and the inputs where they occur (NaN cases skipped)."""
    valid = ~np.isnan(values)
    if not valid.any():
        return {"min": None, "max": None, "n_missing": int(values.size)}
    out = {"n_missing": int(np.sum(~valid))}
    for name, pick in (("min", np.nanargmin), ("max", np.nanargmax)):
        i = int(pick(values))
        out[name] = {"value": float(values[i]), "at": {key: float(v[i]) for key, v in inputs.items()}}
    return out


def distribution(values: np.ndarray) -> dict:
    """Percentiles, mean, standard deviation and range of ``values``; NaN cases counted apart."""
    valid = values[~np.isnan(values)]
    summary = {"n": int(valid.size), "n_missing": int(values.size - valid.size)}
    if not valid.size:
        return summary
    for p, v in zip(PERCENTILES, np.percentile(valid, PERCENTILES), strict=True):
        summary[f"p{p}"] = float(v)
    summary.update(
        mean=float(valid.mean()),
        std=float(valid.std(ddof=1)) if valid.size > 1 else 0.0,
        min=float(valid.min()),
        max=float(valid.max()),
    )
    return summary


def probability(hits: np.ndarray) -> dict:
    """Share of True in ``hits`` with its 95 % Wilson score interval."""
    n, k = hits.size, int(np.sum(hits))
    p = k / n
    centre = (p + Z_95**2 / (2 * n)) / (1 + Z_95**2 / n)
    half = Z_95 * math.sqrt(p * (1 - p) / n + Z_95**2 / (4 * n * n)) / (1 + Z_95**2 / n)
    return {
        "value": p,
        "n": n,
        "count": k,
        "ci95_low": max(0.0, centre - half),
        "ci95_high": min(1.0, centre + half),
    }
