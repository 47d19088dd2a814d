"""Trim to a commanded steady flight: the controls and states that hold it, from the nonlinear equations.

A steady straight, wings-level flight at a commanded forward-speed perturbation u and flight-path
angle gamma has q = p = r = beta = phi = 0 and four unknowns: elevator, throttle, alpha and theta.
They are a root of four equations of the nonlinear right-hand side (:func:`~.equations.rhs`):
u' = alpha' = q' = 0, and the climb angle of the trajectory, ``asin(h' / |(x', y', h')|)``, equal
to gamma (wings level, it is theta - alpha). The other five rates (p', r', beta', theta', phi')
are then zero by the equations' structure, and the residual reported is the largest of all nine,
u', alpha', q', p', r', beta', theta', phi' in their units per second and the climb angle's error
in rad.

The root is found by scipy's hybrid Powell method from the trim (every perturbation zero), where
the equations are nearly linear; the controls enter linearly, so it converges in a few steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from flightsim.models.b727 import equations as model
from flightsim.schedules import Constant, Schedule
from flightsim.schema import Invalid, Record, param

STEADY = (model.U, model.ALPHA, model.Q, model.P, model.R, model.BETA, model.THETA, model.PHI)
"""The states whose rates a steady flight holds at zero (heading and position move steadily)."""
TOLERANCE = 1e-9
"""Largest residual a trim may leave; the root finder reaches about 1e-15."""
GAMMA_LIMIT_RAD = math.radians(30.0)


@dataclass(frozen=True)
class Trim(Record):
    """Start from the steady flight at a commanded speed and flight-path angle (see :mod:`~.trim`)."""

    enabled: bool = param(False, doc="start from this steady flight; `initial` is then measured from it")
    u_ftps: float = param(0.0, unit="ft/s", doc="commanded forward-speed perturbation (U = u0 + u)")
    gamma_rad: float = param(
        0.0,
        ge=-GAMMA_LIMIT_RAD,
        le=GAMMA_LIMIT_RAD,
        unit="rad",
        doc="commanded flight-path angle, climb positive",
    )


@dataclass(frozen=True)
class Solution:
    """A trimmed steady flight: its state (12,), its four controls, and the residual."""

    state: np.ndarray
    controls: tuple[float, float, float, float]
    residual: float
    evaluations: int

    def to_plain(self, command: Trim) -> dict:
        de, dt, _, _ = self.controls
        return {
            "u_ftps": command.u_ftps,
            "gamma_rad": command.gamma_rad,
            "elevator_rad": de,
            "throttle": dt,
            "alpha_rad": float(self.state[model.ALPHA]),
            "theta_rad": float(self.state[model.THETA]),
            "residual": self.residual,
            "evaluations": self.evaluations,
        }


def _state(params, u: float, alpha: float, theta: float) -> np.ndarray:
    y = model.trim_state(params)
    y[model.U], y[model.ALPHA], y[model.THETA] = u, alpha, theta
    return y


def _equations(x, params, command: Trim) -> np.ndarray:
    de, dt, alpha, theta = x
    f = model.rhs(0.0, _state(params, command.u_ftps, alpha, theta), params, model.Held((de, dt, 0.0, 0.0)))
    climb = math.asin(f[model.H] / math.sqrt(f[model.X] ** 2 + f[model.Y] ** 2 + f[model.H] ** 2))
    return np.array([f[model.U], f[model.ALPHA], f[model.Q], climb - command.gamma_rad])


def solve(params: model.B727Params, command: Trim) -> Solution:
    """The steady flight ``command`` asks for.

    Raises
    ------
    Invalid
        No steady flight within the tolerance (the key named is ``trim``).
    """
    if command.u_ftps <= -params.u0_ftps:
        raise Invalid(("trim", "u_ftps"), f"must be > -u0 = {-params.u0_ftps:g}, got {command.u_ftps:g}")
    found = scipy.optimize.root(
        _equations, np.zeros(4), args=(params, command), method="hybr", options={"xtol": 1e-15}
    )
    de, dt, alpha, theta = (float(v) for v in found.x)
    state = _state(params, command.u_ftps, alpha, theta)
    f = model.rhs(0.0, state, params, model.Held((de, dt, 0.0, 0.0)))
    residual = max(float(np.max(np.abs(f[list(STEADY)]))), float(np.max(np.abs(found.fun))))
    flight = f"has no steady flight at u = {command.u_ftps:g} ft/s, gamma = {command.gamma_rad:g} rad"
    if not residual <= TOLERANCE:
        raise Invalid(
            ("trim",),
            f"{flight}: the root finder stopped with a residual of {residual:.3g}, above {TOLERANCE:g}",
        )
    if not (abs(theta) < model.ANGLE_LIMIT_RAD and abs(alpha) < model.ANGLE_LIMIT_RAD):
        raise Invalid(
            ("trim",),
            f"{flight}: the root found has alpha = {alpha:.4g} rad and theta = {theta:.4g} rad, "
            f"beyond the model's +-{model.ANGLE_LIMIT_RAD:.5f} rad (85 deg)",
        )
    return Solution(state, (de, dt, 0.0, 0.0), residual, int(found.nfev))


@dataclass(frozen=True, kw_only=True)
class Offset(Schedule):
    """A control's schedule on top of its trim value: ``base(t) + trim``."""

    kind = "offset"
    base: Schedule
    trim: float

    def __call__(self, t):
        return self.base(t) + self.trim

    def switching_times(self) -> tuple[float, ...]:
        return self.base.switching_times()

    @property
    def piecewise_constant(self) -> bool:
        return self.base.piecewise_constant

    @property
    def is_zero(self) -> bool:
        return False

    def describe(self, unit: str = "") -> str:
        return f"{self.base.describe(unit)} on top of its trim {self.trim:.6g}"


def trimmed(case, solution: Solution):
    """``case`` flown from ``solution``: the initial state and the controls measured from it."""
    import dataclasses

    initial = case.initial
    changes = {
        name: getattr(initial, name) + float(solution.state[i])
        for i, name in ((model.U, "u_ftps"), (model.ALPHA, "alpha_rad"), (model.THETA, "theta_rad"))
    }
    controls = {}
    for (name, schedule), value in zip(case.inputs.schedules.items(), solution.controls, strict=True):
        if value == 0.0:
            controls[name] = schedule
        elif isinstance(schedule, Constant):
            controls[name] = Constant(value=schedule.value + value)
        else:
            controls[name] = Offset(base=schedule, trim=value)
    return dataclasses.replace(
        case,
        initial=dataclasses.replace(initial, **changes),
        inputs=dataclasses.replace(case.inputs, **controls),
    )
