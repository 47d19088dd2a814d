"""Batch integration against a loop of solve_ivp calls, side by side in one run (issue 5, SPEC §4).

For 100, 1,000 and 10,000 glider cases (a CL sweep) the batch path of the runner and a loop of
``solve_ivp`` calls at the same tolerances (rtol = atol = 1e-8, the same two events, a plain
Python right-hand side: the usual hand-written baseline) integrate the same flights; every
touchdown range must agree within 0.01 ft, and a sample must agree with a DOP853 reference at
1e-11 within 0.01 ft. Then the whole ``flightsim glider --sweep-cl`` process for 10,000 CLs is
timed against the loop (the median of 3 runs after a warm-up, as ``bench_kernel`` times it: one
cold run varied by up to 0.9 s on the shared 2-core machine).

For 1,000 B727 cases (a dispersion of case (b): alpha0 and beta0 drawn, 1500 s each) the batch
path and a loop of ``solve_ivp`` calls with a plain-Python right-hand side are timed the same
way, and every final position must agree within 0.01 ft.

Targets: the whole 10,000-case sweep process at least 100x faster than the loop; 1,000 B727
cases at least 30x; the batch's cost per case falling from 100 to 10,000 cases. ``--quick``
times the loops on 1,000 glider and 100 B727 cases and scales them linearly (a loop's cost is
linear in its cases) instead of running them all.

Run from the repository root: ``python -m benchmarks.bench_batch [--quick]``; exits 1 if a
target is missed.
"""

from __future__ import annotations

import argparse
import math
import shutil
import sys
import tempfile
import time

import numpy as np
from scipy.integrate import solve_ivp

from benchmarks._timing import Verdicts, time_command
from flightsim.integrate import Settings
from flightsim.models.glider import equations as model
from flightsim.models.glider import study as glide

TOL = 1e-8
CL_RANGE = (0.3, 1.8)


def loop_ranges(cl: np.ndarray, rtol: float = TOL, method: str = "RK45") -> np.ndarray:
    """Touchdown range of each CL by its own solve_ivp call (plain-Python right-hand side)."""
    p = model.GliderParams()

    def touchdown(t, y):
        return y[2]

    def land(t, y):
        return y[3] - p.land_distance_ft

    touchdown.terminal, touchdown.direction = True, -1
    land.direction = 1
    out = np.empty(cl.size)
    for i, c in enumerate(cl):
        cd = p.cd0 + p.k_induced * c * c

        def f(t, y, c=c, cd=cd):
            vx, vh = y[0], y[1]
            kv = p.k_aero_per_ft * math.sqrt(vx * vx + vh * vh)
            return [kv * (-cd * vx - c * vh), kv * (c * vx - cd * vh) - p.g_ftps2, vh, vx]

        sol = solve_ivp(
            f,
            (0, 3600),
            [51.0, 0.0, 2000.0, 0.0],
            method=method,
            rtol=rtol,
            atol=rtol,
            events=[land, touchdown],
        )
        out[i] = sol.y_events[1][0][3]
    return out


def b727_rhs(t, y):
    """SPEC §1.2 written out with math, scalar by scalar: the hand-written baseline."""
    u, al, q, p, r, be, th, ph, ps, _, _, _ = y
    ad = -0.0001 * u - 0.9967 * al + 1.0046 * q + 0.03867 * (math.cos(th) * math.cos(ph) - 1)
    ud = -0.01008 * u + 2.425 * ad + 7.055 * al - 2.308 * q - 32.17 * th
    qd = 0.8277 * ad - 0.000013 * u - 3.326 * al - 1.337 * q
    bd = -0.2127 * be - 0.0011 * p - 0.9957 * r + 0.03867 * math.cos(th) * math.sin(ph)
    pd = -2.5612 * p + 0.7245 * r - 0.0677 * bd - 14.0174 * be
    rd = 0.8476 * p - 0.4155 * r + 0.3564 * bd + 6.6931 * be
    cph, sph, cth, sth, cps, sps = (
        math.cos(ph),
        math.sin(ph),
        math.cos(th),
        math.sin(th),
        math.cos(ps),
        math.sin(ps),
    )
    big_u = 832.0 + u
    v, w = big_u * math.tan(be), big_u * math.tan(al)
    b, c = cph * v - sph * w, sph * v + cph * w
    a = cth * big_u + sth * c
    return [
        ud,
        ad,
        qd,
        pd,
        rd,
        bd,
        q * cph - r * sph,
        p + (q * sph + r * cph) * sth / cth,
        (q * sph + r * cph) / cth,
        cps * a - sps * b,
        sps * a + cps * b,
        sth * big_u - cth * c,
    ]


