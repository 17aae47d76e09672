# The smallest push at the hip that makes the ankle-knee-hip model fall, over the delay
# and the ankle's proportional gain, with the other gains of chart-ankle.yaml and
# saturating joint torques (issue 23; docs/models.md section 4b).
title: "Ankle-knee-hip model: smallest push at the hip that makes the body fall"
model: ankle-knee-hip
preset: winter70
parameters:
  Kp: [[786, 456, 176], [456, 456, 176], [176, 176, 176]]            # N m/rad
  Kd: [[2267, 1411, 617], [1411, 911, 423], [617, 423, 231]]         # N m s/rad
  Ka: [[30.2, 18.8, 8.2], [18.8, 12.1, 5.6], [8.2, 5.6, 3.1]]        # N m s^2/rad
  alpha1: 150                        # N m
  alpha2: 150                        # N m
  alpha3: 100                        # N m
basin:
  x: {name: tau, start: 0.02, stop: 0.05, num: 16}
  y: {name: "Kp[1,1]", start: 850.0, stop: 1400.0, num: 12}
  perturbation: {shape: push, range: [0.0, 3.0], tol: 0.005, direction: [1, 0, -1]}
  horizon: 5.0                       # s
