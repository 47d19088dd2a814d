"""The shared runner against problems with exact solutions; errors measured in tolerance units."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flightsim.errors import IntegrationError
from flightsim.integrate import Event, Settings, simulate

G = 32.17


def decay(t, y, p):
    return -p * y


def free_fall(t, y, p):
    return np.array([y[1], -G])


def hits_ground(t, y, p):
    return y[0]


@pytest.mark.parametrize("method", ["RK45", "DOP853", "RK23", "Radau", "BDF", "LSODA"])
def test_exponential_decay_error_within_tolerance(method):
    rtol = 1e-8
    run = simulate(decay, [1.0], 0.5, Settings(10.0, 0.5, rtol=rtol, atol=1e-12, method=method), names=["y"])
    exact = np.exp(-0.5 * run.t)
    error_in_tol = np.max(np.abs(run["y"] - exact) / (rtol * exact))
    assert error_in_tol < 100  # global error grows past the local tolerance, not by orders of magnitude
    assert run.stats.method == method and run.stats.nfev > 0


def test_uniform_grid_with_event_rows_and_terminal_end():
    h0 = 1000.0
    event = Event("ground", hits_ground, terminal=True, direction=-1)
    run = simulate(free_fall, [h0, 0.0], None, Settings(100.0, 0.5), names=["h", "v"], events=[event])
    t_ground = math.sqrt(2 * h0 / G)
    hit = run.first("ground")
    assert hit[0] == pytest.approx(t_ground, rel=1e-12)
    assert run.t[-1] == hit[0]
    assert np.allclose(np.diff(run.t[:-1]), 0.5)
    assert run.t[-2] == pytest.approx(math.floor(t_ground / 0.5) * 0.5)
    assert run.stats.terminal_event == "ground" and run.stats.status == 1
    assert abs(run["h"][-1]) < 1e-9


def test_nonterminal_event_is_a_row_and_every_crossing_is_kept():
    def oscillator(t, y, p):
        return np.array([y[1], -y[0]])

    crossing = Event("up", lambda t, y, p: y[0], direction=1)
    run = simulate(
        oscillator,
        [-1.0, 0.0],
        None,
        Settings(20.0, 0.25, rtol=1e-10, atol=1e-12),
        names=["x", "v"],
        events=[crossing],
    )
    times, states = run.events["up"]
    expected = np.array(
        [math.pi / 2 + 2 * math.pi * k for k in range(4) if math.pi / 2 + 2 * math.pi * k < 20]
    )
    assert np.allclose(times, expected, atol=1e-8)
    assert states.shape == (2, expected.size)
    assert set(times) <= set(run.t)
    assert run.t[-1] == 20.0


def test_event_that_never_fires():
    never = Event("never", lambda t, y, p: 1.0)
    run = simulate(decay, [1.0], 1.0, Settings(1.0, 0.1), names=["y"], events=[never])
    assert run.first("never") is None
    assert run.events["never"][1].shape == (1, 0)


def test_breakpoints_split_the_integration_at_a_step_input():
    def ramp_after_step(t, y, p):
        return np.array([1.0 if t >= 1.0 else 0.0])

    settings = Settings(3.0, 0.1, rtol=1e-10, atol=1e-12)
    split = simulate(ramp_after_step, [0.0], None, settings, names=["y"], breakpoints=[1.0])
    assert np.allclose(split["y"], np.maximum(split.t - 1.0, 0.0), rtol=0, atol=1e-10)
    assert split.stats.n_steps >= 2


def test_always_nan_derivative_stops_with_integration_error():
    with pytest.raises(IntegrationError, match=r"t = 0 s: the derivative of `y` became non-finite"):
        simulate(lambda t, y, p: np.array([np.nan]), [1.0], None, Settings(1.0, 0.1), names=["y"])


def test_state_blowing_up_is_reported_with_its_time():
    # dy/dt = y^2 from y(0) = 1 blows up at t = 1.
    with pytest.raises(IntegrationError, match=r"integration failed at t = (0\.99+|1) s"):
        simulate(lambda t, y, p: y * y, [1.0], None, Settings(2.0, 0.1), names=["y"])


def test_non_finite_initial_state_is_refused():
    with pytest.raises(IntegrationError, match="initial state is not finite"):
        simulate(decay, [math.inf], 1.0, Settings(1.0, 0.1), names=["y"])


def test_unsampled_run_keeps_events_and_final_state():
    event = Event("ground", hits_ground, terminal=True, direction=-1)
    run = simulate(
        free_fall, [100.0, 0.0], None, Settings(100.0, 0.5), names=["h", "v"], events=[event], sample=False
    )
    assert run.t.size == 2 and run.t[-1] == run.first("ground")[0]
    assert run.final["v"] == pytest.approx(-G * run.t[-1])


def test_no_step_straddles_a_breakpoint():
    calls = []

    def step_input(t, y, p):
        calls.append(t)
        return np.array([1.0 if t >= 1.0 else 0.0])

    simulate(step_input, [0.0], None, Settings(3.0, 0.1), names=["y"], breakpoints=[1.0])
    first_after = next(i for i, t in enumerate(calls) if t > 1.0)
    assert min(calls[first_after:]) >= 1.0  # never back before the switch once past it
    assert max(calls[:first_after]) <= 1.0

    calls.clear()
    simulate(step_input, [0.0], None, Settings(3.0, 0.1), names=["y"])
    first_after = next(i for i, t in enumerate(calls) if t > 1.0)
    assert min(calls[first_after:]) < 1.0  # without the breakpoint the solver steps across and back


def unit_step_at(t, y, p):
    """a' = 0.0257 from t = p on (0 before), b' = a: a unit-step input scaled, switching at p."""
    return np.array([0.0257 if t >= p else 0.0, y[0]])


def test_a_switch_at_a_breakpoint_costs_no_extra_steps():
    settings = Settings(3.0, 0.1, rtol=1e-10, atol=1e-12)
    switched = simulate(unit_step_at, [0.0, 0.0], 1.0, settings, names=["a", "b"], breakpoints=[1.0])
    never = simulate(unit_step_at, [0.0, 0.0], 10.0, settings, names=["a", "b"], breakpoints=[1.0])
    # The last stage of the step ending at t = 1 sees the input from the left, so the solver
    # does not creep up to the switch with ever smaller steps.
    assert switched.stats.n_steps <= never.stats.n_steps + 8
    exact = 0.0257 * np.maximum(switched.t - 1.0, 0.0) ** 2 / 2
    assert np.max(np.abs(switched["b"] - exact)) < 1e-12


def test_a_switch_at_t_final_is_met_from_the_left_as_every_other():
    # The input after the switch holds at t_final alone, which must not change the flight: the
    # last stage there sees the value before it, so the flight is the one that never switches.
    settings = Settings(3.0, 0.1, rtol=1e-10, atol=1e-12)
    at_end = simulate(unit_step_at, [0.0, 0.0], 3.0, settings, names=["a", "b"], breakpoints=[3.0])
    never = simulate(unit_step_at, [0.0, 0.0], 10.0, settings, names=["a", "b"], breakpoints=[10.0])
    assert (at_end.stats.nfev, at_end.stats.n_steps) == (never.stats.nfev, never.stats.n_steps)
    np.testing.assert_array_equal(at_end.y, never.y)


def test_progress_is_told_the_share_of_the_span_covered():
    told = []
    run = simulate(
        lambda t, y, p: np.cos(t) * np.ones(1),
        [0.0],
        None,
        Settings(50.0, 1.0, max_step=0.01),
        names=("x",),
        t0=10.0,
        progress=told.append,
    )
    assert len(told) == run.stats.nfev // 64  # every 64 evaluations, from the runner alone
    assert told == sorted(told) and told[0] >= 0 and 0.99 <= told[-1] <= 1
