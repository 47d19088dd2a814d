"""Boeing 727 in six degrees of freedom (SPEC §1.2; AAE 421 HW 3, problem 2).

Perturbations from steady level flight at W = 130,000 lb, u0 = 832 ft/s, h0 = 27,000 ft, with
the Euler-angle kinematics and the trajectory in their full nonlinear form::

    alpha' = a_u u + a_alpha alpha + a_q q + a_g (cos(theta) cos(phi) - 1) + a_de de
    u'     = u_u u + u_alphadot alpha' + u_alpha alpha + u_q q + u_theta theta + u_de de + u_dT dT
    q'     = q_alphadot alpha' + q_u u + q_alpha alpha + q_q q + q_de de
    beta'  = b_beta beta + b_p p + b_r r + b_g cos(theta) sin(phi) + b_dr dr
    p'     = p_p p + p_r r + p_betadot beta' + p_beta beta + p_da da + p_dr dr
    r'     = r_p p + r_r r + r_betadot beta' + r_beta beta + r_da da + r_dr dr
    theta' = q cos(phi) - r sin(phi)
    phi'   = p + q sin(phi) tan(theta) + r cos(phi) tan(theta)
    psi'   = (q sin(phi) + r cos(phi)) sec(theta)
    [x', y', z'] = Rz(psi) Ry(theta) Rx(phi) [U, V, W],   h' = -z'
    U = u0 + u,  V = U tan(beta),  W = U tan(alpha)

alpha' and beta' appear on the right of other equations and are evaluated first. The inertial
frame is x forward (range), y right (lateral displacement), z down; h is altitude, up positive.
Controls are perturbations from trim: elevator ``de`` (the source's delta_theta), throttle
``dT``, aileron ``da`` (the source's delta_alpha) and rudder ``dr``; surfaces in rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flightsim.models import State
from flightsim.schedules import Constant, Inputs, Schedule
from flightsim.schema import Invalid, Record, param

STATES = (
    State("u_ftps", "ft/s", "forward-speed perturbation u", "longitudinal"),
    State("alpha_rad", "rad", "angle of attack alpha", "longitudinal", "α"),
    State("q_radps", "rad/s", "pitch rate q", "longitudinal"),
    State("p_radps", "rad/s", "roll rate p", "lateral"),
    State("r_radps", "rad/s", "yaw rate r", "lateral"),
    State("beta_rad", "rad", "sideslip beta", "lateral", "β"),
    State("theta_rad", "rad", "pitch angle theta", "longitudinal", "θ"),
    State("phi_rad", "rad", "bank angle phi", "lateral", "φ"),
    State("psi_rad", "rad", "heading psi", "lateral", "ψ"),
    State("x_ft", "ft", "range x", "position"),
    State("y_ft", "ft", "lateral displacement y", "position"),
    State("h_ft", "ft", "altitude h", "position"),
)
U, ALPHA, Q, P, R, BETA, THETA, PHI, PSI, X, Y, H = range(12)

ANGLE_LIMIT_RAD = math.radians(85.0)
"""Largest |alpha|, |beta| and |theta| a case may start from (tan and sec grow without bound at 90°)."""
THETA_STOP_RAD = math.radians(89.0)
"""|theta| at which a run stops: the Euler angles are singular at +-90° (gimbal lock)."""


@dataclass(frozen=True)
class B727Params(Record):
    """Reference flight condition and every coefficient; the defaults are the source's (HW 3, eqs 1-6).

    A coefficient ``<eq>_<term>`` multiplies ``term`` in the equation of ``eq'``. They are
    dimensional derivatives linearised at the reference condition: changing ``u0_ftps`` moves the
    trajectory (U = u0 + u) but not them (``alpha_gravity`` = ``beta_gravity`` = g/u0 of the
    source), and ``weight_lb`` is recorded for the summary only (it is inside the coefficients).
    """

    # Reference flight condition
    u0_ftps: float = param(832.0, gt=0.0, unit="ft/s", doc="trim speed u0")
    h0_ft: float = param(27_000.0, unit="ft", doc="trim altitude h0 (the altitude integrator's start)")
    weight_lb: float = param(130_000.0, gt=0.0, unit="lb", doc="weight W (informative)")
    # alpha' (eq 2)
    alpha_u: float = param(-0.0001, unit="rad/ft", doc="alpha' per u")
    alpha_alpha: float = param(-0.9967, unit="1/s", doc="alpha' per alpha")
    alpha_q: float = param(1.0046, unit="-", doc="alpha' per q")
    alpha_gravity: float = param(0.03867, unit="1/s", doc="alpha' per (cos(theta) cos(phi) - 1); g/u0")
    alpha_elevator: float = param(-0.03827, unit="1/s", doc="alpha' per elevator de")
    # u' (eq 1)
    u_u: float = param(-0.01008, unit="1/s", doc="u' per u")
    u_alphadot: float = param(2.425, unit="ft/rad", doc="u' per alpha'")
    u_alpha: float = param(7.055, unit="ft/s^2/rad", doc="u' per alpha")
    u_q: float = param(-2.308, unit="ft/s/rad", doc="u' per q")
    u_theta: float = param(-32.17, unit="ft/s^2/rad", doc="u' per theta (gravity, -g)")
    u_elevator: float = param(-0.9679, unit="ft/s^2/rad", doc="u' per elevator de")
    u_throttle: float = param(0.004, unit="ft/s^2 per throttle unit", doc="u' per throttle dT")
    # q' (eq 3)
    q_alphadot: float = param(0.8277, unit="1/s", doc="q' per alpha'")
    q_u: float = param(-0.000013, unit="rad/s^2/(ft/s)", doc="q' per u")
    q_alpha: float = param(-3.326, unit="1/s^2", doc="q' per alpha")
    q_q: float = param(-1.337, unit="1/s", doc="q' per q")
    q_elevator: float = param(-2.57, unit="1/s^2", doc="q' per elevator de")
    # beta' (eq 6)
    beta_beta: float = param(-0.2127, unit="1/s", doc="beta' per beta")
    beta_p: float = param(-0.0011, unit="-", doc="beta' per p")
    beta_r: float = param(-0.9957, unit="-", doc="beta' per r")
    beta_gravity: float = param(0.03867, unit="1/s", doc="beta' per cos(theta) sin(phi); g/u0")
    beta_rudder: float = param(0.03259, unit="1/s", doc="beta' per rudder dr")
    # p' (eq 4)
    p_p: float = param(-2.5612, unit="1/s", doc="p' per p")
    p_r: float = param(0.7245, unit="1/s", doc="p' per r")
    p_betadot: float = param(-0.0677, unit="1/s", doc="p' per beta'")
    p_beta: float = param(-14.0174, unit="1/s^2", doc="p' per beta")
    p_aileron: float = param(0.4395, unit="1/s^2", doc="p' per aileron da")
    p_rudder: float = param(0.3830, unit="1/s^2", doc="p' per rudder dr")
    # r' (eq 5)
    r_p: float = param(0.8476, unit="1/s", doc="r' per p")
    r_r: float = param(-0.4155, unit="1/s", doc="r' per r")
    r_betadot: float = param(0.3564, unit="1/s", doc="r' per beta'")
    r_beta: float = param(6.6931, unit="1/s^2", doc="r' per beta")
    r_aileron: float = param(-0.1556, unit="1/s^2", doc="r' per aileron da")
    r_rudder: float = param(-0.7090, unit="1/s^2", doc="r' per rudder dr")


@dataclass(frozen=True)
class B727Initial(Record):
    """Initial state, keyed by the timeseries column names; zero is trim, ``h_ft`` null is h0."""

    u_ftps: float = param(0.0, unit="ft/s", doc="forward-speed perturbation (U = u0 + u must stay > 0)")
    alpha_rad: float = param(0.0, unit="rad", doc="angle of attack")
    q_radps: float = param(0.0, unit="rad/s", doc="pitch rate")
    p_radps: float = param(0.0, unit="rad/s", doc="roll rate")
    r_radps: float = param(0.0, unit="rad/s", doc="yaw rate")
    beta_rad: float = param(0.0, unit="rad", doc="sideslip")
    theta_rad: float = param(0.0, unit="rad", doc="pitch angle, |theta| <= 85 deg")
    phi_rad: float = param(0.0, unit="rad", doc="bank angle")
    psi_rad: float = param(0.0, unit="rad", doc="heading")
    x_ft: float = param(0.0, unit="ft", doc="range")
    y_ft: float = param(0.0, unit="ft", doc="lateral displacement, right positive")
    h_ft: float | None = param(None, unit="ft", doc="altitude; null starts at the trim altitude h0")

    def check(self) -> None:
        reasons = {
            "alpha_rad": "W = U tan(alpha) grows without bound at 90 deg",
            "beta_rad": "V = U tan(beta) grows without bound at 90 deg",
            "theta_rad": "the Euler angles are singular at +-90 deg (the aircraft pointing straight "
            "up or down: roll and heading become one axis)",
        }
        for name, why in reasons.items():
            value = getattr(self, name)
            if abs(value) > ANGLE_LIMIT_RAD:
                raise Invalid(
                    name,
                    f"must be within +-{ANGLE_LIMIT_RAD:.5f} rad (85 deg), got {value:g} "
                    f"({math.degrees(value):.2f} deg): {why}",
                )

    def vector(self, params: B727Params) -> np.ndarray:
        """The state as the runner integrates it, shape ``(12,)`` (or ``(12, n)`` for per-case values)."""
        return np.array(np.broadcast_arrays(*initial_state(params, self)), dtype=float)


def initial_state(params: B727Params, initial: B727Initial) -> tuple:
    """Each state's initial value; a null ``h_ft`` starts at the trim altitude ``h0_ft``."""
    values = [getattr(initial, s.column) for s in STATES]
    values[H] = params.h0_ft if initial.h_ft is None else initial.h_ft
    return tuple(values)


