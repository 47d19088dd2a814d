"""B727 physics: the equations by hand, trim, linearisation, symmetry, rotation, natural modes."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from flightsim.cases import Simulation
from flightsim.errors import IntegrationError
from flightsim.integrate import Settings, per_case
from flightsim.models.b727 import equations as model
from flightsim.models.b727 import modes as modal
from flightsim.models.b727 import study as sixdof
from flightsim.models.b727 import text as b727_text
from flightsim.schema import Invalid, convert

P = model.B727Params()
TRIM = model.trim_state(P)
TIGHT = Settings(t_final=30.0, output_step=0.5, rtol=1e-12, atol=1e-12, method="DOP853")


def fly(y0, t_final: float, step: float, *, rtol: float = 1e-11, atol: float = 1e-13, params=P):
    initial = model.B727Initial(**{s.column: float(v) for s, v in zip(model.STATES, y0, strict=True)})
    return sixdof.fly(params, initial, model.NO_INPUTS, Settings(t_final, step, rtol=rtol, atol=atol))


def by_hand(y, de=0.0, dT=0.0, da=0.0, dr=0.0) -> np.ndarray:
    """SPEC §1.2 written out with the source's numbers and an explicit Rz Ry Rx matrix product."""
    u, alpha, q, p, r, beta, theta, phi, psi = y[:9]
    alphadot = (
        -0.0001 * u
        - 0.9967 * alpha
        + 1.0046 * q
        + 0.03867 * (math.cos(theta) * math.cos(phi) - 1)
        - 0.03827 * de
    )
    udot = (
        -0.01008 * u + 2.425 * alphadot + 7.055 * alpha - 2.308 * q - 32.17 * theta - 0.9679 * de + 0.004 * dT
    )
    qdot = 0.8277 * alphadot - 0.000013 * u - 3.326 * alpha - 1.337 * q - 2.57 * de
    betadot = (
        -0.2127 * beta - 0.0011 * p - 0.9957 * r + 0.03867 * math.cos(theta) * math.sin(phi) + 0.03259 * dr
    )
    pdot = -2.5612 * p + 0.7245 * r - 0.0677 * betadot - 14.0174 * beta + 0.4395 * da + 0.3830 * dr
    rdot = 0.8476 * p - 0.4155 * r + 0.3564 * betadot + 6.6931 * beta - 0.1556 * da - 0.7090 * dr
    thetadot = q * math.cos(phi) - r * math.sin(phi)
    phidot = p + q * math.sin(phi) * math.tan(theta) + r * math.cos(phi) * math.tan(theta)
    psidot = (q * math.sin(phi) + r * math.cos(phi)) / math.cos(theta)
    rz = np.array([[math.cos(psi), -math.sin(psi), 0], [math.sin(psi), math.cos(psi), 0], [0, 0, 1]])
    ry = np.array([[math.cos(theta), 0, math.sin(theta)], [0, 1, 0], [-math.sin(theta), 0, math.cos(theta)]])
    rx = np.array([[1, 0, 0], [0, math.cos(phi), -math.sin(phi)], [0, math.sin(phi), math.cos(phi)]])
    big_u = 832.0 + u
    xdot, ydot, zdot = rz @ ry @ rx @ np.array([big_u, big_u * math.tan(beta), big_u * math.tan(alpha)])
    return np.array([udot, alphadot, qdot, pdot, rdot, betadot, thetadot, phidot, psidot, xdot, ydot, -zdot])


STATE = np.array([12.0, 0.07, -0.03, 0.05, 0.02, -0.04, 0.15, -0.3, 0.8, 1e4, -300.0, 26_000.0])


def test_rhs_matches_the_equations_written_out_by_hand():
    assert model.rhs(0.0, STATE, P) == pytest.approx(by_hand(STATE), rel=1e-13, abs=1e-15)


def test_rhs_with_every_control():
    inputs = convert(
        model.B727Inputs,
        {"elevator_rad": 0.01, "throttle": 3.0, "aileron_rad": -0.02, "rudder_rad": 0.015},
        ("inputs",),
    )
    expected = by_hand(STATE, de=0.01, dT=3.0, da=-0.02, dr=0.015)
    assert model.rhs(0.0, STATE, P, inputs) == pytest.approx(expected, rel=1e-13, abs=1e-15)


