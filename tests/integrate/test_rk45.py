"""The vectorised Dormand-Prince pieces (flightsim/integrate/rk45.py) against exact answers and scipy."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flightsim.integrate import per_case, take
from flightsim.integrate import rk45 as dopri
from flightsim.models.glider import equations as model

P = model.GliderParams()


def test_find_roots_to_machine_precision():
    # The continuous extension of a step holding y(x) = x (x the fraction of the step).
    n = 3
    t_old, h, y_old = np.array([0.0, 10.0, 100.0]), np.array([2.0, 1.0, 0.5]), np.zeros((1, n))
    Q = np.zeros((4, 1, n))
    Q[0] = 1.0 / h

    def g(t, y):
        return y[0] ** 2 - 0.5

    roots = dopri.find_roots(g, Q, t_old, h, y_old, g(t_old, y_old), np.full(n, 0.5))
    assert roots == pytest.approx(t_old + h * math.sqrt(0.5), rel=4 * np.finfo(float).eps)


def test_initial_step_is_scipys():
    from scipy.integrate._ivp.common import select_initial_step

    y0 = np.array([[51.0, 30.0], [0.0, -2.0], [2000.0, 100.0], [0.0, 5.0]])
    p = per_case(P, cl=[0.9, 0.4])
    f0 = model.rhs(0.0, y0, p)
    ours = dopri.initial_step(
        lambda t, y: model.rhs(t, y, p), np.zeros(2), y0, f0, np.full(2, 3600.0), math.inf, 1e-8, 1e-8
    )
    for i in range(2):
        p_i = take(p, np.array([i]), 2, squeeze=True)
        ref = select_initial_step(
            lambda t, y, p_i=p_i: model.rhs(t, y, p_i),
            0.0,
            y0[:, i],
            3600.0,
            math.inf,
            f0[:, i],
            1,
            4,
            1e-8,
            1e-8,
        )
        assert ours[i] == pytest.approx(ref, rel=1e-14)
