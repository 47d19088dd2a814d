"""What the runner is given and what it returns: settings, events, trajectories, solver statistics.

These types are plain data; :mod:`flightsim.integrate.single` and
:mod:`flightsim.integrate.batch` fill them in, the latter through the functions at the end
(a batch's chunks joined, its event hits gathered, its windows' statistics combined).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from flightsim.errors import IntegrationError
from flightsim.limits import MAX_EVALUATIONS, MAX_WALL_TIME_S  # noqa: F401  (the runner's budgets)

LARGE = 1e150
"""Largest magnitude of a state or derivative the runner trusts: beyond about 1e154 the square
in the solver's error norm overflows, its step-size control is blind, and a run "ends" at once
with an answer no finite integration could give (a touchdown at t = 0). Such a run is stopped
as a numerical failure instead."""


def too_long(limit: float) -> str:
    """Why a case stopped at its wall-clock limit, in the runner's words (every kernel's)."""
    return f"ran longer than {limit:g} s of wall time (simulation.max_wall_time_s)"


@dataclass(frozen=True)
class Settings:
    """What the runner needs to know; a case's ``simulation`` section is one."""

    t_final: float
    output_step: float
    rtol: float = 1e-8
    atol: float = 1e-8
    method: str = "RK45"
    max_step: float | None = None
    max_wall_time_s: float = MAX_WALL_TIME_S


@dataclass(frozen=True)
class Event:
    """A zero crossing of ``function(t, y, params)`` to locate; scipy's semantics."""

    name: str
    function: Callable[[float, np.ndarray, object], float]
    terminal: bool = False
    direction: float = 0.0


@dataclass(frozen=True)
class SolverStats:
    """How the integration went (``summary.json``'s ``solver``)."""

    method: str
    rtol: float
    atol: float
    nfev: int
    njev: int
    nlu: int
    n_steps: int
    status: int
    message: str
    terminal_event: str | None
    wall_time_s: float

    def to_plain(self) -> dict:
        return dict(self.__dict__)


@dataclass(frozen=True)
class Trajectory:
    """A run: samples ``y[:, i]`` at ``t[i]``, events, and solver statistics.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Output grid (uniform, every ``output_step``) with the event instants inserted, in s.
    y : ndarray, shape (n_states, n)
        States at ``t``.
    names : tuple of str
        Column name of each state (units in the name).
    events : dict
        Event name to ``(times, states)``: every crossing found, in order; ``states`` has shape
        ``(n_states, n_crossings)``.
    """

    t: np.ndarray
    y: np.ndarray
    names: tuple[str, ...]
    events: dict[str, tuple[np.ndarray, np.ndarray]]
    stats: SolverStats

    def __getitem__(self, name: str) -> np.ndarray:
        return self.y[self.names.index(name)]

    def first(self, event: str) -> tuple[float, np.ndarray] | None:
        """Time and state of the first crossing of ``event``, or None if it never fired."""
        times, states = self.events[event]
        if times.size == 0:
            return None
        return float(times[0]), states[:, 0]

    @property
    def final(self) -> dict[str, float]:
        """The last state, keyed by column name."""
        return {name: float(value) for name, value in zip(self.names, self.y[:, -1], strict=True)}


@dataclass(frozen=True)
class EventHits:
    """Every crossing of one event in a batch: case index, time and state of each."""

    case: np.ndarray  # (k,) int
    t: np.ndarray  # (k,)
    y: np.ndarray  # (n_states, k)

    def first(self, n_cases: int) -> tuple[np.ndarray, np.ndarray]:
        """Time (n_cases,) and state (n_states, n_cases) of each case's first crossing; NaN if none."""
        times = np.full(n_cases, np.nan)
        states = np.full((self.y.shape[0], n_cases), np.nan)
        order = np.lexsort((self.t, self.case))
        cases, first = np.unique(self.case[order], return_index=True)
        times[cases] = self.t[order][first]
        states[:, cases] = self.y[:, order][:, first]
        return times, states


