"""The B727's linear model: A and B against a linearisation by hand, transfer functions against
python-control's ss2tf, the nonlinear response to a small input, and the file's contract."""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

import flightsim
from flightsim.models.b727 import equations as model
from flightsim.models.b727 import linear
from tests.models.b727.flights import P

control = pytest.importorskip("control")

U, ALPHA, Q, P_, R, BETA, THETA, PHI, PSI, X, Y, H = range(12)
DE, DT, DA, DR = range(4)


def by_hand(k: model.B727Params) -> tuple[np.ndarray, np.ndarray]:
    """A and B written from the equations of SPEC §1.2 at trim (theta = phi = psi = 0, U = u0).

    alpha' and beta' are substituted into u', q', p' and r'; d(cos theta cos phi)/d(theta, phi)
    is zero and d(cos theta sin phi)/d phi is one at trim; the Euler rates are q, p and r; the
    trajectory is x' = u0 + u, y' = u0 (psi + beta), h' = u0 (theta - alpha).
    """
    a, b = np.zeros((12, 12)), np.zeros((12, 4))
    a[ALPHA, [U, ALPHA, Q]] = k.alpha_u, k.alpha_alpha, k.alpha_q
    b[ALPHA, DE] = k.alpha_elevator
    for row, through, direct, control_ in (
        (U, k.u_alphadot, {U: k.u_u, ALPHA: k.u_alpha, Q: k.u_q, THETA: k.u_theta}, {DE: k.u_elevator}),
        (Q, k.q_alphadot, {U: k.q_u, ALPHA: k.q_alpha, Q: k.q_q}, {DE: k.q_elevator}),
    ):
        a[row] = through * a[ALPHA]
        b[row] = through * b[ALPHA]
        for column, value in direct.items():
            a[row, column] += value
        for column, value in control_.items():
            b[row, column] += value
    b[U, DT] += k.u_throttle
    a[BETA, [BETA, P_, R, PHI]] = k.beta_beta, k.beta_p, k.beta_r, k.beta_gravity
    b[BETA, DR] = k.beta_rudder
    for row, through, direct, control_ in (
        (P_, k.p_betadot, {P_: k.p_p, R: k.p_r, BETA: k.p_beta}, {DA: k.p_aileron, DR: k.p_rudder}),
        (R, k.r_betadot, {P_: k.r_p, R: k.r_r, BETA: k.r_beta}, {DA: k.r_aileron, DR: k.r_rudder}),
    ):
        a[row] = through * a[BETA]
        b[row] = through * b[BETA]
        for column, value in direct.items():
            a[row, column] += value
        for column, value in control_.items():
            b[row, column] += value
    a[THETA, Q] = a[PHI, P_] = a[PSI, R] = 1.0
    a[X, U] = 1.0
    a[Y, [PSI, BETA]] = k.u0_ftps
    a[H, [THETA, ALPHA]] = k.u0_ftps, -k.u0_ftps
    return a, b


def test_a_and_b_agree_with_the_linearisation_by_hand():
    a, b = linear.matrices(P)
    hand_a, hand_b = by_hand(P)
    np.testing.assert_allclose(a, hand_a, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(b, hand_b, rtol=1e-13, atol=1e-15)
    assert a.shape == (12, 12) and b.shape == (12, 4)


def test_the_subsystems_decouple_exactly_at_trim():
    a, b = linear.matrices(P)
    long = [U, ALPHA, Q, THETA]
    lat = [P_, R, BETA, PHI]
    assert (a[np.ix_(long, lat)] == 0).all() and (a[np.ix_(lat, long)] == 0).all()
    assert (b[np.ix_(long, [DA, DR])] == 0).all() and (b[np.ix_(lat, [DE, DT])] == 0).all()
    document = linear.linear_model(P)
    assert {name: s["decoupled"] for name, s in document["subsystems"].items()} == {
        "longitudinal": True,
        "lateral": True,
    }


PAIRS = [
    "elevator_rad:theta_rad",
    "aileron_rad:phi_rad",
    "rudder_rad:r_radps",
    "throttle:u_ftps",
    "elevator_rad:h_ft",
    "rudder_rad:psi_rad",
    "aileron_rad:y_ft",
]


@pytest.mark.parametrize("pair", PAIRS)
def test_transfer_functions_agree_with_python_control_on_the_full_twelve_states(pair):
    given, wanted = linear.parse_pair(pair)
    hand_a, hand_b = by_hand(P)
    j, i = linear.INPUTS.index(given), linear.STATE_COLUMNS.index(wanted)
    c = np.zeros((1, 12))
    c[0, i] = 1.0
    reference = control.ss2tf(hand_a, hand_b[:, [j]], c, np.zeros((1, 1)))
    (tf,) = linear.linear_model(P, (pair,))["transfer_functions"]
    assert (tf["input"], tf["output"]) == (given, wanted)
    num, den = np.array(tf["numerator"]), np.array(tf["denominator"])
    assert num[0] != 0.0 and den[0] == 1.0 and num.size < den.size
    for s in (0.01j, 0.3 + 0.5j, 2j, -0.2 + 3j, 10.0):
        ours = np.polyval(num, s) / np.polyval(den, s)
        theirs = complex(reference(s))
        assert abs(ours - theirs) <= 1e-9 * abs(theirs), s
    poles = np.array([complex(p["re"], p["im"]) for p in tf["poles"]])
    np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(np.roots(den)), atol=1e-8)
    if tf["dc_gain"] is None:
        assert den[-1] == 0.0
    else:
        # the steady state of the eight coupled states (psi and the positions are integrators)
        coupled = [U, ALPHA, Q, P_, R, BETA, THETA, PHI]
        steady = np.linalg.solve(hand_a[np.ix_(coupled, coupled)], -hand_b[coupled, j])
        assert tf["dc_gain"] == pytest.approx(steady[coupled.index(i)], rel=1e-9, abs=1e-14)


