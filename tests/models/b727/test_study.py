"""B727 flights: trim stays trim, symmetry, converged tolerances, a clear stop at the Euler singularity."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from flightsim.cases import Simulation
from flightsim.errors import IntegrationError
from flightsim.models.b727 import equations as model
from flightsim.models.b727 import study as sixdof
from tests.models.b727.flights import TRIM, P, fly, initial_state


def test_trim_stays_exactly_at_trim():
    run = fly(TRIM, 600.0, 10.0, rtol=1e-8, atol=1e-8)
    angular = [model.STATES[i].column for i in range(model.X)]
    for name in angular:
        assert np.all(run[name] == 0.0), name
    assert np.all(run["y_ft"] == 0.0)
    assert np.all(run["h_ft"] == P.h0_ft)
    assert run["x_ft"] == pytest.approx(P.u0_ftps * run.t, rel=1e-13)


def test_a_pure_longitudinal_case_leaves_every_lateral_state_at_zero():
    y0 = TRIM.copy()
    y0[[model.U, model.ALPHA, model.Q, model.THETA]] = [5.0, 0.1, -0.02, 0.05]
    run = fly(y0, 60.0, 0.1, rtol=1e-8, atol=1e-8)
    for name in ("p_radps", "r_radps", "beta_rad", "phi_rad", "psi_rad", "y_ft"):
        assert np.all(run[name] == 0.0), name
    assert np.ptp(run["alpha_rad"]) > 0.1  # and the longitudinal motion did happen


def test_mirror_symmetry_of_a_sideslip():
    y0 = TRIM.copy()
    y0[model.BETA] = 0.1
    mirrored = y0.copy()
    mirrored[model.BETA] = -0.1
    right, left = fly(y0, 60.0, 0.1, rtol=1e-8, atol=1e-8), fly(mirrored, 60.0, 0.1, rtol=1e-8, atol=1e-8)
    flips = {"beta_rad", "p_radps", "r_radps", "phi_rad", "psi_rad", "y_ft"}
    for name in right.names:
        sign = -1.0 if name in flips else 1.0
        scale = max(np.max(np.abs(right[name])), 1e-300)
        assert np.max(np.abs(left[name] - sign * right[name])) <= 1e-12 * scale, name
    assert np.max(np.abs(right["y_ft"])) > 100.0  # the flipped states really moved


def test_default_tolerances_are_converged_against_dop853_at_1e_12():
    y0 = TRIM.copy()
    y0[[model.ALPHA, model.BETA]] = 0.1
    defaults = Simulation(t_final=100.0, output_step=0.5)
    ours = sixdof.fly(P, initial_state(y0), model.NO_INPUTS, defaults)
    tight = dataclasses.replace(defaults, method="DOP853", rtol=1e-12, atol=1e-12)
    ref = sixdof.fly(P, initial_state(y0), model.NO_INPUTS, tight)
    for name in ("x_ft", "y_ft", "h_ft", "psi_rad", "u_ftps", "theta_rad"):
        assert ours.final[name] == pytest.approx(ref.final[name], rel=1e-6), name


def test_a_run_that_pitches_to_the_singularity_stops_with_a_clear_error():
    y0 = TRIM.copy()
    y0[model.THETA], y0[model.Q] = 1.0, 3.0
    with pytest.raises(IntegrationError, match=r"pitch angle reached 89 deg at t = 0\.19\d* s.*singular"):
        fly(y0, 20.0, 0.1)
