#!/usr/bin/env bash
# Regenerate every figure the README and the docs pages show, from the shipped cases, with the installed flightsim.
# Run from the repository root: bash docs/make_images.sh
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
images="$repo/docs/images"
cd "$work"
flightsim run "$repo/configs" --out runs --jobs 2 > /dev/null
flightsim glider --out glider > /dev/null
flightsim glider --sweep-cl 0.3:1.8:0.01 --out sweep > /dev/null
cp glider/trajectory.png "$images/glider_trajectory.png"
cp glider/altitude_range_vs_time.png "$images/glider_time.png"
cp sweep/range_vs_cl.png "$images/glider_cl_sweep.png"
cp runs/glider_height_cl_grid/x_touchdown_ft_sweep.png "$images/glider_height_cl_grid.png"
cp runs/glider_monte_carlo/dispersion.png "$images/glider_monte_carlo.png"
cp runs/b727_alpha/angles_rates_vs_time.png "$images/b727_alpha_attitude.png"
cp runs/b727_alpha/displacements_vs_time.png "$images/b727_alpha_displacements.png"
cp runs/b727_alpha/range_vs_altitude.png "$images/b727_alpha_range_altitude.png"
cp runs/b727_beta/angles_rates_vs_time.png "$images/b727_beta_attitude.png"
cp runs/b727_beta/displacements_vs_time.png "$images/b727_beta_displacements.png"
cp runs/b727_beta/range_vs_lateral.png "$images/b727_beta_range_lateral.png"
cp runs/b727_elevator_doublet/angles_rates_vs_time.png "$images/b727_elevator_doublet.png"
cp runs/b727_beta_dispersion/dispersion.png "$images/b727_beta_dispersion.png"
cp runs/autopilot/step_response.png "$images/autopilot_step_response.png"
cp runs/autopilot/bode.png "$images/autopilot_bode.png"
cd "$repo"
python docs/b727_original.py --plot "$images/b727_original_slip.png" > /dev/null
echo "wrote $(ls "$images" | wc -l) figures to docs/images"
