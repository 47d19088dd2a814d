"""An optional extra that is not installed is bad input, named with how to install it."""

from __future__ import annotations

import subprocess
import sys

import pytest

WITHOUT_DASK = (
    "import sys\n"
    "sys.modules['dask'] = None; sys.modules['dask.distributed'] = None  # as if not installed\n"
    "from flightsim.cli import main\n"
    "main(sys.argv[1:])\n"
)


@pytest.mark.parametrize(
    "args", [["glider", "--workers", "2"], ["b727", "--autopilot", "pitch", "--workers", "2"]]
)
def test_workers_without_dask_exit_2_saying_how_to_install_it(args, tmp_path):
    done = subprocess.run(
        [sys.executable, "-c", WITHOUT_DASK, *args, "--no-plots", "--out", "x"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        check=False,
    )
    assert done.returncode == 2, done.stderr
    assert (
        done.stderr == "Error: --scheduler and --workers need Dask: pip install 'flightsim[distributed]'.\n"
    )
    assert not (tmp_path / "x").exists()
