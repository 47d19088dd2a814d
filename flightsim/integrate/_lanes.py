"""The compiled kernel's cases in lockstep lanes: :func:`_kernel.run_cases`, ``LANES`` cases at a time.

Each lane flies a case of its own (its own ``t``, ``h``, rejections, evaluations and budget);
each round of :func:`lane_attempts` makes one attempt in every lane, so that the stages' sums, the
model's ``rhs``, the error norm and the controller of the lanes are loops over the lane axis,
innermost (arrays ``[..., lane]``), which the compiler turns into vector instructions: the lanes'
chains of dependent operations overlap where one case's cannot. The arithmetic of a lane is that
of :func:`_kernel.step`, operation for operation in the same order (sums, products, fused
multiply-adds, square roots and divisions round the same in a vector as alone; ``pow`` and
``nextafter`` stay the same scalar calls), so a case's results are those of
:func:`_kernel.run_cases` to the last bit (``tests/integrate/test_lanes.py``). What is rare goes
through the scalar code: a case's start (:func:`_kernel.initial_step`), a step in which an event
crosses (:func:`_kernel.locate`), the exact code of a failure; a lane whose case ends takes the
next case. The model's ``rhs`` and ``events`` are called on a lane's column of ``[state, lane]``
arrays (views: :func:`lane_attempts` is compiled without reference counts).

Like :mod:`flightsim.integrate._kernel`, plain Python compiled by
:func:`flightsim.integrate.compiled.kernel` around the model's functions; nothing here imports numba.
"""

from __future__ import annotations

import math

import numpy as np

from flightsim.integrate._kernel import (
    B_ROW,
    COLLAPSED,
    E_ROW,
    ERROR_EXPONENT,
    EVALUATIONS,
    MAX_FACTOR,
    MIN_FACTOR,
    N_STAGES,
    NON_FINITE,
    SAFETY,
    START,
    WEIGHTS,
    C,
    P,
    any_crosses,
    dense,
    events,
    fma,
    initial_step,
    locate,
    rhs,
    sane,
    sane_step,
)
from flightsim.integrate.results import LARGE

LANES = 8
"""Cases in lockstep: eight doubles fill an AVX-512 register (two AVX2 ones)."""
T, T_OLD, T_NEW, H, H_ABS, MIN_STEP, T_BOUND, NORM, POWER, SUM, ACC, TIME = range(12)
"""Rows of a lane set's floats ``S``: each lane's times, step, error norm and work space."""
N_FLOATS = 12
CASE, LIVE, REJECTED, EVALS, NFEV, NSTEPS, BUDGET, CODE, ACCEPTED, CROSSED, DONE = range(11)
"""Rows of its integers ``Z``: the case (-1: none), flags and counts."""
N_INTS = 11

COMPILED = ("lane_rhs", "lane_sum", "lane_stages", "lane_norm", "lane_control", "lane_round", "lane_attempts")
COMPILED += ("lane_start", "lane_fill", "lane_locate", "lane_end", "run_lanes")
INLINED = ("lane_rhs", "lane_sum", "lane_stages", "lane_norm", "lane_control", "lane_round", "lane_end")
UNCOUNTED = ("lane_attempts",)


def on_stack(a):  # pragma: no cover - replaced by a copy in the compiled caller's stack frame
    """A copy of ``a`` (lanes last), written back by :func:`copy_back`."""
    return a.copy()


def copy_back(a, copy):
    """``a[...] = copy``."""
    a[...] = copy


def lane_sum(K, row, count, i, total):
    """``total[c] = stage_sum(K[:, :, c], row, count, i)`` for every lane: the same operations."""
    n = K.shape[1]
    for c in range(LANES):
        total[c] = 0.0
    if i >= n - n % 4:
        for j in range(count):
            w = WEIGHTS[row, j]
            for c in range(LANES):
                total[c] = fma(K[j, i, c], w, total[c])
        return
    j = 0
    while count - j >= 4:
        w0, w1, w2, w3 = WEIGHTS[row, j], WEIGHTS[row, j + 1], WEIGHTS[row, j + 2], WEIGHTS[row, j + 3]
        for c in range(LANES):
            part = fma(K[j, i, c], w0, K[j + 1, i, c] * w1)
            part = fma(K[j + 2, i, c], w2, part)
            total[c] = total[c] + fma(K[j + 3, i, c], w3, part)
        j += 4
    if count - j >= 2:
        w0, w1 = WEIGHTS[row, j], WEIGHTS[row, j + 1]
        for c in range(LANES):
            total[c] = total[c] + fma(K[j, i, c], w0, K[j + 1, i, c] * w1)
        j += 2
    if count - j == 1:
        w0 = WEIGHTS[row, j]
        for c in range(LANES):
            total[c] = total[c] + K[j, i, c] * w0


