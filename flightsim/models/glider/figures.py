"""The glider's figures: altitude and range against time, the flight over the sea, the CL study."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from flightsim.models.glider.study import Flight
from flightsim.models.glider.text import RESULTS
from flightsim.plots import LAND, MARK, ROCK, SEA, Panel, Series, figure_with_axes, legend_below, panels


def figures(case, study) -> dict:
    """File name to a function drawing it, for a glider study."""
    if study.kind == "cl_sweep":
        return {"range_vs_cl.png": lambda: _cl_sweep_figure(case, study)}
    run = study.data
    flight = Flight.of(run, case.parameters)
    return {
        "altitude_range_vs_time.png": lambda: _time_figure(case, run, flight),
        "trajectory.png": lambda: _trajectory_figure(case, run, flight),
    }


def _cl_sweep_figure(case, study):
    p, initial = case.parameters, case.initial
    sweep, cd, best = study.data.sweep, study.data.cd, study.data.best
    return cl_figure(
        sweep.cl,
        sweep.grid.x_touchdown_ft,
        steady_range=initial.h_ft * sweep.cl / cd,
        land_distance_ft=p.land_distance_ft,
        best=(sweep.best_cl, best.x_touchdown_ft),
        analytic_cl=sweep.analytic_best_cl,
        reach=(sweep.cl_reach_min, sweep.cl_reach_max),
        title=f"Glider CL sweep from h0 = {initial.h_ft:,.0f} ft: touchdown range against CL",
    )


_TOUCHDOWN = next(r for r in RESULTS if r.column == "x_touchdown_ft")


def _event_marks(flight: Flight, land_distance_ft: float) -> list[tuple[float, str]]:
    marks = []
    if flight.t_at_land_distance_s is not None:
        marks.append(
            (
                flight.t_at_land_distance_s,
                f"x = {land_distance_ft:,.0f} ft at {flight.t_at_land_distance_s:.3f} s",
            )
        )
    if flight.t_touchdown_s is not None:
        marks.append((flight.t_touchdown_s, f"touchdown at {flight.t_touchdown_s:.3f} s"))
    return marks


def _time_figure(case, trajectory, flight):
    return time_histories(
        trajectory.t,
        trajectory["h_ft"],
        trajectory["x_ft"],
        land_distance_ft=case.parameters.land_distance_ft,
        events=_event_marks(flight, case.parameters.land_distance_ft),
        title=f"Glider, CL = {case.parameters.cl:g}: altitude and range against time",
    )


def _trajectory_figure(case, trajectory, flight):
    p = case.parameters
    points = []
    if flight.t_at_land_distance_s is not None:
        points.append(
            (
                p.land_distance_ft,
                flight.h_at_land_distance_ft,
                f"over the land's edge at {flight.t_at_land_distance_s:.2f} s, "
                f"h = {flight.h_at_land_distance_ft:,.0f} ft",
            )
        )
    if flight.t_touchdown_s is not None:
        points.append(
            (
                flight.x_touchdown_ft,
                0.0,
                f"touchdown at {flight.t_touchdown_s:.2f} s, x = {flight.x_touchdown_ft:,.0f} ft",
            )
        )
    return flight_path(
        trajectory["x_ft"],
        trajectory["h_ft"],
        land_distance_ft=p.land_distance_ft,
        h0_ft=case.initial.h_ft,
        points=points,
        title=f"Glider, CL = {p.cl:g}: from the mountain top over the sea to the land",
    )


def time_histories(t, h, x, *, land_distance_ft, events: Sequence[tuple[float, str]], title) -> Figure:
    """Altitude and range against time, as the source plots them, with the events marked."""
    rows = [
        Panel([Series(h, style={"color": "C0"})], "altitude h [ft]", events),
        Panel(
            [
                Series(x, style={"color": "C1"}),
                Series(
                    np.full_like(t, land_distance_ft),
                    f"land at {land_distance_ft:,.0f} ft",
                    style={"color": LAND, "linestyle": ":"},
                ),
            ],
            "range x [ft]",
            events,
        ),
    ]
    return panels(t, rows, xlabel="time t [s]", title=title)


def flight_path(
    x, h, *, land_distance_ft, h0_ft, points: Sequence[tuple[float, float, str]], title
) -> Figure:
    """Altitude against range over the mountain, the sea and the land, with events marked.

    The heights are stretched to be seen; the title states by how much (the ratio of the
    feet per inch along x to those along h).
    """
    figure, (ax,) = figure_with_axes(9.0, 4.4, legend_rows=3)
    x_right = max(float(np.max(x)), land_distance_ft) * 1.08
    ground = 0.04 * h0_ft
    ax.fill_between([-0.04 * x_right, 0.0], -ground, h0_ft, color=ROCK, label="mountain", step="pre")
    ax.fill_between([0.0, land_distance_ft], -ground, 0.0, color=SEA, alpha=0.7, label="sea")
    ax.fill_between([land_distance_ft, x_right], -ground, 0.0, color=LAND, alpha=0.8, label="land")
    ax.plot(x, h, color="C0", label="glider")
    for (px, ph, text), marker in zip(points, ("o", "s"), strict=False):
        ax.plot(px, ph, marker, color=MARK, markersize=6, linestyle="none", label=text)
    ax.set_xlim(-0.04 * x_right, x_right)
    top = 1.12 * max(h0_ft, float(np.max(h)))
    ax.set_ylim(-ground, top)
    ax.set_xlabel("range x [ft]")
    ax.set_ylabel("altitude h [ft]")
    ax.grid(True, alpha=0.4)
    legend_below(figure, ax, columns=3)
    box = ax.get_position()
    stretch = ((1.04 * x_right) / (box.width * figure.get_figwidth())) / (
        (top + ground) / (box.height * figure.get_figheight())
    )
    ax.set_title(f"{title} (heights stretched {stretch:.0f}:1)")
    return figure


def cl_figure(cl, x_touchdown, *, steady_range, land_distance_ft, best, analytic_cl, reach, title) -> Figure:
    """Touchdown range against CL: land distance, simulated and analytic optima, reach interval,
    and below it a zoom on the optimum, where the two best CLs (a hundredth apart) are told apart.

    The legend sits below both panels, off the curves and the reach band; the two optima are
    drawn in two colours and, in the zoom, named beside their lines.
    """
    figure, (ax, zoom) = figure_with_axes(8.0, 8.2, 2, sharex=False, gap=0.95, legend_rows=3)
    if reach[0] is not None:
        ax.axvspan(
            reach[0],
            reach[1],
            color=LAND,
            alpha=0.15,
            label=f"reaches land: {reach[0]:.4f} ≤ CL ≤ {reach[1]:.4f}",
        )
    best_cl, best_x = best
    for panel, dots in ((ax, None), (zoom, ".")):
        panel.plot(cl, x_touchdown, color="C0", marker=dots, label="simulated touchdown range")
        panel.plot(cl, steady_range, color="C2", linestyle="--", linewidth=1.0, label="steady glide h0 CL/CD")
        panel.plot(
            best_cl, best_x, "o", color=MARK, label=f"simulated best CL = {best_cl:.4f} ({best_x:,.1f} ft)"
        )
        panel.axvline(
            analytic_cl,
            color="C4",
            linestyle="-.",
            linewidth=1.0,
            label=f"analytic best glide CL* = {analytic_cl:.4f}",
        )
        panel.set_xlabel("lift coefficient CL [-]")
        panel.set_ylabel(_TOUCHDOWN.axis_label)
        panel.grid(True, alpha=0.4)
    ax.axhline(land_distance_ft, color=LAND, linestyle=":", label=f"land at {land_distance_ft:,.0f} ft")
    _zoom_on_optimum(zoom, cl, (x_touchdown, steady_range), best_cl, analytic_cl)
    legend_below(figure, zoom, columns=2)
    ax.set_title(title)
    return figure


def _zoom_on_optimum(ax, cl, curves, best_cl: float, analytic_cl: float) -> None:
    """Limit ``ax`` to the optimum: five times the two best CLs' distance (at least 0.05) either
    side of their middle, the curves in the upper part, their names beside their lines below."""
    middle = 0.5 * (best_cl + analytic_cl)
    half = max(5.0 * abs(best_cl - analytic_cl), 0.05)
    inside = (cl >= middle - half) & (cl <= middle + half)
    low = min(float(np.min(c[inside])) for c in curves)
    high = max(float(np.max(c[inside])) for c in curves)
    span = max(high - low, 1.0)
    ax.set_xlim(middle - half, middle + half)
    ax.set_ylim(low - 0.45 * span, high + 0.12 * span)
    ax.axvline(best_cl, color=MARK, linestyle=":", linewidth=1.0)
    on_axis = ax.get_xaxis_transform()  # x in CL, y in the axes' height
    left, right = ("best CL", "CL*") if best_cl < analytic_cl else ("CL*", "best CL")
    values = {"best CL": best_cl, "CL*": analytic_cl}
    for name, side in ((left, "right"), (right, "left")):
        ax.annotate(
            f"{name} = {values[name]:.4f}",
            (values[name], 0.12),
            xycoords=on_axis,
            xytext=(-5 if side == "right" else 5, 0),
            textcoords="offset points",
            ha=side,
            fontsize=9,
        )
    ax.set_title(f"around the optimum: {middle - half:.3f} ≤ CL ≤ {middle + half:.3f}", fontsize=10)
