"""Exact analysis of a single-input single-output linear time-invariant system.

Nothing here integrates: the system is linear, so its unit-step response is known in closed
form and is computed to rounding error.

* :func:`step_response` samples ``y(t)`` for ``x' = A x + b``, ``x(0) = 0``, ``y = c x``
  through the matrix exponential of the augmented matrix ``[[A, b], [0, 0]]`` (the
  zero-order-hold discretisation, exact for a constant input), on uniform segments that are
  fine while fast modes last and coarse after (:func:`sampling_plan`), and evaluates ``y``
  and ``dy/dt`` exactly at any instant between samples.
* :func:`step_metrics` finds every instant it reports (the 10 % and 90 % crossings, the peak,
  the last exit from the settling band) as a root on that exact response (Brent's method;
  Newton's with the exact second derivative for extrema), so the metrics do not depend on
  the sampling grid: the grid only brackets the roots.
* :func:`relative_gap` is the ratio of two L2 norms over ``t`` in ``[0, inf)``, each the
  solution of a Lyapunov equation (an observability Gramian): no quadrature and no horizon.

The loop's margins are :mod:`flightsim.analysis.frequency`'s; the matrix exponential is
:mod:`flightsim.analysis.expm`'s.

Conventions (those of MATLAB's ``stepinfo`` and python-control's ``step_info``): overshoot
and the settling band are relative to the final value ``y_f = G(0)``; the rise time runs from
the first crossing of 10 % of ``y_f`` to the first crossing of 90 %; the settling time is the
last instant at which ``|y(t) - y_f|`` equals 2 % of ``|y_f|`` (after it the response stays
inside the band for ever).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from flightsim.analysis.expm import expm, powers, propagate
from flightsim.errors import IntegrationError
from flightsim.models.linear import StateSpace

SETTLING_BAND = 0.02
RISE_LOW, RISE_HIGH = 0.1, 0.9
#: The response is followed until a bound on ``|y - y_f|`` falls below this fraction of ``|y_f|``.
SETTLED_FRACTION = 1e-7
MIN_SAMPLES, MAX_SAMPLES = 1_000, 200_000
#: Below this final value (in magnitude) overshoot, rise and settling are undefined.
MIN_FINAL_VALUE = 1e-12
_BLOCK = 32


@dataclass(frozen=True)
class Segment:
    """``count`` steps of ``step`` s from ``start``: a stretch of uniform sampling."""

    start: float
    step: float
    count: int

    @property
    def end(self) -> float:
        return self.start + self.count * self.step


def uniform(horizon: float, step: float) -> list[Segment]:
    """One segment: samples every ``step`` from 0 to ``horizon`` (the last one at or before it)."""
    return [Segment(0.0, step, max(math.floor(horizon / step + 1e-9), 0))]


class StepResponse:
    """The exact unit-step response of ``system`` from rest, sampled along ``plan``.

    ``plan`` is a list of :class:`Segment`, each sampling uniformly, one after the other (a
    fine step while fast modes last, a coarser one after); the samples go up to ``horizon``
    (default: the end of the plan) and :meth:`extend` takes them further along it. ``t``,
    ``y``, ``dydt`` and ``d2ydt2`` are the samples; :meth:`at` and :meth:`rate` give ``y`` and
    ``dy/dt`` at any instant, exactly, by propagating the nearest earlier sample.
    """

    def __init__(self, system: StateSpace, plan: list[Segment], horizon: float | None = None):
        if plan[0].start != 0 or any(
            abs(b.start - a.end) > 1e-9 * max(1.0, b.start) for a, b in itertools.pairwise(plan)
        ):
            raise ValueError("the segments of a sampling plan must start at 0 and follow one another")
        self.system = system
        self.plan = plan
        self._m = system.augmented()
        self._powers: dict[int, np.ndarray] = {}
        self._out = np.append(system.c, 0.0)
        self._rate = np.append(system.c @ system.a, system.c @ system.b)
        self._accel = np.append(system.c @ system.a @ system.a, system.c @ system.a @ system.b)
        z0 = np.zeros(system.order + 1)
        z0[-1] = 1.0
        self._z = z0[None, :]
        self.t = np.zeros(1)
        self._segment, self._done = 0, 0  # where along the plan the last sample is
        self._turns: dict[int, tuple[float, float]] = {}
        self.evaluations = 0
        self.extend(plan[-1].end if horizon is None else horizon)

    @property
    def end(self) -> float:
        """The end of the plan (how far :meth:`extend` can go)."""
        return self.plan[-1].end

    def extend(self, horizon: float) -> None:
        """Sample on along the plan to ``horizon`` (the samples so far are kept)."""
        z, t = [self._z], [self.t]
        while self._segment < len(self.plan):
            seg = self.plan[self._segment]
            if seg.step not in self._powers:  # blocks of about sqrt(count) steps, at most 32
                block = min(_BLOCK, max(2, math.isqrt(seg.count) + 1))
                self._powers[seg.step] = powers(expm(self._m * seg.step), block)
            reach = math.floor((horizon - seg.start) / seg.step + 1e-9)
            steps = min(seg.count, reach) - self._done
            if steps > 0:
                more = propagate(self._powers[seg.step], z[-1][-1], steps + 1)[1:]
                z.append(more)
                t.append(seg.start + seg.step * np.arange(self._done + 1, self._done + steps + 1))
                self._done += steps
            if self._done < seg.count:
                break
            self._segment, self._done = self._segment + 1, 0
        self._z, self.t = np.concatenate(z), np.concatenate(t)
        with np.errstate(over="ignore", invalid="ignore"):
            self.y = self._z @ self._out
            self.dydt = self._z @ self._rate
            self.d2ydt2 = self._z @ self._accel

    def _state(self, t: float) -> np.ndarray:
        k = min(max(int(np.searchsorted(self.t, t, side="right")) - 1, 0), self.t.size - 1)
        self.evaluations += 1
        return expm(self._m * (t - self.t[k])) @ self._z[k]

    def at(self, t: float) -> float:
        return float(self._state(t) @ self._out)

    def rate(self, t: float) -> float:
        return float(self._state(t) @ self._rate)

    def turn(self, j: int) -> tuple[float, float]:
        """Where ``dy/dt`` changes sign between samples ``j`` and ``j + 1``, and ``y`` there.

        Newton's method on ``dy/dt`` with the exact ``d2y/dt2``, from the secant root of the
        two sampled slopes; Brent's method if it strays from the interval.
        """
        if j not in self._turns:
            self._turns[j] = self._turn(j)
        return self._turns[j]

    def _turn(self, j: int) -> tuple[float, float]:
        a, b = self.t[j], self.t[j + 1]
        fa, fb = self.dydt[j], self.dydt[j + 1]
        t = a + (b - a) * fa / (fa - fb) if fa != fb else 0.5 * (a + b)
        for _ in range(8):
            z = self._state(t)
            slope, curvature = z @ self._rate, z @ self._accel
            if curvature == 0:
                break
            step = slope / curvature
            if not a <= t - step <= b:
                break
            t -= step
            if abs(step) <= 1e-9 * (b - a):
                # y moved by about slope * step / 2 = curvature * step^2 / 2: below rounding.
                return t, float(z @ self._out)
        t = _root(self.rate, a, b)
        return t, self.at(t)


@dataclass(frozen=True)
class Modes:
    """Modal form of the step response: ``y(t) - y_f = sum_i residues_i exp(poles_i t)``."""

    poles: np.ndarray
    residues: np.ndarray

    @classmethod
    def of(cls, system: StateSpace) -> Modes:
        poles, vectors = np.linalg.eig(system.a)
        w = np.linalg.solve(system.a, system.b)  # x(t) - x_final = expm(a t) w
        try:
            residues = (system.c @ vectors) * np.linalg.solve(vectors, w)
        except np.linalg.LinAlgError:  # a defective a: a pseudo-inverse, made conservative
            residues = 1e6 * (system.c @ vectors) * (np.linalg.pinv(vectors) @ w)
        return cls(poles, residues)


def time_below(modes: Modes, level: float) -> float:
    """The first ``t`` with ``sum_i |r_i| exp(Re(p_i) t) <= level``; the bound decreases after it.

    That sum bounds ``|y(s) - y_f|`` for every ``s >= t`` (modal form, see :class:`Modes`).
    """
    from scipy.optimize import brentq

    size = np.abs(modes.residues)
    decay = -modes.poles.real
    keep = size > 0
    size, decay = size[keep], decay[keep]
    if size.size == 0 or size.sum() <= level:
        return 0.0

    logs = np.log(size)

    def excess(t: float) -> float:  # log(bound / level), summed in logs against underflow
        v = logs - decay * t
        top = float(np.max(v))
        return top + math.log(float(np.sum(np.exp(v - top)))) - math.log(level)

    # sum_i |r_i| exp(-d_i t) <= sum_i |r_i| exp(-min(d) t), which meets the level here:
    upper = 1.01 * math.log(size.sum() / level) / decay.min()
    if excess(upper) >= 0:  # rounding at the very end of the decay
        return upper
    return brentq(excess, 0.0, upper, xtol=1e-9 * upper)


def settled_horizon(
    system: StateSpace, fraction: float = SETTLED_FRACTION, modes: Modes | None = None
) -> float:
    """A time after which ``|y(t) - y_f| < fraction * |y_f|`` for ever (``system`` stable).

    For a final value of (nearly) 0, ``fraction`` of the transient's initial size instead.
    """
    modes = modes or Modes.of(system)
    scale = abs(system.dc_gain())
    if scale < MIN_FINAL_VALUE:  # a response that returns to 0: relative to its transient
        scale = max(float(np.sum(np.abs(modes.residues))), 1e-300)
    return time_below(modes, fraction * scale)


def sampling_plan(system: StateSpace, horizon: float, modes: Modes | None = None) -> list[Segment]:
    """Segments of uniform sampling to ``horizon`` that bracket every crossing and extremum.

    While a mode's part of the transient, ``|r_i| exp(Re(p_i) t)``, exceeds 1e-4 of the final
    value, the step is at most half its time constant ``1/|p_i|`` and, for an oscillating
    mode, a sixteenth of its period; once the part has fallen below, that mode no longer sets
    the step (it can no longer move the response by more). So a loop with fast modes and a
    slow tail is sampled finely at first and coarsely after. The step is also at most
    ``horizon / MIN_SAMPLES``; all the steps grow together if that would need more than
    ``MAX_SAMPLES`` samples.
    """
    modes = modes or Modes.of(system)
    scale = abs(system.dc_gain())
    if scale < MIN_FINAL_VALUE:
        scale = max(float(np.sum(np.abs(modes.residues))), 1e-300)
    size = np.abs(modes.residues)
    sigma = np.maximum(-modes.poles.real, 1e-300)
    # Each mode sets the step until its part falls below 1e-4 of the final value.
    with np.errstate(divide="ignore"):
        lasts = np.where(size > 1e-4 * scale, np.log(size / (1e-4 * scale)) / sigma, 0.0)
    need = 0.5 / np.maximum(np.abs(modes.poles), 1e-300)
    oscillating = modes.poles.imag != 0
    need[oscillating] = np.minimum(
        need[oscillating], 2 * math.pi / np.abs(modes.poles.imag[oscillating]) / 16
    )
    coarsest = horizon / MIN_SAMPLES
    edges = sorted({0.0, horizon, *(min(v, horizon) for v in lasts if v > 0)})
    pieces = []
    for a, b in itertools.pairwise(edges):
        alive = lasts >= b
        step = min(float(np.min(need[alive])) if alive.any() else coarsest, coarsest)
        pieces.append((a, b, step))
    total = sum((b - a) / step for a, b, step in pieces)
    stretch = max(1.0, total / MAX_SAMPLES)
    plan = []
    for a, b, step in pieces:
        count = max(1, math.ceil((b - a) / (step * stretch) - 1e-9))
        plan.append(Segment(a, (b - a) / count, count))
    return plan


def transient_bound(modes: Modes, t: float) -> float:
    """``sum_i |r_i| exp(Re(p_i) t)``: an upper bound on ``|y(s) - y_f|`` for every ``s >= t``."""
    return float(np.sum(np.abs(modes.residues) * np.exp(modes.poles.real * t)))


def largest_value(system: StateSpace, sign: float = 1.0, modes: Modes | None = None) -> tuple[float, float]:
    """The peak of ``sign * y`` of the step response of stable ``system``, ``(t, y)``.

    The same samples and refinement as :func:`step_metrics` uses, but the response is followed
    only as far as the bound on the transient (:func:`time_below`) leaves room for a later
    value above the largest one so far; without overshoot so far, to the whole horizon.
    """
    modes = modes or Modes.of(system)
    horizon = max(settled_horizon(system, modes=modes), 1e-6)
    plan = sampling_plan(system, horizon, modes)
    r = StepResponse(system, plan, min(max(horizon / 32, plan[0].start + _BLOCK * plan[0].step), horizon))
    final = system.dc_gain()
    while True:
        t, y = peak(r, sign)
        room = sign * (y - final)
        needed = horizon if room <= 0 else min(time_below(modes, room), horizon)
        reached = r.t.size
        r.extend(needed)
        if r.t.size == reached:  # no sample left before `needed`: nothing later can be larger
            return t, y


def step_response(system: StateSpace, horizon: float | None = None) -> StepResponse:
    """The exact step response, to ``horizon`` (default: until settled to ``SETTLED_FRACTION``)."""
    modes = Modes.of(system)
    if horizon is None:
        horizon = settled_horizon(system, modes=modes)
    horizon = max(horizon, 1e-6)
    return StepResponse(system, sampling_plan(system, horizon, modes))


@dataclass(frozen=True)
class StepMetrics:
    """Step-response characteristics of a stable system (``None`` where undefined)."""

    final_value: float
    peak: float  # the final value when the response never exceeds it
    peak_time_s: float | None  # None when the response never exceeds its final value
    overshoot_pct: float | None
    rise_time_s: float | None
    settling_time_s: float | None
    horizon_s: float
    samples: int
    evaluations: int


def _root(f, a: float, b: float) -> float:
    from scipy.optimize import brentq

    return brentq(f, a, b, xtol=1e-13, rtol=4 * np.finfo(float).eps)


def _first_crossing(r: StepResponse, level: float, sign: float) -> float | None:
    above = np.nonzero(sign * (r.y - level) >= 0)[0]
    if above.size == 0:
        return None
    k = int(above[0])
    if k == 0:
        return 0.0
    return _root(lambda t: sign * (r.at(t) - level), r.t[k - 1], r.t[k])


def peak(r: StepResponse, sign: float = 1.0) -> tuple[float, float]:
    """The largest value of ``sign * y`` over the response and when it occurs, ``(t, y)``."""
    s, ds = sign * r.y, sign * r.dydt
    k = int(np.argmax(s))
    best_t, best = float(r.t[k]), float(s[k])
    # Each local maximum lies between samples where the slope turns from + to -, and exceeds
    # those samples by at most h^2/8 max|y''| (twice that, for safety): refine the maxima
    # that could beat the largest sample.
    turns = np.nonzero((ds[:-1] > 0) & (ds[1:] <= 0))[0]
    curvature = np.maximum(np.abs(r.d2ydt2[turns]), np.abs(r.d2ydt2[turns + 1]))
    h = np.diff(r.t)[turns]
    reach = np.maximum(s[turns], s[turns + 1]) + h**2 / 4 * curvature
    for j in turns[reach >= best]:
        t, y = r.turn(int(j))
        if sign * y > best:
            best_t, best = t, sign * y
    return best_t, sign * best


def step_metrics(system: StateSpace, response: StepResponse | None = None) -> StepMetrics | None:
    """The step metrics of ``system``; ``None`` if it is not stable (no final value)."""
    if not system.is_stable():
        return None
    r = response or step_response(system)
    yf = system.dc_gain()
    if not math.isfinite(yf) or abs(yf) < MIN_FINAL_VALUE:
        t, y = peak(r, 1.0)
        return StepMetrics(yf, y, t, None, None, None, float(r.t[-1]), r.t.size, r.evaluations)
    sign = math.copysign(1.0, yf)
    t_peak, y_peak = peak(r, sign)
    overshoot = max(0.0, 100.0 * (sign * y_peak - abs(yf)) / abs(yf))
    if overshoot == 0.0:  # it never exceeds its final value: no peak, only the approach
        t_peak, y_peak = None, yf
    t_low = _first_crossing(r, RISE_LOW * yf, sign)
    t_high = _first_crossing(r, RISE_HIGH * yf, sign)
    rise = None if t_low is None or t_high is None else t_high - t_low
    settling = _settling_time(r, yf)
    return StepMetrics(
        final_value=yf,
        peak=y_peak,
        peak_time_s=t_peak,
        overshoot_pct=overshoot,
        rise_time_s=rise,
        settling_time_s=settling,
        horizon_s=float(r.t[-1]),
        samples=int(r.t.size),
        evaluations=r.evaluations,
    )


def _settling_time(r: StepResponse, yf: float) -> float | None:
    band = SETTLING_BAND * abs(yf)
    error = np.abs(r.y - yf)
    outside = np.nonzero(error > band)[0]
    if outside.size == 0:
        return 0.0
    k = int(outside[-1])
    if k == r.t.size - 1:
        return None  # still outside the band at the horizon

    def excess(t: float) -> float:
        return abs(r.at(t) - yf) - band

    # The response may leave the band between two samples inside it: such an excursion is a
    # local extremum beyond the band. The last exit follows the last of them, if any.
    d = r.dydt[k:]
    turns = np.nonzero(np.sign(d[:-1]) * np.sign(d[1:]) < 0)[0] + k
    turns = turns[np.maximum(error[turns], error[turns + 1]) > 0.5 * band]
    for j in turns[::-1]:
        t_ext, y_ext = r.turn(int(j))
        if abs(y_ext - yf) > band:
            return _root(excess, t_ext, r.t[j + 1])
    return _root(excess, r.t[k], r.t[k + 1])


def _energy(a: np.ndarray, c: np.ndarray, w: np.ndarray) -> float:
    """``int_0^inf (c expm(a t) w)^2 dt`` for stable ``a``: ``w' P w`` with ``a' P + P a + c c' = 0``."""
    import warnings

    import scipy.linalg as sla

    if not (np.isfinite(a).all() and np.isfinite(c).all() and np.isfinite(w).all()):
        return math.nan  # a model too fast for double precision (wn = 1/tau overflows): the callers say so
    with warnings.catch_warnings():
        # "eigenvalue pair whose sum is very close to zero": the energy then comes out wrong in
        # sign or size, which relative_gap reports as a numerical failure.
        warnings.simplefilter("ignore", RuntimeWarning)
        gramian = sla.solve_continuous_lyapunov(a.T, -np.outer(c, c))
    return float(w @ gramian @ w)


