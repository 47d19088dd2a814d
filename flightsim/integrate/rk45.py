"""The batch solver: Dormand–Prince 5(4) for many cases at once, each with its own step size.

This is scipy's RK45 (``scipy.integrate.RK45``: the same tableau, initial-step rule, step
controller, error norm, dense output and event rules) written over arrays of shape
``(n_states, n_cases)`` so that one call advances every case by one step of its own size. Each
case's error is measured with the RMS norm over *its own* states, as a single-case run measures
it, so no case's error hides among the others' and every case takes the steps its single-case
run would take.

The kernel functions come first (:func:`attempt`, :func:`initial_step`, :func:`step_factor`,
:func:`dense`, :func:`find_roots`); :class:`Batch` drives them: breakpoints, event location,
retiring finished and failed cases. :func:`flightsim.integrate.batch.simulate_batch` is the
front door.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from scipy.integrate import RK45

from flightsim.integrate.params import take
from flightsim.integrate.results import MAX_EVALUATIONS, Event

A, B, C, E, P = RK45.A, RK45.B, RK45.C, RK45.E, RK45.P
N_STAGES = RK45.n_stages  # 6; K holds one more row, the FSAL derivative at the step's end
ERROR_EXPONENT = -1.0 / (RK45.error_estimator_order + 1)
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0
EPS = np.finfo(float).eps
_STAGE_ROWS = [(s, A[s, :s]) for s in range(1, N_STAGES)]  # the rows of A that stages 1..5 use
PENDING_CROSSINGS = 4096
"""Crossings a batch holds before finding their roots (:meth:`Batch.settle`): enough that a
small batch settles once or twice in its whole run, few enough to bound the interpolants held."""

Fun = Callable[[np.ndarray, np.ndarray], np.ndarray]  # (t of shape (n,), y of shape (s, n))


def rms(x: np.ndarray) -> np.ndarray:
    """RMS over the states (axis 0) of each case: scipy's ``norm`` case by case."""
    return np.sqrt(np.add.reduce(x * x, axis=0) / x.shape[0])  # np.mean's sum and division


def initial_step(fun: Fun, t0, y0, f0, t_bound, max_step, rtol, atol) -> np.ndarray:
    """scipy's ``select_initial_step`` (Hairer, Nørsett & Wanner, II.4) for every case."""
    interval = np.abs(t_bound - t0)
    scale = atol + np.abs(y0) * rtol
    d0, d1 = rms(y0 / scale), rms(f0 / scale)
    h0 = np.where((d0 < 1e-5) | (d1 < 1e-5), 1e-6, 0.01 * d0 / np.where(d1 > 0, d1, 1.0))
    h0 = np.minimum(h0, interval)
    f1 = fun(t0 + h0, y0 + h0 * f0)
    d2 = rms((f1 - f0) / scale) / h0
    small = (d1 <= 1e-15) & (d2 <= 1e-15)
    h1 = np.where(
        small,
        np.maximum(1e-6, h0 * 1e-3),
        (0.01 / np.maximum(np.maximum(d1, d2), 1e-300)) ** (-ERROR_EXPONENT),
    )
    return np.minimum(np.minimum(100 * h0, h1), np.minimum(interval, max_step))


