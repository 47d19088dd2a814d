"""The runner: the one place flightsim integrates. It knows nothing of models.

* :func:`simulate` — one case through ``solve_ivp`` (:mod:`~flightsim.integrate.single`);
* :func:`simulate_batch` — many cases at once (:mod:`~flightsim.integrate.batch`), through the
  batch RK45 (:mod:`~flightsim.integrate.rk45`) and, for large batches, worker processes
  (:mod:`~flightsim.integrate.pool`); :func:`simulate_windows` takes a batch too large to
  hold a window of cases at a time and hands it back so;
* the guard that stops a case whose pace cannot reach its end (:mod:`~flightsim.integrate.pace`);
* the types they take and return (:mod:`~flightsim.integrate.results`), and per-case
  parameters (:mod:`~flightsim.integrate.params`).
"""

from flightsim.integrate.batch import simulate_batch, simulate_windows
from flightsim.integrate.params import per_case, take
from flightsim.integrate.results import (
    MAX_EVALUATIONS,
    BatchTrajectory,
    Event,
    EventHits,
    Settings,
    SolverStats,
    Trajectory,
    combined_stats,
)
from flightsim.integrate.single import simulate

__all__ = [
    "MAX_EVALUATIONS",
    "BatchTrajectory",
    "Event",
    "EventHits",
    "Settings",
    "SolverStats",
    "Trajectory",
    "combined_stats",
    "per_case",
    "simulate",
    "simulate_batch",
    "simulate_windows",
    "take",
]
