# Stability switches of the ankle-hip model in the delay, for the modal controller of
# chart-ankle.yaml (issue 15): each delay at which a root pair crosses the imaginary
# axis, from the crossings of det Delta and from a scan of the certified count.
title: "Ankle-hip model: stability switches in the delay, modal controller"
model: ankle-hip
switches:
  preset: winter70
  parameters:
    Kp: [[950, 213], [213, 213]]     # N m/rad
    Kd: [[831, 226], [226, 85]]      # N m s/rad
  tau_max: 0.6
