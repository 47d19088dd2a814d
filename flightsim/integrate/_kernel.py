"""The compiled kernel's functions in plain Python: scipy's RK45 for one case, rule for rule.

:func:`flightsim.integrate.compiled.kernel` compiles these with numba around a model's ``rhs``
and ``events`` (its globals here are placeholders); nothing here imports numba. Each function
names the scipy code it transcribes (``scipy/integrate/_ivp/rk.py``, ``common.py``, ``ivp.py``
and ``scipy/optimize/Zeros/brentq.c``). Arrays are one case's: ``y`` of shape ``(n_states,)``,
``K`` the stages ``(7, n_states)``, ``Q`` the dense output's coefficients ``(n_states, 4)``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import RK45

from flightsim.integrate.results import LARGE

A, B, C, E, P = (np.ascontiguousarray(m, dtype=float) for m in (RK45.A, RK45.B, RK45.C, RK45.E, RK45.P))
N_STAGES = RK45.n_stages
WEIGHTS = np.zeros((N_STAGES + 2, N_STAGES + 1))
"""The stage sums' weights by row: ``A``'s rows, then ``B``, then ``E`` (one table: no views)."""
WEIGHTS[: A.shape[0], : A.shape[1]], WEIGHTS[N_STAGES, :N_STAGES], WEIGHTS[N_STAGES + 1] = A, B, E
B_ROW, E_ROW = N_STAGES, N_STAGES + 1
ERROR_EXPONENT = -1 / (RK45.error_estimator_order + 1)
INITIAL_EXPONENT = 1 / (RK45.error_estimator_order + 1)
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0
ROOT_TOL = 4 * float(np.finfo(float).eps)
"""``xtol`` and ``rtol`` of scipy's ``solve_event_equation``."""
ROOT_ITERATIONS = 100
"""``brentq``'s default ``maxiter``."""

START, NON_FINITE, OVERFLOW, COLLAPSED, EVALUATIONS = 1, 2, 3, 4, 5
"""Why a case failed (worded by :data:`flightsim.integrate.compiled.WHY`)."""

COMPILED = (
    "stage_sum",
    "rms_sum",
    "sane",
    "sane_step",
    "initial_step",
    "attempt",
    "error_norm",
    "step",
    "steps",
    "interpolant",
    "dense",
    "event_value",
    "brentq",
    "append",
    "crosses",
    "any_crosses",
    "locate",
    "fly",
    "run_cases",
)
"""The functions compiled per model, each seeing the model's ``rhs`` and ``events``."""
INLINED = (
    "stage_sum",
    "rms_sum",
    "sane",
    "sane_step",
    "attempt",
    "error_norm",
    "step",
    "interpolant",
    "dense",
    "event_value",
    "crosses",
    "any_crosses",
)
"""Those compiled into their callers (a call between compiled functions costs reference counts)."""
UNCOUNTED = ("steps",)
"""Those compiled without numba's reference counts (they allocate nothing; see :func:`steps`)."""


def rhs(t, y, p, dydt):  # pragma: no cover - replaced by the model's
    raise NotImplementedError


def no_events(t, y, p, g):
    """The events of a model that has none."""


events = no_events


def fma(a, b, c):  # pragma: no cover - replaced by LLVM's fused multiply-add
    """``a * b + c`` rounded once (compiled: ``llvm.fma.f64``)."""
    raise NotImplementedError


