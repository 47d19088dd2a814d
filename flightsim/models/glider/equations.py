"""Point-mass glider in the vertical plane (SPEC §1.1; AAE 421 HW 3, problem 1).

State ``y = [Vx, Vh, h, x]``: horizontal speed (ft/s), vertical speed (ft/s, up positive),
altitude (ft) and range (ft)::

    dVx/dt = K V^2 (-CD cos(gamma) - CL sin(gamma))
    dVh/dt = K V^2 ( CL cos(gamma) - CD sin(gamma)) - g
    dh/dt  = Vh
    dx/dt  = Vx
    CD = CD0 + k CL^2,  V^2 = Vx^2 + Vh^2,  gamma = atan2(Vh, Vx)

``K`` is the lumped rho S / (2 m) in 1/ft. The source writes gamma = arctan(Vh/Vx); atan2 is
the same where Vx > 0 and stays defined where it is not. The right-hand side uses
V cos(gamma) = Vx and V sin(gamma) = Vh, the same equations without trigonometry (and defined
at V = 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flightsim.models import State
from flightsim.schema import Record, param

STATES = (
    State("vx_ftps", "ft/s", "horizontal speed Vx", "velocity"),
    State("vh_ftps", "ft/s", "vertical speed Vh", "velocity"),
    State("h_ft", "ft", "altitude h", "position"),
    State("x_ft", "ft", "range x", "position"),
)
VX, VH, H, X = range(4)


@dataclass(frozen=True)
class GliderParams(Record):
    """Aerodynamics and scenario; the defaults are the source's."""

    cl: float = param(0.9, gt=0.0, le=3.0, doc="lift coefficient CL (held constant)")
    cd0: float = param(0.035, ge=0.0, doc="zero-lift drag coefficient CD0")
    k_induced: float = param(0.04681, ge=0.0, doc="induced-drag factor k in CD = CD0 + k CL^2")
    k_aero_per_ft: float = param(0.0153, gt=0.0, unit="1/ft", doc="lumped rho S / (2 m)")
    g_ftps2: float = param(32.17, gt=0.0, unit="ft/s^2", doc="gravitational acceleration")
    land_distance_ft: float = param(20_000.0, gt=0.0, unit="ft", doc="range where the land begins")

    @property
    def cd(self) -> float:
        """Drag coefficient from the parabolic polar."""
        return self.cd0 + self.k_induced * self.cl**2


@dataclass(frozen=True)
class GliderInitial(Record):
    """Initial state; the defaults are the source's (on the mountain top, 51 ft/s level)."""

    vx_ftps: float = param(51.0, unit="ft/s", doc="horizontal speed")
    vh_ftps: float = param(0.0, unit="ft/s", doc="vertical speed, up positive")
    h_ft: float = param(2000.0, gt=0.0, unit="ft", doc="altitude (the mountain top)")
    x_ft: float = param(0.0, unit="ft", doc="range")

    def vector(self) -> np.ndarray:
        return np.array([self.vx_ftps, self.vh_ftps, self.h_ft, self.x_ft])


def rhs(t: float, y: np.ndarray, p: GliderParams) -> np.ndarray:
    """Time derivative of ``y``, shape ``(4,)`` or ``(4, n_cases)``.

    Fields of ``p`` may be arrays of one value per case (shape ``(n_cases,)``). ``rhs.bind(p)``
    is the same function of ``(t, y)`` with the drag coefficient worked out once (see
    :class:`flightsim.models.Ode`).
    """
    return _rates(y, *_constants(p))


def _constants(p: GliderParams) -> tuple:
    """What the derivative takes of ``p``: CL, -CD, K and g (each a float or one per case)."""
    cl = p.cl
    return cl, -(p.cd0 + p.k_induced * cl**2), p.k_aero_per_ft, p.g_ftps2


def _rates(y: np.ndarray, cl, minus_cd, k_aero, g) -> np.ndarray:
    """The derivative from the state and :func:`_constants`: the equations' one home."""
    vx, vh = y[VX], y[VH]
    k_v = k_aero * np.sqrt(vx * vx + vh * vh)  # K V^2 cos(gamma) = K V Vx, and so on
    dvx_dt = k_v * (minus_cd * vx - cl * vh)
    dvh_dt = k_v * (cl * vx + minus_cd * vh) - g
    # np.array, not np.stack: the same (4,) or (4, n_cases) result at a fraction of the cost.
    return np.array([dvx_dt, dvh_dt, vh, vx])


def _bind(p: GliderParams):
    """``rhs`` for the parameters ``p``, their constants worked out now (``Ode.rhs`` says why)."""
    constants = _constants(p)
    return lambda t, y: _rates(y, *constants)


rhs.bind = _bind


def land_distance(t: float, y: np.ndarray, p: GliderParams) -> float:
    """Zero where the range reaches the land (x = land distance), moving forward."""
    return y[X] - p.land_distance_ft


land_distance.terminal = False
land_distance.direction = 1.0


def touchdown(t: float, y: np.ndarray, p: GliderParams) -> float:
    """Zero where the glider reaches sea level (h = 0), falling: the end of the flight."""
    return y[H]


touchdown.terminal = True
touchdown.direction = -1.0


def speed(y: np.ndarray) -> np.ndarray:
    return np.hypot(y[VX], y[VH])


def flight_path_angle(y: np.ndarray) -> np.ndarray:
    return np.arctan2(y[VH], y[VX])


def best_glide(p: GliderParams) -> tuple[float, float]:
    """Analytic best glide of the parabolic polar: CL* = sqrt(CD0/k), (L/D)max = 1/(2 sqrt(CD0 k))."""
    return math.sqrt(p.cd0 / p.k_induced), 1.0 / (2.0 * math.sqrt(p.cd0 * p.k_induced))


def equilibrium_glide(p: GliderParams) -> tuple[float, float]:
    """Speed (ft/s) and flight-path angle (rad) of the steady glide at ``p.cl``.

    Lift and drag balance weight: K V^2 sqrt(CL^2 + CD^2) = g and tan(gamma) = -CD/CL.
    """
    v = math.sqrt(p.g_ftps2 / (p.k_aero_per_ft * math.hypot(p.cl, p.cd)))
    return v, -math.atan2(p.cd, p.cl)
