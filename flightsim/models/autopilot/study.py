"""The pitch autopilot's study: evaluate the starting gains, tune them, report both (SPEC §1.3, §2.3)."""

from __future__ import annotations

import math
import time

import numpy as np

from flightsim.analysis import lti
from flightsim.cases import MAX_OUTPUT_ROWS
from flightsim.errors import CaseError, IntegrationError
from flightsim.models.autopilot import pid, text
from flightsim.models.autopilot.equations import closed_loop
from flightsim.studies import Study

METHOD = {
    "method": "exact",
    "step_response": "closed-loop state space; matrix exponential of [[A, b], [0, 0]] on a uniform grid "
    "(exact for a step), instants found by Newton/Brent on the exact response to 1e-13 s",
    "relative_gap": "Lyapunov equations (observability Gramians) over t in [0, inf)",
    "margins": "crossover frequencies as real roots of polynomials in omega, Newton-polished",
    "settling_band": lti.SETTLING_BAND,
    "rise_levels": [lti.RISE_LOW, lti.RISE_HIGH],
    "rtol": None,
    "atol": None,
}


def study(case, progress=None) -> Study:
    """Evaluate (and tune) the case's gains; the study of every autopilot case."""
    began = time.perf_counter()
    try:
        tune = Tune(case, progress)
    except np.linalg.LinAlgError as err:
        raise IntegrationError(f"the closed-loop analysis failed: {err}") from err
    _, columns = tune.table()
    return Study(
        kind="tune",
        results=tune.results(),
        solver=tune.solver(time.perf_counter() - began),
        tables={"step_response.csv": columns},
        data=tune,
        failures=text.failures(tune),
    )


