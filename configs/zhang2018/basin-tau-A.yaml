# Fall-risk map (beyond Zhang, Stepan & Insperger 2018; their fig. 7 shows two
# trajectories at one point): the smallest constant lean phi0 on [-tau, 0] from which the
# saturated PDA model at M (Kp = 1200, Kd = 200, alpha = 15 N m) falls within 60 s,
# over the delay and the acceleration gain A = Ka/J. Right of the line tau_c(A) the
# upright position is linearly unstable (critical lean 0). No lean beyond the saddle
# angle 0.1175 rad (where alpha can no longer hold gravity) survives, so the range
# [0, 0.15] rad brackets every point. Horizon 60 s: near the basin boundary
# trajectories linger by the unstable orbit; docs/method.md gives the bias (about 1e-4
# rad at fig. 7's point, smaller elsewhere).
title: "Critical initial lean over delay and acceleration gain (alpha = 15 N m)"
preset: zhang2018
parameters: {Kp: 1200.0, Kd: 200.0, alpha: 15.0}
basin:
  x: {name: tau, start: 0.10, stop: 0.30, num: 101}   # s
  y: {name: A, start: 0.0, stop: 0.8, num: 101}
  perturbation: {shape: lean, range: [0.0, 0.15], tol: 1.0e-4}   # rad
  horizon: 60.0          # s
  steps_per_delay: 10    # the critical lean at fig. 7's point is the same to 1e-5 rad with 40
  marker: {x: 0.21, y: 0.6, label: "2018 fig. 7"}
  compare_orbits: {y: 0.6}   # the unstable orbit along tau at A = 0.6 beside the critical lean