def stage_sum(K, row, count, i):
    """``sum(K[j, i] * w[j] for j < count)`` with ``w = WEIGHTS[row]``, rounded as entry ``i``
    of ``np.dot(K[:count].T, w)`` is rounded.

    scipy forms its stage sums with ``np.dot``, which hands them to OpenBLAS's ``dgemv_n``
    kernel; summed in another order, a case's steps drift from its ``solve_ivp`` run's by
    rounding, and its step-size controller carries the drift on. For rows in blocks of four
    states the x86-64 FMA kernel sums each block of four columns as ``((w1 K1 + w0 K0) + w2 K2)
    + w3 K3`` (each ``+`` fused with its product), a pair as ``w1 K1 + w0 K0`` (fused), a single
    column plainly, and adds the blocks; the remaining rows are one fused chain (fewer than four
    states take another path of OpenBLAS's: their steps agree to rounding only). One state at a
    time, in scalar code: vector loads of a stage just stored state by state would wait for the
    stores (no store forwarding), which cost more than four states gain.
    """
    n = K.shape[1]
    total = 0.0
    if i >= n - n % 4:  # the rows after the last block of four
        for j in range(count):
            total = fma(K[j, i], WEIGHTS[row, j], total)
        return total
    j = 0
    while count - j >= 4:
        part = fma(K[j, i], WEIGHTS[row, j], K[j + 1, i] * WEIGHTS[row, j + 1])
        part = fma(K[j + 2, i], WEIGHTS[row, j + 2], part)
        total = total + fma(K[j + 3, i], WEIGHTS[row, j + 3], part)
        j += 4
    if count - j >= 2:
        total = total + fma(K[j, i], WEIGHTS[row, j], K[j + 1, i] * WEIGHTS[row, j + 1])
        j += 2
    if count - j == 1:
        total = total + K[j, i] * WEIGHTS[row, j]
    return total


def rms_sum(x, scale):
    """scipy's ``norm(x / scale)``: ``sqrt(v . v) / sqrt(n)``, the dot product as OpenBLAS's
    ``ddot`` forms it below 16 states (one fused chain)."""
    total = 0.0
    for i in range(x.size):
        ratio = x[i] / scale[i]
        total = fma(ratio, ratio, total)
    return math.sqrt(total) / x.size**0.5


def sane(v):
    """0 when every entry of ``v`` is finite and at most LARGE; else the failure code."""
    for i in range(v.size):
        if not math.isfinite(v[i]):
            return NON_FINITE
        if abs(v[i]) > LARGE:
            return OVERFLOW
    return 0


def sane_step(K, code):
    """:func:`sane` of the new stages ``K[1:]`` and the new state together, ``code`` the state's."""
    for s in range(1, K.shape[0]):
        for i in range(K.shape[1]):
            if not abs(K[s, i]) <= LARGE:  # one test for the common case: neither fault
                if not math.isfinite(K[s, i]):
                    return NON_FINITE
                code = max(code, OVERFLOW)
    return code


def initial_step(t0, y0, f0, t_bound, max_step, rtol, atol, p, scale, y1, f1):
    """``common.select_initial_step`` (Hairer, Nørsett & Wanner, II.4), forward in time."""
    interval = abs(t_bound - t0)
    if interval == 0.0:
        return 0.0
    for i in range(y0.size):
        scale[i] = atol + abs(y0[i]) * rtol
    d0, d1 = rms_sum(y0, scale), rms_sum(f0, scale)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, interval)
    for i in range(y0.size):
        y1[i] = y0[i] + h0 * f0[i]
    rhs(t0 + h0, y1, p, f1)
    for i in range(y0.size):
        f1[i] = f1[i] - f0[i]
    d2 = rms_sum(f1, scale) / h0
    small = d1 <= 1e-15 and d2 <= 1e-15
    h1 = max(1e-6, h0 * 1e-3) if small else (0.01 / max(d1, d2)) ** INITIAL_EXPONENT
    return min(100 * h0, h1, interval, max_step)


def attempt(t, y, f, h, p, K, y_new, work):
    """``rk.rk_step``: the stages into ``K`` (``K[6]`` the derivative at ``t + h``), ``y_new``
    -> :func:`sane` of ``y_new``, found in the loop that forms it (which the search for the
    first bad entry keeps the compiler from vectorising: see :func:`stage_sum`)."""
    n = y.size
    for i in range(n):
        K[0, i] = f[i]
    for s in range(1, N_STAGES):
        for i in range(n):
            work[i] = y[i] + stage_sum(K, s, s, i) * h
        rhs(t + C[s] * h, work, p, K[s])
    code = 0
    for i in range(n):
        y_new[i] = value = y[i] + h * stage_sum(K, B_ROW, N_STAGES, i)
        if code == 0 and not abs(value) <= LARGE:
            code = OVERFLOW if math.isfinite(value) else NON_FINITE
    rhs(t + h, y_new, p, K[N_STAGES])
    return code


