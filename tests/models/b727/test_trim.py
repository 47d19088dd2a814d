"""Trim to a commanded steady flight: a root of the nonlinear equations, the linear estimate close
to it, and a flight started there that stays there for 600 s."""

from __future__ import annotations

import math

import numpy as np
import pytest

import flightsim
from flightsim.models.b727 import equations as model
from flightsim.models.b727 import linear, trim
from flightsim.schema import Invalid
from tests.models.b727.flights import P


class Held:
    def __init__(self, values):
        self.values = tuple(values)

    def __call__(self, t):
        return self.values


def test_the_trim_is_a_root_of_the_nonlinear_steady_equations():
    command = trim.Trim(enabled=True, u_ftps=20.0, gamma_rad=0.0)
    found = trim.solve(P, command)
    f = model.rhs(0.0, found.state, P, Held(found.controls))
    assert np.max(np.abs(f[list(trim.STEADY)])) <= 1e-13
    assert found.residual <= 1e-13
    assert found.state[model.U] == 20.0
    # wings level, no sideslip: the climb angle is theta - alpha
    assert found.state[model.THETA] - found.state[model.ALPHA] == pytest.approx(0.0, abs=1e-14)
    assert f[model.H] == pytest.approx(0.0, abs=1e-9)


def test_the_linear_estimate_lands_within_the_neglected_cosine_of_the_root():
    """Solve A x + B u = 0 for (de, dT, alpha) with theta = alpha + gamma: off by O(theta^2)."""
    command = trim.Trim(enabled=True, u_ftps=20.0, gamma_rad=0.02)
    found = trim.solve(P, command)
    a, b = linear.matrices(P)
    rows = [model.U, model.ALPHA, model.Q]
    # unknowns de, dT, alpha; theta = alpha + gamma; u given
    m = np.column_stack([b[rows, 0], b[rows, 1], a[rows, model.ALPHA] + a[rows, model.THETA]])
    rhs = -(a[rows, model.U] * command.u_ftps + a[rows, model.THETA] * command.gamma_rad)
    de, dt, alpha = np.linalg.solve(m, rhs)
    theta = found.state[model.THETA]
    assert found.controls[0] == pytest.approx(de, abs=5 * theta**2)
    assert found.state[model.ALPHA] == pytest.approx(alpha, abs=5 * theta**2)
    assert found.controls[1] == pytest.approx(dt, rel=1e-3)
    assert math.asin(math.sin(theta - found.state[model.ALPHA])) == pytest.approx(0.02, abs=1e-12)


@pytest.mark.parametrize("u,gamma", [(20.0, 0.0), (0.0, 0.05), (-30.0, -0.03)])
def test_a_flight_from_the_trim_stays_there_for_600_s(u, gamma):
    result = flightsim.run(
        {
            "model": "b727",
            "trim": {"enabled": True, "u_ftps": u, "gamma_rad": gamma},
            "simulation": {"t_final": 600.0, "output_step": 5.0, "rtol": 1e-10, "atol": 1e-10},
        }
    )
    found = result.results["commanded_trim"]
    series = result.timeseries
    for column in ("u_ftps", "alpha_rad", "theta_rad"):
        reference = u if column == "u_ftps" else found[column]
        drift = np.max(np.abs(series[column] - reference))
        assert drift <= 1e-7 * max(1.0, abs(reference)), column
    for column in ("q_radps", "p_radps", "r_radps", "beta_rad", "phi_rad", "psi_rad", "y_ft"):
        assert np.max(np.abs(series[column])) <= 1e-9, column
    # a straight climb (or descent) at gamma: h rises at |V| sin(gamma), |V| = (u0 + u) / cos(alpha)
    speed = (P.u0_ftps + u) / math.cos(found["alpha_rad"])
    assert series["h_ft"][-1] - P.h0_ft == pytest.approx(600.0 * speed * math.sin(gamma), abs=1e-4)
    assert series["elevator_rad"][0] == found["elevator_rad"] and series["throttle"][-1] == found["throttle"]