def test_rhs_broadcasts_over_cases_and_parameter_arrays():
    rng = np.random.default_rng(7)
    y = STATE[:, None] * (1.0 + 0.3 * rng.standard_normal((12, 5)))
    u0 = np.array([700.0, 832.0, 900.0, 650.0, 1000.0])
    stacked = model.rhs(0.0, y, per_case(P, u0_ftps=u0, p_beta=-14.0 + u0 / 1000))
    assert stacked.shape == (12, 5)
    for j in range(5):
        single = model.rhs(0.0, y[:, j], dataclasses.replace(P, u0_ftps=u0[j], p_beta=-14.0 + u0[j] / 1000))
        assert stacked[:, j] == pytest.approx(single, rel=1e-15, abs=1e-18)


def test_trim_stays_exactly_at_trim():
    run = fly(TRIM, 600.0, 10.0, rtol=1e-8, atol=1e-8)
    angular = [model.STATES[i].column for i in range(model.X)]
    for name in angular:
        assert np.all(run[name] == 0.0), name
    assert np.all(run["y_ft"] == 0.0)
    assert np.all(run["h_ft"] == P.h0_ft)
    assert run["x_ft"] == pytest.approx(P.u0_ftps * run.t, rel=1e-13)


def test_a_pure_longitudinal_case_leaves_every_lateral_state_at_zero():
    y0 = TRIM.copy()
    y0[[model.U, model.ALPHA, model.Q, model.THETA]] = [5.0, 0.1, -0.02, 0.05]
    run = fly(y0, 60.0, 0.1, rtol=1e-8, atol=1e-8)
    for name in ("p_radps", "r_radps", "beta_rad", "phi_rad", "psi_rad", "y_ft"):
        assert np.all(run[name] == 0.0), name
    assert np.ptp(run["alpha_rad"]) > 0.1  # and the longitudinal motion did happen


@settings(max_examples=200, deadline=None)
@given(
    st.floats(-math.pi, math.pi),
    st.floats(-math.radians(89.9), math.radians(89.9)),
    st.floats(-2 * math.pi, 2 * math.pi),
)
def test_rotation_is_orthonormal_with_determinant_one(phi, theta, psi):
    rot = model.rotation(phi, theta, psi)
    assert rot.shape == (3, 3)
    assert rot @ rot.T == pytest.approx(np.eye(3), abs=1e-14)
    assert np.linalg.det(rot) == pytest.approx(1.0, abs=1e-14)


def test_rotation_is_rz_ry_rx_and_vectorizes():
    rng = np.random.default_rng(3)
    phi, theta, psi = rng.uniform(-1.5, 1.5, (3, 7))
    rots = model.rotation(phi, theta, psi)
    assert rots.shape == (3, 3, 7)
    for j in range(7):
        c, s = np.cos, np.sin
        rz = np.array([[c(psi[j]), -s(psi[j]), 0], [s(psi[j]), c(psi[j]), 0], [0, 0, 1]])
        ry = np.array([[c(theta[j]), 0, s(theta[j])], [0, 1, 0], [-s(theta[j]), 0, c(theta[j])]])
        rx = np.array([[1, 0, 0], [0, c(phi[j]), -s(phi[j])], [0, s(phi[j]), c(phi[j])]])
        assert rots[:, :, j] == pytest.approx(rz @ ry @ rx, abs=1e-15)
    # A level aircraft heading 90 deg right flies along +y; pitched up 30 deg it climbs (h' > 0).
    assert model.rotation(0.0, 0.0, math.pi / 2) @ [1, 0, 0] == pytest.approx([0, 1, 0], abs=1e-15)
    climbing = model.rhs(0.0, np.r_[np.zeros(6), math.radians(30), 0, 0, 0, 0, 0], P)
    assert climbing[model.H] == pytest.approx(832.0 * 0.5, rel=1e-14)


PERTURBATION = np.zeros(12)
PERTURBATION[: model.X] = [50.0, 0.5, 0.2, 0.3, -0.2, 0.4, 0.3, -0.5, 0.2]


