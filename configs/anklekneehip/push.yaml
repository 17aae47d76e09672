# Ankle, knee and hip angles of the ankle-knee-hip model after pushes at the hip of
# growing size, under the modal controller of chart-ankle.yaml with saturating joint
# torques (issue 23; docs/models.md section 4b): the small push dies out, the large one
# makes the body fall.
title: "Ankle-knee-hip model: joint angles after a push at the hip, tau = 0.04 s"
model: ankle-knee-hip
preset: winter70
parameters:
  tau: 0.04
  Kp: [[786, 456, 176], [456, 456, 176], [176, 176, 176]]            # N m/rad
  Kd: [[2267, 1411, 617], [1411, 911, 423], [617, 423, 231]]         # N m s/rad
  Ka: [[30.2, 18.8, 8.2], [18.8, 12.1, 5.6], [8.2, 5.6, 3.1]]        # N m s^2/rad
  alpha1: 150                        # N m, largest ankle torque
  alpha2: 150                        # N m, largest knee torque
  alpha3: 100                        # N m, largest hip torque
simulate:
  t_end: 5.0
  theta0: [0.0, 0.0, 0.0]
  dtheta0: [[0.1, 0.0, -0.1], [0.5, 0.0, -0.5], [1.5, 0.0, -1.5]]  # rad/s
