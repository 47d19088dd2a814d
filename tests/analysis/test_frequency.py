"""Stability margins of a loop transfer function (flightsim/analysis/frequency.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flightsim.analysis import frequency


def test_margins_known_answer_and_infinite_gain_margin():
    """L = 2 / (s + 1): |L| = 1 at w = sqrt(3), phase -60 deg; the phase never reaches -180."""
    m = frequency.margins(np.array([2.0]), np.array([1.0, 1.0]))
    assert m.gain_margin_db is None and m.phase_crossover_radps is None
    assert m.gain_crossover_radps == pytest.approx(math.sqrt(3), rel=1e-13)
    assert m.phase_margin_deg == pytest.approx(120.0, rel=1e-12)