def test_small_perturbations_follow_the_linearised_system_and_the_mismatch_shrinks_as_its_square():
    jacobian = modal.jacobian(P)
    steady = model.rhs(0.0, TRIM, P)  # x' = u0 at trim; J has a zero x column, so it just adds up
    times = (0.5, 2.0, 8.0, 30.0)
    mismatch = {}
    for eps in (1e-3, 1e-4):
        run = fly(TRIM + eps * PERTURBATION, 30.0, 0.5, rtol=1e-12, atol=1e-12)
        worst = np.zeros(12)
        for t in times:
            linear = TRIM + steady * t + scipy.linalg.expm(jacobian * t) @ (eps * PERTURBATION)
            k = int(np.flatnonzero(np.isclose(run.t, t))[0])
            worst = np.maximum(worst, np.abs(run.y[:, k] - linear))
            deviation = np.abs(linear - TRIM - steady * t)
            assert np.all(np.abs(run.y[:, k] - linear) <= 1e-2 * eps * PERTURBATION.max() + 0.05 * deviation)
        mismatch[eps] = worst
    ratio = mismatch[1e-3] / mismatch[1e-4]
    assert np.all((ratio > 80) & (ratio < 120)), ratio  # a factor 10 in eps, 100 in the mismatch


def test_mirror_symmetry_of_a_sideslip():
    y0 = TRIM.copy()
    y0[model.BETA] = 0.1
    mirrored = y0.copy()
    mirrored[model.BETA] = -0.1
    right, left = fly(y0, 60.0, 0.1, rtol=1e-8, atol=1e-8), fly(mirrored, 60.0, 0.1, rtol=1e-8, atol=1e-8)
    flips = {"beta_rad", "p_radps", "r_radps", "phi_rad", "psi_rad", "y_ft"}
    for name in right.names:
        sign = -1.0 if name in flips else 1.0
        scale = max(np.max(np.abs(right[name])), 1e-300)
        assert np.max(np.abs(left[name] - sign * right[name])) <= 1e-12 * scale, name
    assert np.max(np.abs(right["y_ft"])) > 100.0  # the flipped states really moved


def test_default_tolerances_are_converged_against_dop853_at_1e_12():
    y0 = TRIM.copy()
    y0[[model.ALPHA, model.BETA]] = 0.1
    defaults = Simulation(t_final=100.0, output_step=0.5)
    ours = sixdof.fly(P, _initial(y0), model.NO_INPUTS, defaults)
    tight = dataclasses.replace(defaults, method="DOP853", rtol=1e-12, atol=1e-12)
    ref = sixdof.fly(P, _initial(y0), model.NO_INPUTS, tight)
    for name in ("x_ft", "y_ft", "h_ft", "psi_rad", "u_ftps", "theta_rad"):
        assert ours.final[name] == pytest.approx(ref.final[name], rel=1e-6), name


def _initial(y0) -> model.B727Initial:
    return model.B727Initial(**{s.column: float(v) for s, v in zip(model.STATES, y0, strict=True)})


@pytest.mark.parametrize("theta", [math.pi / 2, 1.5708, -1.5708, math.radians(86)])
def test_an_euler_singular_start_is_refused(theta):
    with pytest.raises(Invalid, match=r"`theta_rad` must be within \+-1\.48353 rad \(85 deg\).*singular"):
        model.B727Initial(theta_rad=theta)


def test_a_run_that_pitches_to_the_singularity_stops_with_a_clear_error():
    y0 = TRIM.copy()
    y0[model.THETA], y0[model.Q] = 1.0, 3.0
    with pytest.raises(IntegrationError, match=r"pitch angle reached 89 deg at t = 0\.19\d* s.*singular"):
        fly(y0, 20.0, 0.1)


# Natural modes


MODES = {m.name: m for m in modal.natural_modes(P)}


