"""Which slip in the original Simulink model reproduces its plot for case (b)?

The original's figure for case (b) (beta0 = 0.1 rad, 0..1500 s) has its lateral-displacement
axis from -60 to 40 ft and its altitude axis from 26,996 to 27,004 ft; the equations of SPEC
§1.2 give a 26.6 deg turn to the left, 492,443 ft of lateral displacement and a +-100 ft phugoid
in altitude. This script keeps the aircraft's dynamics (the nine attitude and velocity states,
flightsim's own right-hand side) and swaps the trajectory module for each likely slip, then
reports which of them lands inside the original's axes. MATLAB puts an axis limit at the first
tick beyond the data, so the data fill each axis: min(y) in [-60, -40), max(y) in (20, 40],
and the altitude reaches past +-2 ft on both sides but not past +-4 ft.

Run from the repository root::

    python docs/b727_original.py                                         # the table
    python docs/b727_original.py --plot docs/images/b727_original_slip.png
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from flightsim.integrate import Settings, Trajectory, simulate
from flightsim.models import columns
from flightsim.models.b727 import equations as model

P = model.B727Params()
BETA0_RAD = 0.1
T_FINAL_S = 1500.0
ORIGINAL_Y_AXIS_FT = (-60.0, 40.0)
ORIGINAL_H_AXIS_FT = (26_996.0, 27_004.0)


def _angles(y):
    return y[model.PHI], y[model.THETA], y[model.PSI]


def _rotate(phi, theta, psi, body):
    cos_sin = (np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi))
    return model.to_inertial(cos_sin, body)


def _body(y):
    """(U, V, W) of SPEC §1.2: U = u0 + u, V = U tan(beta), W = U tan(alpha)."""
    speed = P.u0_ftps + y[model.U]
    return speed, speed * np.tan(y[model.BETA]), speed * np.tan(y[model.ALPHA])


def correct(y):
    return _rotate(*_angles(y), _body(y))


def psi_not_fed(y):
    phi, theta, _ = _angles(y)
    return _rotate(phi, theta, 0.0, _body(y))


def uwv_order(y):
    forward, right, down = _body(y)
    return _rotate(*_angles(y), (forward, down, right))


def angles_in_degrees(y):
    return _rotate(*(np.radians(a) for a in _angles(y)), _body(y))


def no_u0_in_v_w(y):
    forward = P.u0_ftps + y[model.U]
    u = y[model.U]
    return _rotate(*_angles(y), (forward, u * np.tan(y[model.BETA]), u * np.tan(y[model.ALPHA])))


def perturbation_velocities(y):
    forward, right, down = _body(y)
    x_dot, y_dot, z_dot = _rotate(*_angles(y), (forward - P.u0_ftps, right, down))
    return x_dot + P.u0_ftps, y_dot, z_dot


def r3_third_row_0_1_0(y):
    phi, theta, psi = _angles(y)
    a, b, _ = _rotate(phi, theta, 0.0, _body(y))  # Ry Rx [U, V, W]; a third row [0, 1, 0] drops its z
    return np.cos(psi) * a - np.sin(psi) * b, np.sin(psi) * a + np.cos(psi) * b, b


@dataclass(frozen=True)
class Slip:
    """A candidate: what it changes, and the inertial velocity it gives (x', y', z' down)."""

    name: str
    what: str
    velocity: Callable
    beta0_rad: float = BETA0_RAD


SLIPS = (
    Slip("correct", "none: Rz(psi) Ry(theta) Rx(phi) [u0 + u, V, W] (SPEC §1.2)", correct),
    Slip("psi_not_fed", "heading psi not fed to the rotation (psi = 0 there)", psi_not_fed),
    Slip(
        "uwv_order",
        "[U, W, V] into the rotation: body2inertial names u(2) = wv, u(3) = vv",
        uwv_order,
    ),
    Slip("angles_in_degrees", "the rotation reads the Euler angles as degrees", angles_in_degrees),
    Slip("beta0_in_degrees", "beta0 = 0.1 entered as degrees (0.00175 rad)", correct, math.radians(0.1)),
    Slip("no_u0_in_v_w", "u0 missing from V and W: V = u tan(beta), W = u tan(alpha)", no_u0_in_v_w),
    Slip(
        "perturbation_velocities",
        "the rotation gets the perturbation velocities [u, V, W]; u0 is added to the range rate only",
        perturbation_velocities,
    ),
    Slip("r3_third_row_0_1_0", "the seed's garbled R3 read with third row [0, 1, 0]", r3_third_row_0_1_0),
)
BY_NAME = {s.name: s for s in SLIPS}


def _rhs(t, y, velocity):
    dydt = model.rhs(t, y, P)
    x_dot, y_dot, z_dot = velocity(y)
    dydt[model.X], dydt[model.Y], dydt[model.H] = x_dot, y_dot, -z_dot
    return dydt


def fly(slip: Slip, *, rtol: float = 1e-9, output_step: float = 0.5) -> Trajectory:
    """Case (b) with ``slip``'s trajectory module."""
    y0 = model.trim_state(P)
    y0[model.BETA] = slip.beta0_rad
    settings = Settings(T_FINAL_S, output_step, rtol=rtol, atol=rtol)
    return simulate(_rhs, y0, slip.velocity, settings, names=columns(model.STATES))


@dataclass(frozen=True)
class Band:
    """Range of lateral displacement and altitude over the run, and whether it fills the original's axes."""

    y_min_ft: float
    y_max_ft: float
    h_min_ft: float
    h_max_ft: float
    psi_final_rad: float

    @classmethod
    def of(cls, run: Trajectory) -> Band:
        y, h = run["y_ft"], run["h_ft"]
        return cls(float(y.min()), float(y.max()), float(h.min()), float(h.max()), run.final["psi_rad"])

    @property
    def like_the_original(self) -> bool:
        low, high = ORIGINAL_Y_AXIS_FT
        h_low, h_high = (h - P.h0_ft for h in ORIGINAL_H_AXIS_FT)
        fills_y = low <= self.y_min_ft < low + 20 and high - 20 < self.y_max_ft <= high
        fills_h = (
            h_low <= self.h_min_ft - P.h0_ft < h_low + 2 and h_high - 2 < self.h_max_ft - P.h0_ft <= h_high
        )
        return fills_y and fills_h


def table(bands: dict[str, Band]) -> str:
    lines = [
        "| slip | y over 0..1500 s [ft] | h - h0 [ft] | like the original |",
        "|---|---|---|---|",
    ]
    for name, b in bands.items():
        lines.append(
            f"| `{name}`: {BY_NAME[name].what} | {b.y_min_ft:,.1f} .. {b.y_max_ft:,.1f} | "
            f"{b.h_min_ft - P.h0_ft:+.2f} .. {b.h_max_ft - P.h0_ft:+.2f} | "
            f"{'**yes**' if b.like_the_original else 'no'} |"
        )
    return "\n".join(lines)


def figure(runs: dict[str, Trajectory]):
    """The reproducing slip against the original's axis limits, and its heading."""
    from flightsim import plots

    run = runs["perturbation_velocities"]

    def limits(axis):
        return [
            plots.Series(np.full_like(run.t, value), text, style={"color": plots.MARK, "linestyle": ":"})
            for value, text in zip(axis, ("the original's axis limits", None), strict=True)
        ]

    label = "perturbation velocities rotated, u0 added to the range"
    rows = [
        plots.Panel(
            [plots.Series(run["y_ft"], label), *limits(ORIGINAL_Y_AXIS_FT)], "lateral displacement y [ft]"
        ),
        plots.Panel([plots.Series(run["h_ft"], label), *limits(ORIGINAL_H_AXIS_FT)], "altitude h [ft]"),
        plots.Panel([plots.Series(run["psi_rad"], "heading: the turn still happens")], "heading ψ [rad]"),
    ]
    title = "Case (b) with the slip that reproduces the original's plot: u0 never rotated"
    return plots.tidy(plots.panels(run.t, rows, xlabel="time t [s]", title=title))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--plot", metavar="PNG", help="also draw the reproducing slip against the original's axes"
    )
    args = parser.parse_args()
    runs = {slip.name: fly(slip) for slip in SLIPS}
    print(table({name: Band.of(run) for name, run in runs.items()}))
    if args.plot:
        figure(runs).savefig(args.plot, dpi=110)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
