# Stability chart of the ankle-knee-hip model over the delay and the ankle's proportional
# gain, the other gains fixed (issue 23; docs/models.md section 4b). Winter's 70 kg,
# 1.75 m body with the knee free. The fixed gains are those of the modal controller
# Kp = 1.2 G0, Kd = 30 s^-1 M0, Ka = 0.4 M0 (rounded; marked M): no controller of that
# kind stabilises this body at 0.07 s or more, since its knee mode (a = 480 s^-2) is
# beyond what delayed PDA feedback can hold (docs/models.md section 4b). Each domain is
# labelled with its number of unstable roots.
title: "Ankle-knee-hip model: stability over the delay and the ankle's proportional gain"
model: ankle-knee-hip
preset: winter70
parameters:
  tau: 0.04
  Kp: [[786, 456, 176], [456, 456, 176], [176, 176, 176]]            # N m/rad
  Kd: [[2267, 1411, 617], [1411, 911, 423], [617, 423, 231]]         # N m s/rad
  Ka: [[30.2, 18.8, 8.2], [18.8, 12.1, 5.6], [8.2, 5.6, 3.1]]        # N m s^2/rad
chart:
  x: {name: tau, start: 0.02, stop: 0.07, num: 51}
  y: {name: "Kp[1,1]", start: 600, stop: 1400, num: 81}
  markers: [{label: M, tau: 0.04, "Kp[1,1]": 786}]
plot: {counts: true}
