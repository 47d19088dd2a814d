"""One case: ``solve_ivp`` with events, breakpoints and a guard (the single-case driver).

:func:`simulate` integrates ``dy/dt = rhs(t, y, params)`` from ``t0`` to
``settings.t_final`` (or a terminal event), restarting the solver at every breakpoint so that
no step straddles a discontinuity of an input, and returns a
:class:`~flightsim.integrate.results.Trajectory` sampled on the uniform
``settings.output_step`` grid with the event instants added as rows.

A non-finite state or derivative, or one beyond :data:`~flightsim.integrate.results.LARGE`,
stops the run with an :class:`~flightsim.errors.IntegrationError` at once: scipy's RK45
otherwise keeps shrinking its step on an always-NaN right-hand side and never returns, or
steps blindly once its error norm overflows. So does a run past
``settings.max_wall_time_s`` of wall-clock time or :data:`MAX_EVALUATIONS` evaluations, and
one whose pace cannot reach ``t_final`` within that many (:mod:`~flightsim.integrate.pace`).
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Sequence

import numpy as np
from scipy.integrate import solve_ivp

from flightsim.errors import IntegrationError
from flightsim.integrate import pace
from flightsim.integrate.results import (
    LARGE,
    MAX_EVALUATIONS,
    MAX_WALL_TIME_S,
    Event,
    Settings,
    SolverStats,
    Trajectory,
    too_long,
)

Rhs = Callable[[float, np.ndarray, object], np.ndarray]
Progress = Callable[[float], None]
"""Told the share of a run (or of a batch) done, a number from 0 to 1 (for a progress bar)."""
PROGRESS_EVERY = 64
"""Evaluations between two looks at the clock (the wall-time guard) and two progress calls."""
SAMPLE_CHUNK = 100_000
"""Output times interpolated at once: memory of a 2,000,000-row grid stays that of its result."""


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
    progress: Progress | None = None,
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
    progress : callable, optional
        ``progress(fraction)``, called now and then with the share of ``(t0, t_final)`` covered.

    Raises
    ------
    IntegrationError
        A non-finite state or derivative, a solver failure, more than
        :data:`MAX_EVALUATIONS` right-hand-side evaluations or a pace that needs more.
    """
    y = np.asarray(y0, dtype=float)
    if y.shape != (len(names),):
        raise ValueError(f"`y0` has shape {y.shape}, expected ({len(names)},)")
    if not np.all(np.isfinite(y)):
        raise IntegrationError(f"the initial state is not finite: {y.tolist()}.")
    guarded = _Guarded(rhs, params, names, settings)
    guarded.progress, guarded.t0 = progress, t0
    stops = [t0, *sorted(b for b in set(breakpoints) if t0 < b < settings.t_final), settings.t_final]
    switches_at_end = settings.t_final in set(breakpoints)  # from the left there too
    started = guarded.started
    run = _Pieces(events)
    scipy_events = [_scipy_event(e, params) for e in events]
    for start, stop in itertools.pairwise(stops):
        guarded.segment_end = stop if stop < settings.t_final or switches_at_end else math.inf
        sol = _solve(guarded, (start, stop), y, settings, scipy_events, sample)
        run.add(start, sol)
        y = sol.y[:, -1]
        if sol.status == 1:
            break
    wall = time.perf_counter() - started

    t_end = run.pieces[-1][1]
    events_out = run.events(len(names))
    if sample:
        instants = np.concatenate([times for times, _ in events_out.values()] or [np.empty(0)])
        t = _output_times(t0, t_end, settings.output_step, instants)
        samples = _sample(run.pieces, t, len(names))
    else:
        t = np.array([t0, t_end])
        samples = np.column_stack([np.asarray(y0, dtype=float), y])
    return Trajectory(t, samples, tuple(names), events_out, run.stats(settings, guarded.nfev, wall))