def column(a, c):
    """``a[:, c]``."""
    return a[:, c]


def lane_rhs(t, Y, Pl, out):
    """The model's ``rhs`` in each lane, written out lane by lane (a loop over so large a body
    stays a loop, which the compiler does not turn into vector instructions)."""
    rhs(t[0], column(Y, 0), column(Pl, 0), column(out, 0))
    rhs(t[1], column(Y, 1), column(Pl, 1), column(out, 1))
    rhs(t[2], column(Y, 2), column(Pl, 2), column(out, 2))
    rhs(t[3], column(Y, 3), column(Pl, 3), column(out, 3))
    rhs(t[4], column(Y, 4), column(Pl, 4), column(out, 4))
    rhs(t[5], column(Y, 5), column(Pl, 5), column(out, 5))
    rhs(t[6], column(Y, 6), column(Pl, 6), column(out, 6))
    rhs(t[7], column(Y, 7), column(Pl, 7), column(out, 7))


def lane_stages(S, K, V, Pl):
    """:func:`_kernel.attempt` in every lane (``K[0]`` the lanes' ``f``); -> whether any lane's
    new state or stages hold an entry that is not finite or beyond LARGE (its code: scalar).
    The last stage, the derivative at the new state, is the loop's last round: one place where
    the model's ``rhs`` is compiled in (eight times, :func:`lane_rhs`), not two."""
    y, y_new, work = V[0], V[2], V[4]
    h, t, total, times, bad = S[H], S[T], S[SUM], S[TIME], S[ACC]
    n = y.shape[0]
    for c in range(LANES):
        bad[c] = 0.0
    for s in range(1, N_STAGES + 1):
        last = s == N_STAGES
        for i in range(n):
            if last:
                lane_sum(K, B_ROW, N_STAGES, i, total)
                for c in range(LANES):
                    y_new[i, c] = value = y[i, c] + h[c] * total[c]
                    bad[c] = max(bad[c], 0.0 if abs(value) <= LARGE else 1.0)
            else:
                lane_sum(K, s, s, i, total)
                for c in range(LANES):
                    work[i, c] = y[i, c] + total[c] * h[c]
        node = 1.0 if last else C[s]  # t + 1.0 h is t + h to the bit
        for c in range(LANES):
            times[c] = t[c] + node * h[c]
        lane_rhs(times, V[2 if last else 4], Pl, K[s])
    for s in range(1, N_STAGES + 1):
        for i in range(n):
            for c in range(LANES):
                bad[c] = max(bad[c], 0.0 if abs(K[s, i, c]) <= LARGE else 1.0)
    any_bad = 0.0
    for c in range(LANES):
        any_bad = max(any_bad, bad[c])
    return any_bad > 0.0


def lane_norm(S, K, V, rtol, atol):
    """:func:`_kernel.error_norm` of every lane into ``S[NORM]``."""
    y, y_new = V[0], V[2]
    h, total, acc, norm = S[H], S[SUM], S[ACC], S[NORM]
    n = y.shape[0]
    root = n**0.5
    for c in range(LANES):
        acc[c] = 0.0
    for i in range(n):
        lane_sum(K, E_ROW, N_STAGES + 1, i, total)
        for c in range(LANES):
            ratio = (total[c] * h[c]) / (atol + max(abs(y[i, c]), abs(y_new[i, c])) * rtol)
            acc[c] = fma(ratio, ratio, acc[c])
    for c in range(LANES):
        norm[c] = math.sqrt(acc[c]) / root


