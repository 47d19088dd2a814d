"""The Boeing 727's figures: displacements, flight path, angles and rates against time."""

from __future__ import annotations

import re

import numpy as np
from matplotlib.figure import Figure

from flightsim.models.b727 import equations as model
from flightsim.plots import MARK, Panel, Series, panels, state_panel


def figures(case, study) -> dict:
    """File name to a function drawing it, for one B727 flight."""
    trajectory = study.data
    title = _title(case)
    found = {
        "displacements_vs_time.png": lambda: displacements(
            trajectory, model.STATES, title=f"{title}: displacements against time"
        ),
        "range_vs_altitude.png": lambda: path(
            trajectory, model.STATES, "h_ft", title=f"{title}: altitude against range"
        ),
        "range_vs_lateral.png": lambda: path(
            trajectory, model.STATES, "y_ft", title=f"{title}: lateral displacement against range"
        ),
        "angles_rates_vs_time.png": lambda: attitude(
            trajectory,
            model.STATES,
            inputs=_input_curves(case.inputs, trajectory.t),
            title=f"{title}: speed, angles and rates",
        ),
    }
    if getattr(trajectory, "autopilot", None) is not None:  # a closed-loop flight
        from flightsim.models.b727 import autopilot_figures

        found.update(autopilot_figures.figures(case, study, title))
    return _moved(found, trajectory, case, title)


FT_PER_NMI = 1852.0 / 0.3048
"""Feet in a nautical mile (1852 m exactly)."""

EARLY_WINDOW_S = 20.0
"""A flight longer than five times this gets its angles and rates over the first 20 s as well:
the short period, Dutch roll and roll subsidence are over by then."""


def _moved(found: dict, trajectory, case, title: str) -> dict:
    """Only what the case moved: no ground track of a flight that stays on track; an early window
    of a long flight's angles and rates."""
    if not np.any(trajectory["y_ft"]):
        del found["range_vs_lateral.png"]
    if trajectory.t[-1] > 5 * EARLY_WINDOW_S:
        early = trajectory.t <= trajectory.t[0] + EARLY_WINDOW_S
        found["angles_rates_early.png"] = lambda: attitude(
            _window(trajectory, early),
            model.STATES,
            inputs=_input_curves(case.inputs, trajectory.t[early]),
            title=f"{title}: the first {EARLY_WINDOW_S:g} s",
        )
    return found


class _window:
    """The samples ``keep`` of a trajectory, indexed like one (``run.t``, ``run[column]``)."""

    def __init__(self, run, keep):
        self.t = run.t[keep]
        self._run, self._keep = run, keep

    def __getitem__(self, column):
        return self._run[column][self._keep]


def _title(case) -> str:
    """``Boeing 727, case (a), from trim, α0 = 0.1 rad``: the source's case where the description
    names one, and what the case moved, in symbols, not code names."""
    changed = [
        f"{s.glyph or s.symbol}0 = {getattr(case.initial, s.column):g} {s.unit}"
        for s in model.STATES
        if s.column != "h_ft" and getattr(case.initial, s.column) != 0.0
    ]
    changed += [
        f"{name.removesuffix('_rad')} {schedule.kind}"
        for name, schedule in case.inputs.schedules.items()
        if not schedule.is_zero
    ]
    source = re.match(r"case \([a-z]\)", case.description, re.IGNORECASE)  # "Case (a) of the source ..."
    aircraft = f"Boeing 727, {source.group(0).lower()}," if source else "Boeing 727"
    return f"{aircraft} from trim, {', '.join(changed)}" if changed else f"{aircraft} at trim"


def _input_curves(inputs, t) -> dict[str, tuple]:
    """``{name: (times, values)}`` of each active control, every jump drawn vertical.

    Each switching time appears twice, with the value just before it and the value from it on.
    """
    curves = {}
    for name, schedule in inputs.schedules.items():
        if schedule.is_zero:
            continue
        switches = np.array([s for s in schedule.switching_times() if t[0] <= s <= t[-1]])
        before = np.nextafter(switches, -np.inf)
        times = np.concatenate([t, before, switches])
        order = np.argsort(times, kind="stable")
        curves[name] = (times[order], np.broadcast_to(schedule(times[order]), times.shape))
    return curves


