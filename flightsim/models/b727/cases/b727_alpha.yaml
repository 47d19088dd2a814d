# Case (a) of the source: the angle of attack perturbed, shown over 10 s. The command
# `flightsim b727 --alpha0 RAD` runs this scenario with its alpha(0).
name: b727_alpha
model: b727
description: Case (a) of the source, a perturbed angle of attack, over 10 s.
simulation:
  t_final: 10
  output_step: 0.05
