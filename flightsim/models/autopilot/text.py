"""The pitch autopilot's answer in words: the verdict table, the conclusion, the misses."""

from __future__ import annotations

import math

import numpy as np

from flightsim.models import linear
from flightsim.models.autopilot import pid
from flightsim.models.autopilot.equations import Polynomial


def words(case, study) -> tuple[str, str]:
    """``(answer, line)`` of a tune-pid run."""
    return answer(study.data), line(study.data)


# -- words ------------------------------------------------------------------------------


def failures(tune) -> list[str]:
    """The tune's verdicts against the specification: empty when the final gains meet it."""
    final = tune.final
    if final.meets_spec:
        return []
    misses = _misses(final)
    if tune.tuned is not None and not final.stable:
        return [no_stable_start(tune)]
    if tune.tuned is not None:
        return [
            f"the specification cannot be met within the gain bounds: the best compromise "
            f"{gains(final.gains)} misses {misses}"
        ]
    return [f"the gains {gains(final.gains)} do not meet the specification: {misses}"]


def no_stable_start(tune) -> str:
    """The tuner's answer when none of its starts reached a stable loop: not proof that none is."""
    return (
        f"no start of the tuner reached a stable loop (the least unstable is {gains(tune.final.gains)}, "
        f"{instability(tune.final)}); gains within the bounds it did not try may stabilise it: "
        "start it from stabilising gains (--gains) or narrow `tuning.bounds`"
    )


def instability(e: pid.Evaluation) -> str:
    """ "unstable", or "not stable" for a loop whose least stable pole is on the imaginary axis to
    rounding (:func:`flightsim.models.linear.margin`)."""
    return "unstable" if float(np.max(e.poles.real)) > linear.margin(e.poles) else "not stable"


def line(tune) -> str:
    e = tune.final
    what = "tuned" if tune.tuned is not None else "evaluated"
    verdict = "meets spec" if e.meets_spec else "misses spec"
    if not e.stable:
        return f"{what} {gains(e.gains)}: {instability(e)}, {verdict}"
    return (
        f"{what} {gains(e.gains)}: gap {pct(gap_pct(e.relative_gap))}, "
        f"overshoot {pct(e.metrics.overshoot_pct)}, {verdict}"
    )


def answer(tune) -> str:
    case, spec = tune.case, tune.case.specification
    head = (
        f"Pitch autopilot {_tf_text(case.plant.numerator, case.plant.denominator)}{_origin(case.plant)}, "
        "parallel PID "
        f"with N = {case.controller.n:g} rad/s; reference model wn = {spec.wn_radps:.4g} rad/s "
        f"(tau = {spec.tau_s:g} s), zeta = {spec.zeta:.4f} ({spec.max_overshoot_pct:g} % overshoot)."
    )
    return "\n".join([head, "", verdict_table(tune.initial, tune.tuned, spec), "", conclusion(tune)])


def conclusion(tune) -> str:
    spec = tune.case.specification
    final = tune.final
    if tune.tuning is None:
        verdict = "meet" if final.meets_spec else "do not meet"
        text = f"Evaluated without tuning: the gains {verdict} the specification"
        if not final.meets_spec:
            text += f" ({_misses(final)})"
        return text + "."
    t = tune.tuning
    starts = f"{len(t.runs)} start{'s' if len(t.runs) != 1 else ''}"
    search = (
        f"Tuned from {starts} ({t.starts_at_best} reached the best result; "
        f"{t.evaluations:,} closed-loop evaluations in {t.wall_time_s:.1f} s)"
    )
    if not final.stable:
        return f"{search}: {no_stable_start(tune)}."
    if not final.meets_spec:
        misses = _misses(final)
        return (
            f"{search}: the specification cannot be met within the gain bounds. The best "
            f"compromise is the tuned column: it misses {misses}."
        )
    notes = []
    overshoot = final.metrics.overshoot_pct
    if spec.max_overshoot_pct - overshoot <= pid.BINDING:
        notes.append(f"the overshoot limit is binding ({pct(overshoot)})")
    else:
        notes.append(f"the overshoot limit is not binding ({pct(overshoot)} < {spec.max_overshoot_pct:g} %)")
    notes += list(t.at_bounds)
    return (
        f"{search}: the tuned gains meet the specification, with a relative gap of "
        f"{pct(gap_pct(final.relative_gap))} against the limit of "
        f"{100 * spec.max_relative_gap:g} %; {'; '.join(notes)}."
    )


def gains(g) -> str:
    return f"Kp {g.kp:.6g}, Ki {g.ki:.6g}, Kd {g.kd:.6g}"


def pct(value: float | None) -> str:
    if value is None:
        return "undefined"
    if math.isinf(value):
        return "inf"
    return f"{value:.3f} %"


def gap_pct(gap: float | None) -> float | None:
    return None if gap is None else 100.0 * gap


def _misses(e: pid.Evaluation) -> str:
    """Every requirement ``e`` misses, in words."""
    if not e.stable:
        worst = float(np.max(e.poles.real))
        where = ": on the imaginary axis to rounding" if instability(e) == "not stable" else ""
        return (
            f"stability: the closed loop is {instability(e)} (a pole at Re s = {worst:+.4g} 1/s{where}), "
            "so overshoot, steady-state error and relative gap are undefined"
        )
    return "; ".join(_miss(r, e) for r in e.failed())


