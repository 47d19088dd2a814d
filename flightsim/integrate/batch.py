"""Many cases of one model at once: the front door of the batch path.

:func:`simulate_batch` normalises its arguments, then sends the cases to worker processes
(:mod:`flightsim.integrate.pool`) for large batches, and in each process to the batch RK45
(:mod:`flightsim.integrate.rk45`): the cases advance together, each taking the steps its
single-case run takes, and finished cases leave the batch at once, so they drive neither the
work nor the end time. Any other method runs the cases one by one through
:func:`~flightsim.integrate.single.simulate`.
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import functools
import itertools
import time
from collections.abc import Iterable, Iterator, Sequence

import numpy as np

from flightsim.errors import IntegrationError
from flightsim.integrate import pace, pool
from flightsim.integrate.params import take
from flightsim.integrate.results import (
    LARGE,
    MAX_WALL_TIME_S,
    BatchTrajectory,
    Event,
    Settings,
    gather_hits,
    merged,
    too_long,
)
from flightsim.integrate.rk45 import Batch, Outcomes
from flightsim.integrate.single import Progress, Rhs, simulate
from flightsim.integrate.threads import one_blas_thread

PROGRESS_EVERY = 25
"""Steps of the batch between two progress calls."""

EXECUTOR: contextvars.ContextVar = contextvars.ContextVar("flightsim_executor", default=None)
"""Where large batches go instead of local worker processes: set by
:func:`flightsim.integrate.distributed.cluster` (a callable like :func:`pool.run_chunks`
without ``workers``), None otherwise."""

CHUNK_CASES = 8192
"""Most cases the batch RK45 advances together in one process: a larger batch runs as
consecutive chunks of equal size, at most this many, whose working arrays stay in the
processor's cache and bound the memory the stepper needs, whatever the batch's size. The cost
per case falls with the chunk (the interpreter's cost of a step is shared by its cases) until
the arrays leave the cache: measured on 2026-12-16 (dev-2core, CPU time per case of a CL sweep), 16,384
cases cost 289 us a case unchunked, 314 us in chunks of 8,192 and 323 us in chunks of 4,096;
65,536 cases 348, 287 and 321 us. Chunks of equal size, because a small last chunk (5,000
cases as 4,096 + 904) pays that interpreter cost for few cases: 451 us a case against 357 us
for the 5,000 at once. Re-measured once the events' roots were found many steps' at once
(``rk45.Batch.settle``): 65,536 cases cost 259 to 321 us a case in chunks of 8,192, 254 to 335
in chunks of 16,384 and 276 to 297 in chunks of 4,096, within the machine's noise of each other."""
WINDOW_CASES = 131_072
"""Cases a sweep or dispersion gives :func:`simulate_windows` and takes back at a time: what the
caller holds of a large batch's inputs and results at once (about 20 MB of results for a model
of four states), a few times the workers' chunks so that they stay busy, and one row group of
a per-case Parquet table (:data:`flightsim.output.PARQUET_GROUP_ROWS`)."""


def simulate_batch(
    rhs: Rhs,
    y0: np.ndarray,
    params: object,
    settings: Settings,
    *,
    names: Sequence[str],
    events: Sequence[Event] = (),
    t0: float = 0.0,
    t_final: float | np.ndarray | None = None,
    breakpoints: Sequence[float] | np.ndarray = (),
    workers: int | None = None,
    progress: Progress | None = None,
    kernel: str | None = None,
) -> BatchTrajectory:
    """Integrate many cases of one model at once, each with its own steps and events.

    Parameters
    ----------
    rhs : callable
        ``rhs(t, y, params)`` with ``t`` of shape ``(n,)`` and ``y`` of shape ``(n_states, n)``.
    y0 : ndarray, shape (n_states, n_cases)
        Initial states, one column per case.
    params : object
        Parameters; fields that are arrays of shape ``(n_cases,)`` vary by case (see
        :func:`flightsim.integrate.params.per_case`). Event functions receive the same.
    settings : Settings
        Tolerances, method and ``max_step``; ``output_step`` is not used (no grid is sampled).
    t_final : float or ndarray, optional
        End time of every case, or of each; defaults to ``settings.t_final``.
    breakpoints : sequence of float, or ndarray of shape (n_cases, k)
        Switching times of the inputs, common to all cases or per case (pad with inf); times
        outside (t0, t_final) are ignored.
    workers : int, optional
        Processes to share the cases among. By default a batch of at least
        :data:`~flightsim.integrate.pool.PARALLEL_MIN_CASES` cases uses every core (up to
        :data:`~flightsim.integrate.pool.MAX_WORKERS`), unless this process is itself a
        worker, or a Dask cluster's workers inside
        :func:`flightsim.integrate.distributed.cluster`; the result does not depend on it.
    progress : callable, optional
        ``progress(fraction)``, called now and then with the share of the batch done.
    kernel : str, optional
        The module of a model's scalar equations: the cases then run one by one through the
        compiled kernel (:mod:`flightsim.integrate.compiled`, numba), not the numpy batch RK45.

    Returns
    -------
    BatchTrajectory
        The end of every case, its events and solver statistics; a case that fails is marked
        failed (status -1) and the others go on.
    """
    y0 = np.asarray(y0, dtype=float)
    ((_, part),) = simulate_windows(
        rhs,
        [(y0, params)],
        y0.shape[-1],
        settings,
        names=names,
        events=events,
        t0=t0,
        t_final=t_final,
        breakpoints=breakpoints,
        workers=workers,
        progress=progress,
        kernel=kernel,
    )
    return part


def simulate_windows(
    rhs: Rhs,
    windows: Iterable[tuple[np.ndarray, object]],
    n: int,
    settings: Settings,
    *,
    names: Sequence[str],
    events: Sequence[Event] = (),
    t0: float = 0.0,
    t_final: float | np.ndarray | None = None,
    breakpoints: Sequence[float] | np.ndarray = (),
    workers: int | None = None,
    progress: Progress | None = None,
    kernel: str | None = None,
) -> Iterator[tuple[int, BatchTrajectory]]:
    """A batch of ``n`` cases given and handed back a window of consecutive cases at a time.

    For a batch too large to hold whole: ``windows`` yields the ``(y0, params)`` of each window
    in turn (as :func:`simulate_batch` takes them, for the window's cases alone), and is asked
    for one only when the workers (local processes or a Dask cluster's) are about to need it;
    the caller takes each window's results and lets them go. So memory holds a few windows'
    inputs and results, whatever the batch's size, and the workers never wait between windows.
    The answer is :func:`simulate_batch`'s for the whole batch, to the last bit.

    Parameters
    ----------
    windows : iterable of (ndarray, object)
        Each window's initial states, shape (n_states, m), and parameters (fields of ``m``
        values vary by case), ``n`` cases in all.
    t_final, breakpoints : as for :func:`simulate_batch`
        Per-case arrays hold a value (a row) for each of the ``n`` cases.
    Other parameters
        As for :func:`simulate_batch`; ``workers`` defaults as for a batch of ``n`` cases.

    Yields
    ------
    start : int
        The index of the window's first case in the batch.
    part : BatchTrajectory
        Cases ``start`` to ``start + part.n_cases - 1``; its event hits number cases from 0
        within the window, and its ``wall_time_s`` runs from the call to the window's end.
    """
    started = time.perf_counter()
    source = _windows(windows, n, names, settings, t0, t_final, breakpoints)
    first = next(source)
    source = itertools.chain([first], source)
    job = Chunk(rhs, settings, tuple(names), tuple(events), t0, kernel)
    remote = EXECUTOR.get() if workers is None and n >= pool.PARALLEL_MIN_CASES else None
    workers = pool.default_workers(n) if workers is None else max(1, min(workers, n))
    if remote is not None or (workers > 1 and pool.shippable(job, first.params)):
        if kernel is not None and remote is None and pool.start_method() == "fork":
            from flightsim.integrate import compiled

            compiled.load(kernel, events)  # once here: the forked workers inherit it
        run = remote or functools.partial(pool.run_chunks, workers=workers)
        done = run(job, source, n, progress=progress)
        with contextlib.closing(done):  # a caller that stops early stops the workers
            for window, parts in done:
                yield window.start, merged(parts, names, settings, time.perf_counter() - started)
        return
    for window in source:
        told = progress
        if progress is not None and window.size != n:
            told = lambda fraction, a=window.start, m=window.size: progress((a + fraction * m) / n)  # noqa: E731
        inputs = (window.y0, window.params, settings, events, t0, window.stops, window.ends, told)
        if kernel is not None:
            from flightsim.integrate import compiled

            out = compiled.run(kernel, *inputs)
        elif settings.method == "RK45":
            out = _rk45_chunked(rhs, *inputs)
        else:
            out = _one_by_one(rhs, window.y0, window.params, settings, names, events, t0, window.stops)
        yield window.start, _trajectory(out, names, events, settings, time.perf_counter() - started)


def _windows(windows, n: int, names, settings, t0: float, t_final, breakpoints) -> Iterator[pool.Window]:
    """Each window's :class:`~flightsim.integrate.pool.Window`: its inputs checked, its ends and
    switching times (:func:`_stops`) its own."""
    t_final = np.asarray(settings.t_final if t_final is None else t_final, dtype=float)
    breakpoints = np.asarray(breakpoints, dtype=float)
    if breakpoints.ndim == 2 and breakpoints.shape[0] != n:
        raise ValueError(f"`breakpoints` has {breakpoints.shape[0]} rows for {n} cases")
    start = 0
    for y0, params in windows:
        y0 = np.asarray(y0, dtype=float)
        n_states, m = y0.shape
        if n_states != len(names):
            raise ValueError(f"`y0` has {n_states} rows, expected {len(names)}")
        ends = np.broadcast_to(t_final[start : start + m] if t_final.ndim else t_final, (m,))
        if not (ends >= t0).all():  # NaN too
            raise ValueError(f"`t_final` must be a time at or after `t0` = {t0:g}: a batch runs forward")
        stops = _stops(breakpoints[start : start + m] if breakpoints.ndim == 2 else breakpoints, t0, ends)
        yield pool.Window(start, y0, params, ends, stops)
        start += m
    if start != n:
        raise ValueError(f"the windows hold {start} cases, expected {n}")


def _trajectory(out: Outcomes, names, events, settings, wall: float) -> BatchTrajectory:
    """The BatchTrajectory of the Outcomes of a batch run in this process."""
    return BatchTrajectory(
        names=tuple(names),
        t_end=out.t_end,
        final=out.final,
        status=out.status,
        messages=tuple(out.messages),
        events=gather_hits(out.hits, events, len(names)),
        nfev=out.nfev,
        n_steps=out.n_steps,
        method=settings.method,
        rtol=settings.rtol,
        atol=settings.atol,
        wall_time_s=wall,
    )


def _stops(breakpoints, t0: float, ends: np.ndarray) -> np.ndarray:
    """Each case's row of switching times in (t0, t_final], sorted, padded with inf and ending in
    t_final: a switching time at t_final is kept (the last stretch ends there from the left)."""
    n = ends.size
    stops = np.asarray(breakpoints, dtype=float)
    if stops.ndim <= 1:
        stops = np.broadcast_to(stops.reshape(1, -1), (n, stops.size))
    elif stops.shape[0] != n:
        raise ValueError(f"`breakpoints` has {stops.shape[0]} rows for {n} cases")
    stops = np.sort(np.where((stops > t0) & (stops <= ends[:, None]), stops, np.inf), axis=1)
    return np.concatenate([stops, ends[:, None]], axis=1)


def _rk45(rhs, y0, params, settings, events, t0, stops, ends, progress) -> Outcomes:
    """The batch RK45 on every case; the cases still running ``simulation.max_wall_time_s`` from
    now fail."""
    batch = Batch(rhs, params, events, settings, stops, ends)
    limit = getattr(settings, "max_wall_time_s", MAX_WALL_TIME_S)
    deadline = time.perf_counter() + limit
    batch.start(t0, y0)
    marks = _PaceMarks(batch)
    steps = 0
    while batch.idx.size:
        batch.step()
        steps += 1
        _guard(batch, deadline, limit)
        if steps % PROGRESS_EVERY == 0:
            marks.judge(batch, settings.method)
            if progress is not None:
                progress(batch.fraction_done())
    return batch


def _rk45_chunked(rhs, y0, params, settings, events, t0, stops, ends, progress) -> Outcomes:
    """:func:`_rk45` on consecutive chunks of equal size, at most :data:`CHUNK_CASES` cases,
    gathered into one Outcomes.

    Each chunk has the wall-clock limit (so that whether a case overruns it does not depend on
    how a batch is shared among workers, which hand this function chunks as large as
    :data:`CHUNK_CASES` or whole windows); once a chunk has overrun it, the chunks after it fail
    unstarted, rather than each run out a limit of its own first. BLAS runs on one thread
    meanwhile (:func:`~flightsim.integrate.threads.one_blas_thread`).
    """
    n_states, n = y0.shape
    if n <= CHUNK_CASES:
        with one_blas_thread():
            return _rk45(rhs, y0, params, settings, events, t0, stops, ends, progress)
    out = Outcomes(n_states, n, events)
    limit = getattr(settings, "max_wall_time_s", MAX_WALL_TIME_S)
    overrun = False
    size = -(-n // -(-n // CHUNK_CASES))  # n over the fewest chunks of at most CHUNK_CASES, rounded up
    for start in range(0, n, size):
        cases = np.arange(start, min(start + size, n))
        if overrun:
            out.status[cases], out.t_end[cases], out.final[:, cases] = -1, np.nan, np.nan
            why = f"not run: an earlier chunk of its batch {too_long(limit)}."
            out.messages[start : start + cases.size] = [why] * cases.size
            continue
        told = None
        if progress is not None:
            told = lambda fraction, a=start, size=cases.size: progress((a + fraction * size) / n)  # noqa: E731
        with one_blas_thread():
            part = _rk45(
                rhs,
                y0[:, cases],
                take(params, cases, n),
                settings,
                events,
                t0,
                stops[cases],
                ends[cases],
                told,
            )
        out.status[cases], out.t_end[cases], out.final[:, cases] = part.status, part.t_end, part.final
        out.nfev[cases], out.n_steps[cases] = part.nfev, part.n_steps
        out.messages[start : start + cases.size] = part.messages
        overrun = part.overran
        for name, hits in part.hits.items():
            out.hits[name].extend((start + i, t, y) for i, t, y in hits)
    return out


def _guard(batch: Batch, deadline: float, limit: float) -> None:
    """Stop the cases whose state or derivative left :data:`LARGE` (the error norm would overflow),
    and every case still running past the wall-clock ``deadline``."""
    late_now = time.perf_counter() > deadline
    in_bounds = np.abs(batch.y).max(initial=0.0) <= LARGE and np.abs(batch.f).max(initial=0.0) <= LARGE
    if in_bounds and not late_now:
        return  # the usual step: every case in bounds (a NaN fails the comparison, as it should)
    with np.errstate(invalid="ignore"):
        huge = ~((np.abs(batch.y) <= LARGE).all(axis=0) & (np.abs(batch.f) <= LARGE).all(axis=0))
    late = np.full_like(huge, late_now)
    if huge.any():
        batch._fail(np.flatnonzero(huge), f"the state or its derivative grew beyond {LARGE:.0e} (overflow)")
    if late.any():
        batch.overran = bool((late & ~huge).any())
        batch._fail(np.flatnonzero(late & ~huge), too_long(limit))
    if huge.any() or late.any():
        batch._retire(huge | late)


class _PaceMarks:
    """Each case's pace windows (:mod:`~flightsim.integrate.pace`): evaluations and t at the start
    of its current window (none yet where the evaluations are 0)."""

    def __init__(self, batch: Batch):
        self.nfev = np.zeros(batch.ends.size, dtype=batch.nfev.dtype)
        self.t = np.full(batch.ends.size, np.nan)

    def judge(self, batch: Batch, method: str) -> None:
        """Stop the cases whose last window's pace cannot reach their end within the budget."""
        cases = batch.idx
        (due,) = np.nonzero(batch.evaluations - self.nfev[cases] >= pace.WINDOW)
        if not due.size:
            return
        ran_away = np.zeros(cases.size, dtype=bool)
        for k in due:
            case, t = cases[k], float(batch.t[k])
            if self.nfev[case]:
                nfev = int(batch.evaluations[k])
                window, advanced = nfev - int(self.nfev[case]), t - float(self.t[case])
                why = pace.runaway(nfev, window, advanced, t, float(batch.ends[case]), method)
                if why is not None:
                    batch._fail(np.array([k]), why)
                    ran_away[k] = True
            self.nfev[case], self.t[case] = batch.evaluations[k], t
        if ran_away.any():
            batch._retire(ran_away)


@dataclasses.dataclass(frozen=True)
class Chunk:
    """The arguments every chunk of a batch shares; called with a chunk's own (picklable)."""

    rhs: Rhs
    settings: Settings
    names: tuple[str, ...]
    events: tuple[Event, ...]
    t0: float
    kernel: str | None = None

    def __call__(self, y0, params, ends, breakpoints) -> BatchTrajectory:
        return simulate_batch(
            self.rhs,
            y0,
            params,
            self.settings,
            names=self.names,
            events=self.events,
            t0=self.t0,
            t_final=ends,
            breakpoints=breakpoints,
            workers=1,
            kernel=self.kernel,
        )


def _one_by_one(rhs, y0, params, settings, names, events, t0, stops) -> Outcomes:
    """The cases one by one through :func:`simulate`: the batch path for methods other than RK45."""
    n_states, n = y0.shape
    out = Outcomes(n_states, n, events)
    for i in range(n):
        case_settings = dataclasses.replace(settings, t_final=float(stops[i, -1]))
        try:
            run = simulate(
                rhs,
                y0[:, i],
                take(params, np.array([i]), n, squeeze=True),
                case_settings,
                names=names,
                events=events,
                t0=t0,
                breakpoints=stops[i, :-1][np.isfinite(stops[i, :-1])],
                sample=False,
            )
        except IntegrationError as err:
            out.status[i], out.messages[i] = -1, str(err)
            continue
        out.status[i] = 1 if run.stats.terminal_event else 0
        out.t_end[i], out.final[:, i] = run.t[-1], run.y[:, -1]
        out.nfev[i], out.n_steps[i] = run.stats.nfev, run.stats.n_steps
        for name, (times, states) in run.events.items():
            if times.size:
                out.hits[name].append((np.full(times.size, i), times, states))
    return out
