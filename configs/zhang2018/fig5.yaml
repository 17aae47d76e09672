# Zhang, Stepan & Insperger 2018, figure 5: amplitude of the
# periodic orbits born at the Hopf point versus the delay, for A = 0, 0.2, ..., 0.8 at
# M with alpha = 15 N m; stable (supercritical) solid black, unstable dashed red.
# Amplitude max|phi| ~ sqrt(kappa (tau - tau_c)) with kappa from the normal form
# (see docs/deviations.md: the paper's eq. 4.5 is off by a factor sqrt(2)).
# Circles: the orbits of the full equation (tanh, sin) continued numerically from each
# Hopf point (balancecli.numerics.orbits; docs/method.md), stable filled black, unstable open red;
# each branch ends where its period grows without bound (homoclinic to the saddle at
# |phi| ~ 0.1175 rad, where alpha can no longer hold gravity).
title: "Zhang et al. 2018, fig. 5: bifurcation diagrams for A = 0 ... 0.8"
preset: zhang2018
parameters: {Kp: 1200.0, Kd: 200.0, alpha: 15.0}
hopf:
  sweep: {name: Ka, values: [0.0, 12.0, 24.0, 36.0, 48.0]}
  branches: {tau: [0.13, 0.27], num: 401, amplitude_max: 0.12, numerical: {points: 50}}
