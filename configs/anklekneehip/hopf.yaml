# The first Hopf point of the ankle-knee-hip model along the ankle's proportional gain,
# for the modal controller of chart-ankle.yaml and saturating joint torques (issue 23;
# docs/models.md section 4b): tau_c from the crossings of det Delta, the matrix normal
# form of the full nonlinear equations, and the branches of periodic orbits continued
# numerically (with Floquet multipliers) beside the normal form's.
title: "Ankle-knee-hip model: Hopf points and periodic orbits along the ankle's $K_{p,11}$"
model: ankle-knee-hip
preset: winter70
parameters:
  Kp: [[786, 456, 176], [456, 456, 176], [176, 176, 176]]            # N m/rad
  Kd: [[2267, 1411, 617], [1411, 911, 423], [617, 423, 231]]         # N m s/rad
  Ka: [[30.2, 18.8, 8.2], [18.8, 12.1, 5.6], [8.2, 5.6, 3.1]]        # N m s^2/rad
  alpha1: 150                        # N m, largest ankle torque
  alpha2: 150                        # N m, largest knee torque
  alpha3: 100                        # N m, largest hip torque
hopf:
  sweep: {name: "Kp[1,1]", values: [786, 900, 1100]}
  branches:
    tau: [0.035, 0.07]
    num: 201
    amplitude_max: 0.05               # rad, of the ankle
    numerical: {points: 25}
