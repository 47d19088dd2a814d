"""The pace guard (flightsim/integrate/pace.py): a case that cannot reach t_final within the
evaluation budget stops after two windows of evaluations, in both drivers; one that can runs."""

from __future__ import annotations

import re

import numpy as np
import pytest

from flightsim.errors import IntegrationError
from flightsim.integrate import Settings, pace, simulate, simulate_batch
from flightsim.limits import MAX_EVALUATIONS


class Counted:
    """``y' = -rate (y - cos t)``, its evaluations counted; stiff for RK45 when ``rate`` is large."""

    def __init__(self, rate):
        self.rate, self.calls = rate, 0

    def __call__(self, t, y, p):
        self.calls += 1
        return -self.rate * (y - np.cos(t))


@pytest.fixture
def window(monkeypatch):
    """A pace window of 2,000 evaluations, so that a runaway is judged in milliseconds."""
    monkeypatch.setattr(pace, "WINDOW", 2000)
    return 2000


def test_a_stiff_case_stops_after_two_windows_with_its_pace(window):
    rhs = Counted(1e6)  # RK45 is held to steps of about 3e-6 s: 1e8 steps to t = 100 s
    with pytest.raises(IntegrationError) as err:
        simulate(rhs, [1.0], None, Settings(100.0, 1.0), names=("x",))
    # A bound on evaluations, whatever the machine's speed: the guard judges the pace at the
    # 2 * window-th call and stops it before the right-hand side is evaluated.
    assert rhs.calls == 2 * window - 1
    message = str(err.value)
    assert f"the last {window:,} evaluations advanced t by " in message
    assert "reaching t_final = 100 s takes about " in message
    assert f"over the {MAX_EVALUATIONS:,} a case may take" in message
    assert "simulation.method: Radau" in message


def test_the_pace_predicts_the_evaluations_of_a_stiff_case():
    # Steps at RK45's stability limit, |h lambda| ~ 3.3, six evaluations each.
    need = pace.needed(100_000, 50_000, 50_000 / 6 * 3.3 / 1e6, 0.05, 100.0)
    assert need == pytest.approx(6 * 100.0 / (3.3 / 1e6), rel=1e-3)


def test_an_implicit_method_gets_no_hint_to_use_one():
    why = pace.runaway(100_000, 50_000, 1e-3, 0.1, 100.0, "Radau")
    assert why is not None and "simulation.method" not in why


def test_a_stalled_case_says_its_step_collapsed():
    assert "did not advance t" in pace.runaway(100_000, 50_000, 0.0, 1.0, 2.0, "RK45")


def test_a_case_held_to_the_largest_allowed_max_step_is_not_stopped(window, monkeypatch):
    # The budget shrunk to 30 windows: the largest t_final / max_step it allows is 10,000 steps,
    # all of them needed, which is not a runaway.
    monkeypatch.setattr(pace, "MAX_EVALUATIONS", 30 * window)
    rhs = Counted(1.0)
    run = simulate(rhs, [1.0], None, Settings(100.0, 10.0, max_step=100.0 / 10_000), names=("x",))
    assert run.t[-1] == 100.0
    assert rhs.calls > 29 * window  # every window was judged and passed


def test_a_case_whose_pace_reaches_t_final_within_the_budget_runs(window):
    rhs = Counted(1e4)  # steps of 3e-4 s: about 60,000 evaluations to t = 3 s, under 5,000,000
    run = simulate(rhs, [1.0], None, Settings(3.0, 1.0), names=("x",))
    assert run.t[-1] == 3.0 and rhs.calls > 10 * window


def test_in_a_batch_the_stiff_case_stops_and_the_others_go_on(window):
    def rhs(t, y, p):
        return -p * (y - np.cos(t))

    rates = np.array([1.0, 1e6, 10.0])
    out = simulate_batch(rhs, np.ones((1, 3)), rates, Settings(100.0, 1.0), names=("x",))
    assert out.status.tolist() == [0, -1, 0]
    assert re.search(r"the last 2,\d{3} evaluations advanced t by ", out.messages[1])
    assert 2 * window <= out.nfev[1] <= 2 * (window + 6 * 25) + 2  # judged every 25 steps of 6
    assert out.t_end[0] == out.t_end[2] == 100.0
