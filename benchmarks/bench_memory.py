"""Peak memory of the largest timeseries a case may write (issue 11) and of the largest
dispersion (issue 12), as figures and ratios.

1. One glider flight sampled on the finest grid the row cap allows (about 1,980,000 rows, a
   230 MB timeseries.csv), run as a child process whose peak resident set size the kernel
   reports (``wait4``'s ``ru_maxrss``), against the floor of a child that only imports what the
   command imports (numpy, scipy's integrators, click, yaml). Target: under 300 MB; the rows'
   part (peak minus floor) is printed per row so a regression shows whatever the machine.
2. The issue's command, ``flightsim run configs/glider_monte_carlo.yaml --set
   dispersion.n=1000000`` (the figure included; its ``expect: n_cases`` set to match), in
   about two minutes on 2 cores. Target: under 1 GB; the draws'
   part (peak minus the same run at 2,000 draws) is printed per draw. ``--quick``: 200,000
   draws, no target.

Run from the repository root: ``python -m benchmarks.bench_memory [--quick]``; exits 1 if a
target is missed.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from benchmarks._timing import Verdicts

# t_final / output_step just under flightsim.cases.MAX_OUTPUT_ROWS; the glider lands at ~514 s.
ARGS = [
    "glider",
    "--no-plots",
    "--set",
    "simulation.t_final=520",
    "--set",
    "simulation.output_step=0.00026001",
]
FLOOR = "import numpy, scipy.integrate, click, yaml"


def peak_rss_mb(argv: list[str], cwd: str) -> float:
    """Peak resident set size of the child running ``argv``, in MB (ru_maxrss is in KiB on Linux)."""
    with open(os.devnull, "wb") as null:
        child = subprocess.Popen(argv, cwd=cwd, stdout=null, stderr=subprocess.PIPE)
        _, status, usage = os.wait4(child.pid, 0)
        child.returncode = os.waitstatus_to_exitcode(status)
        stderr = child.stderr.read().decode()
        child.stderr.close()
    if child.returncode != 0:
        sys.exit(f"{' '.join(argv)} failed ({child.returncode}): {stderr.strip()[-300:]}")
    return usage.ru_maxrss / 1024


def dispersion(flightsim: str, draws: int, work: str) -> float:
    """Peak RSS of ``flightsim run`` of the glider's Monte Carlo case at ``draws`` draws, in MB."""
    config = str(Path(__file__).resolve().parents[1] / "configs" / "glider_monte_carlo.yaml")
    sets = ["--set", f"dispersion.n={draws}", "--set", f"expect.n_cases={draws}"]
    return peak_rss_mb([flightsim, "run", config, *sets, "--out", f"mc{draws}"], work)


def main() -> None:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="200,000 draws, not 1,000,000")
    draws = 200_000 if parser.parse_args().quick else 1_000_000
    flightsim = shutil.which("flightsim")
    if flightsim is None:
        sys.exit("flightsim is not on PATH: pip install . first")
    verdicts = Verdicts()
    with tempfile.TemporaryDirectory() as work:
        small, large = dispersion(flightsim, 2_000, work), dispersion(flightsim, draws, work)
    print(f"flightsim run configs/glider_monte_carlo.yaml at 2,000 draws: {small:.0f} MB peak")
    per_draw = (large - small) * 1e6 / draws
    print(f"  at {draws:,} draws: {large:.0f} MB peak; {per_draw:.0f} bytes of peak a draw")
    if draws == 1_000_000:
        verdicts.at_most("peak resident memory, 1,000,000 draws", large, 1000.0, " MB")
    with tempfile.TemporaryDirectory() as work:
        floor = peak_rss_mb([sys.executable, "-c", FLOOR], work)
        peak = peak_rss_mb([flightsim, *ARGS, "--out", "big"], work)
        csv = Path(work, "big", "timeseries.csv")
        rows = sum(1 for _ in csv.open()) - 1
        size = csv.stat().st_size / 1e6
    print(f"imports alone: {floor:.0f} MB; flightsim {' '.join(ARGS)}: {peak:.0f} MB peak")
    print(
        f"{rows:,} rows, timeseries.csv {size:.0f} MB; {(peak - floor) * 1e6 / rows:.0f} bytes of peak a row"
    )
    verdicts.at_most("peak resident memory", peak, 300.0, " MB")
    verdicts.at_most("peak / timeseries.csv size", peak / size, 1.5)
    verdicts.finish()


if __name__ == "__main__":
    main()
