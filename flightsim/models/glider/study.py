"""The glider's questions: does one flight reach the land, and which CL flies farthest.

One flight, any sweep and any dispersion are the flight study's (:mod:`flightsim.studies.flight`),
with the results this module reads off a trajectory or a batch; a sweep of CL alone is the CL
study here (:func:`sweep_cl`), which refines the best CL and the edges of the CL interval that
reaches the land beyond the grid.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from flightsim import models
from flightsim.integrate import BatchTrajectory, Settings, Trajectory
from flightsim.models.glider import equations as model
from flightsim.studies import Study, flight


def _model():
    return models.get("glider")


@dataclass(frozen=True)
class Flight:
    """The answer for one flight (the ``results`` of a single glider run)."""

    reaches_land: bool
    t_at_land_distance_s: float | None
    h_at_land_distance_ft: float | None
    t_touchdown_s: float | None
    x_touchdown_ft: float | None
    v_touchdown_ftps: float | None
    x_final_ft: float

    @classmethod
    def of(cls, trajectory: Trajectory, p: model.GliderParams) -> Flight:
        land = trajectory.first("land_distance")
        down = trajectory.first("touchdown")
        return cls(
            reaches_land=land is not None,
            t_at_land_distance_s=None if land is None else land[0],
            h_at_land_distance_ft=None if land is None else float(land[1][model.H]),
            t_touchdown_s=None if down is None else down[0],
            x_touchdown_ft=None if down is None else float(down[1][model.X]),
            v_touchdown_ftps=None if down is None else float(model.speed(down[1])),
            x_final_ft=float(trajectory.y[model.X, -1]),
        )


def fly(
    p: model.GliderParams, initial: model.GliderInitial, settings: Settings, *, sample: bool = True
) -> Trajectory:
    """One flight from ``initial`` until touchdown (or ``settings.t_final``)."""
    return flight.fly(_model(), p, initial, settings, sample=sample)


@dataclass(frozen=True)
class Flights:
    """The answers of many flights at once, one entry per case (NaN where an event never fired)."""

    reaches_land: np.ndarray
    t_at_land_distance_s: np.ndarray
    t_touchdown_s: np.ndarray
    x_touchdown_ft: np.ndarray
    x_final_ft: np.ndarray
    solver: dict

    @classmethod
    def of(cls, batch: BatchTrajectory) -> Flights:
        t_land, _ = batch.first("land_distance")
        t_down, y_down = batch.first("touchdown")
        return cls(
            reaches_land=~np.isnan(t_land),
            t_at_land_distance_s=t_land,
            t_touchdown_s=t_down,
            x_touchdown_ft=y_down[model.X],
            x_final_ft=batch.final[model.X],
            solver=batch.stats(),
        )

    def columns(self) -> dict[str, np.ndarray]:
        """The per-case results, keyed as the glider's single-run results."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "solver"}


def fly_batch(p, initial, settings: Settings, varied, progress=None) -> Flights:
    """One flight per index of the ``varied`` arrays, ``(section, field)`` to values, as one batch.

    ``section`` is ``parameters`` or ``initial``; every case is as accurate as its single flight.
    """
    return Flights.of(flight.fly_batch(_model(), p, initial, settings, varied, progress=progress))


def fly_many(
    p: model.GliderParams, initial: model.GliderInitial, settings: Settings, cl: np.ndarray, progress=None
) -> Flights:
    """One flight per CL of ``cl``, as one batch; ``progress(fraction)`` is told how far it has come."""
    return fly_batch(p, initial, settings, {("parameters", "cl"): cl}, progress=progress)


def results(trajectory: Trajectory, case) -> dict:
    """The ``results`` of one flight: the events, and the margin over the land distance."""
    found = dataclasses.asdict(Flight.of(trajectory, case.parameters))
    x = found["x_touchdown_ft"]
    found["margin_ft"] = None if x is None else x - case.parameters.land_distance_ft
    return found


def batch_results(batch: BatchTrajectory, case) -> dict[str, np.ndarray]:
    """The per-case results of a sweep or dispersion, keyed as a single flight's."""
    return Flights.of(batch).columns()


def timeseries(trajectory: Trajectory, case) -> dict:
    """The columns of timeseries.csv, in the order of SPEC §2.3."""
    return {
        "t_s": trajectory.t,
        **{name: trajectory[name] for name in ("x_ft", "h_ft", "vx_ftps", "vh_ftps")},
        "v_ftps": model.speed(trajectory.y),
        "gamma_rad": model.flight_path_angle(trajectory.y),
    }


@dataclass(frozen=True)
class ClSweep:
    """A CL sweep: the grid's flights, the refined optimum and the CL interval reaching land."""

    cl: np.ndarray
    grid: Flights
    best_cl: float
    best_limited_by_grid: bool
    cl_reach_min: float | None
    cl_reach_max: float | None
    reach_limited_by_grid: bool
    analytic_best_cl: float
    analytic_max_glide_ratio: float
    n_refine_runs: int


