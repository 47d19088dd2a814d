"""Ensemble statistics (flightsim/analysis/ensemble.py): Wilson intervals and percentiles."""

from __future__ import annotations

import numpy as np

from flightsim.analysis import ensemble
from tests.references import ref


def test_wilson_interval_known_values():
    none = ensemble.probability(np.zeros(10, dtype=bool))
    assert none["value"] == 0 and none["ci95_low"] == 0
    assert none["ci95_high"] == ref("ensemble.wilson.none_of_10.ci95_high").approx()
    half = ensemble.probability(np.array([True, False] * 50))
    assert half["ci95_low"] == ref("ensemble.wilson.half_of_100.ci95_low").approx()
    assert half["ci95_high"] == ref("ensemble.wilson.half_of_100.ci95_high").approx()


def test_distribution_skips_missing_values():
    summary = ensemble.distribution(np.array([1.0, 2.0, np.nan, 3.0]))
    assert summary["n"] == 3 and summary["n_missing"] == 1 and summary["p50"] == 2.0
