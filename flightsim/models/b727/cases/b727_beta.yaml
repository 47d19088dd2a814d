# Case (b) of the source: the sideslip perturbed, shown over 1500 s. The command
# `flightsim b727 --beta0 RAD` runs this scenario with its beta(0).
name: b727_beta
model: b727
description: Case (b) of the source, a perturbed sideslip, over 1500 s.
simulation:
  t_final: 1500
  output_step: 0.05
