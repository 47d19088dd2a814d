"""The compiled kernel (``simulation.kernel: compiled``, issue 12) against its baselines, in one run.

1. Against the compiled peer: 10,000 glider flights (CL uniform in 0.3..1.8, RK45 at
   rtol = atol = 1e-8, touchdown and land events), one process, CPU time per case: flightsim's
   compiled kernel (``flightsim.integrate.compiled``, which also locates the land-distance event
   by Brent's method and checks every stage) against the numba Dormand-Prince of
   ``bench_scale.peer_kernel`` (touchdown only, by bisection). Target: kernel / peer <= 1.5x.
   The numpy batch's figure is printed beside them, and the kernel's in lanes
   (``flightsim.integrate._lanes``, what a batch runs through; ``bench_lanes`` times the two A/B).
2. Against a loop of ``solve_ivp`` calls (``bench_batch.loop_ranges``: a plain-Python
   right-hand side, the usual hand-written baseline; timed on ``--loop-cases`` cases and scaled,
   a loop's cost being linear in its cases): the 10,000-case batch through the study's front
   door (worker processes included), with the kernel and with numpy. Target: >= 400x.
3. The whole ``flightsim glider --sweep-cl`` process for 10,000 CLs (plots included), with the
   kernel and with numpy, median of 3 after a warm-up run (which fills numba's cache), against
   the same loop. Target: >= 200x.

4. The B727: ``bench_batch``'s 1,000 cases of case (b) (alpha0 and beta0 drawn, 1500 s each,
   held controls) in one process, CPU time per case, the kernel against the numpy batch, and
   both against ``bench_batch``'s loop of ``solve_ivp`` calls (timed on 50 cases). Reported;
   every final position must agree with the loop's within 0.01 ft.

Every touchdown range must agree with the loop's within 0.01 ft. The loop is timed first and
the ratios are taken in the same run, so they hold on a loaded machine better than the times.
Run from the repository root: ``python -m benchmarks.bench_kernel``; about 2 minutes on 2 cores;
exits 1 if a target is missed. Needs numba (``pip install ".[fast]"``).
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time

import numpy as np

from benchmarks import bench_batch, bench_scale
from benchmarks._timing import Verdicts, time_command
from flightsim.cases import Simulation
from flightsim.models.glider import equations as model
from flightsim.models.glider import study as glide

N = 10_000
CL_RANGE = bench_batch.CL_RANGE


def settings(kernel: str) -> Simulation:
    return Simulation(t_final=3600.0, output_step=0.1, rtol=1e-8, atol=1e-8, kernel=kernel)


def kernel_cpu(cl: np.ndarray, lanes: bool = False) -> tuple[float, np.ndarray]:
    """CPU time per case of the compiled kernel in this process, and the touchdown ranges: a case
    at a time (``run_cases``) or, with ``lanes``, eight in lockstep (``run_lanes``, what
    ``compiled.run`` flies a batch with)."""
    from flightsim.integrate import compiled, per_case

    kernel = compiled.kernel("flightsim.models.glider.kernel")
    p = compiled.parameter_matrix(per_case(model.GliderParams(), cl=cl), cl.size)
    y0 = np.ascontiguousarray(np.repeat(bench_scale.Y0[None], cl.size, axis=0))
    args = (0.0, np.full(cl.size, 3600.0), 1e-8, 1e-8, np.inf, np.array([1.0, -1.0]), np.array([False, True]))
    budget = np.full(cl.size, 5_000_000)  # evaluations a case may take
    run = kernel.lanes if lanes else kernel.cases
    run(y0[:2], p[:2], *args[:1], args[1][:2], *args[2:], budget[:2])  # load the cache
    started = time.process_time()
    *_, hits, count = run(y0, p, *args, budget)
    cpu = (time.process_time() - started) / cl.size
    down = hits[:count][hits[:count, 1] == 1]
    x = np.full(cl.size, np.nan)
    x[down[:, 0].astype(int)] = down[:, 3 + model.X]
    return cpu, x


def compared_with_the_peer(verdicts: Verdicts) -> None:
    cl = bench_scale.draws(N)
    fly = bench_scale.peer_kernel()
    fly(cl[0], bench_scale.Y0, 1e-8, 1e-8, 3600.0)  # compile (or load the cache)
    started = time.process_time()
    peer = [fly(c, bench_scale.Y0, 1e-8, 1e-8, 3600.0) for c in cl]
    peer_cpu = (time.process_time() - started) / N
    ours_cpu, x_ours = kernel_cpu(cl)
    lanes_cpu, x_lanes = kernel_cpu(cl, lanes=True)
    started = time.process_time()
    numpy_batch = bench_scale.batch(cl)
    numpy_cpu = (time.process_time() - started) / N
    gap = np.max(np.abs(np.array([x for x, _ in peer]) - x_ours))
    print(
        f"{N:,} cases, CPU per case: compiled kernel {ours_cpu * 1e6:.0f} us, "
        f"numba peer {peer_cpu * 1e6:.0f} us, numpy batch {numpy_cpu * 1e6:.0f} us"
    )
    same = np.array_equal(x_lanes, x_ours, equal_nan=True)
    print(f"  the kernel in lanes (as a batch runs it): {lanes_cpu * 1e6:.0f} us; same ranges: {same}")
    print(
        f"  touchdown ranges, kernel vs peer: within {gap:.2g} ft; "
        f"steps a case: {numpy_batch.n_steps.mean():.0f}"
    )
    verdicts.at_most("compiled kernel / compiled peer, CPU per case", ours_cpu / peer_cpu, 1.5)


def b727_compared(verdicts: Verdicts, looped: int = 50) -> None:
    rng = np.random.default_rng(727)  # bench_batch's draws
    alpha, beta = rng.normal(0.0, 0.02, 1_000), rng.normal(0.1, 0.02, 1_000)
    started = time.process_time()
    loop_final = bench_batch.b727_loop(alpha[:looped], beta[:looped])
    loop_cpu = (time.process_time() - started) / looped
    cpu = {}
    for kernel in ("compiled", "numpy"):
        bench_batch.b727_batch(alpha[:2], beta[:2], kernel)  # warm-up (numba's cache)
        started = time.process_time()
        final = bench_batch.b727_batch(alpha, beta, kernel)
        cpu[kernel] = (time.process_time() - started) / alpha.size
        worst = float(np.max(np.abs(final[9:, :looped] - loop_final[9:])))  # x, y, h
        print(
            f"B727, 1,000 cases of 1500 s, {kernel}: {cpu[kernel] * 1e6:.0f} us of CPU a case, "
            f"{loop_cpu / cpu[kernel]:.0f}x the loop ({loop_cpu * 1e3:.1f} ms a case); "
            f"positions within {worst:.1e} ft"
        )
        verdicts.at_most(f"B727 {kernel} batch vs loop final position difference", worst, 0.01, " ft")
    print(f"  B727 compiled / numpy, CPU per case: {cpu['compiled'] / cpu['numpy']:.2f}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--loop-cases", type=int, default=500, help="cases the solve_ivp loop is timed on")
    looped = parser.parse_args().loop_cases
    verdicts = Verdicts()
    cl = np.linspace(*CL_RANGE, N)
    idx = np.linspace(0, N - 1, looped).astype(int)
    started = time.perf_counter()
    loop_x = bench_batch.loop_ranges(cl[idx])
    loop_s = (time.perf_counter() - started) / looped * N
    print(
        f"loop of solve_ivp calls: {loop_s / N * 1e3:.1f} ms a case, "
        f"{loop_s:.0f} s for {N:,} (timed on {looped})"
    )

    for kernel in ("compiled", "numpy"):
        glide.fly_many(model.GliderParams(), model.GliderInitial(), settings(kernel), cl[:10])  # warm-up
        started = time.perf_counter()
        x = glide.fly_many(model.GliderParams(), model.GliderInitial(), settings(kernel), cl).x_touchdown_ft
        batch_s = time.perf_counter() - started
        worst = float(np.max(np.abs(x[idx] - loop_x)))
        print(
            f"{N:,}-case batch, {kernel}: {batch_s:.2f} s = {loop_s / batch_s:.0f}x the loop; "
            f"ranges within {worst:.1e} ft"
        )
        verdicts.at_most(f"{kernel} batch vs loop touchdown range difference", worst, 0.01, " ft")
        verdicts.at_least(f"loop / {N:,}-case batch, {kernel}", loop_s / batch_s, 400.0)

    flightsim = shutil.which("flightsim")
    if flightsim is None:
        sys.exit("flightsim is not on PATH: pip install . first")
    step = (CL_RANGE[1] - CL_RANGE[0]) / (N - 1)
    command = [flightsim, "glider", "--sweep-cl", f"{CL_RANGE[0]}:{CL_RANGE[1]}:{step!r}"]
    for kernel in ("compiled", "numpy"):
        with tempfile.TemporaryDirectory() as work:  # the warm-up run fills numba's cache
            process_s = time_command([*command, "--set", f"simulation.kernel={kernel}"], 3, cwd=work)
        print(
            f"whole flightsim glider --sweep-cl process, {N:,} CLs, {kernel}: {process_s:.2f} s (median of 3)"
        )
        verdicts.at_least(f"loop / whole --sweep-cl process, {kernel}", loop_s / process_s, 200.0)

    compared_with_the_peer(verdicts)
    b727_compared(verdicts)
    verdicts.finish()


if __name__ == "__main__":
    main()
