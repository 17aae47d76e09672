# Critical delay of the ankle-hip model over the ankle's proportional gain, the other
# gains those of the modal controller of chart-ankle.yaml (issue 15; docs/models.md
# section 4a): tau_c from the crossings of det Delta(i omega) = 0 and, independently,
# from the certified count of unstable roots scanned in tau and bisected.
title: "Ankle-hip model: critical delay over the ankle's proportional gain"
model: ankle-hip
switches:
  preset: winter70
  parameters:
    Kp: [[950, 213], [213, 213]]     # N m/rad
    Kd: [[831, 226], [226, 85]]      # N m s/rad
  tau_max: 0.3
  sweep: {name: "Kp[1,1]", start: 750, stop: 1800, num: 43}