REFINE_POINTS = 65  # flights per bracket and round
EDGE_XTOL = 1e-5  # CL bracket width at which an edge is finished by linear interpolation
BEST_WINDOW = 1e-3  # half-width in CL of the final least-squares parabola around the optimum


@dataclass(frozen=True)
class _Edge:
    """A CL bracket [lo, hi] across which the end range crosses the land distance."""

    lo: float
    hi: float
    x_lo: float
    x_hi: float

    @property
    def done(self) -> bool:
        return self.hi - self.lo <= EDGE_XTOL

    def interior(self) -> np.ndarray:
        return np.linspace(self.lo, self.hi, REFINE_POINTS)[1:-1]

    def narrowed(self, cl: np.ndarray, x: np.ndarray, land: float) -> _Edge:
        """The sub-bracket of the crossing among the interior flights ``cl``, ``x``."""
        c = np.concatenate([[self.lo], cl, [self.hi]])
        f = np.concatenate([[self.x_lo], x, [self.x_hi]])
        above = f >= land
        j = int(np.flatnonzero(above[1:] != above[:-1])[0])
        return _Edge(c[j], c[j + 1], f[j], f[j + 1])

    def root(self, land: float) -> float:
        """Linear interpolation in the final bracket (error of order width^2)."""
        return float(self.lo + (land - self.x_lo) * (self.hi - self.lo) / (self.x_hi - self.x_lo))


def _parabola_vertex(cl: np.ndarray, x: np.ndarray) -> float:
    """Vertex of the least-squares parabola through (cl, x), kept within the points' span."""
    centre, scale = cl.mean(), np.ptp(cl) / 2
    a, b, _ = np.polyfit((cl - centre) / scale, x, 2)
    if a >= 0:  # no maximum inside: keep the best sample
        return float(cl[np.argmax(x)])
    return float(np.clip(centre - scale * b / (2 * a), cl.min(), cl.max()))


def sweep_cl(
    p: model.GliderParams,
    initial: model.GliderInitial,
    settings: Settings,
    cl_values: np.ndarray,
    progress=None,
) -> ClSweep:
    """Fly every CL of ``cl_values``, then refine the best CL and the edges of the reach interval.

    Refinement runs in batches too, every open bracket of a round in one batch. The range is
    flat at its optimum, so the integration's own error (about 1e-9 relative) limits how well a
    search of single values can place the maximum (to some 3e-5 in CL); a least-squares
    parabola over 65 flights, first across the grid's best bracket and then within +-1e-3 of
    that vertex, averages that error out. Each edge of the reach interval (where the end range
    crosses the land distance) is narrowed 64-fold a round until it is under 1e-5 wide, then
    finished by linear interpolation.
    """
    land = p.land_distance_ft
    cl = np.asarray(cl_values, dtype=float)
    grid = fly_many(p, initial, settings, cl, progress)  # the long part: a grid of up to 100,000 CLs
    _touched_down(grid.t_touchdown_s, cl, settings)
    x = grid.x_final_ft
    i = int(np.argmax(x))
    limited = i in (0, cl.size - 1)
    best_cl = float(cl[i])
    window = None if limited else (cl[i - 1], cl[i + 1])
    best_rounds = 0
    flips = np.flatnonzero(grid.reaches_land[1:] != grid.reaches_land[:-1])
    edges = [_Edge(cl[j], cl[j + 1], x[j], x[j + 1]) for j in flips]
    runs = 0
    while window is not None or not all(e.done for e in edges):
        parts = [("best", np.linspace(*window, REFINE_POINTS))] if window is not None else []
        parts += [(k, e.interior()) for k, e in enumerate(edges) if not e.done]
        trial_cl = np.concatenate([c for _, c in parts])
        flights = fly_many(p, initial, settings, trial_cl)
        _touched_down(flights.t_touchdown_s, trial_cl, settings)
        runs += trial_cl.size
        x_parts = np.split(flights.x_final_ft, np.cumsum([c.size for _, c in parts])[:-1])
        for (key, trial), x_trial in zip(parts, x_parts, strict=True):
            if key == "best":
                best_cl, best_rounds = _parabola_vertex(trial, x_trial), best_rounds + 1
                wide = window[1] - window[0] > 2 * BEST_WINDOW
                window = (best_cl - BEST_WINDOW, best_cl + BEST_WINDOW) if wide and best_rounds < 2 else None
            else:
                edges[key] = edges[key].narrowed(trial, x_trial, land)
    reach = grid.reaches_land
    reach_min = reach_max = None
    if reach.any():
        reach_min = float(cl[0]) if reach[0] else edges[0].root(land)
        reach_max = float(cl[-1]) if reach[-1] else edges[-1].root(land)
    cl_star, ld_max = model.best_glide(p)
    return ClSweep(
        cl=cl,
        grid=grid,
        best_cl=best_cl,
        best_limited_by_grid=limited,
        cl_reach_min=reach_min,
        cl_reach_max=reach_max,
        reach_limited_by_grid=bool(reach.any() and (reach[0] or reach[-1])),
        analytic_best_cl=cl_star,
        analytic_max_glide_ratio=ld_max,
        n_refine_runs=runs,
    )


