"""One 1500 s B727 run, case (b) of the source, integrated in under 0.3 s (SPEC §4).

The figure is the runner's own integration time (``solver.wall_time_s``: the solver calls, not
loading the case, sampling the output grid or writing files), the median of ``--repeat`` runs at
the shipped case's tolerances (RK45, rtol = atol = 1e-8).

Run from the repository root: ``python -m benchmarks.bench_b727 [--repeat N]``; exits 1 if the
target is missed.
"""

from __future__ import annotations

import argparse
import statistics

from benchmarks._timing import Verdicts
from tests.conftest import CONFIGS

TARGET_S = 0.3


def main() -> None:
    from flightsim.cases import load_case
    from flightsim.models.b727 import study as sixdof

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    case = load_case(CONFIGS / "b727_beta.yaml")
    runs = [
        sixdof.fly(case.parameters, case.initial, case.inputs, case.simulation)
        for _ in range(args.repeat + 1)
    ]
    times = [run.stats.wall_time_s for run in runs[1:]]  # the first one warms up
    stats = runs[-1].stats
    median = statistics.median(times)
    print(
        f"B727 case (b), {case.simulation.t_final:g} s, {stats.method} rtol {stats.rtol:g}: "
        f"{stats.nfev} evaluations, {stats.n_steps} steps, median {median * 1e3:.0f} ms "
        f"({median / stats.nfev * 1e6:.1f} us per evaluation), min {min(times) * 1e3:.0f} ms"
    )
    verdicts = Verdicts()
    verdicts.at_most("integration time of one 1500 s run", median, TARGET_S, unit=" s")
    verdicts.finish()


if __name__ == "__main__":
    main()
