"""Glider flights and CL sweeps: steady glide h·L/D, convergence, the source's answer, the CL optimum."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

from flightsim.cases import Simulation
from flightsim.models.glider import equations as model
from flightsim.models.glider import study as glide
from tests.references import ref

P = model.GliderParams()
Y0 = model.GliderInitial()
DEFAULTS = Simulation(t_final=3600.0, output_step=0.1)


@pytest.mark.parametrize("cl", [0.5, 0.9, 1.4])
def test_steady_glide_range_is_height_times_lift_to_drag(cl):
    p = dataclasses.replace(P, cl=cl)
    v, gamma = model.equilibrium_glide(p)
    start = model.GliderInitial(vx_ftps=v * math.cos(gamma), vh_ftps=v * math.sin(gamma), h_ft=2000.0)
    run = glide.fly(p, start, DEFAULTS)
    flight = glide.Flight.of(run, p)
    assert flight.x_touchdown_ft == pytest.approx(2000.0 * cl / p.cd, rel=1e-7)
    assert flight.t_touchdown_s == pytest.approx(2000.0 / (-v * math.sin(gamma)), rel=1e-7)
    assert np.ptp(model.speed(run.y)) < 1e-5 * v  # it stays on the equilibrium glide


def test_default_tolerances_are_converged_against_dop853_at_1e_12():
    ours = glide.Flight.of(glide.fly(P, Y0, DEFAULTS), P)
    tight = dataclasses.replace(DEFAULTS, method="DOP853", rtol=1e-12, atol=1e-12)
    ref = glide.Flight.of(glide.fly(P, Y0, tight), P)
    for key in ("t_at_land_distance_s", "t_touchdown_s", "x_touchdown_ft"):
        assert getattr(ours, key) == pytest.approx(getattr(ref, key), rel=1e-6), key


def test_event_times_converge_as_tolerance_tightens():
    tight = dataclasses.replace(DEFAULTS, method="DOP853", rtol=1e-13, atol=1e-13)
    ref = glide.Flight.of(glide.fly(P, Y0, tight), P).t_touchdown_s
    errors = []
    for tol in (1e-4, 1e-6, 1e-8, 1e-10):
        run = glide.fly(P, Y0, dataclasses.replace(DEFAULTS, rtol=tol, atol=tol))
        errors.append(abs(glide.Flight.of(run, P).t_touchdown_s - ref))
    assert errors[-1] < 1e-7
    assert all(later < earlier or later < 1e-8 for earlier, later in itertools.pairwise(errors))
    assert errors[0] > 10 * errors[-1]


def test_source_case_answer():
    flight = glide.Flight.of(glide.fly(P, Y0, DEFAULTS), P)
    assert flight.reaches_land
    assert flight.t_at_land_distance_s == ref("glider.flight.t_at_land_distance_s").approx()
    assert flight.t_touchdown_s == ref("glider.flight.t_touchdown_s").approx()
    assert flight.x_touchdown_ft == ref("glider.flight.x_touchdown_ft").approx()


def independent_range(cl: float) -> float:
    """Touchdown range straight from scipy, with nothing of flightsim but the equations."""

    def f(t, y):
        vx, vh = y[0], y[1]
        cd = 0.035 + 0.04681 * cl * cl
        v2, g = vx * vx + vh * vh, math.atan2(vh, vx)
        return [
            0.0153 * v2 * (-cd * math.cos(g) - cl * math.sin(g)),
            0.0153 * v2 * (cl * math.cos(g) - cd * math.sin(g)) - 32.17,
            vh,
            vx,
        ]

    def ground(t, y):
        return y[2]

    ground.terminal, ground.direction = True, -1
    sol = solve_ivp(f, (0, 3600), [51, 0, 2000, 0], method="DOP853", rtol=1e-11, atol=1e-11, events=ground)
    return sol.y_events[0][0][3]


@pytest.fixture(scope="module")
def sweep():
    return glide.sweep_cl(P, Y0, DEFAULTS, np.arange(0.3, 1.8001, 0.05))


def test_sweep_optimum_agrees_with_a_bounded_scalar_optimisation(sweep):
    found = minimize_scalar(
        lambda cl: -independent_range(cl), bounds=(0.3, 1.8), method="bounded", options={"xatol": 1e-7}
    )
    # The range is flat at its optimum (1e-9 relative integration error moves a scalar search's
    # answer by some 3e-5 in CL); the sweep's least-squares vertex must agree within that.
    assert sweep.best_cl == pytest.approx(found.x, abs=1e-4)
    assert found.x == ref("glider.sweep.best_cl").approx()  # the regression value, found independently
    best = glide.Flight.of(glide.fly(dataclasses.replace(P, cl=sweep.best_cl), Y0, DEFAULTS), P)
    assert best.x_touchdown_ft == pytest.approx(-found.fun, abs=1e-3)
    assert not sweep.best_limited_by_grid


def test_sweep_optimum_is_the_maximum_of_a_fine_independent_scan(sweep):
    cl = np.linspace(sweep.best_cl - 5e-3, sweep.best_cl + 5e-3, 11)
    ranges = [independent_range(c) for c in cl]
    assert abs(cl[int(np.argmax(ranges))] - sweep.best_cl) <= 1e-3 / 2 + 1e-9


def test_sweep_reach_interval_edges_land_exactly_on_the_land(sweep):
    assert 0.3 < sweep.cl_reach_min < sweep.best_cl < sweep.cl_reach_max < 1.8
    for edge in (sweep.cl_reach_min, sweep.cl_reach_max):
        assert independent_range(edge) == pytest.approx(P.land_distance_ft, abs=1e-3)
    assert not sweep.reach_limited_by_grid


def test_sweep_grid_values_are_single_flights(sweep):
    for j in (0, 12, sweep.cl.size - 1):
        single = glide.Flight.of(glide.fly(dataclasses.replace(P, cl=float(sweep.cl[j])), Y0, DEFAULTS), P)
        assert sweep.grid.x_touchdown_ft[j] == pytest.approx(single.x_touchdown_ft, abs=1e-3)
        assert sweep.grid.t_touchdown_s[j] == pytest.approx(single.t_touchdown_s, abs=1e-6)
        assert sweep.grid.reaches_land[j] == single.reaches_land


def test_sweep_entirely_short_of_land_reports_no_interval():
    short = glide.sweep_cl(P, Y0, DEFAULTS, np.array([0.1, 0.15, 0.2]))
    assert short.cl_reach_min is None and short.cl_reach_max is None
    assert short.best_limited_by_grid and short.best_cl == pytest.approx(0.2)
    assert np.isnan(short.grid.t_at_land_distance_s).all()


def test_sweep_reaching_at_its_ends_says_the_grid_limits_it():
    inside = glide.sweep_cl(P, Y0, DEFAULTS, np.array([0.6, 0.9, 1.2]))
    assert inside.cl_reach_min == 0.6 and inside.cl_reach_max == 1.2
    assert inside.reach_limited_by_grid


def test_a_cl_sweep_reports_its_progress():
    from flightsim.cases import default_case
    from flightsim.studies import study

    case = default_case("glider", {"sweep": {"cl": {"start": 0.4, "stop": 1.8, "step": 0.05}}})
    shares: list[float] = []
    study(case, progress=shares.append)
    assert shares, "the CL grid reported no progress"
    assert all(0.0 <= a <= b <= 1.0 for a, b in itertools.pairwise(shares))
