# The critical delay of the ankle-knee-hip model over the ankle's proportional gain, the
# other gains those of the modal controller of chart-ankle.yaml (issue 23;
# docs/models.md section 4b): the stability switches in the delay from the crossing
# frequencies of det Delta, at each gain.
title: "Ankle-knee-hip model: critical delay over the ankle's proportional gain"
model: ankle-knee-hip
switches:
  preset: winter70
  parameters:
    Kp: [[786, 456, 176], [456, 456, 176], [176, 176, 176]]          # N m/rad
    Kd: [[2267, 1411, 617], [1411, 911, 423], [617, 423, 231]]       # N m s/rad
    Ka: [[30.2, 18.8, 8.2], [18.8, 12.1, 5.6], [8.2, 5.6, 3.1]]      # N m s^2/rad
  tau_max: 0.2
  sweep: {name: "Kp[1,1]", start: 800, stop: 1400, num: 31}
