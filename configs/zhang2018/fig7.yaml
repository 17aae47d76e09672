# Zhang, Stepan & Insperger 2018, figure 7: time histories at A = 0.6 (Ka = 36
# N m s^2/rad), tau = 0.21 s, alpha = 15 N m, point M. The upright is linearly stable
# (tau < tau_c = 0.2227 s) but the Hopf bifurcation is subcritical: an unstable orbit
# bounds its basin. A lean of phi0 = 0.015 rad recovers; 0.06 rad (3.4 degrees, as the
# paper's text says; its caption is wrong) falls. Fall angle 0.5 rad (see the docs).
title: "Zhang et al. 2018, fig. 7: A = 0.6, tau = 0.21 s, alpha = 15 N m"
preset: zhang2018
parameters: {Kp: 1200.0, Kd: 200.0, Ka: 36.0, alpha: 15.0, tau: 0.21}
simulate:
  t_end: 20.0               # s
  dt: 0.001                 # s; adjusted to divide tau if needed
  phi0: [0.015, 0.06]       # rad, constant history on [-tau, 0]
  fall_angle: 0.5           # rad
