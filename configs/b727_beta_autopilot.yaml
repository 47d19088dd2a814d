# Case (b) of the source, beta(0) = 0.1 rad over 1500 s, with the wing leveler (the bank hold at
# phi_c = 0) and the heading hold (psi_c = 0) engaged (issue 9). Without them the bank the
# sideslip leaves turns the aircraft 26.6 deg left and 492,443 ft off its track
# (configs/b727_beta.yaml); with them the aileron (limited to +-0.35 rad and 0.5 rad/s) levels
# the wings within seconds, the heading returns to zero in about a minute, and the aircraft ends
# 1,385 ft right of its original track, flying parallel to it.
name: b727_beta_autopilot
model: b727
description: Case (b) of the source with the wing leveler and the heading hold engaged, over 1500 s.
initial:
  beta_rad: 0.1
autopilot:
  bank: {enabled: true}      # the tuned gains on aileron -> phi; its command is the heading hold's
  heading: {enabled: true}   # psi_c = 0, bank command limited to 25 deg
simulation:
  t_final: 1500         # s
  output_step: 0.1      # s
  method: LSODA         # stiff: the derivative filter's pole at -100 rad/s holds RK45 to 0.03 s steps
  rtol: 1e-8
  atol: 1e-8
expect:
  final.psi_rad: {min: -0.001, max: 0.001}       # back on its heading
  final.y_ft: {min: -5000, max: 5000}            # near its track (492,443 ft off without the loops)
  final.phi_rad: {min: -0.001, max: 0.001}       # wings level
  autopilot.heading.nonlinear.settling_time_s: {max: 90}
  autopilot.bank.nonlinear.surface.max_deflection_rad: {max: 0.35}
  autopilot.bank.nonlinear.surface.max_rate_radps: {max: 0.5}
