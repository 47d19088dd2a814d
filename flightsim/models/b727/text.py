"""The Boeing 727's answer in words: where it ends, its largest excursions, its natural modes."""

from __future__ import annotations

import math

from flightsim.models.b727 import equations as model
from flightsim.models.b727.modes import Mode


def words(case, study) -> tuple[str, str]:
    """``(answer, line)`` of one B727 flight."""
    r = study.results
    return _words(case, r["final"], r["largest_excursions"], [Mode.from_plain(m) for m in r["modes"]], r)


FORMATS = {"ft/s": "+.3f", "rad": "+.5f", "rad/s": "+.5f", "ft": "+,.1f"}
"""How a deviation from trim is printed, by its state's unit."""
GROUPS = {"longitudinal": "longitudinal", "lateral": "lateral", "position": "flight path"}
"""The state groups, in the order printed, and what the answer calls each."""
BY_COLUMN = {s.column: s for s in model.STATES}


def _perturbation(case) -> str:
    """The initial perturbation and the inputs in words."""
    initial = case.initial
    set_states = [
        f"{s.column} = {getattr(initial, s.column):g}"
        for s in model.STATES
        if s.column != "h_ft" and getattr(initial, s.column) != 0.0
    ]
    if initial.h_ft is not None and initial.h_ft != case.parameters.h0_ft:
        set_states.append(f"h_ft = {initial.h_ft:g}")
    start = "from trim"
    if case.trim.enabled:
        start = (
            f"from the steady flight at u = {case.trim.u_ftps:+g} ft/s, gamma = {case.trim.gamma_rad:g} rad"
        )
    if set_states:
        start += " perturbed by " + ", ".join(set_states)
    units = {"elevator_rad": "rad", "throttle": "", "aileron_rad": "rad", "rudder_rad": "rad"}
    active = [
        f"{name.removesuffix('_rad')} {schedule.describe(units[name])}"
        for name, schedule in case.inputs.schedules.items()
        if not schedule.is_zero
    ]
    beyond = " beyond the trim's" if case.trim.enabled else ""
    return start + (f", no control input{beyond}" if not active else "; " + "; ".join(active))


def _words(case, final: dict, largest: dict, modes: list, study_results: dict) -> tuple[str, str]:
    p = case.parameters
    x, y, h, psi = final["x_ft"], final["y_ft"], final["h_ft"], final["psi_rad"]
    side = "on track" if y == 0 else f"{abs(y):,.1f} ft to the {'right' if y > 0 else 'left'}"
    climb = h - p.h0_ft
    height = (
        "at the trim altitude"
        if climb == 0
        else f"{abs(climb):,.1f} ft {'above' if climb > 0 else 'below'} trim"
    )
    head = [
        f"Boeing 727 at u0 = {p.u0_ftps:g} ft/s, h0 = {p.h0_ft:,.0f} ft, {_perturbation(case)}, "
        f"over {final['t_s']:g} s.",
        f"At t = {final['t_s']:g} s it is {x:,.1f} ft downrange and {side}, at h = {h:,.1f} ft "
        f"({height}), heading psi = {psi:.4f} rad ({math.degrees(psi):.2f} deg).",
        *_trimmed(study_results.get("commanded_trim")),
        "Largest excursions from trim:",
    ]
    body = []
    for group, title in GROUPS.items():
        cells = []
        for name in (n for n in largest if BY_COLUMN[n].group == group):
            unit = BY_COLUMN[name].unit
            fmt, found = FORMATS[unit], largest[name]
            if found["deviation"] != 0.0:
                label = "h - h0" if name == "h_ft" else name.split("_")[0]
                cells.append(f"{label} {found['deviation']:{fmt}} {unit} at {found['t_s']:g} s")
        body.append(
            f"  {title}: " + ("; ".join(cells) if cells else "none, every state stays exactly at trim")
        )
    modes_table = [
        "Natural modes at trim (Jacobian eigenvalues, named from their participation factors):",
        table(modes),
    ]
    answer = "\n".join(head + body + modes_table + _linear(case, study_results))
    line = f"t {final['t_s']:g} s: x {x:,.1f} ft, y {y:,.1f} ft, h {h:,.1f} ft, psi {psi:.4f} rad"
    return answer, line


def _trimmed(found: dict | None) -> list[str]:
    if found is None:
        return []
    return [
        f"Trimmed on the nonlinear equations: elevator {found['elevator_rad']:.6g} rad, throttle "
        f"{found['throttle']:.6g}, alpha {found['alpha_rad']:.6g} rad, theta {found['theta_rad']:.6g} rad "
        f"(residual {found['residual']:.2g})."
    ]


def _polynomial(coefficients: list[float]) -> str:
    n = len(coefficients) - 1
    terms = []
    for k, c in enumerate(coefficients):
        power = n - k
        s = "" if power == 0 else ("s" if power == 1 else f"s^{power}")
        terms.append(s if c == 1.0 and s else f"{c:.6g}" + (f" {s}" if s else ""))
    return " + ".join(terms).replace("+ -", "- ")


def _linear(case, results: dict) -> list[str]:
    """The transfer functions of ``linear_model.json``, when the case asked for them."""
    found = results.get("linear_model")
    if found is None:
        return []
    where = "the commanded steady flight" if "commanded_trim" in results else "trim"
    lines = [f"Linearised at {where} (A, B and these in linear_model.json):"]
    for tf in found["transfer_functions"]:
        dc = "infinite (a pole at s = 0)" if tf["dc_gain"] is None else f"{tf['dc_gain']:.6g}"
        lines.append(
            f"  {tf['output']} / {tf['input']} = ({_polynomial(tf['numerator'])}) / "
            f"({_polynomial(tf['denominator'])}), DC gain {dc}"
        )
    return lines


def table(modes: list[Mode]) -> str:
    """The modes as a fixed-width text table."""
    lines = [
        f"  {'mode':<17}{'eigenvalue [1/s]':>22}{'wn [rad/s]':>12}{'zeta':>9}{'period [s]':>12}"
        f"{'t_half [s]':>12}",
    ]
    for m in modes:
        value = m.eigenvalue
        eig = f"{value.real:.5f} +- {value.imag:.5f}j" if m.oscillatory else f"{value.real:.5f}"
        period = f"{m.period_s:.3f}" if m.period_s is not None else "-"
        if m.t_double_s is not None:
            half = f"x2 in {m.t_double_s:.2f}"
        elif m.t_half_s is not None:
            half = f"{m.t_half_s:.3f}"
        else:
            half = "neutral"
        zeta = "-" if m.zeta is None else f"{m.zeta:.4f}"
        lines.append(f"  {m.name:<17}{eig:>22}{m.wn_radps:>12.5f}{zeta:>9}{period:>12}{half:>12}")
    return "\n".join(lines)
