"""Ensemble statistics (flightsim/analysis/ensemble.py): Wilson intervals and percentiles."""

from __future__ import annotations

import numpy as np
import pytest

from flightsim.analysis import ensemble


def test_wilson_interval_known_values():
    none = ensemble.probability(np.zeros(10, dtype=bool))
    assert none["value"] == 0 and none["ci95_low"] == 0
    assert none["ci95_high"] == pytest.approx(0.2775, abs=1e-4)
    half = ensemble.probability(np.array([True, False] * 50))
    assert half["ci95_low"] == pytest.approx(0.4038, abs=1e-4) and half["ci95_high"] == pytest.approx(
        0.5962, abs=1e-4
    )


def test_distribution_skips_missing_values():
    summary = ensemble.distribution(np.array([1.0, 2.0, np.nan, 3.0]))
    assert summary["n"] == 3 and summary["n_missing"] == 1 and summary["p50"] == 2.0
