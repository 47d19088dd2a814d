"""The matrix exponential against scipy's (flightsim/analysis/expm.py)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from flightsim.analysis.expm import expm
from flightsim.models.autopilot.equations import closed_loop
from tests.models.autopilot.loops import GAINS, IDS, PLANT


@pytest.mark.parametrize("g", GAINS, ids=IDS)
def test_matrix_exponential_agrees_with_scipy(g):
    m = closed_loop(PLANT, g).augmented()
    for t in (1e-4, 0.01, 0.7, 13.0):
        expected = scipy.linalg.expm(m * t)
        assert expm(m * t) == pytest.approx(expected, rel=1e-11, abs=1e-12 * np.abs(expected).max())
