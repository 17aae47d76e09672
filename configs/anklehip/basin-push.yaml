# Fall-risk map of the ankle-hip model (issue 15; docs/models.md section 4a): the
# smallest push at the hip (theta'(0) = v (1, -1): the legs rotate forward, the trunk
# stays upright in space, as in push.yaml) that makes the body fall, over the delay and
# the ankle's acceleration gain. The modal controller of chart-ankle.yaml with torque
# limits of 150 N m (ankle) and 100 N m (hip); a fall is |theta1| or |theta1 + theta2|
# past 0.5 rad. Beyond the Hopf point (tau_c = 0.105 s at Ka[1,1] = 0, 0.126 s at 8) the
# upright is lost to a bounded sway (supercritical, hopf.yaml).
title: "Ankle-hip model: smallest push at the hip that makes the body fall"
model: ankle-hip
preset: winter70
parameters:
  Kp: [[950, 213], [213, 213]]       # N m/rad
  Kd: [[831, 226], [226, 85]]        # N m s/rad
  alpha1: 150                        # N m
  alpha2: 100                        # N m
basin:
  x: {name: tau, start: 0.06, stop: 0.14, num: 33}
  y: {name: "Ka[1,1]", start: 0.0, stop: 12.0, num: 25}
  perturbation: {shape: push, range: [0.0, 1.5], tol: 0.002, direction: [1, -1]}
  horizon: 10.0                      # s: falls after a push take under 2 s
