# Stability chart of the ankle-hip model over the ankle's own gains, the hip's gains and
# the couplings fixed (issue 15; docs/models.md section 4a). Winter's 70 kg, 1.75 m body,
# a delay of 0.1 s. The fixed gains are those of the modal controller Kp = 1.45 G0,
# Kd = 11 s^-1 M0 (rounded; marked M), the most stable of its kind at this delay; the
# decentralised (diagonal) PD controllers we tried do not stabilise this body at 0.1 s
# (docs/models.md section 4a). Panel (b) adds acceleration feedback at the ankle. Each
# domain is labelled with its number of unstable roots.
title: "Ankle-hip model: stability over the ankle gains, hip gains fixed, tau = 0.1 s"
model: ankle-hip
preset: winter70
parameters:
  tau: 0.1
  Kp: [[950, 213], [213, 213]]       # N m/rad
  Kd: [[831, 226], [226, 85]]        # N m s/rad
chart:
  x: {name: "Kp[1,1]", start: 400, stop: 1800, num: 401}
  y: {name: "Kd[1,1]", start: 400, stop: 1400, num: 401}
  panels: {name: "Ka[1,1]", values: [0.0, 8.0]}
  markers: [{label: M, "Kp[1,1]": 950, "Kd[1,1]": 831}]
plot: {counts: true}
