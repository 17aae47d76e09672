# Stability switches in the delay for the gains of point M of Zhang et al. 2018 with
# A = 0.6 (Ka = 36 N m s^2/rad): every crossing delay up to 2 s from the corrected
# closed forms (eqs. 3.8-3.16) and from root tracking, and the stable interval.
title: "Stability switches at M, A = 0.6"
switches:
  preset: zhang2018
  parameters: {Kp: 1200.0, Kd: 200.0, Ka: 36.0}
  tau_max: 2.0              # s
