"""The glider's right-hand side against hand-computed derivatives; the analytic best glide."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from flightsim.integrate import per_case
from flightsim.models.glider import equations as model
from flightsim.schema import Invalid
from tests.references import ref

P = model.GliderParams()


def test_rhs_matches_hand_computation():
    vx, vh = 50.0, -4.0
    v2, gamma = vx**2 + vh**2, math.atan(vh / vx)
    cd = 0.035 + 0.04681 * 0.81
    expected = [
        0.0153 * v2 * (-cd * math.cos(gamma) - 0.9 * math.sin(gamma)),
        0.0153 * v2 * (0.9 * math.cos(gamma) - cd * math.sin(gamma)) - 32.17,
        vh,
        vx,
    ]
    assert model.rhs(0.0, np.array([vx, vh, 1000.0, 5.0]), P) == pytest.approx(expected, rel=1e-14)


def test_rhs_broadcasts_over_cases_and_parameter_arrays():
    y = np.array([[51.0, 40.0, 20.0], [0.0, -3.0, 1.0], [2000.0, 900.0, 5.0], [0.0, 10.0, 7.0]])
    cl = np.array([0.9, 0.6, 2.0])
    stacked = model.rhs(0.0, y, per_case(P, cl=cl))
    assert stacked.shape == (4, 3)
    for j in range(3):
        single = model.rhs(0.0, y[:, j], dataclasses.replace(P, cl=float(cl[j])))
        assert stacked[:, j] == pytest.approx(single, rel=1e-15)


@pytest.mark.parametrize(
    "params, y",
    [
        (P, np.array([51.0, -3.0, 900.0, 10.0])),  # one case
        (
            per_case(P, cl=[0.9, 0.6, 2.0]),
            np.array([[51.0, 40.0, 20.0], [0.0, -3.0, 1.0], [9.0] * 3, [0.0] * 3]),
        ),
        (per_case(P, cd0=[0.02, 0.05]), np.array([[51.0, 30.0], [-1.0, -7.0], [5.0, 6.0], [1.0, 2.0]])),
        (P, np.array([[51.0, 30.0], [-1.0, -7.0], [5.0, 6.0], [1.0, 2.0]])),  # cases sharing every parameter
    ],
)
def test_bound_rhs_is_rhs_to_the_last_bit(params, y):
    """``rhs.bind(p)`` works CD out once (the batch solver's shortcut): nothing else may change."""
    np.testing.assert_array_equal(model.rhs.bind(params)(0.0, y), model.rhs(0.0, y, params))
    vx, vh = y[0], y[1]  # the source's form, term by term: -CD Vx - CL Vh and CL Vx - CD Vh
    cd = params.cd0 + params.k_induced * params.cl**2
    k_v = params.k_aero_per_ft * np.sqrt(vx * vx + vh * vh)
    np.testing.assert_array_equal(
        model.rhs(0.0, y, params)[:2],
        [k_v * (-cd * vx - params.cl * vh), k_v * (params.cl * vx - cd * vh) - params.g_ftps2],
    )


def test_per_case_values_are_validated():
    with pytest.raises(Invalid, match="`cl` must be <= 3"):
        per_case(P, cl=[0.5, 4.0])


def test_atan2_matches_the_sources_arctan_where_vx_is_positive():
    y = np.array([30.0, -2.0, 1.0, 0.0])
    assert model.flight_path_angle(y) == pytest.approx(math.atan(-2.0 / 30.0), rel=1e-15)


def test_analytic_best_glide_is_the_maximum_of_cl_over_cd():
    cl_star, ld_max = model.best_glide(P)
    cl = np.linspace(0.2, 2.0, 200001)
    ratio = cl / (P.cd0 + P.k_induced * cl**2)
    assert cl_star == pytest.approx(cl[np.argmax(ratio)], abs=1e-4)
    assert ld_max == pytest.approx(ratio.max(), rel=1e-10)
    assert cl_star == ref("glider.sweep.analytic_best_cl").approx()
    assert ld_max == ref("glider.sweep.analytic_max_glide_ratio").approx()