def test_theta_per_elevator_is_the_longitudinal_fourth_order_with_a_negative_dc_gain():
    (tf,) = linear.linear_model(P, ("elevator_rad:theta_rad",))["transfer_functions"]
    assert tf["states"] == ["u_ftps", "alpha_rad", "q_radps", "theta_rad"]
    assert len(tf["denominator"]) == 5 and len(tf["numerator"]) == 3
    # leading coefficient: theta'' = q' = q_de de + q_alphadot alpha_de de
    assert tf["numerator"][0] == pytest.approx(P.q_elevator + P.q_alphadot * P.alpha_elevator, rel=1e-15)
    assert tf["dc_gain"] < 0  # trailing edge down (positive) pitches the nose down


def test_the_nonlinear_response_to_a_small_elevator_step_follows_the_linear_model():
    a, b = linear.matrices(P)
    y0 = model.trim_state(P)
    t = np.linspace(0.0, 20.0, 41)
    u = np.array([1e-4, 0.0, 0.0, 0.0])

    class Step(model.B727Inputs):
        def __call__(self, time):
            return tuple(u)

    run = scipy.integrate.solve_ivp(
        lambda time, y: model.rhs(time, y, P, Step()), (0, 20), y0, t_eval=t, rtol=1e-11, atol=1e-12
    )
    block = np.zeros((16, 16))
    block[:12, :12], block[:12, 12:] = a, b
    steady = model.rhs(0.0, y0, P)
    for k, time in enumerate(t):
        linear_y = y0 + steady * time + (scipy.linalg.expm(block * time) @ np.r_[np.zeros(12), u])[:12]
        assert abs(run.y[THETA, k] - linear_y[THETA]) <= 1e-3 * 1e-4 + 1e-9


def test_bad_pairs_are_refused_with_the_reason():
    with pytest.raises(ValueError, match="INPUT:OUTPUT"):
        linear.parse_pair("elevator_rad")
    with pytest.raises(ValueError, match="the inputs are elevator_rad, throttle"):
        linear.parse_pair("stick:theta_rad")
    with pytest.raises(ValueError, match="the outputs are the states"):
        linear.parse_pair("elevator_rad:gamma_rad")
    with pytest.raises(ValueError, match="does not depend on the input"):
        linear.linear_model(P, ("aileron_rad:theta_rad",))


def test_the_api_and_python_control():
    found = flightsim.run(
        {"model": "b727", "linearize": {"enabled": True, "transfer_functions": ["elevator_rad:theta_rad"]}}
    )
    document = found.linear_model
    assert document["A"] == linear.matrices(P)[0].tolist()
    assert found.results["linear_model"]["transfer_functions"] == document["transfer_functions"]
    assert "linear_model.json" in found.summary["files"]
    objects = found.to_control()
    assert isinstance(objects["state_space"], control.StateSpace)
    tf = objects["elevator_rad:theta_rad"]
    assert control.dcgain(tf) == pytest.approx(document["transfer_functions"][0]["dc_gain"], rel=1e-12)
    assert flightsim.linearize({"model": "b727"})["transfer_functions"][1]["output"] == "phi_rad"
    with pytest.raises(ValueError, match="no linear model"):
        flightsim.run({"model": "b727"}).to_control()
    with pytest.raises(flightsim.CaseError, match="cannot be linearised"):
        flightsim.linearize({"model": "glider"})
    with pytest.raises(flightsim.CaseError, match="does not depend"):
        flightsim.linearize({"model": "b727"}, ["aileron_rad:theta_rad"])


def test_the_command_writes_linear_model_json(cli, tmp_path):
    result = cli("b727", "--tf", "elevator_rad:theta_rad", "--tf", "rudder_rad:r_radps", "--no-plots")
    assert result.exit_code == 0, result.output
    out = tmp_path / "out" / "b727"
    document = json.loads((out / "linear_model.json").read_text())
    assert [(t["input"], t["output"]) for t in document["transfer_functions"]] == [
        ("elevator_rad", "theta_rad"),
        ("rudder_rad", "r_radps"),
    ]
    assert document["states"] == list(linear.STATE_COLUMNS) and document["inputs"] == list(linear.INPUTS)
    summary = json.loads((out / "summary.json").read_text())
    assert "linear_model.json" in summary["files"]
    assert "theta_rad / elevator_rad = (-2.60168 s^2" in result.stdout
    default = cli("b727", "--linearize", "--no-plots", "--out", "lin")
    pairs = json.loads((tmp_path / "lin" / "linear_model.json").read_text())["transfer_functions"]
    assert [(t["input"], t["output"]) for t in pairs] == [
        ("elevator_rad", "theta_rad"),
        ("aileron_rad", "phi_rad"),
    ]
    assert default.exit_code == 0


def test_a_bad_pair_exits_2_naming_the_option_and_writes_nothing(cli, tmp_path):
    result = cli("b727", "--tf", "elevator_rad:gamma", "--out", "bad")
    assert result.exit_code == 2
    assert "option --tf: `linearize.transfer_functions.0` names the output 'gamma'" in result.stderr
    assert not (tmp_path / "bad").exists()
    structural = cli("b727", "--tf", "aileron_rad:theta_rad", "--out", "bad")
    assert structural.exit_code == 2, structural.output
    assert "aileron_rad:theta_rad" in structural.stderr and not (tmp_path / "bad").exists()