class Tune:
    """The starting gains evaluated, tuned if the case asks, and the reference model: a tune-pid run."""

    def __init__(self, case, progress=None):
        self.case = case
        plant, spec = case.plant, case.specification
        self.initial = pid.evaluate(plant, case.controller.gains, spec)
        self.tuning = None
        self.tuned = None
        if case.tuning.enabled:
            more = {} if progress is None else {"progress": progress}
            self.tuning = pid.tune(plant, case.controller.gains, spec, case.tuning, **more)
            self.tuned = pid.evaluate(plant, self.tuning.gains, spec)
        self.reference = spec.reference_model()
        self.reference_metrics = lti.step_metrics(self.reference)
        for evaluation in filter(None, (self.initial, self.tuned)):
            _check_finite(evaluation)

    @property
    def final(self) -> pid.Evaluation:
        """The gains the run answers for: the tuned ones, or the evaluated ones without tuning."""
        return self.tuned or self.initial

    def results(self) -> dict:
        spec, plant = self.case.specification, self.case.plant
        ref = self.reference_metrics
        dc = plant.dc_gain
        return {
            "initial": self.initial.to_plain(),
            "tuned": None if self.tuned is None else self.tuned.to_plain(),
            "meets_spec": self.final.meets_spec,
            "reference_model": {
                "tau_s": spec.tau_s,
                "wn_radps": spec.wn_radps,
                "zeta": spec.zeta,
                "overshoot_pct": ref.overshoot_pct,
                "rise_time_s": ref.rise_time_s,
                "settling_time_s": ref.settling_time_s,
                "peak_time_s": ref.peak_time_s,
            },
            "plant": {
                "numerator": plant.numerator.coefficients.tolist(),
                "denominator": plant.denominator.coefficients.tolist(),
                "poles": _complex_list(plant.poles),
                "dc_gain": dc if math.isfinite(dc) else None,
                "stable": bool(np.all(plant.poles.real < 0)),
                "sign": plant.sign,
                "model": plant.model,
                "input": plant.input,
                "output": plant.output,
            },
            "tuning": None if self.tuning is None else self.tuning.to_plain(),
        }

    def solver(self, wall_time: float) -> dict:
        horizons = {
            name: (None if e is None or e.metrics is None else e.metrics.horizon_s)
            for name, e in (("initial", self.initial), ("tuned", self.tuned))
        }
        return {
            **METHOD,
            "nfev": 0 if self.tuning is None else self.tuning.evaluations,
            "status": "success",
            "horizon_s": horizons,
            "wall_time_s": wall_time,
        }

    def t_final(self) -> float:
        if self.case.response.t_final is not None:
            return self.case.response.t_final
        settling = [self.reference_metrics.settling_time_s]
        for e in (self.initial, self.tuned):
            if e is not None and e.metrics is not None and e.metrics.settling_time_s is not None:
                settling.append(e.metrics.settling_time_s)
        return float(max(math.ceil(1.5 * max(settling)), 10.0 * self.case.specification.tau_s))

    def table(self) -> tuple[np.ndarray, dict]:
        step = self.case.response.output_step
        horizon = self.t_final()
        if horizon / step > MAX_OUTPUT_ROWS:
            raise CaseError(
                f"the step response settles only after {horizon:.3g} s, {horizon / step:.3g} rows at "
                f"`response.output_step` = {step:g} s; at most {MAX_OUTPUT_ROWS:,} rows are written: set "
                "`response.t_final` or a larger `response.output_step`",
                key="response.output_step",
            )
        plant = self.case.plant

        def sample(system, stable=True):
            with np.errstate(over="ignore", invalid="ignore"):  # an overflow is reported just below
                y = lti.StepResponse(system, lti.uniform(horizon, step)).y
            if not np.all(np.isfinite(y)):
                if not stable:  # it grows without bound, as its poles say: beyond the floats, empty
                    return np.where(np.isfinite(y), y, np.nan)
                at = float(np.argmin(np.isfinite(y)) * step)
                raise IntegrationError(f"the step response of a stable loop overflows at t = {at:.6g} s")
            return y

        def response(e):
            return sample(closed_loop(plant, e.gains), e.stable)

        theta_initial = response(self.initial)
        t = np.arange(theta_initial.size) * step
        theta_tuned = [None] * t.size if self.tuned is None else response(self.tuned)
        columns = {
            "t_s": t,
            "theta_ref": np.ones_like(t),
            "theta_initial": theta_initial,
            "theta_tuned": theta_tuned,
            "theta_model": sample(self.reference),
        }
        return t, columns


def _check_finite(e: pid.Evaluation) -> None:
    values = [e.steady_state_error_pct, e.margins.gain_margin_db, e.margins.phase_margin_deg]
    if e.metrics is not None:
        values += [e.metrics.final_value, e.metrics.overshoot_pct, e.metrics.peak]
    if e.relative_gap is not None and not math.isinf(e.relative_gap):
        values.append(e.relative_gap)
    if any(v is not None and not math.isfinite(v) for v in values):
        raise IntegrationError(f"the closed-loop metrics of {text.gains(e.gains)} are not finite")


def _complex_list(values: np.ndarray) -> list[dict]:
    return [{"re": float(v.real), "im": float(v.imag)} for v in values]


# -- result paths (flightsim check: an `expect:` path judged without running) -------------------
REFERENCE_KEYS = (
    "tau_s",
    "wn_radps",
    "zeta",
    "overshoot_pct",
    "rise_time_s",
    "settling_time_s",
    "peak_time_s",
)


def result_paths(case) -> tuple[str, ...]:
    """The paths of :meth:`Tune.results`; the evaluations and the tuner's answer are open below."""
    return (
        *("initial.**", "tuned", "tuned.**", "meets_spec"),
        *(f"reference_model.{key}" for key in REFERENCE_KEYS),
        *("plant.numerator.*", "plant.denominator.*", "plant.poles.**", "plant.dc_gain", "plant.stable"),
        *("plant.sign", "plant.model", "plant.input", "plant.output"),
        *("tuning", "tuning.**"),
    )
