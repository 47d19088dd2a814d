"""Autopilot equations: the plant, the controller and closed-loop realisations, the reference model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flightsim.analysis import lti
from flightsim.models.autopilot.equations import (
    Gains,
    Polynomial,
    Specification,
    closed_loop,
    controller_tf,
    damping_ratio,
    loop_tf,
)
from flightsim.schema import convert
from tests.models.autopilot.loops import GAINS, IDS, K_DC, PLANT, START, reference_loop
from tests.references import ref


def test_plant_defaults_are_the_source():
    assert PLANT.numerator.coefficients.tolist() == [3.0]
    assert PLANT.denominator.coefficients.tolist() == [1.0, 12.0, 25.0, 50.0]
    assert PLANT.dc_gain == pytest.approx(K_DC, rel=1e-15)
    assert sorted(PLANT.poles, key=lambda p: (p.real, p.imag)) == pytest.approx([-10, -1 - 2j, -1 + 2j])


@pytest.mark.parametrize("s", [0.3j, 1 + 2j, -0.5 + 7j, 40.0])
def test_realisations_are_the_transfer_functions(s):
    p = PLANT.realisation()
    g_ss = p.c @ np.linalg.solve(s * np.eye(p.order) - p.a, p.b)
    assert g_ss == pytest.approx(3 / ((s + 10) * (s**2 + 2 * s + 5)), rel=1e-12)
    for g in GAINS:
        c_num, c_den = controller_tf(g)
        c_formula = g.kp + (g.ki / s if g.ki else 0) + g.kd * g.n * s / (s + g.n)
        assert np.polyval(c_num, s) / np.polyval(c_den, s) == pytest.approx(c_formula, rel=1e-12)
        num, den = loop_tf(PLANT, g)
        loop = np.polyval(num, s) / np.polyval(den, s)
        cl = closed_loop(PLANT, g)
        t_ss = cl.c @ np.linalg.solve(s * np.eye(cl.order) - cl.a, cl.b)
        assert t_ss == pytest.approx(loop / (1 + loop), rel=1e-10)


def test_zero_gains_leave_no_cancelled_states():
    assert closed_loop(PLANT, Gains(1.0, 0.0, 0.0, 100.0)).order == 3
    assert closed_loop(PLANT, Gains(1.0, 1.0, 0.0, 100.0)).order == 4
    assert closed_loop(PLANT, Gains(1.0, 0.0, 1.0, 100.0)).order == 4
    assert closed_loop(PLANT, START).order == 5


@pytest.mark.parametrize("g", GAINS, ids=IDS)
def test_poles_agree_with_python_control(g):
    _, t = reference_loop(g)
    ours = np.sort_complex(closed_loop(PLANT, g).poles)
    theirs = np.sort_complex(t.poles())
    assert ours == pytest.approx(theirs, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("overshoot", [0.5, 5.0, 20.0, 60.0])
def test_reference_model_overshoots_by_exactly_the_specified_percentage(overshoot):
    spec = Specification(max_overshoot_pct=overshoot, tau_s=2.0)
    zeta = spec.zeta
    assert math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)) == pytest.approx(overshoot / 100, rel=1e-14)
    m = lti.step_metrics(spec.reference_model())
    assert m.overshoot_pct == pytest.approx(overshoot, rel=1e-10)
    # The textbook peak time pi / (wn sqrt(1 - zeta^2)), with wn = 1 / tau.
    assert m.peak_time_s == pytest.approx(math.pi * 2.0 / math.sqrt(1 - zeta**2), rel=1e-10)


def test_five_percent_damping_and_the_critically_damped_limit():
    assert damping_ratio(5.0) == ref("autopilot.reference_model.zeta").approx()
    assert damping_ratio(0.0) == 1.0
    m = lti.step_metrics(Specification(max_overshoot_pct=0.0).reference_model())
    assert m.overshoot_pct == pytest.approx(0.0, abs=1e-9)
    # Critically damped, wn = 1: y = 1 - (1 + t) exp(-t) reaches 0.98 at the settling time.
    t = m.settling_time_s
    assert 1 - (1 + t) * math.exp(-t) == pytest.approx(0.98, abs=1e-12)


def test_plant_as_coefficients_or_factors_is_the_same_plant():
    factored = convert(Polynomial, [[1, 10], [1, 2, 5]], ("denominator",))
    flat = convert(Polynomial, [1, 12, 25, 50], ("denominator",))
    assert factored.coefficients.tolist() == flat.coefficients.tolist()
    assert factored.to_plain() == [[1.0, 10.0], [1.0, 2.0, 5.0]] and flat.to_plain() == [
        1.0,
        12.0,
        25.0,
        50.0,
    ]
