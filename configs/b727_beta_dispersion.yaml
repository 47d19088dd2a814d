# Case (b) with an uncertain initial sideslip and bank: where is the aircraft after 300 s?
# 500 seeded draws, run as one batch; the inputs stay zero.
name: b727_beta_dispersion
model: b727
description: Monte Carlo of case (b)'s initial sideslip, bank and roll rate over 300 s.
initial:
  beta_rad: 0.1
dispersion:
  n: 500
  seed: 727
  beta_rad: {dist: normal, mean: 0.1, std: 0.02}
  phi_rad: {dist: uniform, low: -0.05, high: 0.05}
  p_radps: {dist: normal, mean: 0.0, std: 0.01}
  results: [final_y_ft, final_psi_rad, final_h_ft]
simulation:
  t_final: 300
  output_step: 0.1
expect:
  n_cases: 500
  # Seeded draws repeat exactly; the tolerances allow for integration noise only.
  percentiles.final_y_ft.p50: {value: -52147.9, tol: 1.0}
  percentiles.final_psi_rad.p50: {value: -0.373186, tol: 1.0e-5}
  percentiles.final_psi_rad.p95: {max: 0}
  percentiles.final_h_ft.p50: {value: 27009.20, tol: 0.05}
