# Reference values of the test suite, each with where it comes from. One entry a number:
#
#   value   the number
#   tol     absolute tolerance (or rtol, relative): how well the reference itself is known
#   kind    independent: computed without flightsim (the source, a formula, another library),
#           with `source` saying how; regression: a number flightsim produced, with `set`, the
#           commit (and date) that set it, so a change shows and is explained
#   note    one line: what the number is, and any cross-check
#
# Names are <model>.<scenario>.<result path> (the path a case file's `expect:` uses). Tests read
# the table through tests/references.py (`ref(name).approx()`); docs/reference-values.md is
# generated from it (python docs/tools/reference_values.py); tests/test_references.py checks
# that page, that every entry is used by a test, and that the shipped configs agree.

glider.flight.t_at_land_distance_s:
  value: 415.892121
  tol: 1.0e-5
  kind: regression
  set: 0e1b40e (2026-12-13)
  note: the source case (CL 0.9) passes x = 20,000 ft; RK45 at 1e-8 agrees with DOP853 at 1e-12 to 1e-7 s
glider.flight.t_touchdown_s:
  value: 514.444640
  tol: 1.0e-5
  kind: regression
  set: 0e1b40e (2026-12-13)
  note: the source case touches the sea; the original assignment answered 515.549 s (README)
glider.flight.x_touchdown_ft:
  value: 24740.1848
  tol: 1.0e-3
  kind: regression
  set: 0e1b40e (2026-12-13)
  note: the source case's range at touchdown; DOP853 at 1e-12 agrees to 1e-6 relative
glider.sweep.best_cl:
  value: 0.87973
  tol: 1.0e-4
  kind: regression
  set: 0e1b40e (2026-12-13)
  note: the CL of the longest flight; a bounded scalar search on an independent DOP853 integration agrees
glider.sweep.analytic_best_cl:
  value: 0.8646984920548498
  rtol: 1.0e-14
  kind: independent
  source: analytic, CL* = sqrt(CD0 / k) with CD0 = 0.035, k = 0.04681 (SPEC §1.1)
  note: the CL of the flattest steady glide, the maximum of CL / CD
glider.sweep.analytic_max_glide_ratio:
  value: 12.35283560078357
  rtol: 1.0e-14
  kind: independent
  source: analytic, (L/D)max = 1 / (2 sqrt(CD0 k)) (SPEC §1.1)
  note: the best glide ratio; h (L/D)max is the steady-glide range

b727.alpha.final.u_ftps:
  value: 25.4678645
  tol: 1.0e-5
  kind: regression
  set: 33cfbe7 (2026-12-13)
  note: case (a), alpha0 = 0.1 rad, speed perturbation at 10 s; DOP853 at 1e-12 agrees to ~1e-9 relative
b727.alpha.final.x_ft:
  value: 8418.968606
  tol: 1.0e-4
  kind: regression
  set: 33cfbe7 (2026-12-13)
  note: case (a) downrange distance at 10 s
b727.alpha.final.h_ft:
  value: 26292.623451
  tol: 1.0e-4
  kind: regression
  set: 33cfbe7 (2026-12-13)
  note: case (a) altitude at 10 s (707.4 ft below trim)
b727.beta.final.psi_rad:
  value: -0.46480708
  tol: 1.0e-7
  kind: regression
  set: 33cfbe7 (2026-12-13)
  note: case (b), beta0 = 0.1 rad, heading after 1500 s (26.63 deg left); the spiral mode levels the wings
b727.beta.final.y_ft:
  value: -492442.901
  tol: 0.01
  kind: regression
  set: 33cfbe7 (2026-12-13)
  note: case (b) lateral displacement after 1500 s; the original's plot shows +-60 ft (see b727.original)
b727.beta.extremes.h_ft.min:
  value: 26855.8638
  tol: 1.0e-3
  kind: regression
  set: 33cfbe7 (2026-12-13)
  note: case (b) lowest altitude, the phugoid started by the bank's lost lift
