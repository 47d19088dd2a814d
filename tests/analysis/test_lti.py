"""Exact step responses and step metrics of LTI systems (flightsim/analysis/lti.py)."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from flightsim.analysis import lti
from flightsim.models.autopilot import pid
from flightsim.models.autopilot.equations import Gains, closed_loop
from tests.models.autopilot.loops import PLANT, SPEC, START, reference_loop


def test_settling_time_is_the_last_exit_from_the_two_percent_band():
    system = closed_loop(PLANT, START)
    m = lti.step_metrics(system)
    r = lti.step_response(system)
    assert abs(r.at(m.settling_time_s) - m.final_value) == pytest.approx(0.02 * m.final_value, abs=1e-12)
    later = r.t > m.settling_time_s + 1e-9
    assert np.all(np.abs(r.y[later] - m.final_value) <= 0.02 * m.final_value)
    before = r.t < m.settling_time_s
    assert np.max(np.abs(r.y[before][-50:] - m.final_value)) > 0.02 * m.final_value


def test_step_metrics_do_not_depend_on_the_sampling_grid(monkeypatch):
    system = closed_loop(PLANT, START)
    base = lti.step_metrics(system)
    original = lti.sampling_plan

    def scaled(factor):
        """The same segments, each with about ``factor`` times the step."""

        def plan(*args, **kwargs):
            segments = []
            for s in original(*args, **kwargs):
                count = max(1, round(s.count / factor))
                segments.append(lti.Segment(s.start, (s.end - s.start) / count, count))
            return segments

        return plan

    for factor in (0.31, 2.7):
        monkeypatch.setattr(lti, "sampling_plan", scaled(factor))
        other = lti.step_metrics(system)
        assert other.samples != base.samples
        for name in ("overshoot_pct", "rise_time_s", "settling_time_s", "peak", "peak_time_s"):
            assert getattr(other, name) == pytest.approx(getattr(base, name), rel=1e-10), name


def test_a_slow_tail_does_not_coarsen_the_fast_start():
    """Ki = 1e-3 adds a mode with a time constant of days to a loop that peaks at 0.7 s."""
    g = Gains(50.0, 1e-3, 5.0, 100.0)
    m = pid.evaluate(PLANT, g, SPEC).metrics
    assert m.horizon_s > 1e5 and m.samples < 10_000
    _, t = reference_loop(g)
    dt = 1e-4
    time, y = ct.step_response(t, T=np.arange(0.0, 5.0, dt))
    assert m.peak == pytest.approx(np.max(y), abs=1e-6)
    assert m.peak_time_s == pytest.approx(time[np.argmax(y)], abs=dt)
    assert m.overshoot_pct == pytest.approx(100 * (np.max(y) - 1), abs=1e-4)


def test_sampled_response_is_exact():
    g = Gains(20.0, 5.0, 1.0, 100.0)
    _, t = reference_loop(g)
    r = lti.StepResponse(closed_loop(PLANT, g), lti.uniform(10.0, 0.05))
    _, y = ct.step_response(t, T=r.t)
    assert r.y == pytest.approx(y, abs=1e-12)
    assert r.at(3.14159) == pytest.approx(ct.step_response(t, T=[0, 3.14159]).outputs[-1], abs=1e-12)
