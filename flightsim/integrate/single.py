"""One case: ``solve_ivp`` with events, breakpoints and a guard (the single-case driver).

:func:`simulate` integrates ``dy/dt = rhs(t, y, params)`` from ``t0`` to
``settings.t_final`` (or a terminal event), restarting the solver at every breakpoint so that
no step straddles a discontinuity of an input, and returns a
:class:`~flightsim.integrate.results.Trajectory` sampled on the uniform
``settings.output_step`` grid with the event instants added as rows.

A non-finite state or derivative stops the run with an
:class:`~flightsim.errors.IntegrationError` at once: scipy's RK45 otherwise keeps shrinking its
step on an always-NaN right-hand side and never returns.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Sequence

import numpy as np
from scipy.integrate import solve_ivp

from flightsim.errors import IntegrationError
from flightsim.integrate.results import MAX_EVALUATIONS, Event, Settings, SolverStats, Trajectory

Rhs = Callable[[float, np.ndarray, object], np.ndarray]


class _NonFinite(Exception):
    def __init__(self, t: float, what: str):
        self.t, self.what = t, what


def simulate(
    rhs: Rhs,
    y0: Sequence[float] | np.ndarray,
    params: object,
    settings: Settings,
    *,
    names: Sequence[str],
    events: Sequence[Event] = (),
    t0: float = 0.0,
    breakpoints: Sequence[float] = (),
    sample: bool = True,
) -> Trajectory:
    """Integrate ``rhs`` from ``y0`` at ``t0`` to ``settings.t_final`` or a terminal event.

    Parameters
    ----------
    rhs : callable
        ``rhs(t, y, params) -> dy/dt``, pure.
    y0 : array_like, shape (n_states,)
        Initial state.
    params : object
        Passed unchanged to ``rhs`` and to the event functions.
    settings : Settings
        ``t_final``, ``output_step``, ``rtol``, ``atol``, ``method``, ``max_step``.
    names : sequence of str
        Column name of each state.
    events : sequence of Event
        Crossings to locate on the dense solution.
    breakpoints : sequence of float
        Times where the right-hand side is discontinuous; the solver restarts there.
    sample : bool
        When False, skip the output grid: the trajectory holds only the initial and the final
        state (and the events), which is all a sweep needs.

    Raises
    ------
    IntegrationError
        A non-finite state or derivative, a solver failure, or more than
        :data:`MAX_EVALUATIONS` right-hand-side evaluations.
    """
    y = np.asarray(y0, dtype=float)
    if y.shape != (len(names),):
        raise ValueError(f"`y0` has shape {y.shape}, expected ({len(names)},)")
    if not np.all(np.isfinite(y)):
        raise IntegrationError(f"the initial state is not finite: {y.tolist()}.")
    nfev = 0
    segment_end = math.inf

    def guarded(t: float, y: np.ndarray) -> np.ndarray:
        nonlocal nfev
        nfev += 1
        if nfev > MAX_EVALUATIONS:
            raise _NonFinite(t, f"took more than {MAX_EVALUATIONS:,} evaluations (stiff or chaotic?)")
        # At a segment's end, the limit from the left: the last stage of a step ending on a
        # switching time must not see the input after the switch.
        dydt = rhs(t if t < segment_end else _before(segment_end), y, params)
        if not np.all(np.isfinite(dydt)):
            bad = names[int(np.argmin(np.isfinite(dydt)))]
            what = "the state" if not np.all(np.isfinite(y)) else "the derivative"
            raise _NonFinite(t, f"{what} of `{bad}` became non-finite")
        return dydt

    scipy_events = [_scipy_event(e, params) for e in events]
    stops = [t0, *sorted(b for b in set(breakpoints) if t0 < b < settings.t_final), settings.t_final]
    pieces, hits = [], [([], []) for _ in events]
    njev = nlu = n_steps = 0
    status, message, terminal = 0, "", None
    started = time.perf_counter()
    for start, stop in itertools.pairwise(stops):
        segment_end = stop if stop < settings.t_final else math.inf
        try:
            sol = solve_ivp(
                guarded,
                (start, stop),
                y,
                method=settings.method,
                rtol=settings.rtol,
                atol=settings.atol,
                max_step=settings.max_step or math.inf,
                events=scipy_events or None,
                dense_output=sample,
            )
        except _NonFinite as err:
            raise IntegrationError(f"the integration failed at t = {err.t:.6g} s: {err.what}.") from None
        if sol.status < 0:
            raise IntegrationError(f"the integration failed at t = {sol.t[-1]:.6g} s: {sol.message}")
        njev, nlu, n_steps = njev + sol.njev, nlu + sol.nlu, n_steps + sol.t.size - 1
        pieces.append((start, float(sol.t[-1]), sol.sol))
        for (times, states), t_ev, y_ev in zip(hits, sol.t_events or (), sol.y_events or (), strict=True):
            times.extend(t_ev.tolist())
            states.extend(list(y_ev))
        status, message = sol.status, sol.message
        y = sol.y[:, -1]
        if sol.status == 1:
            terminal = next(
                e.name for e, t_ev in zip(events, sol.t_events, strict=True) if e.terminal and t_ev.size
            )
            break
    wall = time.perf_counter() - started

    t_end = pieces[-1][1]
    events_out = {
        e.name: (np.array(times), np.array(states).T.reshape(len(names), -1))
        for e, (times, states) in zip(events, hits, strict=True)
    }
    if sample:
        instants = np.concatenate([times for times, _ in events_out.values()] or [np.empty(0)])
        t = _output_times(t0, t_end, settings.output_step, instants)
        samples = _sample(pieces, t, len(names))
    else:
        t = np.array([t0, t_end])
        samples = np.column_stack([np.asarray(y0, dtype=float), y])
    stats = SolverStats(
        method=settings.method,
        rtol=settings.rtol,
        atol=settings.atol,
        nfev=nfev,
        njev=njev,
        nlu=nlu,
        n_steps=n_steps,
        status=status,
        message=message,
        terminal_event=terminal,
        wall_time_s=wall,
    )
    return Trajectory(t, samples, tuple(names), events_out, stats)


def _before(t: float) -> float:
    """The float just below ``t``."""
    return math.nextafter(t, -math.inf)


def _scipy_event(event: Event, params: object) -> Callable:
    def function(t: float, y: np.ndarray) -> float:
        return event.function(t, y, params)

    function.terminal = event.terminal
    function.direction = event.direction
    return function


def _output_times(t0: float, t_end: float, step: float, instants: np.ndarray) -> np.ndarray:
    """The uniform grid from t0 to t_end (t_end included) merged with the event instants.

    A grid point within 1e-9 output steps of an event instant gives way to the event.
    """
    count = math.floor((t_end - t0) / step * (1 + 1e-12)) + 1
    grid = t0 + step * np.arange(count)
    if t_end - grid[-1] > 1e-9 * step:
        grid = np.append(grid, t_end)
    if instants.size:
        nearest = np.clip(np.rint((instants - t0) / step).astype(int), 0, count - 1)
        close = np.abs(grid[nearest] - instants) <= 1e-9 * step
        grid = np.delete(grid, nearest[close])
    return np.unique(np.concatenate([grid, instants]))


def _sample(pieces: list, t: np.ndarray, n_states: int) -> np.ndarray:
    """Evaluate the piecewise dense solution at ``t``."""
    y = np.empty((n_states, t.size))
    ends = np.array([end for _, end, _ in pieces])
    which = np.minimum(np.searchsorted(ends, t, side="left"), len(pieces) - 1)
    for index, (_, _, dense) in enumerate(pieces):
        mask = which == index
        if mask.any():
            y[:, mask] = dense(t[mask])
    return y