@dataclass(frozen=True)
class BatchTrajectory:
    """The end of every case of a batch, its events, and how the integration went.

    ``status`` per case: 0 reached its ``t_final``, 1 stopped by a terminal event, -1 failed
    (``messages`` says why).
    """

    names: tuple[str, ...]
    t_end: np.ndarray  # (n,)
    final: np.ndarray  # (n_states, n)
    status: np.ndarray  # (n,)
    messages: tuple[str | None, ...]
    events: dict[str, EventHits]
    nfev: np.ndarray  # (n,) right-hand-side evaluations of each case
    n_steps: np.ndarray  # (n,) accepted steps of each case
    method: str
    rtol: float
    atol: float
    wall_time_s: float

    @property
    def n_cases(self) -> int:
        return self.t_end.size

    def first(self, event: str) -> tuple[np.ndarray, np.ndarray]:
        return self.events[event].first(self.n_cases)

    def raise_failures(self, label: Callable[[int], str] = lambda i: f"case {i}") -> None:
        """Raise IntegrationError for the first failed case, named by ``label(index)``."""
        failed = np.flatnonzero(self.status < 0)
        if failed.size:
            i = int(failed[0])
            more = f" ({failed.size - 1} more cases failed too)" if failed.size > 1 else ""
            raise IntegrationError(f"{label(i)}: {self.messages[i]}{more}")

    def stats(self) -> dict:
        """``summary.json``'s ``solver`` for a batch."""
        return {
            "method": self.method,
            "rtol": self.rtol,
            "atol": self.atol,
            "n_cases": self.n_cases,
            "nfev": int(self.nfev.sum()),
            "nfev_per_case_max": int(self.nfev.max()),
            "n_steps_per_case_max": int(self.n_steps.max()),
            "status": int(self.status.min()),
            "n_failed": int(np.sum(self.status < 0)),
            "wall_time_s": self.wall_time_s,
        }


def combined_stats(windows: Sequence[dict]) -> dict:
    """``summary.json``'s ``solver`` of a batch run in windows, from each window's
    :meth:`BatchTrajectory.stats` (:func:`flightsim.integrate.simulate_windows`: every window's
    wall time runs from the start of the batch)."""
    total = {key: [w[key] for w in windows] for key in windows[0]}
    return {
        **windows[0],
        **{key: sum(total[key]) for key in ("n_cases", "nfev", "n_failed")},
        **{key: max(total[key]) for key in ("nfev_per_case_max", "n_steps_per_case_max", "wall_time_s")},
        "status": min(total["status"]),
    }


def merged(parts: list, names, settings, wall: float) -> BatchTrajectory:
    """One BatchTrajectory from the chunks' (every case back at its place in the whole batch)."""
    order = np.argsort(np.concatenate([c for c, _ in parts]))

    def joined(field: str, axis: int = -1) -> np.ndarray:
        return np.take(np.concatenate([getattr(b, field) for _, b in parts], axis=axis), order, axis=axis)

    events = {}
    for name in parts[0][1].events:
        hits = [(c[b.events[name].case], b.events[name].t, b.events[name].y) for c, b in parts]
        events[name] = EventHits(*(np.concatenate(part, axis=-1) for part in zip(*hits, strict=True)))
    messages = [m for _, b in parts for m in b.messages]
    return BatchTrajectory(
        names=tuple(names),
        t_end=joined("t_end"),
        final=joined("final"),
        status=joined("status"),
        messages=tuple(messages[i] for i in order),
        events=events,
        nfev=joined("nfev"),
        n_steps=joined("n_steps"),
        method=settings.method,
        rtol=settings.rtol,
        atol=settings.atol,
        wall_time_s=wall,
    )


def gather_hits(hits: dict[str, list], events: Sequence[Event], n_states: int) -> dict[str, EventHits]:
    out = {}
    for event in events:
        chunks = hits[event.name]
        if chunks:
            out[event.name] = EventHits(
                *(np.concatenate(part, axis=-1) for part in zip(*chunks, strict=True))
            )
        else:
            out[event.name] = EventHits(np.empty(0, dtype=int), np.empty(0), np.empty((n_states, 0)))
    return out
