# The pitch-attitude hold flown in the Boeing 727's six-degree-of-freedom equations (issue 9): a
# theta step of 0.05 rad at 1 s, held by the PID that `flightsim tune-pid` finds on the aircraft's
# own plant, plant: {model: b727, input: elevator_rad, output: theta_rad} (Kp 1.1136, Ki 0.08362,
# Kd 0.07304, N 100; the loop closes with the sign reversed, the plant's DC gain being negative),
# the elevator limited to +-0.35 rad and 0.5 rad/s. The same loop on the linear model at trim is
# flown beside it. The step's derivative kick meets the elevator's rate limit for 0.1 s; the
# overshoot is 5.26 % in the nonlinear flight and 5.09 % in the linear loop, and both settle in
# 98 s: the phugoid, which the tuned loop barely damps, sets the slow tail (docs/autopilot.md).
name: b727_pitch_hold
model: b727
description: Pitch-attitude hold of the Boeing 727, a theta step of 0.05 rad at 1 s, over 150 s.
autopilot:
  pitch:
    enabled: true
    command: {kind: step, amplitude: 0.05, start: 1}
    gains: {kp: 1.11357970389538, ki: 0.08362270238743133, kd: 0.07304370828954883, n: 100}
    elevator: {limit_rad: 0.35, rate_radps: 0.5, tau_s: 0.05}
simulation:
  t_final: 150          # s
  output_step: 0.05     # s
  method: LSODA         # stiff: the derivative filter's pole at -100 rad/s holds RK45 to 0.03 s steps
  rtol: 1e-8
  atol: 1e-8
expect:
  autopilot.pitch.sign: -1
  autopilot.pitch.nonlinear.final_error: {min: -0.001, max: 0.001}       # rad
  autopilot.pitch.nonlinear.settling_time_s: {max: 120}
  autopilot.pitch.nonlinear.overshoot_pct: {value: 5.262, tol: 0.01}
  autopilot.pitch.linear.overshoot_pct: {value: 5.087, tol: 0.01}
  autopilot.pitch.difference.max_response_difference: {max: 0.005}       # rad
  autopilot.pitch.nonlinear.surface.max_deflection_rad: {max: 0.35}
  autopilot.pitch.nonlinear.surface.max_rate_radps: {max: 0.5}
