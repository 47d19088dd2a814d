"""The pitch autopilot's figures: the step responses against the specification, and the Bode plot."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MultipleLocator

from flightsim.analysis import frequency, lti
from flightsim.models.autopilot import pid
from flightsim.models.autopilot.equations import loop_tf
from flightsim.models.autopilot.text import gains, gap_pct, instability, pct
from flightsim.plots import MARK, Panel, Series, legend_below, panels


def figures(case, study) -> dict:
    """File name to a function drawing it, for a tune-pid run."""
    tune, columns = study.data, study.tables["step_response.csv"]
    return {
        "step_response.png": lambda: step_figure(tune, columns["t_s"], columns),
        "bode.png": lambda: bode_figure(tune),
    }


def step_figure(tune, t: np.ndarray, columns: dict) -> Figure:
    spec = tune.case.specification
    responses = [
        Response(
            columns["theta_model"],
            f"reference model (ωn = {spec.wn_radps:.3g} rad/s, ζ = {spec.zeta:.3f})",
            style={"color": "C2", "linestyle": "--", "linewidth": 1.6},
            settling=_settling_mark(tune.reference_metrics, t, columns["theta_model"]),
        ),
        _response(tune.initial, t, columns["theta_initial"], "starting gains", "C1"),
    ]
    if tune.tuned is not None:
        responses.append(_response(tune.tuned, t, columns["theta_tuned"], "tuned gains", "C0", width=2.0))
    return step_responses(
        t,
        responses,
        command=columns["theta_ref"],
        final_value=1.0,
        overshoot_limit_pct=spec.max_overshoot_pct,
        band=lti.SETTLING_BAND,
        title="Pitch autopilot: response to a unit step in θc (dots: the 2 % settling times)",
    )


def bode_figure(tune) -> Figure:
    plant = tune.case.plant
    evaluations = [(tune.initial, "starting gains", "C1")]
    if tune.tuned is not None:
        evaluations.append((tune.tuned, "tuned gains", "C0"))
    tfs = [loop_tf(plant, e.gains) for e, _, _ in evaluations]
    w = _frequencies(tfs, [e.margins for e, _, _ in evaluations])
    loops = []
    for (e, label, color), (num, den) in zip(evaluations, tfs, strict=True):
        response = frequency.frequency_response(num, den, w)
        m = e.margins
        loops.append(
            Loop(
                magnitude_db=20.0 * np.log10(np.abs(response)),
                phase_deg=np.degrees(np.unwrap(np.angle(response))),
                label=f"{label}: {gains(e.gains)}",
                color=color,
                gain_margin_db=m.gain_margin_db,
                phase_crossover_radps=m.phase_crossover_radps,
                phase_margin_deg=m.phase_margin_deg,
                gain_crossover_radps=m.gain_crossover_radps,
            )
        )
    return bode(w, loops, title="Pitch autopilot: loop transfer function L = C G, margins marked")


def _response(e: pid.Evaluation, t, y, label: str, color: str, width: float = 1.4) -> Response:
    if not e.stable:
        text = f"{label} {gains(e.gains)}: {instability(e)}"
    else:
        m = e.metrics
        text = (
            f"{label} {gains(e.gains)}: overshoot {pct(m.overshoot_pct)}, gap {pct(gap_pct(e.relative_gap))}"
        )
    return Response(
        y,
        text,
        style={"color": color, "linewidth": width},
        settling=_settling_mark(e.metrics, t, y),
        unstable=not e.stable,
    )


def _settling_mark(m: lti.StepMetrics | None, t: np.ndarray, y: np.ndarray) -> tuple[float, float] | None:
    if m is None or m.settling_time_s is None or m.settling_time_s > t[-1]:
        return None
    return m.settling_time_s, float(np.interp(m.settling_time_s, t, y))


def _frequencies(tfs, margins) -> np.ndarray:
    """A log-spaced grid two decades either side of every pole, zero and crossover."""
    features = []
    for num, den in tfs:
        features += [abs(r) for r in np.concatenate([np.roots(num), np.roots(den)]) if abs(r) > 1e-9]
    for m in margins:
        features += [w for w in (m.phase_crossover_radps, m.gain_crossover_radps) if w]
    features = features or [1.0]
    low = math.floor(math.log10(min(features))) - 1
    high = math.ceil(math.log10(max(features))) + 1
    w = np.logspace(low, high, 200 * (high - low) + 1)
    extra = [f for f in features if 10.0**low <= f <= 10.0**high]
    return np.unique(np.concatenate([w, extra]))


@dataclass(frozen=True)
class Response:
    """One step response on the step-response figure; ``settling`` marks ``(t_s, y(t_s))``."""

    y: np.ndarray
    label: str
    style: dict = field(default_factory=dict)
    settling: tuple[float, float] | None = None
    unstable: bool = False


def step_responses(
    t: np.ndarray,
    responses: Sequence[Response],
    *,
    command: np.ndarray,
    final_value: float,
    overshoot_limit_pct: float,
    band: float,
    title: str,
) -> Figure:
    """Step responses against the command, with the overshoot limit and the settling band.

    Two panels: the early window where the responses rise and overshoot (twice the reference
    model's settling time), with the 10 % and 90 % levels the rise time runs between; and
    below it, the whole run close to the final value, so the 2 % band, the settling times
    and the overshoot limit (5.18 % against 5 %) can be read. The legend sits under both.
    """
    series = [Series(command, "command θc (unit step)", style={"color": "black", "linewidth": 0.8})]
    series += [Series(r.y, r.label, style=r.style) for r in responses]
    rows = [Panel(series, "pitch angle θ [rad]"), Panel(series, "θ near its final value [rad]")]
    figure = panels(
        t,
        rows,
        xlabel="time t [s]",
        title=title,
        width=9.0,
        height=7.4,
        legend_rows=len(responses) + 4,
        sharex=False,
    )
    whole, near = figure.axes
    limit = final_value * (1.0 + overshoot_limit_pct / 100.0)
    for ax, labelled in ((whole, False), (near, True)):
        ax.axhline(
            limit,
            color=MARK,
            linestyle="--",
            linewidth=1.0,
            label=f"overshoot limit {overshoot_limit_pct:g} % (θ = {limit:g} rad)" if labelled else None,
        )
        ax.axhspan(
            final_value * (1 - band),
            final_value * (1 + band),
            color="C2",
            alpha=0.25,
            label=f"settling band ±{100 * band:g} % of the final value" if labelled else None,
        )
    for level in (lti.RISE_LOW, lti.RISE_HIGH):
        whole.axhline(level * final_value, color="0.45", linestyle=":", linewidth=0.9)
    whole.lines[-1].set_label(
        f"{100 * lti.RISE_LOW:g} % and {100 * lti.RISE_HIGH:g} % of the final value (rise time between)"
    )
    for r in responses:
        if r.settling is not None:
            near.plot(*r.settling, "o", color=r.style.get("color", "C0"), markersize=5)
    stable = [r.y for r in responses if not r.unstable] + [command]
    high = max(float(np.nanmax(y)) for y in stable)
    low = min(float(np.nanmin(y)) for y in stable)
    span = max(high, limit) - min(low, 0.0)
    whole.set_ylim(min(low, 0.0) - 0.05 * span, max(high, limit) + 0.08 * span)
    near.set_ylim(final_value * (1 - 3 * band), max(limit, final_value * (1 + 2 * band)) + final_value * band)
    reference = responses[0].settling
    whole.set_xlim(t[0], min(t[-1], 2.0 * reference[0]) if reference else t[-1])
    near.set_xlim(t[0], t[-1])
    legend_below(figure, near, columns=1)
    return figure


@dataclass(frozen=True)
class Loop:
    """One loop on the Bode figure, with its margins (``None``: no such crossover)."""

    magnitude_db: np.ndarray
    phase_deg: np.ndarray
    label: str
    color: str
    gain_margin_db: float | None = None
    phase_crossover_radps: float | None = None
    phase_margin_deg: float | None = None
    gain_crossover_radps: float | None = None


def bode(w: np.ndarray, loops: Sequence[Loop], *, title: str) -> Figure:
    """Magnitude and phase of loop transfer functions against frequency, margins marked.

    The gain margin is drawn as a bar from |L| up to 0 dB at the phase crossover, the phase
    margin as a bar from -180 deg up to the phase at the gain crossover; the legend gives
    both with their frequencies.
    """

    def label(loop: Loop) -> str:
        gm = (
            "GM inf (no phase crossover)"
            if loop.gain_margin_db is None
            else f"GM {loop.gain_margin_db:.1f} dB at {loop.phase_crossover_radps:.3g} rad/s"
        )
        pm = (
            "no gain crossover"
            if loop.phase_margin_deg is None
            else f"PM {loop.phase_margin_deg:.1f}° at {loop.gain_crossover_radps:.3g} rad/s"
        )
        return f"{loop.label}\n{gm}, {pm}"

    rows = [
        Panel(
            [Series(loop.magnitude_db, label(loop), style={"color": loop.color}) for loop in loops],
            "|L(jω)| [dB]",
        ),
        Panel(
            [Series(loop.phase_deg, style={"color": loop.color}) for loop in loops], "phase of L(jω) [deg]"
        ),
    ]
    figure = panels(
        w, rows, xlabel="frequency ω [rad/s]", title=title, width=9.0, legend_rows=2 * len(loops) + 2
    )
    magnitude_ax, phase_ax = figure.axes
    magnitude_ax.axhline(0.0, color="black", linewidth=0.8)
    phase_ax.axhline(-180.0, color="black", linewidth=0.8)
    for ax in figure.axes:
        ax.set_xscale("log")
        ax.set_xlim(w[0], w[-1])
    for loop in loops:
        if loop.gain_margin_db is not None:
            wpc = loop.phase_crossover_radps
            magnitude_ax.plot([wpc, wpc], [-loop.gain_margin_db, 0.0], color=loop.color, linewidth=3.0)
            phase_ax.axvline(
                wpc,
                color=loop.color,
                linestyle=":",
                linewidth=0.9,
                label=f"phase crossover ωpc = {wpc:.3g} rad/s",
            )
        if loop.phase_margin_deg is not None:
            wgc = loop.gain_crossover_radps
            phase = float(np.interp(np.log(wgc), np.log(w), loop.phase_deg))
            phase_ax.plot([wgc, wgc], [phase - loop.phase_margin_deg, phase], color=loop.color, linewidth=3.0)
            magnitude_ax.axvline(
                wgc,
                color=loop.color,
                linestyle="--",
                linewidth=0.9,
                label=f"gain crossover ωgc = {wgc:.3g} rad/s",
            )
    lowest = min(float(np.min(loop.phase_deg)) for loop in loops)
    phase_ax.set_ylim(max(lowest, -400.0) - 20.0, None)
    phase_ax.yaxis.set_major_locator(MultipleLocator(45))
    legend_below(figure, phase_ax, columns=2)
    return figure