class _Guarded:
    """``rhs`` as solve_ivp calls it, counted and checked: a non-finite derivative stops the run.

    At a segment's end it is evaluated from the left: the last stage of a step ending on a
    switching time must not see the input after the switch.
    """

    def __init__(self, rhs: Rhs, params: object, names: Sequence[str], settings: Settings):
        self.rhs, self.params, self.names = rhs, params, names
        self.nfev = 0
        self.segment_end = math.inf
        self.t_final, self.method = settings.t_final, settings.method
        self.max_wall_time_s = getattr(settings, "max_wall_time_s", MAX_WALL_TIME_S)
        self.started = time.perf_counter()
        self.deadline = self.started + self.max_wall_time_s
        self.mark: float | None = None  # t at the start of the current pace window
        self.progress: Progress | None = None
        self.t0 = self.reached = 0.0

    def __call__(self, t: float, y: np.ndarray) -> np.ndarray:
        self.nfev += 1
        if self.nfev > MAX_EVALUATIONS:
            raise _NonFinite(t, f"took more than {MAX_EVALUATIONS:,} evaluations (stiff or chaotic?)")
        if not math.isfinite(t):
            raise _NonFinite(t, "the solver's step size is not finite (is atol 0 with a state at zero?)")
        if self.nfev % PROGRESS_EVERY == 0:
            self._look(t)
        if self.nfev % pace.WINDOW == 0:
            self._judge_pace(t)
        with np.errstate(all="ignore"):  # a non-finite or huge result is reported just below
            dydt = self.rhs(t if t < self.segment_end else _before(self.segment_end), y, self.params)
            sane = np.abs(dydt) <= LARGE
        if not np.all(sane):
            bad = self.names[int(np.argmin(sane))]
            what = "the state" if not np.all(np.abs(y) <= LARGE) else "the derivative"
            if np.all(np.isfinite(dydt)):
                raise _NonFinite(t, f"{what} of `{bad}` grew beyond {LARGE:.0e} (overflow)")
            raise _NonFinite(t, f"{what} of `{bad}` became non-finite")
        return dydt

    def _look(self, t: float) -> None:
        """The wall-time guard, and the progress so far (the furthest stage time reached)."""
        if time.perf_counter() > self.deadline:
            raise _NonFinite(t, too_long(self.max_wall_time_s))
        if self.progress is not None:
            self.reached = max(self.reached, t)
            self.progress((self.reached - self.t0) / (self.t_final - self.t0))

    def _judge_pace(self, t: float) -> None:
        if self.mark is not None:
            why = pace.runaway(self.nfev, pace.WINDOW, t - self.mark, t, self.t_final, self.method)
            if why is not None:
                raise _NonFinite(t, why)
        self.mark = t


def _solve(fun, span, y, settings: Settings, scipy_events: list, dense: bool):
    """One stretch between breakpoints through ``solve_ivp``; its failures as IntegrationError."""
    # Overflow inside scipy's step control ends in _NonFinite below; its warnings say nothing more.
    try:
        with np.errstate(all="ignore"):
            sol = solve_ivp(
                fun,
                span,
                y,
                method=settings.method,
                rtol=settings.rtol,
                atol=settings.atol,
                max_step=settings.max_step or math.inf,
                events=scipy_events or None,
                dense_output=dense,
            )
    except _NonFinite as err:
        at = f"t = {err.t:.6g} s" if math.isfinite(err.t) else f"the first step from t = {span[0]:g} s"
        raise IntegrationError(f"the integration failed at {at}: {err.what}.") from None
    if sol.status < 0:
        at = (
            f"t = {sol.t[-1]:.6g} s"
            if np.isfinite(sol.t[-1])
            else f"the start of ({span[0]:g}, {span[1]:g}) s"
        )
        raise IntegrationError(f"the integration failed at {at}: {sol.message}")
    return sol


class _Pieces:
    """The stretches of a run between breakpoints: dense solutions, event hits, solver counts."""

    def __init__(self, events: Sequence[Event]):
        self.event_list = list(events)
        self.pieces: list = []
        self.hits = [([], []) for _ in events]
        self.njev = self.nlu = self.n_steps = 0
        self.status, self.message, self.terminal = 0, "", None

    def add(self, start: float, sol) -> None:
        self.njev, self.nlu = self.njev + sol.njev, self.nlu + sol.nlu
        self.n_steps += sol.t.size - 1
        self.pieces.append((start, float(sol.t[-1]), sol.sol))
        for (times, states), t_ev, y_ev in zip(
            self.hits, sol.t_events or (), sol.y_events or (), strict=True
        ):
            times.extend(t_ev.tolist())
            states.extend(list(y_ev))
        self.status, self.message = sol.status, sol.message
        if sol.status == 1:
            self.terminal = next(
                e.name
                for e, t_ev in zip(self.event_list, sol.t_events, strict=True)
                if e.terminal and t_ev.size
            )

    def stats(self, settings: Settings, nfev: int, wall: float) -> SolverStats:
        return SolverStats(
            method=settings.method,
            rtol=settings.rtol,
            atol=settings.atol,
            nfev=nfev,
            njev=self.njev,
            nlu=self.nlu,
            n_steps=self.n_steps,
            status=self.status,
            message=self.message,
            terminal_event=self.terminal,
            wall_time_s=wall,
        )

    def events(self, n_states: int) -> dict:
        return {
            e.name: (np.array(times), np.array(states).T.reshape(n_states, -1))
            for e, (times, states) in zip(self.event_list, self.hits, strict=True)
        }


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
        (at,) = np.nonzero(which == index)
        for start in range(0, at.size, SAMPLE_CHUNK):  # scipy's interpolant takes ~20 floats a point
            part = at[start : start + SAMPLE_CHUNK]
            y[:, part] = dense(t[part])
    return y