b727.beta.extremes.h_ft.max:
  value: 27100.8339
  tol: 1.0e-3
  kind: regression
  set: 33cfbe7 (2026-12-13)
  note: case (b) highest altitude
b727.original.perturbation_velocities.y_min_ft:
  value: -59.5
  tol: 0.2
  kind: regression
  set: 552f9b5 (2026-12-13)
  note: case (b) with only [u, V, W] rotated (docs/b727_original.py), the original's plot (about -60 ft)
b727.original.perturbation_velocities.h_min_ft:
  value: 26996.34
  tol: 0.05
  kind: regression
  set: 552f9b5 (2026-12-13)
  note: that slip's lowest altitude, inside the original plot's 26,996..27,004 ft axis

autopilot.initial.overshoot_pct:
  value: 17.0717685
  tol: 1.0e-6
  kind: regression
  set: 7b31d19 (2026-12-13)
  note: the source's gains 50, 10, 5; python-control's step_info on a 2e-4 s grid agrees to 1e-4 %
autopilot.initial.relative_gap:
  value: 0.815190600
  tol: 1.0e-8
  kind: regression
  set: 7b31d19 (2026-12-13)
  note: the source's gains against the second-order model (81.519 %)
autopilot.tuned.gains.kp:
  value: 0.0
  tol: 1.0e-6
  kind: regression
  set: 7b31d19 (2026-12-13)
  note: the default tune puts Kp on its lower bound 0; the gap is flat there, hence the gains' looser tol
autopilot.tuned.gains.ki:
  value: 11.46048
  tol: 1.0e-4
  kind: regression
  set: 7b31d19 (2026-12-13)
  note: the default tune's Ki, 1/s (MATLAB's tuner gave 11.99 in the source)
autopilot.tuned.gains.kd:
  value: 2.005748
  tol: 1.0e-4
  kind: regression
  set: 7b31d19 (2026-12-13)
  note: the default tune's Kd, s
autopilot.tuned.relative_gap:
  value: 0.0824347320
  tol: 1.0e-9
  kind: regression
  set: 7b31d19 (2026-12-13)
  note: the default tune's gap (8.243 %); a quadrature of python-control's step responses agrees to 1e-7
autopilot.tuned.overshoot_pct:
  value: 1.86216
  tol: 1.0e-4
  kind: regression
  set: 7b31d19 (2026-12-13)
  note: the default tune's overshoot, under the 5 % limit (not binding)
autopilot.fixed_ki_kd.tuned.gains.kp:
  value: 0.0700374
  tol: 1.0e-5
  kind: regression
  set: 8284e08 (2026-12-13)
  note: Kp alone tuned with the source's Ki 11.9851, Kd 4.3389 held; the 5 % overshoot limit binds
autopilot.reference_model.zeta:
  value: 0.6901067305598216
  rtol: 1.0e-15
  kind: independent
  source: analytic, zeta = -ln(0.05) / sqrt(pi^2 + ln(0.05)^2), 5 % overshoot of a second-order step
  note: the reference model's damping ratio for the default 5 % overshoot

ensemble.wilson.none_of_10.ci95_high:
  value: 0.2775327998628892
  rtol: 1.0e-12
  kind: independent
  source: Wilson (1927) score interval by hand, z = 1.959963984540054, 0 successes in 10
  note: the upper end of P's 95 % interval when nothing of 10 succeeds
ensemble.wilson.half_of_100.ci95_low:
  value: 0.4038315303659956
  rtol: 1.0e-12
  kind: independent
  source: Wilson (1927) score interval by hand, z = 1.959963984540054, 50 successes in 100
  note: the lower end of P's 95 % interval for 50 of 100
ensemble.wilson.half_of_100.ci95_high:
  value: 0.5961684696340044
  rtol: 1.0e-12
  kind: independent
  source: Wilson (1927) score interval by hand, z = 1.959963984540054, 50 successes in 100
  note: the upper end of P's 95 % interval for 50 of 100
