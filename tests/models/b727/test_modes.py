"""B727 linearisation and natural modes: the exact Jacobian, the five named modes, free responses."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg

from flightsim.models.b727 import equations as model
from flightsim.models.b727 import modes as modal
from flightsim.models.b727 import text as b727_text
from tests.models.b727.flights import TRIM, P, fly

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
