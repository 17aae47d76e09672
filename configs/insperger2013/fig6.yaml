# Insperger, Milton & Stepan 2013, figure 6: dead-zone PDA control of subject JR (2013
# table 2) with the gains of table 3 (Kp = 804.9 N m/rad, Kd = 268.3 N m s/rad,
# Ka = 48.29 N m s^2/rad; dimensionless 0.6, 1, 0.9), sensory thresholds 0.004 rad,
# rad/s, rad/s^2, step 1 ms, phi(0) = 0.001 rad. Dead-zone bands shaded. The paper used
# the zeroth-order semi-discretisation; `method: rk4` gives the same picture.
title: "Insperger et al. 2013, fig. 6: dead-zone PDA control, subject JR"
preset: loram-jr
parameters: {Kp: 804.9, Kd: 268.3, Ka: 48.29}
simulate:
  t_end: 60.0               # s (the paper's window is not printed)
  dt: 0.001                 # s
  phi0: [0.001]             # rad
  deadzone: {phi: 0.004, dphi: 0.004, ddphi: 0.004}
  method: semi-discretisation
  every: 10                 # store every 10 ms
plot: {zoom: [40.0, 46.0]}    # a window beside the whole run shows the discontinuities