@dataclass(frozen=True)
class B727Inputs(Inputs):
    """The four controls, each a number (held) or a schedule (:mod:`flightsim.schedules`)."""

    elevator_rad: Schedule = param(factory=Constant, unit="rad", doc="elevator de (the source's delta_theta)")
    throttle: Schedule = param(factory=Constant, unit="the source's throttle unit", doc="throttle dT")
    aileron_rad: Schedule = param(factory=Constant, unit="rad", doc="aileron da (the source's delta_alpha)")
    rudder_rad: Schedule = param(factory=Constant, unit="rad", doc="rudder dr")


NO_INPUTS = B727Inputs()


class Held:
    """Controls held at given values ``(elevator, throttle, aileron, rudder)``, called as the
    right-hand side calls ``inputs(t)``: the trim's and the autopilot's controls."""

    def __init__(self, controls):
        self.controls = tuple(controls)

    def __call__(self, t):
        return self.controls


def to_inertial(cos_sin: tuple, body: tuple) -> tuple:
    """Rz(psi) Ry(theta) Rx(phi) times the body vector ``body = (forward, right, down)``.

    ``cos_sin`` is ``(cos(phi), sin(phi), cos(theta), sin(theta), cos(psi), sin(psi))``; every
    entry may be a scalar or an array, and they broadcast. Returns ``(x, y, z)`` components in the
    inertial frame (x forward, y right, z down). Written out rather than as a matrix product: the
    right-hand side calls this thousands of times per run.
    """
    c_ph, s_ph, c_th, s_th, c_ps, s_ps = cos_sin
    a, b, c = body
    # Ry(theta) Rx(phi) body, then Rz(psi)
    b_rolled = c_ph * b - s_ph * c
    c_rolled = s_ph * b + c_ph * c
    a_pitched = c_th * a + s_th * c_rolled
    return (
        c_ps * a_pitched - s_ps * b_rolled,
        s_ps * a_pitched + c_ps * b_rolled,
        -s_th * a + c_th * c_rolled,
    )


