"""Peak memory of the largest timeseries a case may write (issue 11), as a figure and a ratio.

One glider flight sampled on the finest grid the row cap allows (about 1,980,000 rows, a
230 MB timeseries.csv), run as a child process whose peak resident set size the kernel reports
(``wait4``'s ``ru_maxrss``), against the floor of a child that only imports what the command
imports (numpy, scipy's integrators, click, yaml). Target: under 300 MB; the rows' part (peak
minus floor) is printed per row so a regression shows whatever the machine.

Run from the repository root: ``python -m benchmarks.bench_memory``; exits 1 if a target is missed.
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


def main() -> None:
    flightsim = shutil.which("flightsim")
    if flightsim is None:
        sys.exit("flightsim is not on PATH: pip install . first")
    verdicts = Verdicts()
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