def lane_control(S, Z):
    """The end of :func:`_kernel.step`'s attempt in every live lane without a failure: its
    step accepted (``h_abs`` the next step's, ``t`` moved on) or rejected (``h_abs`` the retry's)."""
    norm, power, h_abs = S[NORM], S[POWER], S[H_ABS]
    for c in range(LANES):  # pow: the same scalar call per lane
        power[c] = norm[c] ** ERROR_EXPONENT
    for c in range(LANES):
        ok = Z[LIVE, c] != 0 and Z[CODE, c] == 0
        accept = ok and norm[c] < 1
        grow = MAX_FACTOR if norm[c] == 0 else min(MAX_FACTOR, SAFETY * power[c])
        grow = min(1.0, grow) if Z[REJECTED, c] != 0 else grow
        shrink = max(MIN_FACTOR, SAFETY * power[c])
        h_abs[c] = h_abs[c] * (grow if accept else shrink) if ok else h_abs[c]
        Z[REJECTED, c] = 1 if (ok and not accept) else Z[REJECTED, c]
        Z[ACCEPTED, c] = 1 if accept else 0
        S[T_OLD, c] = S[T, c] if accept else S[T_OLD, c]
        S[T, c] = S[T_NEW, c] if accept else S[T, c]


def lane_attempts(S, Z, K, V, G, Pl, rtol, atol, max_step, direction):
    """Rounds of attempts in every lane until a lane's case needs the scalar code: a failure
    (``Z[CODE]``), an event crossed (``Z[CROSSED]``) or its end reached (``Z[DONE]``).

    The rounds work on copies of the lanes in this call's stack frame (:func:`on_stack`), which
    the compiler knows no other array shares, so that it may form a loop over the lanes as one
    vector of loads, operations and stores.
    """
    s_, z_, k_, v_, g_, p_ = on_stack(S), on_stack(Z), on_stack(K), on_stack(V), on_stack(G), on_stack(Pl)
    while not lane_round(s_, z_, k_, v_, g_, p_, rtol, atol, max_step, direction):
        pass
    copy_back(S, s_)
    copy_back(Z, z_)
    copy_back(K, k_)
    copy_back(V, v_)
    copy_back(G, g_)


def lane_round(S, Z, K, V, G, Pl, rtol, atol, max_step, direction):
    """One attempt in every lane -> whether a lane needs the scalar code."""
    y, f, y_new, y_old = V[0], V[1], V[2], V[3]
    g, g_new = G[0], G[1]
    n, m = y.shape[0], g.shape[0]
    for c in range(LANES):  # the attempt's step, as _kernel.step sizes it
        collapsed = Z[LIVE, c] != 0 and S[H_ABS, c] < S[MIN_STEP, c]
        Z[CODE, c] = COLLAPSED if collapsed else 0
        t_new = S[T, c] + S[H_ABS, c]
        t_new = S[T_BOUND, c] if t_new - S[T_BOUND, c] > 0 else t_new
        S[T_NEW, c] = t_new if Z[LIVE, c] != 0 and not collapsed else S[T, c]
        S[H, c] = S[T_NEW, c] - S[T, c]
        S[H_ABS, c] = abs(S[H, c]) if Z[LIVE, c] != 0 and not collapsed else S[H_ABS, c]
    for i in range(n):
        for c in range(LANES):
            K[0, i, c] = f[i, c]
    if lane_stages(S, K, V, Pl):
        for c in range(LANES):
            if Z[LIVE, c] != 0 and Z[CODE, c] == 0:
                Z[CODE, c] = sane_step(K[:, :, c], sane(y_new[:, c]))
    lane_norm(S, K, V, rtol, atol)
    for c in range(LANES):
        counted = Z[LIVE, c] != 0 and Z[CODE, c] != COLLAPSED
        Z[EVALS, c] = Z[EVALS, c] + N_STAGES if counted else Z[EVALS, c]
        over = Z[CODE, c] == 0 and Z[EVALS, c] > Z[BUDGET, c] - Z[NFEV, c]
        Z[CODE, c] = EVALUATIONS if over else Z[CODE, c]
        infinite = Z[CODE, c] == 0 and not math.isfinite(S[NORM, c])
        Z[CODE, c] = NON_FINITE if infinite else Z[CODE, c]
    lane_control(S, Z)
    for i in range(n):
        for c in range(LANES):
            accept = Z[ACCEPTED, c] != 0
            y_old[i, c] = y[i, c] if accept else y_old[i, c]
            y[i, c] = y_new[i, c] if accept else y[i, c]
            f[i, c] = K[N_STAGES, i, c] if accept else f[i, c]
    if m:
        for c in range(LANES):
            events(S[T, c], column(y, c), column(Pl, c), column(g_new, c))
    attention = False
    for c in range(LANES):
        if Z[ACCEPTED, c] == 0:
            attention = attention or (Z[LIVE, c] != 0 and Z[CODE, c] != 0)
            continue
        t = S[T, c]  # accepted: the next step's start, as _kernel.step begins it
        Z[NFEV, c] += Z[EVALS, c]
        Z[NSTEPS, c] += 1
        Z[EVALS, c], Z[REJECTED, c] = 0, 0
        S[MIN_STEP, c] = min_step = 10 * abs(np.nextafter(t, np.inf) - t)
        S[H_ABS, c] = max_step if S[H_ABS, c] > max_step else max(S[H_ABS, c], min_step)
        Z[CROSSED, c] = any_crosses(column(g, c), column(g_new, c), direction) if m else False
        Z[DONE, c] = 0 if t < S[T_BOUND, c] else 1
        attention = attention or Z[CROSSED, c] != 0 or Z[DONE, c] != 0
    return attention