def b727_loop(alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    finals = [
        solve_ivp(b727_rhs, (0, 1500), [0, a, 0, 0, 0, b, 0, 0, 0, 0, 0, 27_000.0], rtol=TOL, atol=TOL).y[
            :, -1
        ]
        for a, b in zip(alpha, beta, strict=True)
    ]
    return np.array(finals).T


def b727_batch(alpha: np.ndarray, beta: np.ndarray, kernel: str = "numpy") -> np.ndarray:
    from flightsim.cases import Simulation
    from flightsim.models.b727 import equations as b727
    from flightsim.models.b727 import study as sixdof

    varied = {("initial", "alpha_rad"): alpha, ("initial", "beta_rad"): beta}
    settings = Simulation(t_final=1500.0, output_step=0.1, rtol=TOL, atol=TOL, kernel=kernel)
    batch = sixdof.fly_batch(b727.B727Params(), b727.B727Initial(), b727.B727Inputs(), settings, varied)
    return batch.final


def batch_ranges(cl: np.ndarray) -> np.ndarray:
    flights = glide.fly_many(model.GliderParams(), model.GliderInitial(), Settings(3600.0, 0.1, TOL, TOL), cl)
    return flights.x_touchdown_ft


def timed(function, *args):
    started = time.perf_counter()
    value = function(*args)
    return time.perf_counter() - started, value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="time the loop on 1,000 cases and scale it")
    args = parser.parse_args()
    verdicts = Verdicts()
    per_case = {}
    loop_per_case = None
    print(f"glider CL sweep, rtol = atol = {TOL:g}, RK45")
    for n in (100, 1_000, 10_000):
        cl = np.linspace(*CL_RANGE, n)
        batch_s, batch_x = timed(batch_ranges, cl)
        looped = n if not (args.quick and n > 1_000) else 1_000
        idx = np.linspace(0, n - 1, looped).astype(int)
        loop_s, loop_x = timed(loop_ranges, cl[idx])
        loop_per_case = loop_s / looped
        loop_total = loop_per_case * n
        worst = float(np.max(np.abs(batch_x[idx] - loop_x)))
        note = "" if looped == n else f" (loop timed on {looped:,} cases, scaled)"
        print(
            f"  {n:>6,} cases: batch {batch_s:7.2f} s ({batch_s / n * 1e3:.3f} ms/case), "
            f"loop {loop_total:7.1f} s ({loop_per_case * 1e3:.1f} ms/case){note}: "
            f"{loop_total / batch_s:6.1f}x; largest difference {worst:.2e} ft"
        )
        verdicts.at_most(f"{n:,} cases: batch vs loop touchdown range difference", worst, 0.01, " ft")
        per_case[n] = batch_s / n

    sample = np.linspace(*CL_RANGE, 25)
    reference = loop_ranges(sample, rtol=1e-11, method="DOP853")
    worst = float(np.max(np.abs(batch_ranges(sample) - reference)))
    verdicts.at_most("batch vs DOP853 at 1e-11 (25 CLs)", worst, 0.01, " ft")
    verdicts.at_most("batch cost per case, 1,000 / 100 cases", per_case[1_000] / per_case[100], 1.0)
    verdicts.at_most("batch cost per case, 10,000 / 1,000 cases", per_case[10_000] / per_case[1_000], 1.0)

    print("B727, 1,000 cases of case (b) with alpha0 ~ N(0, 0.02), beta0 ~ N(0.1, 0.02), 1500 s each")
    rng = np.random.default_rng(727)
    alpha, beta = rng.normal(0.0, 0.02, 1_000), rng.normal(0.1, 0.02, 1_000)
    batch_s, batch_final = timed(b727_batch, alpha, beta)
    looped = 100 if args.quick else 1_000
    loop_s, loop_final = timed(b727_loop, alpha[:looped], beta[:looped])
    loop_total = loop_s / looped * 1_000
    worst = float(np.max(np.abs(batch_final[9:, :looped] - loop_final[9:])))  # x, y, h
    note = "" if looped == 1_000 else f" (loop timed on {looped} cases, scaled)"
    print(
        f"   1,000 cases: batch {batch_s:7.2f} s, loop {loop_total:7.1f} s{note}: "
        f"{loop_total / batch_s:.1f}x; largest position difference {worst:.2e} ft"
    )
    verdicts.at_most("B727 batch vs loop final position difference", worst, 0.01, " ft")
    verdicts.at_least("B727 loop / batch, 1,000 cases", loop_total / batch_s, 30.0)

    flightsim = shutil.which("flightsim")
    if flightsim is None:
        sys.exit("flightsim is not on PATH: pip install . first")
    step = (CL_RANGE[1] - CL_RANGE[0]) / 9_999
    with tempfile.TemporaryDirectory() as work:
        command = [flightsim, "glider", "--sweep-cl", f"{CL_RANGE[0]}:{CL_RANGE[1]}:{step!r}"]
        process_s = time_command(command, 3, cwd=work)
    loop_10k = loop_per_case * 10_000
    print(
        f"  flightsim glider --sweep-cl, 10,000 CLs, whole process (plots included): {process_s:.2f} s "
        "(median of 3)"
    )
    verdicts.at_least("loop of 10,000 / whole flightsim --sweep-cl process", loop_10k / process_s, 100.0)
    verdicts.finish()


if __name__ == "__main__":
    main()
