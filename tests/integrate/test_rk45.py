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


def _scipys_factor(error_norm: float, rejected_before: bool) -> float:
    """The factor of scipy's ``RK45._step_impl``, case by case as it writes it."""
    if error_norm < 1:
        if error_norm == 0:
            factor = dopri.MAX_FACTOR
        else:
            factor = min(dopri.MAX_FACTOR, dopri.SAFETY * error_norm**dopri.ERROR_EXPONENT)
        return min(1.0, factor) if rejected_before else factor
    return max(dopri.MIN_FACTOR, dopri.SAFETY * error_norm**dopri.ERROR_EXPONENT)


def test_step_factor_is_scipys_at_every_edge():
    # Zero (the largest growth), the caps' crossings (0.9 x^-0.2 = 10 and = 1), just below and
    # at 1 (accept/reject), the floor's crossing (0.9 x^-0.2 = 0.2), huge and inf norms. (Not
    # NaN: a batch ends a case whose error is not finite, where scipy would shrink its step.)
    norms = [0.0, 5e-324, 1e-300, 1e-6, 0.9**5 / 1e5, 0.5, 0.9**5, 1 - 2**-53, 1.0, 1.5, 0.9**5 / 0.2**5, 1e4]
    norms += [1e300, math.inf]
    for rejected in (False, True):
        with np.errstate(divide="ignore"):
            ours = dopri.step_factor(np.array(norms), np.full(len(norms), rejected))
        expected = np.array([_scipys_factor(x, rejected) for x in norms])
        np.testing.assert_array_equal(ours, expected)  # to the last bit