def test_jacobian_is_exact_against_hand_derivatives_and_central_differences():
    jacobian = modal.jacobian(P)
    u, alpha, q, p, r, beta, theta, phi = (model.U, model.ALPHA, model.Q, model.P, model.R, model.BETA,
                                           model.THETA, model.PHI)  # fmt: skip
    # alpha' feeds u' and q': their alpha columns carry the alpha' coefficient times u_alphadot, q_alphadot.
    assert jacobian[u, alpha] == pytest.approx(7.055 + 2.425 * -0.9967, rel=1e-15)
    assert jacobian[q, alpha] == pytest.approx(-3.326 + 0.8277 * -0.9967, rel=1e-15)
    assert jacobian[q, q] == pytest.approx(-1.337 + 0.8277 * 1.0046, rel=1e-15)
    assert jacobian[p, beta] == pytest.approx(-14.0174 - 0.0677 * -0.2127, rel=1e-15)
    assert jacobian[r, phi] == pytest.approx(0.3564 * 0.03867, rel=1e-15)
    assert jacobian[u, theta] == -32.17 and jacobian[theta, q] == 1.0 and jacobian[phi, p] == 1.0
    assert jacobian[model.Y, model.PSI] == 832.0 and jacobian[model.H, alpha] == -832.0
    # Every column against central differences (truncation and rounding errors ~1e-8 at h = 1e-5).
    for j in range(12):
        h = 1e-5
        step = np.zeros(12)
        step[j] = h
        central = (model.rhs(0.0, TRIM + step, P) - model.rhs(0.0, TRIM - step, P)) / (2 * h)
        assert jacobian[:, j] == pytest.approx(central, abs=1e-7), model.STATES[j].column
    # psi feeds only the positions, the positions nothing: the Jacobian is block triangular and
    # its (psi, x, y, h) block strictly triangular, so four zero eigenvalues.
    assert np.all(jacobian[np.ix_(modal.MODE_STATES, modal.NEUTRAL_STATES)] == 0.0)
    assert np.all(jacobian[model.PSI, list(modal.NEUTRAL_STATES)] == 0.0)
    assert np.all(jacobian[:, [model.X, model.Y, model.H]] == 0.0)


def test_the_full_jacobian_has_the_modes_eigenvalues_and_four_zeros():
    values = np.linalg.eigvals(modal.jacobian(P))
    expected = [m.eigenvalue for m in MODES.values()] + [m.eigenvalue.conjugate() for m in MODES.values()]
    expected = [v for v in dict.fromkeys(expected)] + [0.0] * 4
    assert np.sort_complex(values) == pytest.approx(np.sort_complex(np.array(expected)), abs=1e-12)


def test_the_five_classical_modes_are_found_and_named():
    assert list(MODES) == ["short_period", "phugoid", "dutch_roll", "roll_subsidence", "spiral"]
    assert (
        MODES["short_period"].oscillatory and MODES["phugoid"].oscillatory and MODES["dutch_roll"].oscillatory
    )
    assert not MODES["roll_subsidence"].oscillatory and not MODES["spiral"].oscillatory
    assert all(m.stable for m in MODES.values())
    sp, ph, dr = MODES["short_period"], MODES["phugoid"], MODES["dutch_roll"]
    assert sp.participation["alpha_rad"] + sp.participation["q_radps"] > 0.99
    assert ph.participation["u_ftps"] + ph.participation["theta_rad"] > 0.98
    assert dr.participation["beta_rad"] + dr.participation["r_radps"] > 0.7
    assert MODES["roll_subsidence"].participation["p_radps"] > 0.6
    assert MODES["spiral"].participation["phi_rad"] > 0.85


def test_mode_entries_follow_the_output_contract():
    for mode in MODES.values():
        entry = mode.to_plain()
        assert {"name", "eigenvalue_re", "eigenvalue_im", "wn_radps", "zeta", "period_s", "t_half_s"} <= set(
            entry
        )
        value = complex(entry["eigenvalue_re"], entry["eigenvalue_im"])
        assert entry["wn_radps"] == pytest.approx(abs(value), rel=1e-15)
        assert entry["zeta"] == pytest.approx(-value.real / abs(value), rel=1e-15)
        assert entry["t_half_s"] == pytest.approx(math.log(2) / -value.real, rel=1e-15)
        if mode.oscillatory:
            assert entry["period_s"] == pytest.approx(2 * math.pi / value.imag, rel=1e-15)
        else:
            assert entry["period_s"] is None and entry["zeta"] == 1.0


def test_an_unstable_mode_reports_its_time_to_double():
    weak_dihedral = dataclasses.replace(P, p_beta=-1.0)  # too little roll from sideslip: the spiral diverges
    spiral = {m.name: m for m in modal.natural_modes(weak_dihedral)}["spiral"]
    assert spiral.eigenvalue.real > 0 and not spiral.stable
    entry = spiral.to_plain()
    assert "t_half_s" not in entry and entry["t_double_s"] == pytest.approx(
        math.log(2) / spiral.eigenvalue.real
    )
    assert entry["zeta"] == -1.0


