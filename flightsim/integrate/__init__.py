"""The runner: the one place flightsim integrates. It knows nothing of models.

* :func:`simulate` — one case through ``solve_ivp`` (:mod:`~flightsim.integrate.single`);
* :func:`simulate_batch` — many cases at once (:mod:`~flightsim.integrate.batch`), through the
  batch RK45 (:mod:`~flightsim.integrate.rk45`) and, for large batches, worker processes
  (:mod:`~flightsim.integrate.pool`);
* the guard that stops a case whose pace cannot reach its end (:mod:`~flightsim.integrate.pace`);
* the types they take and return (:mod:`~flightsim.integrate.results`), and per-case
  parameters (:mod:`~flightsim.integrate.params`).
"""

from flightsim.integrate.batch import simulate_batch
from flightsim.integrate.params import per_case, take
from flightsim.integrate.results import (
    MAX_EVALUATIONS,
    BatchTrajectory,
    Event,
    EventHits,
    Settings,
    SolverStats,
    Trajectory,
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
    "per_case",
    "simulate",
    "simulate_batch",
    "take",
]
