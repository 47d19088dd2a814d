"""A model plugs in through the registry alone: a point mass on a spring, defined here, not in flightsim/.

It runs a single flight, a sweep and a dispersion through the same code as the bundled models,
from the API and from ``flightsim run``, and its answers are checked against the exact solution
of the undamped oscillator, x(t) = x0 cos(w t), w = sqrt(k / m).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import pytest

import flightsim
from flightsim import models
from flightsim.cases import Case, Dispersion, Expectations, FlightCase, Simulation, Sweep
from flightsim.models import Model, Ode, State
from flightsim.schema import Record, param

STATES = (
    State("x_m", "m", "displacement x", "position"),
    State("v_mps", "m/s", "velocity v", "velocity"),
)


@dataclass(frozen=True)
class SpringParams(Record):
    k_npm: float = param(4.0, gt=0.0, unit="N/m", doc="stiffness k")
    m_kg: float = param(1.0, gt=0.0, unit="kg", doc="mass m")
    c_nspm: float = param(0.0, ge=0.0, unit="N s/m", doc="damping c")


@dataclass(frozen=True)
class SpringInitial(Record):
    x_m: float = param(0.1, unit="m", doc="displacement")
    v_mps: float = param(0.0, unit="m/s", doc="velocity")


@dataclass(frozen=True)
class SpringCase(FlightCase, Case):
    model: Literal["spring"] = "spring"
    name: str = "spring"
    parameters: SpringParams = param(factory=SpringParams)
    initial: SpringInitial = param(factory=SpringInitial)
    sweep: Sweep | None = None
    dispersion: Dispersion | None = None
    simulation: Simulation = param(factory=lambda: Simulation(t_final=10.0, output_step=0.01))
    expect: Expectations = param(factory=Expectations)


def rhs(t, y, p):
    x, v = y[0], y[1]
    return np.array([v, -(p.k_npm * x + p.c_nspm * v) / p.m_kg])


def through_zero(t, y, p):
    """The mass passing the rest position, moving left."""
    return y[0]


through_zero.terminal = False
through_zero.direction = -1.0


def results(trajectory, case):
    first = trajectory.first("through_zero")
    return {
        "final": {"t_s": float(trajectory.t[-1]), **trajectory.final},
        "t_first_zero_s": None if first is None else first[0],
    }


def batch_results(batch, case):
    t_zero, _ = batch.first("through_zero")
    return {"t_first_zero_s": t_zero, "final_x_m": batch.final[0]}


SPRING = Model(
    name="spring",
    title="Mass on a spring",
    case=SpringCase,
    ode=Ode(
        states=STATES,
        rhs=rhs,
        events=(through_zero,),
        results=results,
        batch_results=batch_results,
        sweep_result="t_first_zero_s",
        dispersion_results=("t_first_zero_s", "final_x_m"),
    ),
)


@pytest.fixture
def spring():
    models.register(SPRING)
    yield SPRING
    models.unregister("spring")


def quarter_period(k=4.0, m=1.0):
    return 0.5 * math.pi / math.sqrt(k / m)


def test_a_registered_model_is_listed_and_refused_once_gone(spring):
    assert "spring" in models.names()
    models.unregister("spring")
    assert "spring" not in models.names()
    with pytest.raises(flightsim.CaseError, match="`model` is the string 'spring'; expected one of"):
        flightsim.run({"model": "spring"})
    models.register(SPRING)


def test_single_flight_matches_the_exact_oscillator(spring):
    result = flightsim.run(
        {"model": "spring", "initial": {"x_m": 0.2}, "simulation": {"rtol": 1e-10, "atol": 1e-12}}
    )
    t = result.timeseries["t_s"]
    assert list(result.timeseries) == ["t_s", "x_m", "v_mps"]
    assert np.max(np.abs(result.timeseries["x_m"] - 0.2 * np.cos(2.0 * t))) < 1e-8
    assert result.results["t_first_zero_s"] == pytest.approx(quarter_period(), abs=1e-8)
    assert result.answer.startswith("Mass on a spring, spring: at t = 10 s, x = ")
    assert list(result.figures()) == ["states_vs_time"]


def test_sweep_of_the_stiffness_gives_the_quarter_periods(spring):
    result = flightsim.run({"model": "spring", "sweep": {"k_npm": [1.0, 4.0, 16.0]}})
    sweep = result.tables["sweep.csv"]
    assert list(sweep) == ["k_npm", "t_first_zero_s", "final_x_m"]
    np.testing.assert_allclose(sweep["t_first_zero_s"], [quarter_period(k) for k in (1, 4, 16)], rtol=1e-6)
    assert result.results["min"]["at"] == {"k_npm": 16.0}


def test_dispersion_of_the_mass_is_seeded_and_summarised(spring):
    case = {
        "model": "spring",
        "dispersion": {"n": 200, "seed": 3, "m_kg": {"dist": "uniform", "low": 0.5, "high": 2}},
    }
    first, again = flightsim.run(case), flightsim.run(case)
    drawn = first.tables["dispersion.csv"]["m_kg"]
    np.testing.assert_array_equal(drawn, again.tables["dispersion.csv"]["m_kg"])
    expected = [quarter_period(4.0, m) for m in drawn]
    np.testing.assert_allclose(first.tables["dispersion.csv"]["t_first_zero_s"], expected, rtol=1e-6)
    p50 = first.results["percentiles"]["t_first_zero_s"]["p50"]
    assert p50 == pytest.approx(np.median(expected), rel=1e-6)


def test_bad_input_to_a_registered_model_names_the_key(spring):
    with pytest.raises(flightsim.CaseError, match=r"`parameters.k_npm` must be > 0, got -1"):
        flightsim.run({"model": "spring", "parameters": {"k_npm": -1}})
    with pytest.raises(flightsim.CaseError, match=r"`sweep.result` is not a result of a spring batch"):
        flightsim.run({"model": "spring", "sweep": {"k_npm": [1, 2], "result": "x_final"}})


def test_flightsim_run_runs_a_registered_model(spring, cli, tmp_path):
    (tmp_path / "spring.yaml").write_text(
        "model: spring\nexpect:\n  t_first_zero_s: {value: 0.7853982, tol: 1e-6}\n"
    )
    result = cli("run", tmp_path / "spring.yaml")
    assert result.exit_code == 0, result.output
    assert result.stdout.startswith("PASS spring: t 10 s: x = ")
    summary = json.loads((tmp_path / "out" / "spring" / "summary.json").read_text())
    assert summary["files"] == ["timeseries.csv", "states_vs_time.png", "summary.json"]
