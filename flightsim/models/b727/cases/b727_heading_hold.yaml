# The heading hold over the bank hold in the six-degree-of-freedom equations: a heading change of
# 0.2 rad (11.5 deg) to the right at 1 s. `flightsim b727 --autopilot heading` runs it.
name: b727_heading_hold
model: b727
description: Heading hold, a heading step of 0.2 rad at 1 s, over 300 s.
autopilot:
  bank: {enabled: true}
  heading:
    enabled: true
    command: {kind: step, amplitude: 0.2, start: 1}
simulation:
  t_final: 300
  output_step: 0.1
  method: LSODA    # stiff: the derivative filter's pole at -100 rad/s holds RK45 to 0.03 s steps