def test_inputs_add_to_the_trim_and_the_linear_model_is_taken_there():
    result = flightsim.run(
        {
            "model": "b727",
            "trim": {"enabled": True, "u_ftps": 20.0},
            "inputs": {"elevator_rad": {"kind": "step", "amplitude": 0.001, "start": 1.0}, "throttle": 1.0},
            "linearize": {"enabled": True},
        }
    )
    found = result.results["commanded_trim"]
    series = result.timeseries
    assert series["elevator_rad"][0] == found["elevator_rad"]
    assert series["elevator_rad"][-1] == pytest.approx(found["elevator_rad"] + 0.001, abs=1e-15)
    assert series["throttle"][0] == found["throttle"] + 1.0
    reference = result.linear_model["reference"]
    assert reference["inputs"]["elevator_rad"] == found["elevator_rad"]
    assert reference["state"]["theta_rad"] == found["theta_rad"]


@pytest.mark.parametrize(
    "keys,message",
    [
        (["trim.gamma_rad=0.6"], "`trim.gamma_rad` must be <= 0.523599"),
        (["trim.u_ftps=-900"], "`trim.u_ftps` must be > -u0 = -832"),
        (
            ["sweep={initial.alpha_rad: [0, 0.1]}"],
            "`trim.enabled` cannot go with a sweep or dispersion",
        ),
    ],
)
def test_a_bad_trim_exits_2_naming_the_key(cli, tmp_path, keys, message):
    args = ["b727", "--set", "trim.enabled=true", "--out", "bad"]
    for key in keys:
        args += ["--set", key]
    result = cli(*args)
    assert result.exit_code == 2, result.output
    assert message in result.stderr
    assert not (tmp_path / "bad").exists()


def test_a_root_beyond_the_angle_limits_is_refused_saying_so(cli, tmp_path):
    """At 20,000 ft/s the only root the finder reaches has wrapped angles: a converged root, but
    no flight the equations can start from, and the message says which."""
    result = cli(
        *["b727", "--set", "trim.enabled=true", "--set", "trim.u_ftps=20000", "--set", "trim.gamma_rad=0.5"]
    )
    assert result.exit_code == 2, result.output
    assert "`trim` has no steady flight at u = 20000 ft/s, gamma = 0.5 rad: the root found has alpha = " in (
        result.stderr
    )
    assert "beyond the model's +-1.48353 rad (85 deg)." in result.stderr
    assert result.stderr.count("\n") == 1 and "converged" not in result.stderr


def test_a_root_finder_that_stops_short_is_reported_in_one_line(monkeypatch):
    monkeypatch.setattr(trim, "TOLERANCE", 0.0)
    with pytest.raises(Invalid) as err:
        trim.solve(P, trim.Trim(enabled=True, u_ftps=20.0, gamma_rad=0.0))
    message = str(err.value)
    assert "the root finder stopped with a residual of " in message and message.endswith(", above 0.")
    assert "\n" not in message


def test_the_modes_are_taken_at_the_commanded_flight():
    from flightsim.models.b727 import modes

    command = {"enabled": True, "u_ftps": 20.0, "gamma_rad": 0.1}
    result = flightsim.run({"model": "b727", "trim": command, "simulation": {"t_final": 1.0}})
    state = trim.solve(P, trim.Trim(**command)).state
    block = modes.jacobian(P, state)[np.ix_(modes.MODE_STATES, modes.MODE_STATES)]
    expected = np.linalg.eigvals(block)
    for mode in result.results["modes"]:
        value = complex(mode["eigenvalue_re"], mode["eigenvalue_im"])
        assert np.min(np.abs(expected - value)) <= 1e-10 * abs(value)
    level = flightsim.run({"model": "b727", "simulation": {"t_final": 1.0}}).results["modes"]
    spiral = {m["name"]: m["t_half_s"] for m in result.results["modes"]}["spiral"]
    assert spiral > 2 * {m["name"]: m["t_half_s"] for m in level}["spiral"]  # climbing at 0.1 rad