def error_norm(K, h, y, y_new, rtol, atol):
    """``RK45._estimate_error_norm``: RMS of ``h K^T E`` over ``atol + max(|y|, |y_new|) rtol``
    (as :func:`rms_sum`, in one loop: its running sum keeps the compiler from vectorising the
    loads of ``K[6]``, stored a moment ago)."""
    n = y.size
    total = 0.0
    for i in range(n):
        ratio = (stage_sum(K, E_ROW, N_STAGES + 1, i) * h) / (atol + max(abs(y[i]), abs(y_new[i])) * rtol)
        total = fma(ratio, ratio, total)
    return math.sqrt(total) / n**0.5


def step(t, y, f, h_abs, t_bound, max_step, rtol, atol, p, K, y_new, work, budget):
    """``RK45._step_impl``: attempts until one is accepted -> (code, t_new, next h_abs, evaluations).

    ``budget`` is the evaluations left to the case; a nonzero code is a failure.
    """
    min_step = 10 * abs(np.nextafter(t, np.inf) - t)
    if h_abs > max_step:
        h_abs = max_step
    elif h_abs < min_step:
        h_abs = min_step
    rejected = False
    evaluations = 0
    while True:
        if h_abs < min_step:
            return COLLAPSED, t, h_abs, evaluations
        t_new = t + h_abs
        if t_new - t_bound > 0:
            t_new = t_bound
        h = t_new - t
        h_abs = abs(h)
        code = sane_step(K, attempt(t, y, f, h, p, K, y_new, work))
        evaluations += N_STAGES
        if code == 0 and evaluations > budget:
            code = EVALUATIONS
        norm = error_norm(K, h, y, y_new, rtol, atol)
        if code == 0 and not math.isfinite(norm):
            code = NON_FINITE
        if code:
            return code, t, h_abs, evaluations
        if norm < 1:
            factor = MAX_FACTOR if norm == 0 else min(MAX_FACTOR, SAFETY * norm**ERROR_EXPONENT)
            if rejected:
                factor = min(1.0, factor)
            return 0, t_new, h_abs * factor, evaluations
        h_abs *= max(MIN_FACTOR, SAFETY * norm**ERROR_EXPONENT)
        rejected = True


def steps(t, h_abs, nfev, n_steps, t_bound, max_step, rtol, atol, budget, p, K, V, G, direction, times):
    """:func:`step` after step from ``t`` until ``t_bound``, a failure or a step in which an event
    crosses -> ``(code, t_old, t, h_abs, nfev, n_steps, crossed)``, as :func:`fly` counts them.

    ``V`` holds the case's vectors by row (``y``, ``f``, ``y_new``, ``y_old``, work), ``G``'s
    first two rows the events at the last step and at the new one. Compiled without numba's
    reference counts (it allocates nothing, so that row views cost nothing): numba counts every
    array handed to an inlined function with an atomic add, a third of the step's time when
    :func:`fly` ran this loop itself (docs/benchmarks.md).
    """
    y, f, y_new, y_old, work = V[0], V[1], V[2], V[3], V[4]
    g, g_new = G[0], G[1]
    t_old = t
    while t < t_bound:
        code, t_new, h_abs, evaluations = step(
            t, y, f, h_abs, t_bound, max_step, rtol, atol, p, K, y_new, work, budget - nfev
        )
        nfev += evaluations
        if code:
            return code, t_old, t, h_abs, nfev, n_steps, False
        t_old, t = t, t_new
        for i in range(y.size):  # loops: numba's slice copies cost more than the four numbers
            y_old[i], y[i], f[i] = y[i], y_new[i], K[N_STAGES, i]
        if n_steps < times.size:
            times[n_steps] = t
        n_steps += 1
        if g.size:
            events(t, y, p, g_new)
            if any_crosses(g, g_new, direction):
                return 0, t_old, t, h_abs, nfev, n_steps, True
    return 0, t_old, t, h_abs, nfev, n_steps, False