def _touched_down(t_touchdown_s: np.ndarray, cl: np.ndarray, settings: Settings) -> None:
    """Refuse a CL study whose flights end before touchdown: it ranks the ranges at touchdown,
    which such flights do not have (the end of the flight is ``simulation.t_final``)."""
    from flightsim.errors import CaseError

    airborne = np.isnan(t_touchdown_s)
    if airborne.any():
        which = cl[airborne]
        span = f"CL {which[0]:g}" if which.size == 1 else f"CL {which.min():g} to {which.max():g}"
        raise CaseError(
            f"`simulation.t_final` = {settings.t_final:g} s ends {which.size:,} of {cl.size:,} flights "
            f"of the CL sweep before touchdown ({span}); the CL study compares the ranges at "
            "touchdown: give a longer t_final",
            key="simulation.t_final",
        )


@dataclass(frozen=True)
class ClStudy:
    """What the CL study's words and figure are drawn from."""

    sweep: ClSweep
    cd: np.ndarray
    best: Flight


def study(case, progress=None) -> Study | None:
    """The CL study for a sweep of CL alone; any other case is the flight study's (None)."""
    return cl_study(case, progress) if case.is_cl_sweep else None


def cl_study(case, progress=None) -> Study:
    """Fly the case's CL grid, refine the best CL and the reach interval, and fly the best CL."""
    p, initial = case.parameters, case.initial
    ((_, axis),) = case.sweep.axes
    result = sweep_cl(p, initial, case.simulation, np.array(axis.values), progress)
    grid = result.grid
    cd = p.cd0 + p.k_induced * result.cl**2
    table = {  # SPEC §2.3's columns first, then the extras
        "cl": result.cl,
        "cd": cd,
        "t_touchdown_s": grid.t_touchdown_s,
        "x_touchdown_ft": grid.x_touchdown_ft,
        "reaches_land": grid.reaches_land,
        "glide_ratio": result.cl / cd,
        "t_at_land_distance_s": grid.t_at_land_distance_s,
    }
    best_run = fly(dataclasses.replace(p, cl=result.best_cl), initial, case.simulation)
    best = Flight.of(best_run, p)
    _touched_down(np.array([best.t_touchdown_s], dtype=float), np.array([result.best_cl]), case.simulation)
    results = {
        "best_cl": result.best_cl,
        "best_x_touchdown_ft": best.x_touchdown_ft,
        "best_t_touchdown_s": best.t_touchdown_s,
        "best_cl_limited_by_grid": result.best_limited_by_grid,
        "cl_reach_min": result.cl_reach_min,
        "cl_reach_max": result.cl_reach_max,
        "cl_reach_limited_by_grid": result.reach_limited_by_grid,
        "analytic_best_cl": result.analytic_best_cl,
        "analytic_max_glide_ratio": result.analytic_max_glide_ratio,
        "analytic_steady_glide_range_ft": initial.h_ft * result.analytic_max_glide_ratio,
        "n_cases": int(result.cl.size),
        "n_refine_runs": result.n_refine_runs,
    }
    return Study(
        kind="cl_sweep",
        results=results,
        solver={**grid.solver, "n_refine_runs": result.n_refine_runs},
        tables={"sweep.csv": table, "timeseries.csv": timeseries(best_run, case)},
        data=ClStudy(result, cd, best),
    )


# -- result paths (flightsim check: an `expect:` path judged without flying) --------------------
BATCH_RESULT_KINDS = {f.name: bool if f.type in ("bool", bool) else float for f in dataclasses.fields(Flight)}
"""The per-case results of a sweep or dispersion (:meth:`Flights.columns`), true/false or numbers."""

CL_STUDY_RESULTS = (
    *("best_cl", "best_x_touchdown_ft", "best_t_touchdown_s", "best_cl_limited_by_grid"),
    *("cl_reach_min", "cl_reach_max", "cl_reach_limited_by_grid"),
    *("analytic_best_cl", "analytic_max_glide_ratio", "analytic_steady_glide_range_ft"),
    *("n_cases", "n_refine_runs"),
)
"""The keys of the CL study's results (:func:`cl_study`)."""


def result_paths(case) -> tuple[str, ...]:
    """The paths of one flight's :func:`results`."""
    return (*BATCH_RESULT_KINDS, "margin_ft")


def own_result_paths(case) -> tuple[str, ...] | None:
    """The paths of the CL study's results; None for the cases the flight study answers."""
    return CL_STUDY_RESULTS if case.is_cl_sweep else None


def limits(case) -> dict:
    """The touchdown range is judged against the land distance (sweeps and dispersions draw it)."""
    land = case.parameters.land_distance_ft
    return {"x_touchdown_ft": (land, f"land at {land:,.0f} ft")}