def lane_fill(c, following, settings, S, Z, V, G, Pl, scratch, out):
    """The next case that does not end at its start (cases ``following`` on) into lane ``c``
    -> ``(the case after it, whether the lane took one)``."""
    n_cases = settings[0].shape[0]
    while following < n_cases:
        following += 1
        if lane_start(c, following - 1, settings, S, Z, V, G, Pl, scratch, out):
            return following, True
    return following, False


def lane_start(c, case, settings, S, Z, V, G, Pl, scratch, out):
    """Case ``case`` into lane ``c`` as :func:`_kernel.fly` starts it -> whether it took the lane
    (a case that fails at its start or has nothing to fly ends at once, into ``out``)."""
    y0, p, t0, ends, rtol, atol, max_step, budget = settings
    n, m = y0.shape[1], G.shape[1]
    # The rows are as long as the longer of the state and the events: each vector takes its own.
    y, f, work, y_new, g = scratch[0, :n], scratch[1, :n], scratch[2, :n], scratch[3, :n], scratch[4, :m]
    k1 = scratch[5, :n]
    y[:] = y0[case]
    t_bound = ends[case]
    rhs(t0, y, p[case], f)
    h_abs = initial_step(t0, y, f, t_bound, max_step, rtol, atol, p[case], work, y_new, k1)
    code = sane(f)
    if code == NON_FINITE or not math.isfinite(h_abs):
        code = START
    events(t0, y, p[case], g)
    status, codes, t_end, final, nfev, n_steps = out
    if code != 0 or not t0 < t_bound:
        status[case], codes[case], t_end[case], nfev[case], n_steps[case] = (
            (-1 if code else 0),
            code,
            t0,
            2,
            0,
        )
        final[case] = y
        return False
    for i in range(n):
        V[0, i, c], V[1, i, c], V[3, i, c] = y[i], f[i], y[i]
    for k in range(m):
        G[0, k, c] = g[k]
    Pl[:, c] = p[case]
    S[T, c], S[T_OLD, c], S[T_BOUND, c] = t0, t0, t_bound
    S[MIN_STEP, c] = min_step = 10 * abs(np.nextafter(t0, np.inf) - t0)
    S[H_ABS, c] = max_step if h_abs > max_step else max(h_abs, min_step)
    Z[CASE, c], Z[LIVE, c], Z[REJECTED, c], Z[EVALS, c], Z[NFEV, c], Z[NSTEPS, c] = case, 1, 0, 0, 2, 0
    Z[BUDGET, c], Z[CODE, c], Z[ACCEPTED, c], Z[CROSSED, c], Z[DONE, c] = budget[case], 0, 0, 0, 0
    return True