def interpolant(K, Q):
    """``RK45._dense_output_impl``: ``Q = K^T P``."""
    for i in range(K.shape[1]):
        for j in range(P.shape[1]):
            acc = 0.0
            for k in range(K.shape[0]):
                acc += K[k, i] * P[k, j]
            Q[i, j] = acc
    return Q


def dense(t, t_old, h, y_old, Q, out):
    """``RkDenseOutput._call_impl`` at one time: ``y_old + h Q [x, x^2, x^3, x^4]``."""
    x = (t - t_old) / h
    x2 = x * x
    x3 = x2 * x
    x4 = x3 * x
    for i in range(y_old.size):
        out[i] = h * (Q[i, 0] * x + Q[i, 1] * x2 + Q[i, 2] * x3 + Q[i, 3] * x4) + y_old[i]


def event_value(k, t, t_old, h, y_old, Q, p, y_at, g_at):
    """Event ``k`` on the dense output at ``t``."""
    dense(t, t_old, h, y_old, Q, y_at)
    events(t, y_at, p, g_at)
    return g_at[k]


def brentq(k, xa, xb, t_old, h, y_old, Q, p, y_at, g_at):
    """scipy's ``brentq`` (``Zeros/brentq.c``) on event ``k`` of the dense output in ``[xa, xb]``."""
    xpre, xcur = xa, xb
    xblk, fblk, spre, scur = 0.0, 0.0, 0.0, 0.0
    fpre = event_value(k, xpre, t_old, h, y_old, Q, p, y_at, g_at)
    fcur = event_value(k, xcur, t_old, h, y_old, Q, p, y_at, g_at)
    if fpre == 0:
        return xpre
    if fcur == 0:
        return xcur
    for _ in range(ROOT_ITERATIONS):
        if fpre != 0 and fcur != 0 and (math.copysign(1.0, fpre) != math.copysign(1.0, fcur)):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (ROOT_TOL + ROOT_TOL * abs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        if fcur == 0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:  # interpolate
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:  # extrapolate
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):  # good short step
                spre, scur = scur, stry
            else:
                spre, scur = sbis, sbis
        else:
            spre, scur = sbis, sbis
        xpre, fpre = xcur, fcur
        xcur += scur if abs(scur) > delta else (delta if sbis > 0 else -delta)
        fcur = event_value(k, xcur, t_old, h, y_old, Q, p, y_at, g_at)
    return xcur


def append(hits, count, case, k, t, y):
    """Row ``case, k, t, y...`` at ``count`` of ``hits``, grown when full -> (hits, count + 1)."""
    if count == hits.shape[0]:
        grown = np.empty((2 * hits.shape[0] + 4, hits.shape[1]))
        grown[:count] = hits[:count]
        hits = grown
    hits[count, 0], hits[count, 1], hits[count, 2] = case, k, t
    hits[count, 3:] = y
    return hits, count + 1


def crosses(g, g_new, direction, k):
    """``ivp.find_active_events`` for event ``k``: whether it crosses from ``g`` to ``g_new``."""
    up = g[k] <= 0 and g_new[k] >= 0
    down = g[k] >= 0 and g_new[k] <= 0
    return (up and direction[k] > 0) or (down and direction[k] < 0) or ((up or down) and direction[k] == 0)


def any_crosses(g, g_new, direction):
    """Whether any event crosses; ``g`` becomes ``g_new`` when none does (the common step)."""
    for k in range(g.size):
        if crosses(g, g_new, direction, k):
            return True
    for k in range(g.size):
        g[k] = g_new[k]
    return False


