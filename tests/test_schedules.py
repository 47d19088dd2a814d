"""Input schedules: the values they promise at and around their switching times."""

from __future__ import annotations

import numpy as np
import pytest

from flightsim.models.b727.equations import B727Inputs
from flightsim.schedules import Constant, Doublet, Pulse, Schedule, Step, Table
from flightsim.schema import convert

PATH = ("inputs", "elevator_rad")


def just_before(t: float) -> float:
    return float(np.nextafter(t, -np.inf))


def parse(value) -> Schedule:
    return convert(Schedule, value, PATH)


def test_a_number_is_a_constant():
    held = parse(0.02)
    assert held == Constant(value=0.02)
    assert held(0.0) == 0.02 and held(1e6) == 0.02
    assert np.all(held(np.linspace(0, 5, 7)) == 0.02)
    assert held.switching_times() == ()


def test_step_switches_on_at_its_start():
    step = parse({"kind": "step", "amplitude": 0.05, "start": 2.0})
    assert step == Step(amplitude=0.05, start=2.0)
    assert step(just_before(2.0)) == 0.0
    assert step(2.0) == 0.05
    assert step(100.0) == 0.05
    assert step.switching_times() == (2.0,)


def test_pulse_is_on_for_its_duration():
    pulse = parse({"kind": "pulse", "amplitude": -0.1, "start": 1.0, "duration": 0.5})
    assert pulse(just_before(1.0)) == 0.0
    assert pulse(1.0) == -0.1
    assert pulse(just_before(1.5)) == -0.1
    assert pulse(1.5) == 0.0
    assert pulse.switching_times() == (1.0, 1.5)


def test_doublet_is_plus_then_minus_then_off():
    doublet = parse({"kind": "doublet", "amplitude": 0.01, "start": 1.0, "duration": 2.0})
    expected = {
        just_before(1.0): 0.0,
        1.0: 0.01,
        just_before(2.0): 0.01,
        2.0: -0.01,
        just_before(3.0): -0.01,
        3.0: 0.0,
        50.0: 0.0,
    }
    for t, value in expected.items():
        assert doublet(t) == value, t
    assert doublet.switching_times() == (1.0, 2.0, 3.0)
    midpoints = np.arange(4000) * 1e-3 + 5e-4
    # Its net area is zero: no lasting change of the trim.
    assert np.sum(doublet(midpoints)) * 1e-3 == pytest.approx(0.0, abs=1e-15)


def test_table_interpolates_linearly_and_holds_its_end_values():
    table = parse({"kind": "table", "points": [[1, 0], [2, 0.02], [4, 0.02], [5, -0.01]]})
    assert table(0.0) == 0.0 and table(1.0) == 0.0
    assert table(1.5) == pytest.approx(0.01, rel=1e-15)
    assert table(2.0) == 0.02 and table(3.0) == 0.02
    assert table(4.5) == pytest.approx(0.005, rel=1e-14)
    assert table(5.0) == -0.01 and table(9.0) == -0.01
    assert table.switching_times() == (1.0, 2.0, 4.0, 5.0)


@pytest.mark.parametrize(
    "schedule",
    [
        Step(amplitude=0.05, start=2.0),
        Pulse(amplitude=-0.1, start=1.0, duration=0.5),
        Doublet(amplitude=0.01, start=1.0, duration=2.0),
        Table(points=((0.0, 0.0), (1.0, 0.02), (3.0, -0.01))),
    ],
    ids=lambda s: s.kind,
)
def test_vectorized_values_equal_the_scalar_ones(schedule):
    times = np.array([[0.0, 0.5, 1.0], [1.5, 2.0, 2.999], [3.0, 7.0, 1e3]])
    values = schedule(times)
    assert values.shape == times.shape
    for t, value in zip(times.ravel(), values.ravel(), strict=True):
        assert value == schedule(float(t))


def test_schedules_round_trip_through_plain_data():
    for value in (
        0.3,
        {"kind": "step", "amplitude": 0.05, "start": 2.0},
        {"kind": "pulse", "amplitude": 1.0, "start": 0.0, "duration": 3.0},
        {"kind": "doublet", "amplitude": 0.01, "start": 1.0, "duration": 2.0},
        {"kind": "table", "points": [[0.0, 0.0], [1.0, 0.02]]},
    ):
        schedule = parse(value)
        assert schedule.to_plain() == value
        assert parse(schedule.to_plain()) == schedule


def test_inputs_collect_every_switching_time_and_sample_their_history():
    inputs = convert(
        B727Inputs,
        {
            "elevator_rad": {"kind": "doublet", "amplitude": 0.01, "start": 1, "duration": 2},
            "rudder_rad": {"kind": "pulse", "amplitude": 0.02, "start": 2, "duration": 4},
            "throttle": 5,
        },
        ("inputs",),
    )
    assert inputs.switching_times() == (1.0, 2.0, 3.0, 6.0)
    assert inputs(2.0) == (-0.01, 5.0, 0.0, 0.02)
    assert inputs(np.nextafter(2.0, 0.0)) == (0.01, 5.0, 0.0, 0.0)  # the left limit the runner uses at t = 2
    history = inputs.history(np.array([0.0, 1.0, 2.0, 6.0]))
    assert list(history) == ["elevator_rad", "throttle", "aileron_rad", "rudder_rad"]
    assert history["elevator_rad"].tolist() == [0.0, 0.01, -0.01, 0.0]
    assert history["throttle"].tolist() == [5.0] * 4
    assert history["rudder_rad"].tolist() == [0.0, 0.0, 0.02, 0.0]
    assert not inputs.is_zero and B727Inputs().is_zero
