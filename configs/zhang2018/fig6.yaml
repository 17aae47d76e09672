# Zhang, Stepan & Insperger 2018, figure 6: amplitude of the periodic
# orbits versus the delay for several saturation limits alpha at A = 0.6 (Ka = 36) and
# M. Only the saturation part of the Poincare-Lyapunov constant depends on alpha (as
# 1/alpha^2), so the weaker the ankle, the smaller the unstable orbit that bounds the
# basin of the upright position. alpha values (not printed in the paper) from 10 to 50 N m.
# Circles: the numerically continued orbits of the full equation (docs/method.md).
title: "Zhang et al. 2018, fig. 6: bifurcation diagrams for several alpha, A = 0.6"
preset: zhang2018
parameters: {Kp: 1200.0, Kd: 200.0, Ka: 36.0}
hopf:
  sweep: {name: alpha, values: [10.0, 15.0, 20.0, 30.0, 50.0]}   # N m
  branches: {tau: [0.18, 0.23], num: 401, amplitude_max: 0.12, numerical: {points: 50}}
