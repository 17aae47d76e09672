# Stability switches in the delay of the ankle-knee-hip model under the modal controller
# of chart-ankle.yaml (issue 23; docs/models.md section 4b): stable from tau = 0 up to the
# first switch, then ever more unstable roots.
title: "Ankle-knee-hip model: stability switches in the delay, modal controller"
model: ankle-knee-hip
switches:
  preset: winter70
  parameters:
    Kp: [[786, 456, 176], [456, 456, 176], [176, 176, 176]]          # N m/rad
    Kd: [[2267, 1411, 617], [1411, 911, 423], [617, 423, 231]]       # N m s/rad
    Ka: [[30.2, 18.8, 8.2], [18.8, 12.1, 5.6], [8.2, 5.6, 3.1]]      # N m s^2/rad
  tau_max: 0.2
