"""A million flights (issue 12): cost per case from 1e3 to 1e6 cases, the batch against a compiled
per-case Dormand-Prince taking the same steps, and a dispersion on 2 Dask workers against 1.

1. Cost per case: glider flights (CL drawn uniformly in 0.3..1.8, RK45 at rtol = atol = 1e-8,
   touchdown and land events) as one batch in this process (``workers=1``), CPU time per case
   for 1e3, 1e4, 1e5 and 1e6 cases (the least of up to 3 runs), through the numpy batch and
   through the compiled kernel (``simulation.kernel: compiled``; skipped without numba).
   Target, for each: every size within 1.3x of the cheapest per case.
2. Compiled peer: the same flights, one by one, through a Dormand-Prince 5(4) written in numba
   (scipy's tableau, initial step, controller and RMS error norm, touchdown located by bisection
   on the dense output): CPU time per case at 10,000 cases, and the share of cases taking the very
   steps of the batch, for the numpy batch and the compiled kernel. Target: the compiled kernel
   (the batch path with ``flightsim[fast]``) / peer <= 1.5x; the numpy batch's ratio is printed.
   Skipped without numba.
3. Dask: a 1,000,000-draw glider dispersion on a local cluster of 2 worker processes against 1
   (wall time; ``dask[distributed]`` needed). Reported, no target (the ratio is the cores').

``--quick`` (about a minute on 2 cores) runs 1e3, 1e4 and 3e4 cases, the peer at 2,000 and the
Dask comparison at 20,000 draws. Run from the repository root:
``python -m benchmarks.bench_scale [--quick]``; exits 1 if a target is missed.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from benchmarks._timing import Verdicts
from flightsim import models
from flightsim.integrate import Settings, per_case, simulate_batch
from flightsim.models.glider import equations as model
from flightsim.studies import flight

SETTINGS = Settings(3600.0, 0.1, rtol=1e-8, atol=1e-8)
REPEAT_WITHIN_S = 20.0
"""A size is run again (3 runs at most) while its runs have taken less CPU time than this."""
P = model.GliderParams()
Y0 = model.GliderInitial().vector()


def draws(n: int, seed: int = 12) -> np.ndarray:
    return np.random.default_rng(seed).uniform(0.3, 1.8, n)


def batch(cl: np.ndarray, kernel: str | None = None):
    ode = models.get("glider").ode
    y0 = np.repeat(Y0[:, None], cl.size, axis=1)
    names = models.columns(model.STATES)
    return simulate_batch(
        model.rhs,
        y0,
        per_case(P, cl=cl),
        SETTINGS,
        names=names,
        events=flight.events(ode),
        workers=1,
        kernel=ode.kernel if kernel == "compiled" else None,
    )


def cost_per_case(sizes, verdicts: Verdicts, kernel: str = "numpy") -> None:
    """CPU time per case at each size; the issue's target: every size within 1.3x of the best."""
    if kernel == "compiled":
        try:
            batch(draws(2), kernel)  # numba imported, the machine code loaded from its cache
        except ImportError:
            print("cost per case, compiled kernel: skipped (pip install 'flightsim[fast]')")
            return
    print(f"cost per case, {kernel} batch in one process (CPU time, the least of up to 3 runs):")
    per = {}
    for n in sizes:
        cl = draws(n)
        runs = []
        while len(runs) < 3 and sum(runs) < REPEAT_WITHIN_S:  # a shared machine's noise only adds
            started = time.process_time()
            batch(cl, kernel)
            runs.append(time.process_time() - started)
        per[n] = min(runs) / n
        print(f"  {n:>9,} cases: {per[n] * 1e6:7.1f} us a case ({len(runs)} run{'s' * (len(runs) > 1)})")
    worst = max(per, key=per.get)
    verdicts.at_most(
        f"cost per case, {kernel}: costliest size ({worst:,}) / cheapest",
        per[worst] / min(per.values()),
        1.3,
    )