def _miss(r: pid.Requirement, e: pid.Evaluation) -> str:
    """How requirement ``r`` of evaluation ``e`` is missed, in words."""
    if r.value is None:  # stable, but the final value is 0
        return f"{r.name} (undefined: the response settles at 0)"
    if r.key == "relative_gap":
        if math.isinf(r.value):
            return (
                f"{r.name} (infinite: the response settles at {e.metrics.final_value:.4g}, not 1, "
                "so the mismatch never dies out)"
            )
        return f"{r.name} {pct(100 * r.value)} > {100 * r.limit:g} %"
    return f"{r.name} {pct(r.value)} > {r.limit:g} %"


def _poly_text(coefficients) -> str:
    """``s^2 + 2 s + 5`` from ``[1, 2, 5]``."""
    coefficients = list(coefficients)
    degree = len(coefficients) - 1
    terms = []
    for k, c in enumerate(coefficients):
        power = degree - k
        if c == 0:
            continue
        magnitude = abs(c)
        number = "" if (magnitude == 1 and power > 0) else f"{magnitude:g}"
        variable = "" if power == 0 else ("s" if power == 1 else f"s^{power}")
        term = f"{number} {variable}".strip()
        sign = "-" if c < 0 else "+"
        terms.append((sign, term))
    if not terms:
        return "0"
    first_sign, first = terms[0]
    text = ("-" if first_sign == "-" else "") + first
    return text + "".join(f" {sign} {term}" for sign, term in terms[1:])


def _factor_text(p: Polynomial) -> str:
    if len(p.factors) == 1:
        return _poly_text(p.factors[0])
    return "".join(f"({_poly_text(f)})" for f in p.factors)


def _origin(plant) -> str:
    """Where a plant came from, and the sign its loop closes with."""
    found = ""
    if plant.model is not None:
        found = f" ({plant.output} / {plant.input} of the {plant.model} linear model at trim)"
    if plant.sign < 0:
        found += (
            "; its DC gain is negative, so the loop closes with the command's sign reversed, "
            "u = -C(s) (theta_c - theta)"
        )
    return found


def _tf_text(num: Polynomial, den: Polynomial) -> str:
    top = _factor_text(num)
    bottom = _factor_text(den)
    if len(num.factors) == 1 and len(num.factors[0]) > 1:
        top = f"({top})"
    if len(den.factors) > 1 or len(den.factors[0]) > 1:
        bottom = f"({bottom})"
    return f"theta/delta_c = {top} / {bottom}"


def verdict_table(initial: pid.Evaluation, tuned: pid.Evaluation | None, spec) -> str:
    """Each requirement, its limit, the value and verdict for each set of gains; then the rest."""
    evaluations = [("starting gains" if tuned is not None else "evaluated gains", initial)]
    if tuned is not None:
        evaluations.append(("tuned gains", tuned))
    limits = {
        "stable": "required",
        "overshoot_pct": f"<= {spec.max_overshoot_pct:g} %",
        "steady_state_error_pct": f"<= {spec.max_steady_state_error_pct:g} %",
        "relative_gap": f"<= {100 * spec.max_relative_gap:g} %",
    }
    names = {
        "stable": "closed-loop stable",
        "overshoot_pct": "overshoot",
        "steady_state_error_pct": "steady-state error",
        "relative_gap": "relative gap to the model",
    }
    rows = [["", "limit", *(x for label, _ in evaluations for x in (label, ""))]]
    rows.append(["Kp, Ki, Kd", "", *(x for _, e in evaluations for x in (_gain_cells(e.gains), ""))])
    for key in limits:
        cells = []
        for _, e in evaluations:
            r = next(r for r in e.requirements if r.key == key)
            cells += [_value_cell(r), "PASS" if r.passed else "FAIL"]
        rows.append([names[key], limits[key], *cells])
    rows.append(
        [
            "meets the specification",
            "",
            *(x for _, e in evaluations for x in ("yes" if e.meets_spec else "no", "")),
        ]
    )
    for name, cell in (
        ("rise time 10-90 %", lambda e: _seconds(None if e.metrics is None else e.metrics.rise_time_s)),
        ("settling time 2 %", lambda e: _seconds(None if e.metrics is None else e.metrics.settling_time_s)),
        ("gain margin", lambda e: _margin(e.margins.gain_margin_db, "dB", e.margins.phase_crossover_radps)),
        (
            "phase margin",
            lambda e: _margin(e.margins.phase_margin_deg, "deg", e.margins.gain_crossover_radps),
        ),
    ):
        rows.append([name, "", *(x for _, e in evaluations for x in (cell(e), ""))])
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = [
        "  ".join(cell.ljust(width) for cell, width in zip(row, widths, strict=True)).rstrip() for row in rows
    ]
    return "\n".join(lines)


def _gain_cells(g) -> str:
    return f"{g.kp:.6g}, {g.ki:.6g}, {g.kd:.6g}"


def _value_cell(r: pid.Requirement) -> str:
    if r.key == "stable":
        return "yes" if r.value else "no"
    if r.value is None:
        return "undefined"
    if r.key == "relative_gap":
        return "inf" if math.isinf(r.value) else pct(100 * r.value)
    return pct(r.value)


def _seconds(value: float | None) -> str:
    return "undefined" if value is None else f"{value:.4g} s"


def _margin(value: float | None, unit: str, w: float | None) -> str:
    if value is None:
        return "inf (no crossover)" if unit == "dB" else "none (|L| never 1)"
    return f"{value:.2f} {unit} at {w:.3f} rad/s"
