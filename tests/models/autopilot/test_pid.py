"""The PID evaluation and tuner: exact step metrics and margins, the relative gap, the tuner.

The independent reference is python-control (a test-only dependency): its ``step_info`` on a
dense grid, its ``stability_margins`` and its closed-loop poles; the relative gap is checked
against a quadrature of python-control's step responses.
"""

from __future__ import annotations

import dataclasses
import math

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import simpson
from scipy.optimize import brentq

from flightsim.analysis import lti
from flightsim.cases import default_case
from flightsim.models.autopilot import pid
from flightsim.models.autopilot.case import Tuning
from flightsim.models.autopilot.equations import Gains, Plant, Polynomial
from flightsim.models.linear import ROUNDING, STABILITY_MARGIN, margin
from flightsim.output import json_text
from tests.models.autopilot.loops import GAINS, IDS, K_DC, PLANT, SPEC, START, reference_loop
from tests.references import ref


@pytest.mark.parametrize("g", GAINS, ids=IDS)
def test_step_metrics_agree_with_python_control(g):
    """python-control reads samples (here 1e-4 s apart); flightsim finds exact instants."""
    e = pid.evaluate(PLANT, g, SPEC)
    assert e.stable
    m = e.metrics
    dt = 2e-4
    _, t = reference_loop(g)
    info = ct.step_info(t, T=np.arange(0.0, 1.5 * m.settling_time_s + 5.0, dt))
    assert m.final_value == pytest.approx(info["SteadyStateValue"], rel=1e-12)
    if info["Overshoot"] > 0:
        # The largest sample is below the true peak by at most y'' dt^2 / 8.
        assert 0 <= m.peak - info["Peak"] <= 1e-6
        assert m.peak_time_s == pytest.approx(info["PeakTime"], abs=dt)
        assert m.overshoot_pct == pytest.approx(info["Overshoot"], abs=1e-4)
    else:
        assert m.overshoot_pct == 0.0 and m.peak_time_s is None
    # Each sampled instant is the first sample at or past the exact one.
    assert m.rise_time_s == pytest.approx(info["RiseTime"], abs=2 * dt)
    assert info["SettlingTime"] - dt <= m.settling_time_s <= info["SettlingTime"] + dt


@pytest.mark.parametrize("g", GAINS, ids=IDS)
def test_margins_agree_with_python_control(g):
    loop, _ = reference_loop(g)
    gm, pm, _, wpc, wgc, _ = ct.stability_margins(loop)
    m = pid.evaluate(PLANT, g, SPEC).margins
    assert m.gain_margin_db == pytest.approx(20 * math.log10(gm), rel=1e-9)
    assert m.phase_crossover_radps == pytest.approx(wpc, rel=1e-9)
    if math.isinf(pm):  # |L| < 1 at every frequency
        assert m.phase_margin_deg is None and m.gain_crossover_radps is None
    else:
        assert m.phase_margin_deg == pytest.approx(pm, rel=1e-9)
        assert m.gain_crossover_radps == pytest.approx(wgc, rel=1e-9)


@pytest.mark.parametrize("kp", [0.5, 2.0, 10.0, 40.0])
def test_p_only_steady_state_error_is_one_over_one_plus_k_kp(kp):
    e = pid.evaluate(PLANT, Gains(kp, 0.0, 0.0, 100.0), SPEC)
    assert e.stable
    assert e.steady_state_error_pct == pytest.approx(100 / (1 + K_DC * kp), rel=1e-12)
    # Without integral action the mismatch with the model never dies out: an infinite gap.
    assert math.isinf(e.relative_gap)
    assert not e.meets_spec
    plain = e.to_plain()
    assert plain["relative_gap_infinite"] is True


@pytest.mark.parametrize(
    "g", [g for g in GAINS if g.ki != 0], ids=[i for g, i in zip(GAINS, IDS, strict=True) if g.ki]
)
def test_integral_action_gives_zero_steady_state_error(g):
    e = pid.evaluate(PLANT, g, SPEC)
    assert e.steady_state_error_pct < 1e-12
    assert e.metrics.final_value == pytest.approx(1.0, abs=1e-14)


