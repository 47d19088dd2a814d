"""The pitch autopilot's case files: plant, controller, specification, tuning and response grid."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

import numpy as np

from flightsim import models
from flightsim.cases import MAX_OUTPUT_ROWS, Case, Expectations, default_case
from flightsim.models.autopilot.equations import Controller, Plant, Polynomial, Specification
from flightsim.schema import Invalid, Record, build, convert, describe, param, reads, suggest


@reads(Polynomial)
def _polynomial(cls: type, value: object, path: tuple[str, ...]) -> Polynomial:
    """``[1, 12, 25, 50]`` (coefficients), or ``[[1, 10], [1, 2, 5]]`` (a product of factors)."""
    if not isinstance(value, list | tuple) or not value:
        got = "an empty list" if isinstance(value, list | tuple) else describe(value)
        raise Invalid(path, f"must be a non-empty list of coefficients or of factors, got {got}")
    factored = all(isinstance(v, list | tuple) for v in value)
    if not factored and any(isinstance(v, list | tuple) for v in value):
        raise Invalid(path, "mixes numbers and lists; give coefficients, or a list of factors")
    raw = value if factored else [value]
    factors = []
    for i, factor in enumerate(raw):
        where = (*path, str(i)) if factored else path
        if not factor:
            raise Invalid(where, "must hold at least one coefficient")
        factors.append(tuple(convert(float, c, (*where, str(j))) for j, c in enumerate(factor)))
    try:
        return cls(tuple(factors), factored)
    except Invalid as err:
        raise err.under(*path) from None


MODEL_KEYS = ("model", "input", "output")


def _low_frequency_sign(numerator, denominator) -> float:
    """The sign of G(s) as s -> 0: of the DC gain, or, for a plant with a pole or a zero at s = 0,
    of the first term of its expansion there (the lowest nonzero coefficients' ratio)."""
    low = [next(c for c in reversed(p) if c != 0.0) for p in (numerator, denominator)]
    return float(np.sign(low[0] / low[1]))


@reads(Plant)
def _plant(cls: type, value: object, path: tuple[str, ...]) -> Plant:
    """Polynomials (``numerator``, ``denominator``, ``sign``), or ``{model, input, output}``: the
    transfer function of another model's linear model, closed with the sign that makes its DC
    gain (its low-frequency gain, for a pole or a zero at s = 0) positive."""
    if not (isinstance(value, Mapping) and value.get("model") is not None):
        return build(cls, value, path)
    resolved = {f.name for f in dataclasses.fields(cls)} - set(MODEL_KEYS)
    for key in value:
        if key not in MODEL_KEYS and key not in resolved:
            raise Invalid((*path, str(key)), f"is not a known key{suggest(str(key), MODEL_KEYS, path)}")
    name, given, wanted = (convert(str | None, value.get(k), (*path, k)) for k in MODEL_KEYS)
    try:
        model = models.get(name)
    except KeyError:
        raise Invalid((*path, "model"), f"is {name!r}, not a model{suggest(name, models.names())}") from None
    if model.linearize is None:
        able = [m.name for m in models.all_models().values() if m.linearize is not None]
        raise Invalid(
            (*path, "model"),
            f"is {name!r}, which has no linear model; models that have one: {', '.join(able)}",
        )
    for key, found in (("input", given), ("output", wanted)):
        if found is None:
            raise Invalid((*path, key), "is missing: with `model`, the plant needs an input and an output")
    try:
        (tf,) = model.linearize(default_case(name), (f"{given}:{wanted}",))["transfer_functions"]
    except ValueError as err:
        raise Invalid((*path, "input"), f"and `output` give no plant: {err}") from None
    sign = -1 if _low_frequency_sign(tf["numerator"], tf["denominator"]) < 0 else 1
    found = cls(
        numerator=Polynomial.of(*tf["numerator"]),
        denominator=Polynomial.of(*tf["denominator"]),
        sign=sign,
        model=name,
        input=given,
        output=wanted,
    )
    # A resolved case (summary.json's) repeats the plant it was given: it must be the same.
    for key in sorted(resolved & set(value)):
        if key == "sign":
            same = value[key] == found.sign
        else:
            given_polynomial = convert(Polynomial, value[key], (*path, key))
            same = np.array_equal(given_polynomial.coefficients, getattr(found, key).coefficients)
        if not same:
            raise Invalid(
                (*path, key),
                f"differs from the {name} linear model's; with `model`, leave it out (it is computed)",
            )
    return found


@dataclass(frozen=True)
class Bound(Record):
    """The interval a tuned gain may take."""

    min: float = param(0.0, doc="smallest value")
    max: float = param(200.0, doc="largest value")

    def check(self) -> None:
        if self.min > self.max:
            raise Invalid("max", f"must be >= `min` ({self.min:g}), got {self.max:g}")


@dataclass(frozen=True)
class GainBounds(Record):
    """Bounds of the tuned gains; ``min == max`` holds a gain fixed."""

    kp: Bound = param(factory=lambda: Bound(0.0, 200.0), doc="proportional gain")
    ki: Bound = param(factory=lambda: Bound(0.0, 200.0), unit="1/s", doc="integral gain")
    kd: Bound = param(factory=lambda: Bound(0.0, 50.0), unit="s", doc="derivative gain")


MAX_TUNING_EVALUATIONS = 100_000
"""Closed-loop evaluations one tune may take, over all its starts (``tuning.starts + 1`` of them)."""


@dataclass(frozen=True)
class Tuning(Record):
    """How ``tune-pid`` searches for the gains (deterministic for given values)."""

    enabled: bool = param(True, doc="tune; false evaluates the controller's gains only")
    bounds: GainBounds = param(factory=GainBounds)
    starts: int = param(8, ge=0, le=100, doc="starts besides the controller's gains (Latin hypercube)")
    seed: int = param(0, ge=0, doc="seed of the Latin hypercube of starts")
    max_evaluations: int = param(1000, ge=10, le=100_000, doc="closed-loop evaluations per start")

    def check(self) -> None:
        total = (self.starts + 1) * self.max_evaluations
        if self.enabled and total > MAX_TUNING_EVALUATIONS:
            raise Invalid(
                "max_evaluations",
                f"gives up to {total:,} closed-loop evaluations over {self.starts + 1} starts; a tune may "
                f"take {MAX_TUNING_EVALUATIONS:,} (about a millisecond each)",
            )


@dataclass(frozen=True)
class Response(Record):
    """The grid of ``step_response.csv`` and of the plots (the metrics do not depend on it)."""

    t_final: float | None = param(
        None, gt=0.0, unit="s", doc="end; default: 1.5 times the longest settling time, at least 10 tau"
    )
    output_step: float = param(0.01, gt=0.0, unit="s", doc="spacing of the samples")

    def check(self) -> None:
        if self.t_final is not None and self.t_final / self.output_step > MAX_OUTPUT_ROWS:
            raise Invalid(
                "output_step",
                f"gives {self.t_final / self.output_step:.3g} rows over t_final = {self.t_final:g} s; "
                f"at most {MAX_OUTPUT_ROWS:,} rows are written",
            )


def reference_horizon_s(spec: Specification) -> float:
    """A lower bound of the default response horizon: 10 tau, and 1.5 times the reference model's
    2 % settling time, about 4 / (zeta wn) (its envelope exp(-zeta wn t) falls to 2 %)."""
    settling = math.log(50.0) / (spec.zeta * spec.wn_radps) if spec.zeta < 1.0 else 0.0
    return max(1.5 * settling, 10.0 * spec.tau_s)


@dataclass(frozen=True)
class AutopilotCase(Case):
    """The pitch autopilot of SPEC §1.3: evaluate PID gains, and tune them to the specification."""

    model: Literal["autopilot"] = "autopilot"
    name: str = "autopilot"
    plant: Plant = param(factory=Plant)
    controller: Controller = param(factory=Controller)
    specification: Specification = param(factory=Specification)
    tuning: Tuning = param(factory=Tuning)
    response: Response = param(factory=Response)
    expect: Expectations = param(factory=Expectations)

    def _check_response_budget(self) -> None:
        """The response grid's rows, known before the run when ``response.t_final`` is null only
        as a lower bound (the closed loop may settle later still; :meth:`Tune.table` checks again)."""
        if self.response.t_final is not None:
            return
        horizon = reference_horizon_s(self.specification)
        rows = horizon / self.response.output_step
        if rows > MAX_OUTPUT_ROWS:
            slow = 10.0 * self.specification.tau_s >= horizon
            key = ("specification", "tau_s" if slow else "max_overshoot_pct")
            if horizon / Response().output_step <= MAX_OUTPUT_ROWS:
                key = ("response", "output_step")  # the default step would do: the step is the culprit
            raise Invalid(
                key,
                f"gives a reference response of at least {horizon:.3g} s, {rows:.3g} rows at "
                f"`response.output_step` = {self.response.output_step:g} s; at most {MAX_OUTPUT_ROWS:,} rows "
                "are written: set `response.t_final` or a larger `response.output_step`",
            )

    def check(self) -> None:
        super().check()
        self._check_response_budget()
        if not self.tuning.enabled:
            return
        for gain in ("kp", "ki", "kd"):
            value, bound = getattr(self.controller, gain), getattr(self.tuning.bounds, gain)
            if not bound.min <= value <= bound.max:
                raise Invalid(
                    ("controller", gain),
                    f"is {value:g}, outside `tuning.bounds.{gain}` [{bound.min:g}, {bound.max:g}]; "
                    "the tuner starts from the controller's gains",
                )
