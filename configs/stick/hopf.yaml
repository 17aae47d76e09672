# Stick balancing: the first Hopf point in the delay for a 0.32 m stick and a hand limited
# to u_max = 10 m/s^2, along the acceleration gain ka (m/rad; A = 3 ka/(2 l) = 0.4 ...
# 0.8). The cos(phi) factor of the fingertip's push enters the cubic part of the
# equation, so the normal form is the generic numerical one (docs/models.md); the
# branches are the analytic amplitude law and the numerically continued orbits. The
# cubic law stays within 10 % of the orbits up to 0.18-0.27 rad; the continued orbits
# lose stability near 0.17-0.2 rad for A = 0.4, 0.5 and end near 0.24-0.27 rad, their
# period growing (a homoclinic orbit at the saddle where the hand can no longer hold
# gravity). Window chosen to show the whole branches.
title: "Stick on the fingertip: Hopf points and branches, l = 0.32 m"
model: stick
preset: milton2016
parameters: {kp: 10.2, kd: 2.5}
hopf:
  sweep: {name: ka, values: [0.0853333, 0.1066667, 0.128, 0.1493333, 0.1706667]}  # A = 0.4 ... 0.8
  branches: {tau: [0.2, 0.25], num: 401, amplitude_max: 0.35, numerical: {points: 40}}
