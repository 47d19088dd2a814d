"""Pitch autopilot: plant, PID controller, unity feedback and reference model (SPEC §1.3).

AAE 421 HW 3, problem 3::

    plant       G(s) = theta(s) / delta_c(s) = 3 / ((s + 10)(s^2 + 2 s + 5))
    controller  C(s) = Kp + Ki / s + Kd N s / (s + N)       (parallel PID, derivative filter N)
    loop        L(s) = C(s) G(s);  closed loop T(s) = L / (1 + L)  (unity feedback)
    reference   T_ref(s) = wn^2 / (s^2 + 2 zeta wn s + wn^2),  wn = 1 / tau,
                zeta = cos(atan2(pi, -ln(OS / 100)))

The reference model is the one of MATLAB's Control System Tuner step-tracking goal; its step
response overshoots by exactly OS percent (see :func:`damping_ratio`). Angles are in rad, time
in s, frequencies in rad/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from flightsim.models.linear import StateSpace
from flightsim.schema import Invalid, Record, param

MAX_DEGREE = 20


@dataclass(frozen=True)
class Polynomial:
    """Coefficients in descending powers of ``s``, or a product of such factors.

    In YAML: ``[1, 12, 25, 50]`` (s^3 + 12 s^2 + 25 s + 50), or a list of factors,
    ``[[1, 10], [1, 2, 5]]`` for (s + 10)(s^2 + 2 s + 5), as the source writes it.
    """

    factors: tuple[tuple[float, ...], ...]
    factored: bool = False

    def __post_init__(self) -> None:
        for i, factor in enumerate(self.factors):
            where = (str(i),) if self.factored else ()
            if all(c == 0 for c in factor):
                raise Invalid(where, "is zero; a polynomial needs a nonzero coefficient")
            if factor[0] == 0:
                raise Invalid(
                    where,
                    f"has the leading coefficient 0 (got {list(factor)}); write the polynomial "
                    "without leading zeros",
                )
        if self.degree > MAX_DEGREE:
            raise Invalid((), f"has degree {self.degree}; at most {MAX_DEGREE} is supported")

    @classmethod
    def of(cls, *coefficients: float) -> Polynomial:
        return cls((tuple(float(c) for c in coefficients),))

    @property
    def coefficients(self) -> np.ndarray:
        out = np.array([1.0])
        for factor in self.factors:
            out = np.polymul(out, np.array(factor))
        return out

    @property
    def degree(self) -> int:
        return sum(len(f) - 1 for f in self.factors)

    def to_plain(self) -> object:
        if self.factored:
            return [list(f) for f in self.factors]
        return list(self.factors[0])


@dataclass(frozen=True)
class Plant(Record):
    """The transfer function from elevator command to pitch angle, theta / delta_c."""

    numerator: Polynomial = param(factory=lambda: Polynomial.of(3.0), doc="numerator in s")
    denominator: Polynomial = param(
        factory=lambda: Polynomial(((1.0, 10.0), (1.0, 2.0, 5.0)), factored=True),
        doc="denominator in s: coefficients, or a list of factors",
    )

    sign: Literal[1, -1] = param(
        1,
        doc="how the loop closes: 1, u = C(s) e; -1, u = -C(s) e (a plant of negative DC gain)",
    )
    model: str | None = param(None, doc="a model whose linear model gives the plant (with input, output)")
    input: str | None = param(None, doc="the model's input, a control (with `model`)")
    output: str | None = param(None, doc="the model's output, a state (with `model`)")

    def check(self) -> None:
        for key in ("input", "output"):
            if self.model is None and getattr(self, key) is not None:
                raise Invalid(key, "goes with `model` (a model whose linear model gives the plant)")
        if self.numerator.degree >= self.denominator.degree:
            raise Invalid(
                "numerator",
                f"has degree {self.numerator.degree}, but the plant must be strictly proper: "
                f"the degree of `plant.denominator` is {self.denominator.degree}",
            )

    def realisation(self) -> StateSpace:
        """A state-space realisation (controllable canonical form), ``d = 0``."""
        den = self.denominator.coefficients
        num = self.loop_numerator / den[0]
        den = den / den[0]
        n = den.size - 1
        a = np.zeros((n, n))
        a[0, :] = -den[1:]
        a[1:, :-1] = np.eye(n - 1)
        b = np.zeros(n)
        b[0] = 1.0
        c = np.zeros(n)
        c[n - num.size :] = num
        return StateSpace(a, b, c)

    @property
    def loop_numerator(self) -> np.ndarray:
        """The numerator the controller sees: ``sign`` times the plant's."""
        return self.sign * self.numerator.coefficients

    @property
    def poles(self) -> np.ndarray:
        return np.roots(self.denominator.coefficients)

    @property
    def dc_gain(self) -> float:
        """G(0); ``inf`` for a plant with a pole at the origin."""
        den0 = self.denominator.coefficients[-1]
        num0 = self.numerator.coefficients[-1]
        return math.inf if den0 == 0 else float(num0 / den0)


@dataclass(frozen=True)
class Gains:
    """Parallel PID gains: ``C(s) = kp + ki / s + kd n s / (s + n)``."""

    kp: float
    ki: float
    kd: float
    n: float

    def to_plain(self) -> dict:
        return {"kp": self.kp, "ki": self.ki, "kd": self.kd, "n": self.n}


