"""PID gains judged against the specification, and tuned to it (SPEC §1.3).

:func:`evaluate` computes, for given gains, everything ``tune-pid`` reports: closed-loop poles
and stability, the step metrics, the steady-state error, the relative gap to the reference
model, and the loop's margins, then judges each requirement.

:func:`tune` minimises the relative gap subject to the hard limits (stable, overshoot,
steady-state error) within the gain bounds. Each start runs Nelder-Mead on the gains scaled to
``[0, 1]`` by their bounds, on the gap plus an exact (L1) penalty on the limits, and is then
polished by SLSQP with the limits as constraints. The starts are the case's gains and a
Latin hypercube of further points with a fixed seed, so a case file always tunes the same way.
Every candidate is measured on the true closed-loop step response (exact, see
:mod:`flightsim.analysis.lti`), not on a surrogate.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize

from flightsim.analysis import frequency, lti
from flightsim.models.autopilot.equations import Gains, Plant, Specification, closed_loop, loop_tf

TUNED = ("kp", "ki", "kd")
#: Penalty on a violated hard limit, per percentage point, in units of relative gap. The gap
#: changes by a few thousandths per point of overshoot near an optimum, so this is exact.
PENALTY = 1.0
UNSTABLE_SCORE = 1e6
NO_TRACKING_SCORE = 1e3
#: A limit met with less room than this (in the limit's unit) counts as binding.
BINDING = 1e-3
#: SLSQP polishes towards the limits minus this much, so that rounding cannot breach them.
LIMIT_ROOM = 1e-7


@dataclass(frozen=True)
class Requirement:
    """One line of the verdict: what is required, the value, and whether it passes."""

    key: str
    name: str
    limit: float | bool
    value: float | bool | None
    passed: bool

    def to_plain(self) -> dict:
        return {"limit": self.limit, "value": self.value, "passed": self.passed}


@dataclass(frozen=True)
class Evaluation:
    """Everything ``tune-pid`` reports for one set of gains."""

    gains: Gains
    poles: np.ndarray
    stable: bool
    metrics: lti.StepMetrics | None
    steady_state_error_pct: float | None
    relative_gap: float | None  # inf when the final value is not the reference's
    margins: frequency.Margins
    requirements: tuple[Requirement, ...]

    @property
    def meets_spec(self) -> bool:
        return all(r.passed for r in self.requirements)

    def failed(self) -> list[Requirement]:
        return [r for r in self.requirements if not r.passed]

    def to_plain(self) -> dict:
        m = self.metrics
        gap = self.relative_gap
        return {
            "gains": self.gains.to_plain(),
            "stable": self.stable,
            "overshoot_pct": None if m is None else m.overshoot_pct,
            "rise_time_s": None if m is None else m.rise_time_s,
            "settling_time_s": None if m is None else m.settling_time_s,
            "steady_state_error_pct": self.steady_state_error_pct,
            "relative_gap": gap,
            "relative_gap_infinite": gap is not None and math.isinf(gap),
            "gain_margin_db": self.margins.gain_margin_db,
            "phase_margin_deg": self.margins.phase_margin_deg,
            "meets_spec": self.meets_spec,
            "phase_crossover_radps": self.margins.phase_crossover_radps,
            "gain_crossover_radps": self.margins.gain_crossover_radps,
            "final_value": None if m is None else m.final_value,
            "peak": None if m is None else m.peak,
            "peak_time_s": None if m is None else m.peak_time_s,
            "poles": [{"re": float(p.real), "im": float(p.imag)} for p in self.poles],
            "requirements": {r.key: r.to_plain() for r in self.requirements},
        }


def _requirements(
    spec: Specification, stable: bool, overshoot: float | None, error: float | None, gap: float | None
) -> tuple[Requirement, ...]:
    def at_most(value, limit):
        return value is not None and value <= limit

    return (
        Requirement("stable", "closed loop stable", True, stable, stable),
        Requirement(
            "overshoot_pct",
            "overshoot",
            spec.max_overshoot_pct,
            overshoot,
            at_most(overshoot, spec.max_overshoot_pct),
        ),
        Requirement(
            "steady_state_error_pct",
            "steady-state error",
            spec.max_steady_state_error_pct,
            error,
            at_most(error, spec.max_steady_state_error_pct),
        ),
        Requirement(
            "relative_gap",
            "relative gap to the reference model",
            spec.max_relative_gap,
            gap,
            at_most(gap, spec.max_relative_gap),
        ),
    )


def steady_state_error_pct(final_value: float) -> float:
    """``100 |1 - y_f|`` for a unit step command."""
    return 100.0 * abs(1.0 - final_value)


def evaluate(plant: Plant, gains: Gains, spec: Specification) -> Evaluation:
    """Judge ``gains`` on ``plant`` against ``spec``."""
    system = closed_loop(plant, gains)
    poles = system.poles
    stable = system.is_stable(poles)
    margins = frequency.margins(*loop_tf(plant, gains))
    if not stable:
        requirements = _requirements(spec, False, None, None, None)
        return Evaluation(gains, poles, False, None, None, None, margins, requirements)
    metrics = lti.step_metrics(system)
    error = steady_state_error_pct(metrics.final_value)
    gap = lti.relative_gap(system, *_reference(spec))
    requirements = _requirements(spec, True, metrics.overshoot_pct, error, gap)
    return Evaluation(gains, poles, True, metrics, error, gap, margins, requirements)


# ---------------------------------------------------------------------------------------------
# Tuning


@dataclass(frozen=True)
class Trial:
    """What the tuner measures at one point: enough to rank it, nothing more."""

    stable: bool
    max_real_pole: float
    steady_state_error_pct: float | None
    relative_gap: float | None
    overshoot_pct: float | None


@functools.lru_cache(maxsize=32)
def _reference(spec: Specification) -> tuple[lti.StateSpace, float]:
    model = spec.reference_model()
    return model, lti.transient_energy(model)


def measure(plant: Plant, gains: Gains, spec: Specification, realisation=None) -> Trial:
    """Stability, steady-state error, gap and overshoot of ``gains`` (the tuner's measurements)."""
    system = closed_loop(plant, gains, realisation)
    poles = system.poles
    if not system.is_stable(poles):
        return Trial(False, float(np.max(poles.real)), None, None, None)
    final = system.dc_gain()
    error = steady_state_error_pct(final)
    gap = lti.relative_gap(system, *_reference(spec))
    overshoot = None
    if abs(final) >= lti.MIN_FINAL_VALUE:  # else overshoot is undefined, as in step_metrics
        sign = math.copysign(1.0, final)
        _, y_peak = lti.largest_value(system, sign)
        overshoot = max(0.0, 100.0 * (sign * y_peak - abs(final)) / abs(final))
    return Trial(True, float(np.max(poles.real)), error, gap, overshoot)


def violation(trial: Trial, spec: Specification) -> float:
    """How far the hard limits are exceeded, in percentage points (0 when met)."""
    if not trial.stable:
        return math.inf
    over = math.inf if trial.overshoot_pct is None else max(0.0, trial.overshoot_pct - spec.max_overshoot_pct)
    error = max(0.0, trial.steady_state_error_pct - spec.max_steady_state_error_pct)
    return over + error


def score(trial: Trial, spec: Specification) -> float:
    """The penalised objective: the gap plus ``PENALTY`` per point of violated limit.

    Unstable points score above every stable one, more the less stable they are; stable points
    whose final value differs from 1 (an infinite gap) score above every point with a finite
    gap, more the larger their steady-state error.
    """
    if not trial.stable:
        return UNSTABLE_SCORE * (1.0 + max(trial.max_real_pole, 0.0))
    penalty = PENALTY * violation(trial, spec)
    if math.isinf(trial.relative_gap):
        return NO_TRACKING_SCORE + trial.steady_state_error_pct + penalty
    return trial.relative_gap + penalty


@dataclass(frozen=True)
class Run:
    """One start of the tuner and where it ended."""

    start: Gains
    end: Gains
    relative_gap: float | None
    violation: float
    score: float
    evaluations: int

    @property
    def feasible(self) -> bool:
        return self.violation == 0

    def to_plain(self) -> dict:
        gap = self.relative_gap
        return {
            "start": {k: getattr(self.start, k) for k in TUNED},
            "end": {k: getattr(self.end, k) for k in TUNED},
            "relative_gap": gap,
            "meets_limits": self.feasible,
            "evaluations": self.evaluations,
        }


@dataclass(frozen=True)
class Tuned:
    """The tuner's answer: the best gains over every start, and how each start went."""

    gains: Gains
    runs: tuple[Run, ...]
    evaluations: int
    wall_time_s: float
    feasible: bool
    at_bounds: tuple[str, ...] = field(default=())
    starts_at_best: int = 0

    def to_plain(self) -> dict:
        return {
            "method": "multi-start Nelder-Mead on the gains scaled to their bounds, gap plus an exact "
            "L1 penalty on the hard limits; each start polished by SLSQP with the limits as constraints",
            "starts": len(self.runs),
            "starts_at_best": self.starts_at_best,
            "evaluations": self.evaluations,
            "wall_time_s": self.wall_time_s,
            "limits_met": self.feasible,
            "gains_at_bounds": list(self.at_bounds),
            "runs": [r.to_plain() for r in self.runs],
        }


class _Problem:
    """The tuning problem in scaled coordinates ``u`` in ``[0, 1]`` per free gain."""

    def __init__(self, plant: Plant, start: Gains, spec: Specification, bounds):
        self.plant, self.spec, self.start = plant, spec, start
        self.realisation = plant.realisation()
        self.lo = np.array([getattr(bounds, k).min for k in TUNED], dtype=float)
        self.hi = np.array([getattr(bounds, k).max for k in TUNED], dtype=float)
        self.free = np.nonzero(self.hi > self.lo)[0]
        self.evaluations = 0
        self._trial = functools.lru_cache(maxsize=4096)(self._measure)

    def gains(self, u: np.ndarray) -> Gains:
        values = self.lo.copy()
        values[self.free] = self.lo[self.free] + np.clip(u, 0.0, 1.0) * (self.hi - self.lo)[self.free]
        return dataclasses.replace(self.start, **{k: float(v) for k, v in zip(TUNED, values, strict=True)})

    def scaled(self, g: Gains) -> np.ndarray:
        values = np.array([getattr(g, k) for k in TUNED])
        return ((values - self.lo) / np.where(self.hi > self.lo, self.hi - self.lo, 1.0))[self.free]

    def _measure(self, key: tuple[float, ...]) -> Trial:
        self.evaluations += 1
        return measure(self.plant, self.gains(np.array(key)), self.spec, self.realisation)

    def trial(self, u: np.ndarray) -> Trial:
        return self._trial(tuple(float(v) for v in np.clip(u, 0.0, 1.0)))

    def score(self, u: np.ndarray) -> float:
        return score(self.trial(u), self.spec)


def _starts(problem: _Problem, count: int, seed: int) -> list[np.ndarray]:
    first = np.clip(problem.scaled(problem.start), 0.0, 1.0)
    if count == 0 or problem.free.size == 0:
        return [first]
    from scipy.stats import qmc  # here: scipy.stats costs a second import of the model

    sampler = qmc.LatinHypercube(d=problem.free.size, seed=seed)
    return [first, *sampler.random(count)]


def _simplex(u0: np.ndarray, size: float = 0.05) -> np.ndarray:
    """An initial simplex around ``u0``, each vertex stepping into the box."""
    vertices = [u0]
    for i in range(u0.size):
        v = u0.copy()
        v[i] = u0[i] + size if u0[i] + size <= 1.0 else u0[i] - size
        vertices.append(v)
    return np.array(vertices)


def _polish(problem: _Problem, u: np.ndarray) -> np.ndarray:
    """SLSQP from ``u``: minimise the gap with the hard limits as smooth constraints."""
    spec = problem.spec

    def gap(v):
        t = problem.trial(v)
        if not t.stable or t.relative_gap is None or math.isinf(t.relative_gap):
            return 10.0 + problem.score(v) * 1e-6
        return t.relative_gap

    def room_overshoot(v):
        t = problem.trial(v)
        return -1.0 if t.overshoot_pct is None else spec.max_overshoot_pct - LIMIT_ROOM - t.overshoot_pct

    def room_error(v):
        t = problem.trial(v)
        if t.steady_state_error_pct is None:
            return -1.0
        return spec.max_steady_state_error_pct - LIMIT_ROOM - t.steady_state_error_pct

    result = minimize(
        gap,
        u,
        method="SLSQP",
        bounds=[(0.0, 1.0)] * u.size,
        constraints=[{"type": "ineq", "fun": room_overshoot}, {"type": "ineq", "fun": room_error}],
        options={"ftol": 1e-13, "maxiter": 200},
    )
    return np.clip(result.x, 0.0, 1.0)


def _better(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """Compare (violation, gap): meeting the limits first, then the smaller gap."""
    return a[0] < b[0] or (a[0] == b[0] and a[1] < b[1])


def tune(plant: Plant, start: Gains, spec: Specification, options, progress=None) -> Tuned:
    """The gains within ``options.bounds`` that best match the reference model within the limits.

    ``options`` has ``bounds`` (``kp``, ``ki``, ``kd``, each with ``min`` and ``max``), ``starts``
    (extra starts besides ``start``), ``seed`` and ``max_evaluations`` (per start).
    ``progress(fraction)``, if given, hears the share of the starts done.
    """
    began = time.perf_counter()
    problem = _Problem(plant, start, spec, options.bounds)
    runs = []
    starts = _starts(problem, options.starts, options.seed)
    for i, u0 in enumerate(starts):
        if progress is not None:
            progress(i / len(starts))
        before = problem.evaluations
        u = u0
        if problem.free.size:
            result = minimize(
                problem.score,
                u0,
                method="Nelder-Mead",
                options={
                    "initial_simplex": _simplex(u0),
                    "xatol": 1e-6,
                    "fatol": 1e-10,
                    "maxfev": options.max_evaluations,
                },
            )
            u = np.clip(result.x, 0.0, 1.0)
            if problem.trial(u).stable:
                polished = _polish(problem, u)
                if _better(_rank(problem, polished), _rank(problem, u)):
                    u = polished
            u = _snap(problem, u)
        trial = problem.trial(u)
        runs.append(
            Run(
                start=problem.gains(u0),
                end=problem.gains(u),
                relative_gap=trial.relative_gap,
                violation=violation(trial, spec),
                score=score(trial, spec),
                evaluations=problem.evaluations - before,
            )
        )
    best = min(runs, key=lambda r: (r.violation, r.score))
    gap = best.relative_gap
    at_best = sum(
        r.feasible == best.feasible
        and r.relative_gap is not None
        and gap is not None
        and abs(r.relative_gap - gap) <= 1e-6 * max(gap, 1e-12)
        for r in runs
    )
    return Tuned(
        gains=best.end,
        runs=tuple(runs),
        evaluations=problem.evaluations,
        wall_time_s=time.perf_counter() - began,
        feasible=best.feasible,
        at_bounds=_at_bounds(problem, best.end),
        starts_at_best=int(at_best),
    )


def _snap(problem: _Problem, u: np.ndarray) -> np.ndarray:
    """``u`` with coordinates within 1e-9 of a bound put on it, unless that makes it worse.

    An optimum on a bound (``kp = 0``, say) is reached only to the optimiser's tolerance;
    reporting ``kp = 5e-18`` would hide that the bound is active.
    """
    snapped = np.where(u < 1e-9, 0.0, np.where(u > 1.0 - 1e-9, 1.0, u))
    if np.array_equal(snapped, u):
        return u
    (v_snap, gap_snap), (v, gap) = _rank(problem, snapped), _rank(problem, u)
    if v_snap <= v and gap_snap <= gap + 1e-12 * max(gap, 1.0):
        return snapped
    return u


def _rank(problem: _Problem, u: np.ndarray) -> tuple[float, float]:
    t = problem.trial(u)
    gap = math.inf if t.relative_gap is None else t.relative_gap
    return violation(t, problem.spec), gap


def _at_bounds(problem: _Problem, g: Gains) -> tuple[str, ...]:
    out = []
    for i in problem.free:
        name, value = TUNED[i], getattr(g, TUNED[i])
        width = problem.hi[i] - problem.lo[i]
        if value - problem.lo[i] <= 1e-9 * width:
            out.append(f"{name} at its lower bound {problem.lo[i]:g}")
        elif problem.hi[i] - value <= 1e-9 * width:
            out.append(f"{name} at its upper bound {problem.hi[i]:g}")
    return tuple(out)