def rotation(phi, theta, psi) -> np.ndarray:
    """Body-to-inertial rotation Rz(psi) Ry(theta) Rx(phi), shape ``(3, 3)`` or ``(3, 3, *shape)``.

    Columns are the body axes (forward, right wing, down) in the inertial frame (x forward, y right,
    z down), computed by :func:`to_inertial`, the function the right-hand side uses.
    """
    cos_sin = (np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi))
    shape = np.broadcast(phi, theta, psi).shape
    one, zero = np.ones(shape), np.zeros(shape)
    columns = [
        to_inertial(cos_sin, axis) for axis in ((one, zero, zero), (zero, one, zero), (zero, zero, one))
    ]
    return np.stack([np.stack(column) for column in columns], axis=1)


def rhs(t: float, y: np.ndarray, params: B727Params, inputs: B727Inputs = NO_INPUTS) -> np.ndarray:
    """Time derivative of the state ``y``, shape ``(12,)`` or ``(12, n_cases)``.

    Fields of ``params`` may be arrays of one value per case (shape ``(n_cases,)``), and
    ``inputs(t)`` may return such arrays.
    """
    k = params
    u, alpha, q, p, r, beta, theta = y[:PHI]  # phi and psi enter through their sines and cosines
    de, dT, da, dr = inputs(t)
    angles = y[THETA : PSI + 1]  # one call per function for the three Euler angles
    c_th, c_ph, c_ps = np.cos(angles)
    s_th, s_ph, s_ps = np.sin(angles)
    tan_alpha, tan_beta = np.tan(y[ALPHA : BETA + 1 : BETA - ALPHA])

    # Longitudinal: alpha' first, it drives u' and q'
    dalpha_dt = (
        k.alpha_u * u
        + k.alpha_alpha * alpha
        + k.alpha_q * q
        + k.alpha_gravity * (c_th * c_ph - 1.0)
        + k.alpha_elevator * de
    )
    du_dt = (
        k.u_u * u
        + k.u_alphadot * dalpha_dt
        + k.u_alpha * alpha
        + k.u_q * q
        + k.u_theta * theta
        + k.u_elevator * de
        + k.u_throttle * dT
    )
    dq_dt = k.q_alphadot * dalpha_dt + k.q_u * u + k.q_alpha * alpha + k.q_q * q + k.q_elevator * de

    # Lateral-directional: beta' first, it drives p' and r'
    dbeta_dt = (
        k.beta_beta * beta + k.beta_p * p + k.beta_r * r + k.beta_gravity * c_th * s_ph + k.beta_rudder * dr
    )
    dp_dt = (
        k.p_p * p + k.p_r * r + k.p_betadot * dbeta_dt + k.p_beta * beta + k.p_aileron * da + k.p_rudder * dr
    )
    dr_dt = (
        k.r_p * p + k.r_r * r + k.r_betadot * dbeta_dt + k.r_beta * beta + k.r_aileron * da + k.r_rudder * dr
    )

    # Euler kinematics (singular at theta = +-90 deg)
    q_s_r_c = q * s_ph + r * c_ph
    dtheta_dt = q * c_ph - r * s_ph
    dphi_dt = p + q_s_r_c * s_th / c_th
    dpsi_dt = q_s_r_c / c_th

    # Trajectory: body velocity to the inertial frame, z down
    speed = k.u0_ftps + u
    dx_dt, dy_dt, dz_dt = to_inertial(
        (c_ph, s_ph, c_th, s_th, c_ps, s_ps), (speed, speed * tan_beta, speed * tan_alpha)
    )

    # np.array, not np.stack: the same (12,) or (12, n_cases) result, since every derivative has
    # the shape of a state, at a twentieth of the cost (9 us), which is a third of this function.
    return np.array(
        [du_dt, dalpha_dt, dq_dt, dp_dt, dr_dt, dbeta_dt, dtheta_dt, dphi_dt, dpsi_dt, dx_dt, dy_dt, -dz_dt]
    )


def euler_singularity(t: float, y: np.ndarray, params: B727Params) -> float:
    """Zero where |theta| reaches :data:`THETA_STOP_RAD`: the run stops there, as a failure."""
    return np.cos(y[THETA]) - math.cos(THETA_STOP_RAD)


euler_singularity.terminal = True
euler_singularity.direction = -1.0
euler_singularity.failure = (
    f"the pitch angle reached {math.degrees(THETA_STOP_RAD):.0f} deg at t = {{t:.6g}} s, where the Euler "
    "angles become singular (roll and heading turn about one axis at 90 deg)"
)


def trim_state(params: B727Params) -> np.ndarray:
    """The reference condition: every perturbation zero, at the trim altitude, shape ``(12,)``."""
    y = np.zeros(len(STATES))
    y[H] = params.h0_ft
    return y
