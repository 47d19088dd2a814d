# How sure is the glider of reaching the land? 2000 seeded draws of the pilot's CL, the launch
# speed and the usable height of the mountain top, run as one batch.
name: glider_monte_carlo
model: glider
description: Monte Carlo of CL, launch speed and launch height for the glider of problem 1.
dispersion:
  n: 2000
  seed: 2026
  cl: {dist: normal, mean: 0.9, std: 0.05}
  initial.vx_ftps: {dist: uniform, low: 45, high: 57}
  initial.h_ft: {dist: normal, mean: 2000, std: 50}
  results: [reaches_land, x_touchdown_ft, t_touchdown_s]
expect:
  n_cases: 2000
  probability_reaches_land.value: {min: 0.999}
  percentiles.x_touchdown_ft.p50: {value: 24697, tol: 20}
  percentiles.x_touchdown_ft.p5: {min: 23000}
