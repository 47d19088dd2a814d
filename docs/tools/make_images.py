"""Regenerate every figure the README and the docs pages show, from the shipped cases.

Run from the repository root with the installed flightsim: ``python docs/tools/make_images.py``.
Each case of ``configs/`` runs through the API and is saved by the one writer (as
``flightsim run`` would), and the figures the pages show are copied to ``docs/images/``; the
comparison with the original program comes from ``docs/b727_original.py --plot``. Look at
the figures you changed before you commit them.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import flightsim
from flightsim.cases import bundled_case

ROOT = Path(__file__).resolve().parents[2]
IMAGES = ROOT / "docs" / "images"

SHOWN = {
    "glider": {"trajectory": "glider_trajectory", "altitude_range_vs_time": "glider_time"},
    "glider_cl_sweep": {"range_vs_cl": "glider_cl_sweep"},
    "glider_height_cl_grid": {"x_touchdown_ft_sweep": "glider_height_cl_grid"},
    "glider_monte_carlo": {"dispersion": "glider_monte_carlo"},
    "b727_alpha": {
        "angles_rates_vs_time": "b727_alpha_attitude",
        "displacements_vs_time": "b727_alpha_displacements",
        "range_vs_altitude": "b727_alpha_range_altitude",
    },
    "b727_beta": {
        "angles_rates_vs_time": "b727_beta_attitude",
        "angles_rates_early": "b727_beta_attitude_early",
        "displacements_vs_time": "b727_beta_displacements",
        "range_vs_lateral": "b727_beta_range_lateral",
    },
    "b727_elevator_doublet": {"angles_rates_vs_time": "b727_elevator_doublet"},
    "b727_beta_dispersion": {"dispersion": "b727_beta_dispersion"},
    "autopilot": {"step_response": "autopilot_step_response", "bode": "autopilot_bode"},
    "b727_pitch_hold": {"autopilot_pitch": "b727_pitch_hold"},
    "b727_beta_autopilot": {
        "autopilot_bank": "b727_beta_autopilot_bank",
        "autopilot_heading": "b727_beta_autopilot_heading",
    },
    "b727:b727_heading_hold": {"autopilot_bank": "b727_heading_step_bank"},
}
"""Shipped case (``configs/<name>.yaml``, or ``model:scenario``, a bundled scenario) to its
figures the pages show: figure to image name."""


def main() -> int:
    with tempfile.TemporaryDirectory() as work:
        for case, figures in SHOWN.items():
            model, _, scenario = case.rpartition(":")
            folder = Path(work) / scenario
            source = bundled_case(model, scenario) if model else ROOT / "configs" / f"{case}.yaml"
            flightsim.run(source).save(folder)
            for figure, image in figures.items():
                shutil.copyfile(folder / f"{figure}.png", IMAGES / f"{image}.png")
                print(f"docs/images/{image}.png")
    original = IMAGES / "b727_original_slip.png"
    subprocess.run(
        [sys.executable, str(ROOT / "docs" / "b727_original.py"), "--plot", str(original)], check=True
    )
    print(f"docs/images/{original.name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
