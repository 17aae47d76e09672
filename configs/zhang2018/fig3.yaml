# Zhang, Stepan & Insperger 2018, figure 3: stability charts in the (P, D) plane for
# A = -0.2 ... 0.8, human system parameter a = 2.15 1/s^2, reaction delay tau = 0.2 s.
# Colour: decay rate -max Re(lambda) [1/s] in the stable domain. Point M: P = 20 1/s^2,
# D = 3.33 1/s (Kp = 1200 N m/rad, Kd = 200 N m s/rad with J = 60 kg m^2).
# The paper does not print its axis ranges; P in [0, 60] 1/s^2 and D in [0, 10] 1/s show
# every stable domain whole (the largest, A = 0.8, ends near P = 50).
title: "Zhang et al. 2018, fig. 3: stability charts, a = 2.15 1/s^2, tau = 0.2 s"
form: zhang2018           # physical-time parameters a, b [1/s^2, 1/s]; P, D, A; tau [s]
preset: zhang2018         # mg l = 600 N m, J = 60 kg m^2, k_t = 471 N m/rad, tau = 0.2 s
chart:
  x: {name: P, start: 0.0, stop: 60.0, num: 401}     # proportional gain P [1/s^2]
  y: {name: D, start: 0.0, stop: 10.0, num: 401}     # derivative gain D [1/s]
  panels: {name: A, values: [-0.2, 0.0, 0.2, 0.4, 0.6, 0.8]}   # acceleration gain [1]
  markers: [{label: M, P: 20.0, D: 3.3333333333}]
  dcurves: true
plot: {style: decay, columns: 3}
