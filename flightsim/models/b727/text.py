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
    nothing = ", no pilot input" if case.autopilot.engaged else f", no control input{beyond}"
    said = start + (nothing if not active else "; " + "; ".join(active))
    return said + _engaged(case.autopilot)


LOOP_WORDS = {
    "pitch": ("pitch hold", "theta_c", "rad"),
    "bank": ("bank hold", "phi_c", "rad"),
    "heading": ("heading hold", "psi_c", "rad"),
    "yaw_damper": ("yaw damper", None, None),
}


def _engaged(autopilot) -> str:
    """``, with the pitch hold engaged (theta_c step to 0.05 rad at 1 s)``."""
    said = []
    for name in autopilot.engaged:
        words, symbol, unit = LOOP_WORDS[name]
        loop = getattr(autopilot, name)
        commanded = name == "bank" and autopilot.heading.enabled
        if symbol is None or commanded:
            said.append(words + (" (its command the heading hold's)" if commanded else ""))
        else:
            said.append(f"{words} ({symbol} {loop.command.describe(unit)})")
    return f", with the {_join(said)} engaged" if said else ""


def _join(items: list[str]) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _autopilot(results: dict) -> list[str]:
    """Each loop measured on the nonlinear flight, the linear closed loop's value in brackets."""
    found = results.get("autopilot")
    if found is None:
        return []
    lines = [
        "Autopilot, on the nonlinear flight [the linear closed loop at trim, no limits]:",
        f"  {'loop':<13}{'overshoot':>20}{'settling 2 %':>22}{'final error':>24}   surface",
    ]
    for name, loop in found.items():
        if name not in LOOP_WORDS:
            continue
        nl, lin = loop["nonlinear"], loop["linear"]
        unit = "rad/s" if loop["measured"].endswith("radps") else "rad"
        lines.append(
            f"  {LOOP_WORDS[name][0]:<13}"
            f"{_pair(nl['overshoot_pct'], lin['overshoot_pct'], '.2f', ' %'):>20}"
            f"{_pair(nl['settling_time_s'], lin['settling_time_s'], '.4g', ' s'):>22}"
            f"{_pair(nl['final_error'], lin['final_error'], '+.2g', ''):>24} {unit}"
            f"   {_surface(loop)}"
        )
    return lines


def _pair(a, b, fmt: str, unit: str) -> str:
    def one(v):
        return "-" if v is None else f"{v:{fmt}}{unit}"

    if a is None and b is None:
        return "-"
    return f"{one(a)} [{one(b)}]"


def _surface(loop: dict) -> str:
    if "surface" not in loop:
        return "the bank hold's command"
    s, used = loop["surface"], loop["nonlinear"]["surface"]
    name = s["name"].removesuffix("_rad")
    held = f", at a limit {used['saturated_s']:.3g} s" if used["saturated_s"] else ""
    return (
        f"{name} up to {used['max_deflection_rad']:.3g} of {s['limit_rad']:g} rad "
        f"[{loop['linear']['surface']['max_deflection_rad']:.3g}]{held}"
    )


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
    answer = "\n".join(head + body + modes_table + _autopilot(study_results) + _linear(case, study_results))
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
