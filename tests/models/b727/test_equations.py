"""B727 equations (SPEC §1.2): the right-hand side written out by hand, the rotation, the start's limits."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flightsim.integrate import per_case
from flightsim.models.b727 import equations as model
from flightsim.schema import Invalid, convert

P = model.B727Params()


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


@pytest.mark.parametrize("theta", [math.pi / 2, 1.5708, -1.5708, math.radians(86)])
def test_an_euler_singular_start_is_refused(theta):
    with pytest.raises(Invalid, match=r"`theta_rad` must be within \+-1\.48353 rad \(85 deg\).*singular"):
        model.B727Initial(theta_rad=theta)