def test_a_zero_eigenvalue_is_a_neutral_mode_not_a_division_by_zero():
    no_bank_feedback = dataclasses.replace(P, beta_gravity=0.0)  # phi then feeds nothing: spiral neutral
    spiral = {m.name: m for m in modal.natural_modes(no_bank_feedback)}["spiral"]
    assert spiral.eigenvalue == 0 and spiral.zeta is None and spiral.wn_radps == 0.0
    entry = spiral.to_plain()
    assert entry["t_half_s"] is None and "t_double_s" not in entry and entry["period_s"] is None
    assert "neutral" in b727_text.table([spiral])
    nothing_lateral = dataclasses.replace(
        P, **{f.name: 0.0 for f in dataclasses.fields(P) if f.name.startswith(("beta_", "p_", "r_"))}
    )
    names = [m.name for m in modal.natural_modes(nothing_lateral)]
    assert names[:2] == ["short_period", "phugoid"] and len(names) == 6  # and no exception


def _crossings(t: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Zero crossings of the samples ``s``, linearly interpolated (t = 0 excluded)."""
    i = np.flatnonzero(s[:-1] * s[1:] < 0)
    return t[i] - s[i] * (t[i + 1] - t[i]) / (s[i + 1] - s[i])


def _on_mode(mode: modal.Mode, amplitude: float) -> tuple[np.ndarray, str]:
    """A start on the mode's eigenvector (real part), and the state that takes most part in it."""
    matrix = modal.jacobian(P)[np.ix_(modal.MODE_STATES, modal.MODE_STATES)]
    values, vectors = np.linalg.eig(matrix)
    vector = vectors[:, int(np.argmin(np.abs(values - mode.eigenvalue)))]
    column = max(mode.participation, key=mode.participation.get)
    vector = vector / vector[modal.MODE_STATES.index(model.STATES.index(_state(column)))]
    y0 = TRIM.copy()
    y0[list(modal.MODE_STATES)] = amplitude * vector.real
    return y0, column


def _state(column: str):
    return next(s for s in model.STATES if s.column == column)


@pytest.mark.parametrize("name", ["short_period", "phugoid", "dutch_roll", "roll_subsidence", "spiral"])
def test_a_free_response_has_the_period_and_decay_of_its_named_mode(name):
    mode = MODES[name]
    y0, column = _on_mode(mode, 1e-3)
    if mode.oscillatory:
        run = fly(y0, 4 * mode.period_s, mode.period_s / 1000)
        signal = run[column]
        period = 2 * np.mean(np.diff(_crossings(run.t, signal)))
        assert period == pytest.approx(mode.period_s, rel=1e-2)
        t0 = 0.3 * mode.period_s  # an amplitude ratio over one period, away from the zeros
        ratio = np.interp(t0 + period, run.t, signal) / np.interp(t0, run.t, signal)
        assert math.log(2) / -math.log(ratio) * period == pytest.approx(mode.t_half_s, rel=1e-2)
    else:
        run = fly(y0, 2 * mode.t_half_s, mode.t_half_s / 1000)
        signal = run[column]
        assert signal[0] == pytest.approx(1e-3)
        halved = _crossings(run.t, signal - 0.5 * signal[0])
        assert halved[0] == pytest.approx(mode.t_half_s, rel=1e-2)


def test_a_speed_perturbation_oscillates_with_the_phugoid():
    y0 = TRIM.copy()
    y0[model.U] = 10.0  # 10 ft/s too fast: the aircraft climbs, slows, dives, ... for minutes
    run = fly(y0, 700.0, 0.1, rtol=1e-9, atol=1e-9)
    late = run.t > 30.0  # the short period has died out (e^{-0.75 * 30})
    crossings = _crossings(run.t[late], run["u_ftps"][late])
    assert 2 * np.mean(np.diff(crossings)) == pytest.approx(MODES["phugoid"].period_s, rel=1e-3)


def test_a_bank_angle_dies_away_with_the_spiral_mode():
    y0 = TRIM.copy()
    y0[model.PHI] = 0.05  # wings let go at 2.9 deg of bank
    run = fly(y0, 160.0, 0.05, rtol=1e-9, atol=1e-9)
    start = int(np.searchsorted(run.t, 20.0))  # roll subsidence and Dutch roll are gone
    halved = _crossings(run.t[start:], run["phi_rad"][start:] - 0.5 * run["phi_rad"][start])
    assert halved[0] - 20.0 == pytest.approx(MODES["spiral"].t_half_s, rel=1e-2)