@dataclass(frozen=True)
class Controller(Record):
    """The PID controller and its starting gains (the source's)."""

    form: Literal["parallel"] = param("parallel", doc="C(s) = kp + ki/s + kd n s/(s + n)")
    kp: float = param(50.0, doc="proportional gain")
    ki: float = param(10.0, unit="1/s", doc="integral gain")
    kd: float = param(5.0, unit="s", doc="derivative gain")
    n: float = param(100.0, gt=0.0, unit="rad/s", doc="derivative filter: pole at s = -n")

    @property
    def gains(self) -> Gains:
        return Gains(self.kp, self.ki, self.kd, self.n)


def controller_tf(g: Gains) -> tuple[np.ndarray, np.ndarray]:
    """``C(s)`` as (numerator, denominator), without the factors a zero gain cancels.

    With ``ki = 0`` there is no integrator and with ``kd = 0`` no filter pole: keeping them
    would leave a cancelled pole at ``s = 0`` (or ``-n``) in the closed loop.
    """
    num, den = np.array([g.kp]), np.array([1.0])
    if g.ki != 0:
        num, den = np.polyadd(np.polymul(num, [1.0, 0.0]), [g.ki]), np.polymul(den, [1.0, 0.0])
    if g.kd != 0:
        derivative = np.polymul([g.kd * g.n, 0.0], den)
        num = np.polyadd(np.polymul(num, [1.0, g.n]), derivative)
        den = np.polymul(den, [1.0, g.n])
    return num, den


def loop_tf(plant: Plant, g: Gains) -> tuple[np.ndarray, np.ndarray]:
    """The loop transfer function ``L(s) = sign C(s) G(s)`` as (numerator, denominator)."""
    cn, cd = controller_tf(g)
    return np.polymul(cn, plant.loop_numerator), np.polymul(cd, plant.denominator.coefficients)


def closed_loop(plant: Plant, g: Gains, realisation: StateSpace | None = None) -> StateSpace:
    """The unity-feedback loop from theta_c to theta, in state space.

    States: the plant's, then the integral of the error (if ``ki != 0``), then the derivative
    filter ``x_f = n / (s + n) e`` (if ``kd != 0``), so that with ``e = theta_c - theta``::

        u = kp e + ki x_i + kd n (e - x_f)
    """
    p = realisation or plant.realisation()
    ap, bp, cp = p.a, p.b, p.c
    np_ = ap.shape[0]
    integral, derivative = g.ki != 0, g.kd != 0
    size = np_ + integral + derivative
    a = np.zeros((size, size))
    b = np.zeros(size)
    c = np.zeros(size)
    direct = g.kp + (g.kd * g.n if derivative else 0.0)  # gain of u on e
    a[:np_, :np_] = ap - direct * np.outer(bp, cp)
    b[:np_] = direct * bp
    c[:np_] = cp
    k = np_
    if integral:
        a[:np_, k] = g.ki * bp
        a[k, :np_] = -cp
        b[k] = 1.0
        k += 1
    if derivative:
        a[:np_, k] = -g.kd * g.n * bp
        a[k, :np_] = -g.n * cp
        a[k, k] = -g.n
        b[k] = g.n
    return StateSpace(a, b, c)


def damping_ratio(overshoot_pct: float) -> float:
    """``zeta = cos(atan2(pi, -ln(OS/100)))``, the damping whose step overshoots by OS %.

    With ``phi = atan2(pi, -ln(OS/100))``, ``tan(phi) = pi / -ln(OS/100)``, and the overshoot
    of a second-order step response, ``exp(-pi zeta / sqrt(1 - zeta^2)) = exp(-pi cot(phi))``,
    is ``OS/100`` exactly. OS = 0 gives zeta = 1 (critical damping).
    """
    if overshoot_pct == 0:
        return 1.0
    return math.cos(math.atan2(math.pi, -math.log(overshoot_pct / 100.0)))


@dataclass(frozen=True)
class Specification(Record):
    """What the tuned loop must do (the source's): track a step like a second-order model."""

    tau_s: float = param(1.0, gt=0.0, unit="s", doc="time constant; the model's wn = 1/tau")
    max_overshoot_pct: float = param(5.0, ge=0.0, lt=100.0, unit="%", doc="hard limit; also the model's")
    max_steady_state_error_pct: float = param(10.0, ge=0.0, unit="%", doc="hard limit")
    max_relative_gap: float = param(
        0.10, ge=0.0, doc="||y - y_ref||_2 / ||1 - y_ref||_2 at most this (a fraction)"
    )

    @property
    def wn_radps(self) -> float:
        return 1.0 / self.tau_s

    @property
    def zeta(self) -> float:
        return damping_ratio(self.max_overshoot_pct)

    def reference_model(self) -> StateSpace:
        """``wn^2 / (s^2 + 2 zeta wn s + wn^2)``: states ``[y, y']``."""
        wn, zeta = self.wn_radps, self.zeta
        square = wn * wn  # not wn**2: inf past the floats (tau_s = 1e-160), where ** raises OverflowError
        a = np.array([[0.0, 1.0], [-square, -2.0 * zeta * wn]])
        return StateSpace(a, np.array([0.0, square]), np.array([1.0, 0.0]))
