"""Building blocks of control loops flown in a model's own equations: PID, actuator, washout.

Every block is a pure function of its states and inputs, vectorised like a right-hand side
(scalars or arrays of samples), so that a model's closed-loop equations are a few lines of
wiring and one function gives both the derivatives the runner integrates and the signals the
timeseries records.

PID with a derivative filter, the form ``flightsim tune-pid`` tunes::

    c = kp e + ki x_i + kd n (d - x_f),   x_i' = e (held while the actuator saturates),
                                           x_f' = n (d - x_f)

with ``d = e``, so that ``C(s) = kp + ki/s + kd n s/(s + n)``; or ``d = -y``, the derivative
on the measurement alone, which gives the loop the same poles without the derivative's kick
at a command step. The loop's output is ``u = sign c``: a plant
whose DC gain is negative closes with ``sign = -1`` and the gains stay positive.

Actuator: a first-order servo of time constant ``tau`` that moves no faster than its rate
limit towards the demand, which is clipped to the deflection limit::

    v' = clip((clip(u, -L, L) - v) / tau, -R, R),   deflection = clip(v, -L, L)

The surface's position ``v`` never leaves ``[-L, L]`` in exact arithmetic; the clip of the
deflection holds that against the integrator's rounding, so every sample is within the limit.

Anti-windup is conditional integration (clamping; Astrom and Hagglund, *Advanced PID
Control*, 2006, section 3.5): while the actuator is at its deflection or rate limit and the
error would drive it further, the integrator holds its value. Unsaturated, the loop is exactly
the linear PID above, so the linear and the nonlinear closed loops agree in small motions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from flightsim.schema import Record, param


@dataclass(frozen=True)
class Pid(Record):
    """Parallel PID gains with a derivative filter, ``C(s) = kp + ki/s + kd n s/(s + n)``."""

    kp: float = param(1.0, ge=0.0, doc="proportional gain (surface per unit of error)")
    ki: float = param(0.0, ge=0.0, unit="1/s", doc="integral gain")
    kd: float = param(0.0, ge=0.0, unit="s", doc="derivative gain")
    n: float = param(100.0, gt=0.0, unit="rad/s", doc="derivative filter: pole at s = -n")
    derivative: Literal["error", "measurement"] = param(
        "error",
        doc="what the derivative acts on: the error (as tune-pid tunes), or the measurement alone, "
        "so that a command step gives no derivative kick (the same poles)",
    )


@dataclass(frozen=True)
class Actuator(Record):
    """A control surface's servo: deflection and rate limits, and its time constant."""

    limit_rad: float = param(0.35, ge=0.0, unit="rad", doc="largest deflection either way")
    rate_radps: float = param(0.5, ge=0.0, unit="rad/s", doc="largest rate either way")
    tau_s: float = param(0.05, gt=0.0, unit="s", doc="servo time constant (first order)")


UNLIMITED = Actuator(limit_rad=np.inf, rate_radps=np.inf)
"""No limits, for the linear closed loop (the same servo lag)."""


def derivative_input(g: Pid, e, measured):
    """What the derivative filter differentiates: the error, or minus the measurement."""
    return e if g.derivative == "error" else -measured


def pid_output(g: Pid, e, x_i, x_f, d=None):
    """``c = kp e + ki x_i + kd n (d - x_f)``, ``d`` the derivative's input (default: ``e``)."""
    d = e if d is None else d
    return g.kp * e + g.ki * x_i + g.kd * g.n * (d - x_f)


def filter_rate(g: Pid, d, x_f):
    """``x_f' = n (d - x_f)``: the derivative filter's state follows its input."""
    return g.n * (d - x_f)


def demand(a: Actuator, u):
    """The servo's demand: ``u`` clipped to the deflection limit."""
    return np.clip(u, -a.limit_rad, a.limit_rad)


def servo_rate(a: Actuator, u, v):
    """``v' = clip((clip(u, -L, L) - v) / tau, -R, R)``."""
    return np.clip((demand(a, u) - v) / a.tau_s, -a.rate_radps, a.rate_radps)


def deflection(a: Actuator, v):
    """The surface's deflection from the servo state ``v``, within the limit."""
    return np.clip(v, -a.limit_rad, a.limit_rad)


def saturated(a: Actuator, u, v):
    """``+1`` where the actuator is held at its upper deflection or rate limit, ``-1`` at the lower,
    ``0`` where it follows the demand."""
    wanted = (np.clip(u, -a.limit_rad, a.limit_rad) - v) / a.tau_s
    high = (u > a.limit_rad) | (wanted > a.rate_radps)
    low = (u < -a.limit_rad) | (wanted < -a.rate_radps)
    return np.where(high, 1.0, 0.0) - np.where(low, 1.0, 0.0)


def integrator_rate(e, push, held):
    """``x_i' = e``, or 0 while ``held`` (+1 or -1, see :func:`saturated`) and the error pushes
    the output (``push``, the error's effect on it: ``sign e``) further the same way."""
    return np.where(held * push > 0.0, 0.0, e)


def washout_rate(tau_s: float, signal, x_w):
    """``x_w' = (signal - x_w) / tau``; the washed-out signal is ``signal - x_w``, ``s tau/(s tau + 1)``."""
    return (signal - x_w) / tau_s