@pytest.mark.parametrize("g", [START, Gains(0.0, 11.46, 2.0, 100.0), Gains(5.0, 11.9851, 4.3389, 100.0)])
def test_relative_gap_agrees_with_a_quadrature_of_the_step_responses(g):
    _, t_cl = reference_loop(g)
    wn, zeta = SPEC.wn_radps, SPEC.zeta
    model = ct.tf([wn**2], [1, 2 * zeta * wn, wn**2])
    horizon = 150.0  # both transients are below 1e-6 well before
    t = np.linspace(0.0, horizon, 150_001)
    _, y = ct.step_response(t_cl, T=t)
    _, y_ref = ct.step_response(model, T=t)
    assert abs(y[-1] - 1) < 1e-6 and abs(y_ref[-1] - 1) < 1e-6
    gap = math.sqrt(simpson((y - y_ref) ** 2, x=t) / simpson((1 - y_ref) ** 2, x=t))
    assert pid.evaluate(PLANT, g, SPEC).relative_gap == pytest.approx(gap, rel=1e-7)


def test_unstable_gains_are_reported_unstable_not_garbage():
    e = pid.evaluate(PLANT, Gains(200.0, 0.0, 0.0, 100.0), SPEC)
    assert not e.stable and not e.meets_spec
    assert max(p.real for p in e.poles) > 0
    plain = e.to_plain()
    for key in ("overshoot_pct", "rise_time_s", "settling_time_s", "steady_state_error_pct", "relative_gap"):
        assert plain[key] is None, key
    assert plain["requirements"]["stable"] == {"limit": True, "value": False, "passed": False}
    # The margins still describe the loop: negative, as for any loop closed past instability.
    assert plain["gain_margin_db"] < 0 and plain["phase_margin_deg"] < 0


# The overshoot's tolerance, in points: the response of a loop with a pole at -1e10 1/s, from the
# matrix exponential of a matrix of norm 1.6e11, keeps fewer digits.
@pytest.mark.parametrize(("n", "tolerance"), [(1e9, 1e-4), (1e10, 1e-3)])
def test_a_fast_derivative_filter_does_not_make_a_stable_loop_unstable(n, tolerance):
    """The filter's pole at -n is no reason to count the slow poles (-0.155 1/s, ...) as on the
    imaginary axis: the loop is stable, its poles python-control's, and as n grows it tends to
    the ideal PID's loop, Kp + Ki/s + Kd s (python-control's step_info, on a 2e-4 s grid)."""
    g = Gains(50.0, 10.0, 5.0, n)
    e = pid.evaluate(PLANT, g, SPEC)
    assert e.stable and max(p.real for p in e.poles) == pytest.approx(-0.1546, abs=1e-4)
    _, loop = reference_loop(g)
    # Each pole within the rounding the verdict allows of python-control's (the roots of T's denominator).
    expected = np.sort_complex(ct.poles(loop))
    np.testing.assert_allclose(np.sort_complex(e.poles), expected, rtol=1e-9, atol=margin(e.poles))
    s = ct.tf("s")
    ideal = ct.feedback((g.kp + g.ki / s + g.kd * s) * ct.tf([3.0], np.polymul([1, 10], [1, 2, 5])), 1)
    info = ct.step_info(ideal, T=np.arange(0.0, 30.0, 2e-4))
    assert e.metrics.overshoot_pct == pytest.approx(info["Overshoot"], abs=tolerance)
    assert e.metrics.rise_time_s == pytest.approx(info["RiseTime"], abs=4e-4)