def lane_locate(c, p, S, Z, K, V, G, direction, terminal, hits, count, work, y_out):
    """:func:`_kernel.locate` after lane ``c``'s step in which an event crossed, on a copy of the
    lane -> ``(stop, hits, count)``; at a terminal event (``stop`` finite) ``y_out`` the state there."""
    Ks, Q, Gs, order, y_at, y_old = work
    n, m = Ks.shape[1], Gs.shape[1]
    for s in range(N_STAGES + 1):
        for i in range(n):
            Ks[s, i] = K[s, i, c]
    for i in range(n):
        y_old[i] = V[3, i, c]
    for k in range(m):
        Gs[0, k], Gs[1, k] = G[0, k, c], G[1, k, c]
    case, t_old, t = Z[CASE, c], S[T_OLD, c], S[T, c]
    stop, hits, count = locate(
        case, t_old, t, y_old, Ks, Q, Gs, p[case], direction, terminal, hits, count, order, y_at
    )
    for k in range(m):
        G[0, k, c] = Gs[0, k]
    if stop < np.inf:
        dense(stop, t_old, t - t_old, y_old, Q, y_out)
    return stop, hits, count


def lane_end(c, status, t_end, y_out, S, Z, out):
    """Lane ``c``'s case ends at ``t_end`` in ``y_out``, with ``status``: its results into ``out``."""
    statuses, codes, t_ends, final, nfev, n_steps = out
    case, code = Z[CASE, c], Z[CODE, c]
    statuses[case], codes[case], t_ends[case] = status, code, t_end
    nfev[case] = Z[NFEV, c] + (Z[EVALS, c] if code else 0)
    n_steps[case] = Z[NSTEPS, c]
    final[case] = y_out
    Z[LIVE, c], Z[CASE, c], Z[CODE, c], Z[CROSSED, c], Z[DONE, c] = 0, -1, 0, 0, 0


def run_lanes(y0, p, t0, ends, rtol, atol, max_step, direction, terminal, budget):
    """:func:`_kernel.run_cases` with its cases in ``LANES`` lanes (the same arguments and results;
    the hits in the order the cases record them, not by case: :func:`flightsim.integrate.compiled.run`
    sorts them)."""
    n_cases, n = y0.shape
    m = direction.size
    status, code = np.zeros(n_cases, dtype=np.int64), np.zeros(n_cases, dtype=np.int64)
    t_end, final = np.empty(n_cases), np.empty((n_cases, n))
    nfev, n_steps = np.zeros(n_cases, dtype=np.int64), np.zeros(n_cases, dtype=np.int64)
    out = (status, code, t_end, final, nfev, n_steps)
    hits, count = np.empty((2 * n_cases + 4, 3 + n)), 0
    S, Z = np.zeros((N_FLOATS, LANES)), np.zeros((N_INTS, LANES), dtype=np.int64)
    K, V, G = np.zeros((N_STAGES + 1, n, LANES)), np.zeros((5, n, LANES)), np.zeros((2, m, LANES))
    Pl, scratch = np.zeros((p.shape[1], LANES)), np.zeros((6, max(n, m)))
    work = (np.empty((N_STAGES + 1, n)), np.empty((n, P.shape[1])), np.empty((4, m)))
    work = (*work, np.empty(m, dtype=np.int64), np.empty(n), np.empty(n))
    y_out = np.empty(n)
    Z[CASE] = -1
    settings = (y0, p, t0, ends, rtol, atol, max_step, budget)
    following, live = 0, 0
    for c in range(LANES):
        following, took = lane_fill(c, following, settings, S, Z, V, G, Pl, scratch, out)
        live += took
    while live:
        lane_attempts(S, Z, K, V, G, Pl, rtol, atol, max_step, direction)
        for c in range(LANES):
            if Z[LIVE, c] == 0:
                continue
            ends_with = -2  # the case's status, once it ends
            for i in range(n):
                y_out[i] = V[0, i, c]
            if Z[CODE, c]:
                ends_with = -1
            elif Z[CROSSED, c]:
                stop, hits, count = lane_locate(
                    c, p, S, Z, K, V, G, direction, terminal, hits, count, work, y_out
                )
                if stop < np.inf:
                    S[T, c], ends_with = stop, 1
            if ends_with == -2 and Z[DONE, c]:
                ends_with = 0
            Z[CROSSED, c] = 0
            if ends_with == -2:
                continue
            lane_end(c, ends_with, S[T, c], y_out, S, Z, out)
            following, took = lane_fill(c, following, settings, S, Z, V, G, Pl, scratch, out)
            live += took - 1
    return status, code, t_end, final, nfev, n_steps, hits, count