def locate(case, t_old, t, y_old, K, Q, G, p, direction, terminal, hits, count, order, y_at):
    """``ivp.handle_events`` after a step from ``t_old`` to ``t`` in which an event crosses.

    Records the crossings (up to and including the first terminal one, in time order) in
    ``hits``; ``G``'s rows are the events at ``t_old`` (``g``), which become those at ``t``
    (``g_new``), then work space, as ``order`` and ``y_at`` are. Returns ``(terminal time or
    inf, hits, count)``.
    """
    g, g_new, g_at, roots = G[0], G[1], G[2], G[3]
    m = g.size
    active = 0
    for k in range(m):
        if crosses(g, g_new, direction, k):
            order[active] = k
            active += 1
    for k in range(m):
        g[k] = g_new[k]
    interpolant(K, Q)
    h = t - t_old
    for a in range(active):
        roots[a] = brentq(order[a], t_old, t, t_old, h, y_old, Q, p, y_at, g_at)
    last, stop, ends = active, np.inf, False
    for a in range(active):
        ends = ends or terminal[order[a]]
    if ends:
        for a in range(1, active):  # np.argsort of so few roots: a stable insertion sort
            b = a
            while b > 0 and roots[b] < roots[b - 1]:
                roots[b], roots[b - 1] = roots[b - 1], roots[b]
                order[b], order[b - 1] = order[b - 1], order[b]
                b -= 1
        last = 1
        while not terminal[order[last - 1]]:
            last += 1
        stop = roots[last - 1]
    for a in range(last):
        dense(roots[a], t_old, h, y_old, Q, y_at)
        hits, count = append(hits, count, case, order[a], roots[a], y_at)
    return stop, hits, count


def fly(
    case, y0, p, t0, t_bound, rtol, atol, max_step, direction, terminal, budget, y_out, times, hits, count
):
    """One case from ``t0`` to ``t_bound`` or a terminal event: ``solve_ivp``'s loop.

    The final state goes to ``y_out``, the time of accepted step ``i`` to ``times[i]`` (while
    ``times`` lasts). Returns ``(status, code, t_end, nfev, n_steps, hits, count)``: status 0
    at ``t_bound``, 1 at a terminal event, -1 failed (``code`` says why, ``t_end`` where).
    """
    n, m = y0.size, direction.size
    K, Q, V, G = np.empty((N_STAGES + 1, n)), np.empty((n, P.shape[1])), np.empty((5, n)), np.empty((4, m))
    y, f, y_new, y_old, work = V[0], V[1], V[2], V[3], V[4]
    g, order, y_at = G[0], np.empty(m, dtype=np.int64), np.empty(n)
    y[:] = y0
    t = t0
    rhs(t, y, p, f)
    h_abs = initial_step(t, y, f, t_bound, max_step, rtol, atol, p, work, y_new, K[1])
    nfev, n_steps = 2, 0
    code = sane(f)
    if code == NON_FINITE or not math.isfinite(h_abs):
        code = START
    events(t, y, p, g)
    while code == 0 and t < t_bound:
        code, t_old, t, h_abs, nfev, n_steps, crossed = steps(
            t, h_abs, nfev, n_steps, t_bound, max_step, rtol, atol, budget, p, K, V, G, direction, times
        )
        if crossed:
            stop, hits, count = locate(
                case, t_old, t, y_old, K, Q, G, p, direction, terminal, hits, count, order, y_at
            )
            if stop < np.inf:
                dense(stop, t_old, t - t_old, y_old, Q, y_out)
                return 1, 0, stop, nfev, n_steps, hits, count
    y_out[:] = y
    return (-1 if code else 0), code, t, nfev, n_steps, hits, count


def run_cases(y0, p, t0, ends, rtol, atol, max_step, direction, terminal, budget):
    """:func:`fly` for every row of ``y0`` (states) and ``p`` (parameters), ends ``ends``.

    Returns per-case ``status, code, t_end, final (n, n_states), nfev, n_steps`` and the hits
    (rows ``case, event, t, y...``) with their count. ``budget`` holds each case's evaluations
    left.
    """
    n, n_states = y0.shape
    status, code = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    t_end, final = np.empty(n), np.empty((n, n_states))
    nfev, n_steps = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    hits, count = np.empty((2 * n + 4, 3 + n_states)), 0
    times = np.empty(0)
    for i in range(n):
        status[i], code[i], t_end[i], nfev[i], n_steps[i], hits, count = fly(
            i,
            y0[i],
            p[i],
            t0,
            ends[i],
            rtol,
            atol,
            max_step,
            direction,
            terminal,
            budget[i],
            final[i],
            times,
            hits,
            count,
        )
    return status, code, t_end, final, nfev, n_steps, hits, count
