# The pitch-attitude hold in the six-degree-of-freedom equations: a theta step of 0.05 rad at 1 s,
# held by the PID that `flightsim tune-pid` finds on the aircraft's own elevator-to-theta plant,
# the elevator limited to +-0.35 rad and 0.5 rad/s. `flightsim b727 --autopilot pitch` runs it.
name: b727_pitch_hold
model: b727
description: Pitch-attitude hold, a theta step of 0.05 rad at 1 s, over 150 s.
autopilot:
  pitch:
    enabled: true
    command: {kind: step, amplitude: 0.05, start: 1}
    elevator: {limit_rad: 0.35, rate_radps: 0.5}
simulation:
  t_final: 150
  output_step: 0.05
  method: LSODA    # stiff: the derivative filter's pole at -100 rad/s holds RK45 to 0.03 s steps
