# Time histories of the ankle-hip model after a push at the hip (issue 15): the legs
# start to rotate forward (theta1' > 0) while the trunk stays upright in space
# (theta2' = -theta1'), under the modal controller of chart-ankle.yaml with acceleration
# feedback at the ankle, a delay of 0.1 s and saturating joint torques. The full
# nonlinear equations (mass matrix, Coriolis terms, sin, tanh). Pushes of 0.1 and
# 0.4 rad/s are recovered, one of 0.45 rad/s falls backward: the hip extends (theta2 < 0)
# until the trunk passes 0.5 rad from the vertical (|theta1 + theta2|). The direction
# (1, -1) is our idealisation of a push at the hip (docs/models.md section 4a).
title: "Ankle-hip model: ankle and hip angles after a push at the hip, tau = 0.1 s"
model: ankle-hip
preset: winter70
parameters:
  tau: 0.1
  Kp: [[950, 213], [213, 213]]       # N m/rad
  Kd: [[831, 226], [226, 85]]        # N m s/rad
  Ka: [[8, 0], [0, 0]]               # N m s^2/rad
  alpha1: 150                        # N m, largest ankle torque
  alpha2: 100                        # N m, largest hip torque
simulate:
  t_end: 10.0
  theta0: [0.0, 0.0]
  dtheta0: [[0.1, -0.1], [0.4, -0.4], [0.45, -0.45]]  # rad/s