def displacements(run, states, *, title: str) -> Figure:
    """Range, lateral displacement (when the flight leaves its track) and altitude against time."""
    shown = [c for c in ("x_ft", "y_ft", "h_ft") if c != "y_ft" or np.any(run[c])]
    figure = panels(run.t, [state_panel(run, states, [c]) for c in shown], xlabel="time t [s]", title=title)
    by_column = {s.column: s for s in states}
    far = [(ax, c) for ax, c in zip(figure.axes, shown, strict=True) if c != "h_ft" and _far(run[c])]
    if far:  # hundreds of thousands of feet: nautical miles too, on the right
        figure.subplots_adjust(right=1 - 1.0 / figure.get_figwidth())
    for ax, column in far:
        ax.secondary_yaxis("right", functions=_TO_NMI).set_ylabel(f"{by_column[column].printed} [nmi]")
    return figure


_TO_NMI = (lambda f: f / FT_PER_NMI, lambda n: n * FT_PER_NMI)


def _far(*distances_ft) -> bool:
    """Whether a distance spans more than 10 nautical miles: then it is read in them too."""
    return max(float(np.ptp(d)) for d in distances_ft) > 10 * FT_PER_NMI


def path(run, states, vertical: str, *, title: str) -> Figure:
    """``vertical`` (altitude or lateral displacement) against range x, start and end marked."""
    by_column = {s.column: s for s in states}
    x, v = run["x_ft"], run[vertical]
    ends = Series(
        np.array([v[0], v[-1]]),
        f"start (t = {run.t[0]:g} s) and end (t = {run.t[-1]:g} s)",
        x=np.array([x[0], x[-1]]),
        style={"linestyle": "none", "marker": "o", "color": MARK},
    )
    row = Panel([Series(v, "flight path", style={"color": "C0"}), ends], by_column[vertical].axis_label)
    figure = panels(x, [row], xlabel=by_column["x_ft"].axis_label, title=title, width=8.5, height=4.6)
    if vertical == "y_ft":  # a ground track: at equal scales, so a turn is seen as it is
        ax = figure.axes[0]
        psi = float(run["psi_rad"][-1])
        reach = 0.12 * max(float(np.ptp(x)), float(np.ptp(v)), 1.0)
        ax.plot(
            [x[-1] - reach * np.cos(psi), x[-1]],
            [v[-1] - reach * np.sin(psi), v[-1]],
            color=MARK,
            linewidth=2.5,
            alpha=0.6,
            label=f"heading at the end ψ = {psi:.4f} rad ({np.degrees(psi):.1f}°)",
        )
        ax.set_aspect("equal", adjustable="datalim")
        ax.legend(fontsize=8, loc="best")
        if _far(x, v):  # hundreds of thousands of feet: nautical miles too
            width, height = figure.get_figwidth(), figure.get_figheight()
            figure.subplots_adjust(right=1 - 1.0 / width, top=1 - 1.05 / height)
            ax.secondary_yaxis("right", functions=_TO_NMI).set_ylabel(f"{by_column[vertical].printed} [nmi]")
            ax.secondary_xaxis("top", functions=_TO_NMI).set_xlabel(f"{by_column['x_ft'].printed} [nmi]")
    elif _far(x):  # a long flight's range in nautical miles too, on top
        figure.subplots_adjust(top=1 - 1.05 / figure.get_figheight())
        top = figure.axes[0].secondary_xaxis("top", functions=_TO_NMI)
        top.set_xlabel(f"{by_column['x_ft'].printed} [nmi]")
    return figure


def attitude(run, states, *, inputs: dict[str, tuple] | None = None, title: str) -> Figure:
    """Speed, aerodynamic angles, Euler angles and body rates against time, and the active inputs.

    ``inputs`` maps a control's name to its ``(times, values)``, drawn on a panel of their own.
    """
    groups = [
        ("u_ftps",),
        ("alpha_rad", "beta_rad"),
        ("theta_rad", "phi_rad", "psi_rad"),
        ("q_radps", "p_radps", "r_radps"),
    ]
    moved = [[c for c in g if np.any(run[c])] for g in groups]  # a zero curve hides in the legend
    if not any(moved):  # a flight in trim: every perturbation zero, which is what the panels show
        moved = groups
    rows = [state_panel(run, states, g) for g in moved if g]
    if inputs:
        units = sorted({"throttle unit" if name == "throttle" else "rad" for name in inputs})
        words = {"elevator_rad": "elevator δe", "aileron_rad": "aileron δa", "rudder_rad": "rudder δr"}
        series = [Series(v, words.get(name, name), x=t) for name, (t, v) in inputs.items()]
        rows.append(Panel(series, f"control inputs [{', '.join(units)}]"))
    return panels(run.t, rows, xlabel="time t [s]", title=title)
