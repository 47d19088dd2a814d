"""The Boeing 727's equations for the compiled kernel (``simulation.kernel: compiled``).

The same right-hand side and event as :mod:`~flightsim.models.b727.equations`, written for one
case in plain scalar Python so that numba compiles them (:mod:`flightsim.integrate.compiled`):
``y`` is one case's state, ``p`` its parameters as floats in the order of
:class:`~flightsim.models.b727.equations.B727Params`' fields followed by the four controls'
values in the order of :class:`~flightsim.models.b727.equations.B727Inputs`' (constant over the
stretch between two switching times that the kernel is flying), and the results go into the
array given last. The
arithmetic is that of :func:`equations.rhs` term by term (``tests/models/b727/test_kernel.py``
holds the two to each other).
"""

from __future__ import annotations

import dataclasses
import math

from flightsim.models.b727.equations import (
    ALPHA,
    BETA,
    PHI,
    PSI,
    THETA,
    THETA_STOP_RAD,
    B727Inputs,
    B727Params,
    H,
    P,
    Q,
    R,
    U,
    X,
    Y,
)

NAMES = tuple(f.name for f in dataclasses.fields(B727Params)) + tuple(
    f.name for f in dataclasses.fields(B727Inputs)
)
"""What each entry of ``p`` is: the parameters' fields, then the controls'."""
_AT = {name: i for i, name in enumerate(NAMES)}
U0 = _AT["u0_ftps"]
A_U, A_ALPHA, A_Q, A_G, A_DE = (_AT["alpha_" + t] for t in ("u", "alpha", "q", "gravity", "elevator"))
U_U, U_AD, U_ALPHA, U_Q, U_THETA, U_DE, U_DT = (
    _AT["u_" + t] for t in ("u", "alphadot", "alpha", "q", "theta", "elevator", "throttle")
)
Q_AD, Q_U, Q_ALPHA, Q_Q, Q_DE = (_AT["q_" + t] for t in ("alphadot", "u", "alpha", "q", "elevator"))
B_BETA, B_P, B_R, B_G, B_DR = (_AT["beta_" + t] for t in ("beta", "p", "r", "gravity", "rudder"))
P_P, P_R, P_BD, P_BETA, P_DA, P_DR = (
    _AT["p_" + t] for t in ("p", "r", "betadot", "beta", "aileron", "rudder")
)
R_P, R_R, R_BD, R_BETA, R_DA, R_DR = (
    _AT["r_" + t] for t in ("p", "r", "betadot", "beta", "aileron", "rudder")
)
DE, DT, DA, DR = (_AT[name] for name in ("elevator_rad", "throttle", "aileron_rad", "rudder_rad"))

COS_STOP = math.cos(THETA_STOP_RAD)
EVENTS = ("euler_singularity",)
"""The events :func:`events` evaluates, in the order of the model's ``Ode.events``."""


def rhs(t, y, p, dydt):
    """:func:`equations.rhs` of one case, its controls ``p``'s last four values."""
    u, alpha, q, p_rate, r, beta, theta = y[U], y[ALPHA], y[Q], y[P], y[R], y[BETA], y[THETA]
    de, dT, da, dr = p[DE], p[DT], p[DA], p[DR]
    c_th, c_ph, c_ps = math.cos(theta), math.cos(y[PHI]), math.cos(y[PSI])
    s_th, s_ph, s_ps = math.sin(theta), math.sin(y[PHI]), math.sin(y[PSI])
    tan_alpha, tan_beta = math.tan(alpha), math.tan(beta)

    dalpha_dt = p[A_U] * u + p[A_ALPHA] * alpha + p[A_Q] * q + p[A_G] * (c_th * c_ph - 1.0) + p[A_DE] * de
    dydt[ALPHA] = dalpha_dt
    dydt[U] = (
        p[U_U] * u
        + p[U_AD] * dalpha_dt
        + p[U_ALPHA] * alpha
        + p[U_Q] * q
        + p[U_THETA] * theta
        + p[U_DE] * de
        + p[U_DT] * dT
    )
    dydt[Q] = p[Q_AD] * dalpha_dt + p[Q_U] * u + p[Q_ALPHA] * alpha + p[Q_Q] * q + p[Q_DE] * de

    dbeta_dt = p[B_BETA] * beta + p[B_P] * p_rate + p[B_R] * r + p[B_G] * c_th * s_ph + p[B_DR] * dr
    dydt[BETA] = dbeta_dt
    dydt[P] = (
        p[P_P] * p_rate + p[P_R] * r + p[P_BD] * dbeta_dt + p[P_BETA] * beta + p[P_DA] * da + p[P_DR] * dr
    )
    dydt[R] = (
        p[R_P] * p_rate + p[R_R] * r + p[R_BD] * dbeta_dt + p[R_BETA] * beta + p[R_DA] * da + p[R_DR] * dr
    )

    q_s_r_c = q * s_ph + r * c_ph
    dydt[THETA] = q * c_ph - r * s_ph
    dydt[PHI] = p_rate + q_s_r_c * s_th / c_th
    dydt[PSI] = q_s_r_c / c_th

    # equations.to_inertial of the body velocity (U, U tan(beta), U tan(alpha)); z down
    speed = p[U0] + u
    forward, right, down = speed, speed * tan_beta, speed * tan_alpha
    b_rolled = c_ph * right - s_ph * down
    c_rolled = s_ph * right + c_ph * down
    a_pitched = c_th * forward + s_th * c_rolled
    dydt[X] = c_ps * a_pitched - s_ps * b_rolled
    dydt[Y] = s_ps * a_pitched + c_ps * b_rolled
    dydt[H] = -(-s_th * forward + c_th * c_rolled)


def events(t, y, p, g):
    """:func:`equations.euler_singularity` of one case, into ``g``."""
    g[0] = math.cos(y[THETA]) - COS_STOP