def test_type_one_plant_under_p_control_is_the_textbook_second_order_loop():
    """G = 2 / (s (s + 3)), C = 4.5: T = 9 / (s^2 + 3 s + 9), wn = 3 rad/s, zeta = 0.5."""
    plant = Plant(numerator=Polynomial.of(2.0), denominator=Polynomial(((1.0, 0.0), (1.0, 3.0)), True))
    e = pid.evaluate(plant, Gains(4.5, 0.0, 0.0, 100.0), SPEC)
    zeta, wn = 0.5, 3.0
    wd = wn * math.sqrt(1 - zeta**2)
    assert e.steady_state_error_pct < 1e-12  # the plant's integrator, no Ki needed
    assert e.metrics.overshoot_pct == pytest.approx(100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)))
    assert e.metrics.peak_time_s == pytest.approx(math.pi / wd, rel=1e-12)

    def y(t):
        return 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))

    t10 = brentq(lambda t: y(t) - 0.1, 0.0, math.pi / wd)
    t90 = brentq(lambda t: y(t) - 0.9, 0.0, math.pi / wd)
    assert e.metrics.rise_time_s == pytest.approx(t90 - t10, rel=1e-12)
    t_s = e.metrics.settling_time_s
    assert abs(y(t_s) - 1) == pytest.approx(0.02, abs=1e-12)
    assert np.all(np.abs(y(np.linspace(t_s + 1e-9, t_s + 20.0, 200_001)) - 1) <= 0.02)
    assert np.abs(y(t_s - 1e-3) - 1) > 0.02
    # No phase crossover: the phase of 9 / (s (s + 3)) stays above -180 deg.
    assert e.margins.gain_margin_db is None
    w_c = math.sqrt((-9 + math.sqrt(81 + 4 * 81)) / 2)  # |L(j w)| = 1: w^4 + 9 w^2 - 81 = 0
    assert e.margins.gain_crossover_radps == pytest.approx(w_c, rel=1e-12)
    assert e.margins.phase_margin_deg == pytest.approx(90 - math.degrees(math.atan(w_c / 3)), rel=1e-12)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    kp=st.floats(-20, 300),
    ki=st.floats(0, 300) | st.just(0.0),
    kd=st.floats(0, 60) | st.just(0.0),
    n=st.floats(1, 1000),
)
def test_any_gains_give_a_stable_verdict_or_unstable_with_nulls(kp, ki, kd, n):
    e = pid.evaluate(PLANT, Gains(kp, ki, kd, n), SPEC)
    plain = e.to_plain()
    json_text(plain)  # always valid JSON: no NaN, no infinity
    # Stable: every pole left of -max(1e-9, 100 eps |p|max); a pole nearer the axis is marginal.
    bound = max(STABILITY_MARGIN, ROUNDING * np.finfo(float).eps * float(np.max(np.abs(e.poles))))
    assert plain["stable"] == all(p.real < -bound for p in e.poles)
    if not e.stable:
        assert plain["overshoot_pct"] is None and plain["relative_gap"] is None
        assert plain["meets_spec"] is False
        return
    m = e.metrics
    if abs(m.final_value) < lti.MIN_FINAL_VALUE:  # no control to speak of: theta stays at 0
        assert m.overshoot_pct is None and not e.meets_spec
        return
    assert m.overshoot_pct >= 0 and m.rise_time_s > 0 and m.settling_time_s > 0
    if ki != 0:
        assert e.steady_state_error_pct < 1e-9 and math.isfinite(e.relative_gap)
    else:
        assert e.steady_state_error_pct == pytest.approx(100 / (1 + K_DC * kp), rel=1e-9)
    assert plain["meets_spec"] == all(r["passed"] for r in plain["requirements"].values())


@pytest.fixture
def tuned(default_tune):
    """The tuner's answer for the default case (tuned once per session, tests/conftest.py)."""
    return default_tune.study.data.tuning


