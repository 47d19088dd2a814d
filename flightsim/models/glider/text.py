"""The glider's answers in words: one flight, and the CL study."""

from __future__ import annotations

from flightsim.models import State
from flightsim.models.glider.study import Flight

RESULTS = (
    State("reaches_land", "-", "reaches the land"),
    State("t_at_land_distance_s", "s", "time over the land's edge t"),
    State("h_at_land_distance_ft", "ft", "altitude over the land's edge h"),
    State("t_touchdown_s", "s", "time of touchdown t"),
    State("x_touchdown_ft", "ft", "touchdown range x"),
    State("v_touchdown_ftps", "ft/s", "touchdown speed V"),
    State("x_final_ft", "ft", "range at the end x"),
)
"""The results of a flight (and the per-case columns of a sweep or dispersion) in words, as the
figures name them: ``touchdown range x [ft]``."""


def words(case, study) -> tuple[str, str]:
    """``(answer, line)`` of a glider study: one flight, or the CL study."""
    if study.kind == "cl_sweep":
        return _cl_sweep(case, study)
    return _flight(case, Flight.of(study.data, case.parameters))


def _flight(case, flight: Flight) -> tuple[str, str]:
    p = case.parameters
    land = f"{p.land_distance_ft:,.0f} ft"
    if flight.t_touchdown_s is None:
        where = f"it is still airborne at t = {case.simulation.t_final:g} s, {flight.x_final_ft:,.1f} ft out"
    else:
        where = (
            f"touches down at t = {flight.t_touchdown_s:.3f} s, "
            f"{flight.x_touchdown_ft:,.1f} ft from the start"
        )
    if flight.reaches_land:
        answer = (
            f"With CL = {p.cl:g} the glider reaches the land: it passes the {land} mark at "
            f"t = {flight.t_at_land_distance_s:.3f} s, {flight.h_at_land_distance_ft:,.1f} ft "
            f"up, and {where}."
        )
    else:
        answer = f"With CL = {p.cl:g} the glider does not reach the land ({land} away): {where}."
        if flight.t_touchdown_s is not None:
            answer = (
                answer[:-1] + f", {p.land_distance_ft - flight.x_touchdown_ft:,.1f} ft short, in the sea."
            )
    touchdown = (
        "airborne at t_final"
        if flight.t_touchdown_s is None
        else f"touchdown {flight.t_touchdown_s:.3f} s at {flight.x_touchdown_ft:,.1f} ft"
    )
    line = f"CL {p.cl:g}: {'reaches' if flight.reaches_land else 'misses'} land, {touchdown}"
    return answer, line


def _cl_sweep(case, study) -> tuple[str, str]:
    r, sweep, best = study.results, study.data.sweep, study.data.best
    reach = (
        "no CL of the sweep reaches the land"
        if sweep.cl_reach_min is None
        else f"it reaches the land for {sweep.cl_reach_min:.5f} <= CL <= {sweep.cl_reach_max:.5f}"
        + (" (an edge of the sweep)" if sweep.reach_limited_by_grid else "")
    )
    answer = (
        f"Best range {best.x_touchdown_ft:,.1f} ft at CL = {sweep.best_cl:.5f}"
        f"{' (at an edge of the sweep)' if sweep.best_limited_by_grid else ''}; the analytic best "
        f"glide is CL* = {sweep.analytic_best_cl:.5f} with (L/D)max = "
        f"{sweep.analytic_max_glide_ratio:.4f} ({r['analytic_steady_glide_range_ft']:,.1f} ft "
        f"in a steady glide from {case.initial.h_ft:,.0f} ft); {reach}."
    )
    line = f"{sweep.cl.size} CLs: best CL {sweep.best_cl:.5f}, {best.x_touchdown_ft:,.1f} ft"
    return answer, line