def transient_energy(system: StateSpace) -> float:
    """``int_0^inf (y(t) - y_f)^2 dt`` for the unit-step response of stable ``system``."""
    return _energy(system.a, system.c, np.linalg.solve(system.a, system.b))


def relative_gap(system: StateSpace, reference: StateSpace, reference_energy: float | None = None) -> float:
    """``||y - y_ref||_2 / ||1 - y_ref||_2`` for unit steps, the norms over ``[0, inf)``.

    Both systems must be stable and ``reference`` must have unit DC gain (so that ``1 - y_ref``
    is its transient). When the final values differ the mismatch never dies out and the gap
    is infinite (``inf``); a difference below 1e-9 is taken as rounding.
    ``reference_energy`` is ``transient_energy(reference)``, if already known.
    """
    import scipy.linalg as sla

    yf, yf_ref = system.dc_gain(), reference.dc_gain()
    if abs(1.0 - yf_ref) > 1e-9:
        raise ValueError(f"the reference model must have unit DC gain, got {yf_ref:g}")
    if abs(yf - yf_ref) > 1e-9:
        return math.inf
    # Both final values are 1, so y - y_ref is the difference of the two transients.
    a = sla.block_diag(system.a, reference.a)
    b = np.concatenate([system.b, reference.b])
    c = np.concatenate([system.c, -reference.c])
    mismatch = _energy(a, c, np.linalg.solve(a, b))
    tracking = transient_energy(reference) if reference_energy is None else reference_energy
    if not (tracking > 0.0 and math.isfinite(mismatch)):
        raise IntegrationError(
            f"the step-response energies came out {tracking:.3g} (reference) and {mismatch:.3g} "
            "(mismatch): the Lyapunov solution lost its precision (time scales too far apart?)"
        )
    return math.sqrt(max(mismatch, 0.0) / tracking)


# ---------------------------------------------------------------------------------------------
# Frequency response and stability margins of a loop transfer function L(s) = num(s) / den(s)