def test_tuned_gains_meet_every_hard_limit_when_resimulated_independently(tuned):
    g = tuned.gains
    _, t_cl = reference_loop(g)
    assert np.all(t_cl.poles().real < 0)
    dt = 5e-4
    info = ct.step_info(t_cl, T=np.arange(0.0, 30.0, dt))
    assert info["Overshoot"] <= SPEC.max_overshoot_pct
    assert 100 * abs(1 - info["SteadyStateValue"]) <= SPEC.max_steady_state_error_pct
    wn, zeta = SPEC.wn_radps, SPEC.zeta
    t = np.linspace(0.0, 150.0, 150_001)
    _, y = ct.step_response(t_cl, T=t)
    _, y_ref = ct.step_response(ct.tf([wn**2], [1, 2 * zeta * wn, wn**2]), T=t)
    gap = math.sqrt(simpson((y - y_ref) ** 2, x=t) / simpson((1 - y_ref) ** 2, x=t))
    assert gap <= SPEC.max_relative_gap
    assert pid.evaluate(PLANT, g, SPEC).meets_spec


def test_tuner_finds_the_best_match_not_merely_a_passing_one(tuned):
    """Every start reaches the same optimum, and no feasible step from it lowers the gap."""
    assert tuned.feasible and tuned.starts_at_best == len(tuned.runs) == 9
    best = pid.evaluate(PLANT, tuned.gains, SPEC).relative_gap
    assert best == ref("autopilot.tuned.relative_gap").approx()
    assert tuned.gains.ki == ref("autopilot.tuned.gains.ki").approx()
    assert tuned.gains.kd == ref("autopilot.tuned.gains.kd").approx()
    # The overshoot limit is not binding; kp sits on its lower bound 0.
    assert tuned.gains.kp == 0.0 == ref("autopilot.tuned.gains.kp").value
    assert tuned.at_bounds == ("kp at its lower bound 0",)
    for name in ("kp", "ki", "kd"):
        for factor in (-1e-3, 1e-3):
            value = getattr(tuned.gains, name) + factor * max(getattr(tuned.gains, name), 1.0)
            if value < 0:
                continue
            e = pid.evaluate(PLANT, dataclasses.replace(tuned.gains, **{name: value}), SPEC)
            assert e.relative_gap > best, (name, factor)


def test_tuner_is_deterministic():
    case = default_case("autopilot")
    options = dataclasses.replace(case.tuning, starts=1, max_evaluations=200)
    first = pid.tune(PLANT, START, SPEC, options)
    again = pid.tune(PLANT, START, SPEC, options)
    assert first.gains == again.gains and first.evaluations == again.evaluations


def test_tuner_reports_its_progress_start_by_start_and_the_same_answer():
    case = default_case("autopilot")
    options = dataclasses.replace(case.tuning, starts=3, max_evaluations=100)
    heard = []
    quiet = pid.tune(PLANT, START, SPEC, options)
    told = pid.tune(PLANT, START, SPEC, options, progress=heard.append)
    assert heard == [0.0, 0.25, 0.5, 0.75]  # the given start and 3 more: 4 starts
    assert told.gains == quiet.gains


def test_tuner_respects_bounds_and_fixed_gains():
    """The original's surviving Ki and Kd held fixed: the tuner chooses Kp alone."""
    bounds = dataclasses.replace(
        Tuning().bounds,
        ki=dataclasses.replace(Tuning().bounds.ki, min=11.9851, max=11.9851),
        kd=dataclasses.replace(Tuning().bounds.kd, min=4.3389, max=4.3389),
    )
    options = Tuning(bounds=bounds, starts=2)
    result = pid.tune(PLANT, Gains(1.0, 11.9851, 4.3389, 100.0), SPEC, options)
    g = result.gains
    assert (g.ki, g.kd) == (11.9851, 4.3389)
    e = pid.evaluate(PLANT, g, SPEC)
    # The overshoot limit binds: Kp = 0 would overshoot by 5.18 %, more than 5 %.
    assert e.metrics.overshoot_pct == pytest.approx(5.0, abs=1e-5)
    assert g.kp == ref("autopilot.fixed_ki_kd.tuned.gains.kp").approx()
    assert not e.meets_spec and e.relative_gap > SPEC.max_relative_gap
