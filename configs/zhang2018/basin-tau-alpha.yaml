# Fall-risk map over the delay and the ankle's torque limit alpha at A = 0.6 (Ka = 36)
# and M: the smallest constant lean on [-tau, 0] that ends in a fall within 60 s. The
# linear stability boundary tau_c = 0.2227 s does not depend on alpha; the basin does:
# for small alpha (a weak ankle) a lean of a fraction of a degree is enough (the
# critical lean is nearly proportional to alpha). Range [0, 0.4] rad: beyond the
# saddle angle (0.34 rad at alpha = 40 N m) nothing recovers.
title: "Critical initial lean over delay and torque limit (A = 0.6)"
preset: zhang2018
parameters: {Kp: 1200.0, Kd: 200.0, Ka: 36.0}
basin:
  x: {name: tau, start: 0.10, stop: 0.30, num: 81}   # s
  y: {name: alpha, start: 5.0, stop: 40.0, num: 71}   # N m
  perturbation: {shape: lean, range: [0.0, 0.4], tol: 1.0e-4}   # rad
  horizon: 60.0
  steps_per_delay: 10
  marker: {x: 0.21, y: 15.0, label: "2018 fig. 7"}
  compare_orbits: {y: 15.0}
