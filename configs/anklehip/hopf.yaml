# The first Hopf point of the ankle-hip model along the ankle's acceleration gain, for
# the modal controller of chart-ankle.yaml and saturating joint torques (issue 15;
# docs/models.md section 4a): tau_c from the crossings of det Delta and from the
# certified count, the matrix normal form of the full nonlinear equations (mass matrix,
# Coriolis terms, gravity, tanh), the sense, and the amplitude law
# max|theta1| ~ sqrt(kappa (tau - tau_c)) of the ankle with the hip's share; and the
# branches of periodic orbits continued numerically (Fourier collocation of the full
# equations, Floquet multipliers), beside the normal form's.
title: "Ankle-hip model: Hopf points and periodic orbits along the ankle's $K_{a,11}$"
model: ankle-hip
preset: winter70
parameters:
  Kp: [[950, 213], [213, 213]]       # N m/rad
  Kd: [[831, 226], [226, 85]]        # N m s/rad
  alpha1: 150                        # N m, largest ankle torque
  alpha2: 100                        # N m, largest hip torque
hopf:
  sweep: {name: "Ka[1,1]", values: [0, 4, 8, 12]}
  branches:
    tau: [0.1, 0.14]
    num: 201
    amplitude_max: 0.12               # rad, of the ankle
    numerical: {points: 25}           # the orbits continued, with Floquet multipliers