def peer_kernel():
    """The numba peer: one glider flight by Dormand-Prince 5(4), scipy's rules -> (touchdown x, steps)."""
    import numba
    from scipy.integrate import RK45

    A, B, E, Pd = (np.ascontiguousarray(m) for m in (RK45.A, RK45.B, RK45.E, RK45.P))  # autonomous: no C
    cd0, ki, kaero, g = P.cd0, P.k_induced, P.k_aero_per_ft, P.g_ftps2

    @numba.njit(cache=True)
    def f(y, cl, out):
        cd = cd0 + ki * cl * cl
        kv = kaero * np.sqrt(y[0] * y[0] + y[1] * y[1])
        out[0] = kv * (-cd * y[0] - cl * y[1])
        out[1] = kv * (cl * y[0] - cd * y[1]) - g
        out[2] = y[1]
        out[3] = y[0]

    @numba.njit(cache=True)
    def rms(x):
        return np.sqrt(np.mean(x * x))

    @numba.njit(cache=True)
    def fly(cl, y0, rtol, atol, t_end):
        n = y0.size
        K = np.empty((7, n))
        y, t = y0.copy(), 0.0
        f(y, cl, K[0])
        scale = atol + np.abs(y) * rtol
        d0, d1 = rms(y / scale), rms(K[0] / scale)
        h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
        f1 = np.empty(n)
        f(y + h0 * K[0], cl, f1)
        d2 = rms((f1 - K[0]) / scale) / h0
        h1 = max(1e-6, h0 * 1e-3) if d1 <= 1e-15 and d2 <= 1e-15 else (0.01 / max(d1, d2)) ** 0.2
        h = min(100 * h0, h1, t_end)
        steps, rejected = 0, False
        ynew, dy, err = np.empty(n), np.empty(n), np.empty(n)
        while t < t_end:
            hs = min(h, t_end - t)
            for s in range(1, 6):
                for i in range(n):
                    acc = 0.0
                    for j in range(s):
                        acc += A[s, j] * K[j, i]
                    dy[i] = y[i] + acc * hs
                f(dy, cl, K[s])
            for i in range(n):
                acc = 0.0
                for j in range(6):
                    acc += B[j] * K[j, i]
                ynew[i] = y[i] + hs * acc
            f(ynew, cl, K[6])
            for i in range(n):
                acc = 0.0
                for j in range(7):
                    acc += E[j] * K[j, i]
                err[i] = hs * acc / (atol + max(abs(y[i]), abs(ynew[i])) * rtol)
            norm = rms(err)
            if norm < 1:
                factor = 10.0 if norm == 0 else min(10.0, 0.9 * norm**-0.2)
                if rejected:
                    factor = min(1.0, factor)
                steps += 1
                if ynew[2] <= 0 < y[2]:  # touchdown inside the step: bisect the dense output
                    lo, hi = 0.0, 1.0
                    Q = Pd.T @ K
                    for _ in range(60):
                        mid = 0.5 * (lo + hi)
                        hgt = y[2] + hs * mid * (Q[0, 2] + mid * (Q[1, 2] + mid * (Q[2, 2] + mid * Q[3, 2])))
                        if hgt > 0:
                            lo = mid
                        else:
                            hi = mid
                    x = lo
                    return y[3] + hs * x * (Q[0, 3] + x * (Q[1, 3] + x * (Q[2, 3] + x * Q[3, 3]))), steps
                t += hs
                y[:] = ynew
                K[0] = K[6]
                rejected = False
            else:
                factor = max(0.2, 0.9 * norm**-0.2)
                rejected = True
            h = hs * factor
        return np.nan, steps

    return fly


def compiled_peer(n: int, verdicts: Verdicts) -> None:
    try:
        fly = peer_kernel()
    except ImportError:
        print("compiled peer: skipped (numba is not installed: pip install 'flightsim[fast]')")
        return
    cl = draws(n)
    fly(cl[0], Y0, SETTINGS.rtol, SETTINGS.atol, SETTINGS.t_final)  # compile (or load the cache)
    started = time.process_time()
    peer = [fly(c, Y0, SETTINGS.rtol, SETTINGS.atol, SETTINGS.t_final) for c in cl]
    peer_cpu = (time.process_time() - started) / n
    x_peer = np.array([x for x, _ in peer])
    print(f"compiled peer, {n:,} cases: numba {peer_cpu * 1e6:.1f} us a case")
    for kernel in ("numpy", "compiled"):  # the target is the batch path's with flightsim[fast]
        batch(cl[:2], kernel)  # the compiled kernel: numba imported, its cache loaded
        started = time.process_time()
        ours = batch(cl, kernel)
        ours_cpu = (time.process_time() - started) / n
        same = np.mean(ours.n_steps == np.array([s for _, s in peer]))
        gap = np.max(np.abs(x_peer - ours.first("touchdown")[1][3]))
        print(
            f"  {kernel} batch {ours_cpu * 1e6:.1f} us a case = {ours_cpu / peer_cpu:.2f}x the peer; "
            f"same steps as the peer in {same:.1%} of cases; touchdown ranges within {gap:.2g} ft"
        )
    verdicts.at_most("compiled batch / compiled peer, CPU per case", ours_cpu / peer_cpu, 1.5)


def dask_workers(n: int) -> None:
    try:
        from flightsim.integrate import distributed
    except ImportError:
        print("Dask: skipped (pip install 'flightsim[distributed]')")
        return
    import flightsim

    case = {
        "model": "glider",
        "dispersion": {"n": n, "seed": 1, "cl": {"dist": "normal", "mean": 0.9, "std": 0.05}},
    }
    walls = {}
    for workers in (1, 2):
        with distributed.cluster(workers=workers):
            started = time.perf_counter()
            flightsim.run(case)
            walls[workers] = time.perf_counter() - started
        print(f"  {n:,} draws on {workers} Dask worker(s): {walls[workers]:.1f} s")
    print(f"Dask: 2 workers / 1 worker, wall time = {walls[2] / walls[1]:.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller sizes (about a minute)")
    quick = parser.parse_args().quick
    verdicts = Verdicts()
    sizes = (1_000, 10_000, 30_000) if quick else (1_000, 10_000, 100_000, 1_000_000)
    for kernel in ("numpy", "compiled"):
        cost_per_case(sizes, verdicts, kernel)
    compiled_peer(2_000 if quick else 10_000, verdicts)
    dask_workers(20_000 if quick else 1_000_000)
    verdicts.finish()


if __name__ == "__main__":
    main()
