"""The compiled kernel's lanes (``flightsim.integrate._lanes``) against its scalar cases, in one process.

The same cases through ``run_cases`` (one case at a time) and ``run_lanes`` (eight in lockstep),
alternated A/B/A/B in this process, CPU time per case, the least of ``--repeats`` runs of each
(the machine is shared: the least is the run the others disturbed least); every output of the
two must be equal to the last bit (hits included). Glider: ``--cases`` flights, CL uniform in
0.3..1.8, RK45 at rtol = atol = 1e-8, both events (``bench_kernel``'s part 1). B727: 200 cases
of ``bench_batch``'s case (b) (1500 s, held controls). Run from the repository root:
``python -m benchmarks.bench_lanes``; exits 1 if a result differs.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from benchmarks import bench_scale
from flightsim.integrate import compiled, per_case
from flightsim.models.b727 import equations as b727
from flightsim.models.glider import equations as glider


def glider_args(n: int) -> tuple:
    cl = bench_scale.draws(n)
    p = compiled.parameter_matrix(per_case(glider.GliderParams(), cl=cl), n)
    y0 = np.ascontiguousarray(np.repeat(bench_scale.Y0[None], n, axis=0))
    events = (np.array([1.0, -1.0]), np.array([False, True]))
    return y0, p, 0.0, np.full(n, 3600.0), 1e-8, 1e-8, np.inf, *events, np.full(n, 5_000_000)


def b727_args(n: int) -> tuple:
    rng = np.random.default_rng(727)  # bench_batch's draws
    params = b727.B727Params()
    alpha, beta = rng.normal(0.0, 0.02, n), rng.normal(0.1, 0.02, n)
    initial = [b727.B727Initial(alpha_rad=a, beta_rad=b) for a, b in zip(alpha, beta, strict=True)]
    y0 = np.array([state.vector(params) for state in initial])
    p = compiled.parameter_matrix((params, b727.B727Inputs()), n)  # the controls held from t = 0
    events = (np.array([-1.0]), np.array([True]))
    return y0, p, 0.0, np.full(n, 1500.0), 1e-8, 1e-8, np.inf, *events, np.full(n, 5_000_000)


def compared(module: str, args: tuple, repeats: int) -> bool:
    kernel = compiled.kernel(module)
    n = args[0].shape[0]
    runs = {"scalar": kernel.cases, "lanes": kernel.lanes}
    results = {name: run(*args) for name, run in runs.items()}  # warm-up: loads or compiles
    *scalar, scalar_hits, scalar_count = results["scalar"]
    *lanes, lanes_hits, lanes_count = results["lanes"]
    order = np.argsort(lanes_hits[:lanes_count, 0], kind="stable")
    same = all(np.array_equal(a, b, equal_nan=True) for a, b in zip(scalar, lanes, strict=True))
    same = same and np.array_equal(scalar_hits[:scalar_count], lanes_hits[:lanes_count][order])
    cpu = {name: [] for name in runs}
    for _ in range(repeats):
        for name, run in runs.items():
            started = time.process_time()
            run(*args)
            cpu[name].append((time.process_time() - started) / n)
    least = {name: min(times) for name, times in cpu.items()}
    print(
        f"{module}, {n:,} cases, CPU per case (least of {repeats}, A/B alternated): "
        f"scalar {least['scalar'] * 1e6:.1f} us, lanes {least['lanes'] * 1e6:.1f} us = "
        f"{least['scalar'] / least['lanes']:.2f}x; every output bit for bit: {same}"
    )
    print("  all runs, us:", {name: [round(t * 1e6, 1) for t in times] for name, times in cpu.items()})
    return same


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=10_000)
    parser.add_argument("--repeats", type=int, default=5)
    options = parser.parse_args()
    same = compared("flightsim.models.glider.kernel", glider_args(options.cases), options.repeats)
    same = compared("flightsim.models.b727.kernel", b727_args(200), options.repeats) and same
    sys.exit(0 if same else 1)


if __name__ == "__main__":
    main()
