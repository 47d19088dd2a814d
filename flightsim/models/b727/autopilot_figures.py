"""The autopilot's figures: each loop's command, nonlinear and linear responses, and its surface.

One figure per engaged loop (``autopilot_<loop>.png``): above, the command and the measured
state in the nonlinear flight and in the linear closed loop at trim; below, what the loop moves
(the surface's deflection, or for the heading hold the bank command) against its limits. A long
flight is drawn over its loop's transient: up to one and a half times its settling time after the
command's last change, at least 20 s.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from flightsim.models.b727 import autopilot as ap
from flightsim.models.b727 import equations as model
from flightsim.plots import MARK, Panel, Series, legend_below, panels

BY_COLUMN = {s.column: s for s in model.STATES}
MOVES = {
    "pitch": ("elevator_rad", "elevator δe [rad]"),
    "bank": ("aileron_rad", "aileron δa [rad]"),
    "heading": ("phi_command_rad", "bank command φc [rad]"),
    "yaw_damper": ("rudder_rad", "rudder δr [rad]"),
}
SHORTEST_WINDOW_S = 20.0
NONLINEAR = "nonlinear six-degree-of-freedom flight"
LINEAR = "linear closed loop at trim, no limits"


def figures(case, study, title: str) -> dict:
    """File name to a function drawing it, one per engaged loop."""
    run = study.data
    found = {}
    for name in run.autopilot.engaged:
        measured = study.results["autopilot"][name]["nonlinear"]
        found[f"autopilot_{name}.png"] = lambda name=name, measured=measured: loop_figure(
            run, name, _window(run, measured), title=f"{title}: the {ap.NAMES[name]}{_command(run, name)}"
        )
    return found


def _command(run, name: str) -> str:
    """``, θc step to 0.05 rad at 1 s``: the loop's command, unless another loop gives it."""
    loop = getattr(run.autopilot, name)
    if not hasattr(loop, "command") or (name == "bank" and run.autopilot.heading.enabled):
        return ""
    state = BY_COLUMN[ap.MEASURED[name]]
    return f", {state.glyph or state.symbol}c {loop.command.describe('rad')}"


def _window(run, measured: dict) -> float:
    """End of the time drawn: the transient of the loop, or the whole flight."""
    settled = measured["settling_time_s"]
    if settled is None:
        return float(run.t[-1])
    start = measured["t_change_s"]
    return float(min(run.t[-1], max(SHORTEST_WINDOW_S, start + 1.5 * settled)))


def _limit(autopilot, name: str) -> float:
    """The deflection limit of the loop's surface, or the heading hold's bank limit."""
    loop = getattr(autopilot, name)
    if name == "heading":
        return loop.bank_limit_rad
    return getattr(loop, ap.SURFACES[name]).limit_rad


def loop_figure(run, name: str, t_end: float, *, title: str) -> Figure:
    """Command, nonlinear and linear responses of loop ``name``, and what it moves, to ``t_end``."""
    keep = run.t <= t_end
    t = run.t[keep]
    state = BY_COLUMN[ap.MEASURED[name]]
    symbol = state.glyph or state.symbol
    nl, lin = run.signals, run.linear_signals
    command = np.broadcast_to(nl.get(ap.COMMANDS.get(name), 0.0), run.t.shape)[keep]
    response = [
        Series(command, f"command {symbol}c", style={"color": "black", "linestyle": ":", "linewidth": 1.2}),
        Series(run[state.column][keep], NONLINEAR, style={"color": "C0"}),
        Series(
            run.linear[state.column][keep],
            LINEAR,
            style={"color": "C1", "linestyle": "--"},
        ),
    ]
    column, words = MOVES[name]
    limit = _limit(run.autopilot, name)
    moved = [
        Series(np.broadcast_to(nl[column], run.t.shape)[keep], NONLINEAR, style={"color": "C0"}),
        Series(
            np.broadcast_to(lin[column], run.t.shape)[keep],
            LINEAR,
            style={"color": "C1", "linestyle": "--"},
        ),
    ]
    reach = max(float(np.max(np.abs(m.y))) for m in moved)
    far = reach < 0.5 * limit  # the limit off the scale: keep the motion readable, and say so
    for sign in (1.0, -1.0):
        moved.append(
            Series(
                np.full(t.shape, sign * limit),
                (f"limit ±{limit:.3g} rad" + (", off the scale" if far else "")) if sign > 0 else None,
                style={"color": MARK, "linestyle": "-.", "linewidth": 1.0},
            )
        )
    rows = [Panel(response, state.axis_label), Panel(moved, words)]
    # One legend below the panels, where it covers no curve; a name shared by both panels once.
    figure = panels(t, rows, xlabel="time t [s]", title=title, legend_rows=2)
    legend_below(figure, figure.axes[-1], columns=2)
    if far:
        span = 1.15 * max(reach, 1e-6)
        figure.axes[1].set_ylim(-span, span)
    return figure