def attempt(fun: Fun, t, y, f, h) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One trial step of size ``h`` (per case): new state, stages ``K`` and error norm factor.

    Returns ``y_new`` (s, n), ``K`` (7, s, n) with ``K[-1]`` the derivative at ``t + h``, and
    the error estimate ``h * K^T E`` (s, n), not yet scaled.
    """
    K = np.empty((N_STAGES + 1, *y.shape))
    flat = K.reshape(N_STAGES + 1, -1)  # a view: stage combinations as matrix-vector products
    K[0] = f
    stage_t = t + C[:, None] * h  # every stage's time at once; the last, t + 1.0 * h, is t + h
    for s, a in _STAGE_ROWS:
        dy = (a @ flat[:s]).reshape(y.shape) * h
        K[s] = fun(stage_t[s], y + dy)
    y_new = y + h * (B @ flat[:-1]).reshape(y.shape)
    K[-1] = fun(stage_t[-1], y_new)
    return y_new, K, h * (E @ flat).reshape(y.shape)


def step_factor(error_norm: np.ndarray, rejected_before: np.ndarray) -> np.ndarray:
    """scipy's step-size factor: growth after an accepted step, shrink after a rejected one.

    scipy grows an accepted step (``error_norm < 1``) by ``min(MAX_FACTOR, SAFETY *
    error_norm**ERROR_EXPONENT)``, by ``MAX_FACTOR`` at a zero norm and by at most 1 right after
    a rejection, and shrinks a rejected one by ``max(MIN_FACTOR, SAFETY * ...)``. One clamp
    gives all four: an accepted step's raw factor exceeds ``SAFETY`` (above ``MIN_FACTOR``), a
    rejected one's is at most ``SAFETY`` (below either cap) and a zero norm's is inf (so the
    cap). A NaN norm gives NaN (scipy's gives ``MIN_FACTOR``): :meth:`Batch.step` ends that case.

    Called under ``np.errstate(divide="ignore")`` (a zero error norm gives inf); :meth:`Batch.step`
    runs with every floating-point warning off.
    """
    cap = np.where(rejected_before, 1.0, MAX_FACTOR)
    return np.minimum(cap, np.maximum(MIN_FACTOR, SAFETY * error_norm**ERROR_EXPONENT))


def interpolant(K: np.ndarray) -> np.ndarray:
    """Coefficients ``Q`` (4, s, n) of the steps' continuous extensions (scipy's ``K.T @ P``)."""
    return (P.T @ K.reshape(K.shape[0], -1)).reshape(P.shape[1], *K.shape[1:])


def dense(Q: np.ndarray, t_old, h, y_old, t) -> np.ndarray:
    """The step's 4th-order continuous extension at ``t`` (per case), as scipy's RkDenseOutput."""
    x = (t - t_old) / h
    y = Q[3] * x
    for j in (2, 1, 0):  # Horner: h (Q0 x + Q1 x^2 + Q2 x^3 + Q3 x^4)
        y = (y + Q[j]) * x
    return y_old + h * y


def find_roots(
    g: Callable[[np.ndarray, np.ndarray], np.ndarray], Q, t_old, h, y_old, g_old, g_new
) -> np.ndarray:
    """Where ``g(t, dense(t))`` crosses zero in each case's step, to 4 machine epsilons.

    ``g_old`` and ``g_new`` are ``g`` at the step's ends and bracket a root (or touch zero).
    The Illinois variant of regula falsi converges superlinearly; each trial point is kept at
    least half a tolerance inside the bracket (as Brent's method does), so once the iterate has
    converged the next evaluation closes the bracket from the far side. Typically 3
    evaluations (2 to 5 over the shipped sweeps, counted on 2026-12-16); should it take
    30, bisection finishes the job.
    """
    lo, hi = t_old.astype(float), t_old + h
    g_lo, g_hi = g_old.astype(float), g_new.astype(float)
    tol = 4 * EPS * np.maximum(np.abs(hi), 1.0)
    root = np.where(g_hi == 0, hi, np.where(g_lo == 0, lo, np.nan))
    todo = np.flatnonzero(np.isnan(root))
    kept = np.zeros(lo.size, dtype=np.int8)  # the end kept last time: +1 hi, -1 lo
    for iteration in range(200):
        if not todo.size:
            break
        a, b, ga, gb = lo[todo], hi[todo], g_lo[todo], g_hi[todo]
        if iteration < 30:
            mid = a - ga * (b - a) / (gb - ga)
            mid = np.where(np.isfinite(mid), mid, 0.5 * (a + b))
            margin = np.minimum(0.5 * tol[todo], 0.25 * (b - a))
            mid = np.clip(mid, a + margin, b - margin)
        else:
            mid = 0.5 * (a + b)
        g_mid = g(mid, dense(Q[:, :, todo], t_old[todo], h[todo], y_old[:, todo], mid))
        left = np.sign(g_mid) == np.sign(ga)  # the root lies in [mid, b]: mid replaces lo
        # Illinois: when one end is kept twice running, halve its value.
        gb = np.where(left & (kept[todo] == 1), 0.5 * gb, gb)
        ga = np.where(~left & (kept[todo] == -1), 0.5 * ga, ga)
        lo[todo], g_lo[todo] = np.where(left, mid, a), np.where(left, g_mid, ga)
        hi[todo], g_hi[todo] = np.where(left, b, mid), np.where(left, gb, g_mid)
        kept[todo] = np.where(left, 1, -1)
        done = (g_mid == 0) | (hi[todo] - lo[todo] <= tol[todo])
        root[todo[done]] = np.where(g_mid[done] == 0, mid[done], 0.5 * (lo[todo[done]] + hi[todo[done]]))
        todo = todo[~done]
    return np.where(np.isnan(root), 0.5 * (lo + hi), root)


class Outcomes:
    """Per-case results of a batch, filled in as cases end."""

    def __init__(self, n_states: int, n: int, events: Sequence[Event]):
        self.status = np.zeros(n, dtype=int)
        self.messages: list[str | None] = [None] * n
        self.t_end = np.full(n, np.nan)
        self.final = np.full((n_states, n), np.nan)
        self.nfev = np.zeros(n, dtype=int)
        self.n_steps = np.zeros(n, dtype=int)
        self.hits: dict[str, list] = {e.name: [] for e in events}


class Batch(Outcomes):
    """The cases still running, advanced together one step (of each case's own size) at a time.

    Arrays of the active set run in step: ``idx`` (global case numbers), ``t``, ``y``, ``f``
    (derivative at ``t``), ``h_abs`` (next step size), ``rejected`` (the current step was
    rejected once: scipy then forbids growth), ``g`` (event functions at ``t``), ``stop`` (the
    column of ``stops`` holding the case's next switching time or its end), and ``evaluations``
    and ``steps``, each case's counts so far (copied to ``nfev`` and ``n_steps`` as it leaves).
    ``attempts`` counts the calls of :meth:`step`: no case has taken more steps. ``overran``
    says whether the wall-clock limit stopped cases (:func:`flightsim.integrate.batch._guard`).
    """

    def __init__(self, rhs, params, events, settings, stops, ends):
        self.rhs, self.params, self.events = rhs, params, list(events)
        self.terminal = [k for k, e in enumerate(self.events) if e.terminal]
        directions = np.array([float(e.direction) for e in self.events]).reshape(-1, 1)
        self.upward, self.downward = directions >= 0, directions <= 0  # 0: both ways
        self.pending: list[tuple] = []  # crossings waiting for their roots (see settle)
        self.n_pending = 0
        self.ends = ends
        self.bounds = np.minimum(stops, ends[:, None])  # where each stretch ends: a switch, or the end
        self.left = np.isfinite(stops)  # the stretch ends at a switching time: met from the left
        self.left[:, -1] = False
        self.rtol, self.atol = settings.rtol, settings.atol
        self.max_step = settings.max_step or math.inf
        self.overran = False

    # -- right-hand side, limited to a subset ``j`` of the active cases ---------------------
    def _fun(self, j: np.ndarray | None = None) -> Callable:
        """The right-hand side of active cases ``j`` (all when None), t taken from the left at a switch.

        All cases' is kept until the active set or a case's segment changes (:meth:`_changed`);
        a right-hand side with ``bind`` (:class:`flightsim.models.Ode`) is bound to their
        parameters then.
        """
        if j is None and self._all_fun is not None:
            return self._all_fun
        stop = self.stop if j is None else self.stop[j]
        cases = self.idx if j is None else self.idx[j]
        p = self.p if j is None else take(self.p, j, self.idx.size)
        bound = self.bounds[cases, stop]
        switching = self.left[cases, stop]
        rhs = self.rhs
        # A functools.wraps wrapper inherits ``bind`` with the rest of the __dict__: not its own.
        bind = None if hasattr(rhs, "__wrapped__") else getattr(rhs, "bind", None)
        if bind is not None:
            f = bind(p)
        else:

            def f(t, y):
                return rhs(t, y, p)

        if not switching.any():
            fun = f
        else:
            segment_end = np.where(switching, bound, np.inf)
            left_of_end = np.nextafter(segment_end, -np.inf)

            def fun(t, y):
                return f(np.where(t < segment_end, t, left_of_end), y)

        if j is None:
            self._all_fun = fun
        return fun

    def _bound(self) -> np.ndarray:
        """Each active case's next switching time or end (kept until :meth:`_changed`)."""
        if self._all_bound is None:
            self._all_bound = self.bounds[self.idx, self.stop]
        return self._all_bound

    def _changed(self) -> None:
        """Forget what :meth:`_fun` and :meth:`_bound` keep: the active set or a segment changed."""
        self._all_fun = self._all_bound = None

    def fraction_done(self) -> float:
        """Share of the batch's simulated time covered so far (finished cases count whole)."""
        span = self.ends[self.idx] - self.t0
        remaining = np.sum((self.ends[self.idx] - self.t) / np.where(span > 0, span, 1.0))
        return 1.0 - remaining / self.ends.size

    def _restart(self, j: np.ndarray) -> None:
        """Start (or restart after a switching time) cases ``j``: fresh derivative and first step."""
        self._changed()
        cases = self.idx[j]
        p = take(self.p, j, self.idx.size)
        self.evaluations[j] += 2  # this derivative and one more inside initial_step
        self.f[:, j] = self.rhs(self.t[j], self.y[:, j], p)  # right of the switch
        bound = self.bounds[cases, self.stop[j]]
        self.h_abs[j] = initial_step(
            self._fun(j), self.t[j], self.y[:, j], self.f[:, j], bound, self.max_step, self.rtol, self.atol
        )
        self.rejected[j] = False

    def start(self, t0: float, y0: np.ndarray) -> None:
        n_states, n = y0.shape
        Outcomes.__init__(self, n_states, n, self.events)
        self.idx = np.arange(n)
        self.t0 = float(t0)
        self.p = self.params
        self.t, self.y = np.full(n, float(t0)), y0.copy()
        self.f, self.h_abs = np.empty_like(y0), np.empty(n)
        self.rejected, self.stop = np.zeros(n, dtype=bool), np.zeros(n, dtype=int)
        self.evaluations, self.steps = np.zeros(n, dtype=int), np.zeros(n, dtype=int)
        self.attempts = 0
        self._changed()
        with np.errstate(all="ignore"):
            self._restart(np.arange(n))
            self.g = self._events_at(self.t, self.y, slice(None))
        bad = ~(np.isfinite(self.f).all(axis=0) & np.isfinite(self.h_abs))
        if bad.any():
            self._fail(np.flatnonzero(bad), "the derivative is not finite at the initial state")
            self._retire(bad)

    def _events_at(self, t, y, j) -> np.ndarray:
        p = self.p if isinstance(j, slice) else take(self.p, j, self.idx.size)
        g = np.empty((len(self.events), t.size))
        for k, event in enumerate(self.events):
            g[k] = event.function(t, y, p)  # a scalar or one value per case, broadcast
        return g

    def _fail(self, j: np.ndarray, why: str) -> None:
        for k in j:
            case = self.idx[k]
            self.status[case] = -1
            self.messages[case] = f"the integration failed at t = {self.t[k]:.6g} s: {why}."

    def _retire(self, ended: np.ndarray) -> None:
        """Drop the ``ended`` cases from the active set; the last one out settles the events."""
        leaving = self.idx[ended]
        self.nfev[leaving], self.n_steps[leaving] = self.evaluations[ended], self.steps[ended]
        keep = ~ended
        self.p = take(self.params, self.idx[keep], self.ends.size)
        self.idx, self.t, self.h_abs = self.idx[keep], self.t[keep], self.h_abs[keep]
        self.rejected, self.stop = self.rejected[keep], self.stop[keep]
        self.evaluations, self.steps = self.evaluations[keep], self.steps[keep]
        # compress, not [:, keep]: a third of the cost, and a batch retires cases hundreds of times
        self.y, self.f, self.g = (a.compress(keep, axis=1) for a in (self.y, self.f, self.g))
        self._changed()
        if not self.idx.size:
            self.settle()

    def step(self) -> None:
        """One attempt for every active case (scipy's RK45 `_step_impl`, case by case).

        The usual step takes the short way past each rare condition: every stage and new state
        finite, no case near the step limit, no event crossed.
        """
        with np.errstate(all="ignore"):
            t, y = self.t, self.y
            # scipy's 10 * |nextafter(t, inf) - t|: the spacing of t, where no time is negative
            min_step = 10 * (np.spacing(t) if self.t0 >= 0 else np.abs(np.nextafter(t, np.inf) - t))
            fresh = ~self.rejected
            h_abs = self.h_abs
            if self.max_step < math.inf:
                h_abs = np.where(fresh & (h_abs > self.max_step), self.max_step, h_abs)
            h_abs = np.where(fresh & (h_abs < min_step), min_step, h_abs)
            bound = self._bound()
            t_new = np.minimum(t + h_abs, bound)
            h = t_new - t  # >= 0: every end is at or after t0 (batch._windows)
            y_new, K, err = attempt(self._fun(), t, y, self.f, h)
            self.evaluations += N_STAGES
            self.attempts += 1
            error_norm = rms(err / (self.atol + np.maximum(np.abs(y), np.abs(y_new)) * self.rtol))
            finite = np.True_  # the usual step: one test of the whole batch, not one of each case
            if not (np.isfinite(K).all() and np.isfinite(y_new).all()):
                finite = np.isfinite(K).all(axis=(0, 1)) & np.isfinite(y_new).all(axis=0)
            accepted = finite & (error_norm < 1)
            self.h_abs = h * step_factor(error_norm, self.rejected)
            collapsed = finite & ~accepted & (self.h_abs < min_step)
            self.rejected = ~accepted
            too_long = np.False_  # no case can have taken more steps than the batch's attempts
            if self.attempts >= MAX_EVALUATIONS // 6:
                too_long = self.steps >= MAX_EVALUATIONS // 6
            ended = ~finite | collapsed | too_long
            if ended.any():
                self._fail(np.flatnonzero(~finite), "the state or its derivative became non-finite")
                self._fail(np.flatnonzero(collapsed), "the step size collapsed (stiff or singular?)")
                self._fail(np.flatnonzero(too_long), f"took more than {MAX_EVALUATIONS:,} evaluations")

            # Accepted steps move on (masks, not index copies: nearly every case is accepted).
            self.steps += accepted
            self.t = np.where(accepted, t_new, t)
            self.y = np.where(accepted, y_new, y)
            self.f = np.where(accepted, K[-1], self.f)
            stopped = self._locate_events(accepted, t, y, h, K)

            reached = accepted & (t_new >= bound)
            if reached.any():  # at the end, or at a switching time
                if stopped is not None:
                    reached &= ~stopped
                at_end = reached & (bound >= self.ends[self.idx])
                self.t_end[self.idx[at_end]] = self.t[at_end]
                self.final[:, self.idx[at_end]] = self.y[:, at_end]
                ended |= at_end
                switch = np.flatnonzero(reached & ~at_end)
                if switch.size:
                    self.stop[switch] += 1
                    self._restart(switch)
        if stopped is not None:
            ended |= stopped
        if ended.any():
            self._retire(ended)

    def _locate_events(self, accepted, t_old, y_old, h, K) -> np.ndarray | None:
        """Note the crossings inside the accepted steps; True where a terminal one ends the case
        (None where no case crossed an event in a direction it counts).

        scipy's rules: a crossing counts when ``g`` goes from <= 0 to >= 0 (up) or the reverse
        (down) as ``direction`` asks; roots lie on the step's dense output; crossings after a
        terminal one are dropped. Whether a terminal event ends the case needs no root, so the
        roots wait (with each step's interpolant) to be found many steps' at once by
        :meth:`settle`: a root-finding pass costs the interpreter about the same for one case as
        for thousands, and a small batch would otherwise pay one for nearly every step.
        """
        if not self.events:
            return None
        # A rejected case is where it was: its g_new is its g_old, bit for bit.
        g_old = self.g
        self.g = g_new = self._events_at(self.t, self.y, slice(None))
        if (g_old * g_new > 0).all():  # most steps: no sign changes, no zeros (a NaN goes on)
            return None
        up = (g_old <= 0) & (g_new >= 0)
        down = (g_old >= 0) & (g_new <= 0)
        cross = accepted & ((up & self.upward) | (down & self.downward))  # as each event's direction asks
        (c,) = cross.any(axis=0).nonzero()
        if not c.size:
            return None
        # Only the few cases with a crossing in this step are interpolated (take: a third of the
        # cost of fancy indexing along the last axis).
        cross = cross.take(c, axis=1)
        noted = (self.idx[c], interpolant(K.take(c, axis=2)), t_old[c], h[c], y_old.take(c, axis=1))
        self.pending.append((*noted, g_old.take(c, axis=1), g_new.take(c, axis=1), cross))
        self.n_pending += c.size
        stopped = np.zeros(accepted.size, dtype=bool)
        if self.terminal:
            stopped[c] = cross[self.terminal].any(axis=0)
        if self.n_pending >= PENDING_CROSSINGS:
            self.settle()
        return stopped

    def settle(self) -> None:
        """Find the roots of the crossings noted since the last call and record the events' hits,
        and the end of the cases a terminal one stopped.

        Every case's roots are its own (:func:`find_roots` works case by case), so they do not
        depend on which steps are settled together.
        """
        if not self.pending:
            return
        parts = [np.concatenate(part, axis=-1) for part in zip(*self.pending, strict=True)]
        self.pending, self.n_pending = [], 0
        cases, Q, t_old, h, y_old, g_old, g_new, cross = parts
        p = take(self.params, cases, self.ends.size)
        roots = np.full(g_new.shape, np.nan)
        for k, event in enumerate(self.events):
            j = np.flatnonzero(cross[k])
            if j.size:
                p_j = take(p, j, cases.size)
                roots[k, j] = find_roots(
                    lambda t, y, e=event, p=p_j: e.function(t, y, p),
                    Q[:, :, j],
                    t_old[j],
                    h[j],
                    y_old[:, j],
                    g_old[k, j],
                    g_new[k, j],
                )
        stop_at = np.full(cases.size, np.inf)
        if self.terminal:
            stop_at = np.fmin.reduce(
                np.where(np.isnan(roots[self.terminal]), np.inf, roots[self.terminal]), axis=0
            )
        for k, event in enumerate(self.events):
            j = np.flatnonzero(roots[k] <= stop_at)
            if j.size:
                y_j = dense(Q[:, :, j], t_old[j], h[j], y_old[:, j], roots[k, j])
                self.hits[event.name].append((cases[j], roots[k, j], y_j))
                ends_here = roots[k, j] == stop_at[j]
                ended = cases[j[ends_here]]
                self.status[ended], self.t_end[ended] = 1, roots[k, j[ends_here]]
                self.final[:, ended] = y_j[:, ends_here]
