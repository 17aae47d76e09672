# Zhang, Stepan & Insperger 2018, figure 4: the critical delay tau_c of the first Hopf
# point versus the acceleration gain A (shaded: stable upright), coloured by the sense
# of the bifurcation, and the frequency omega_c/2pi at the loss of stability. Point M
# (Kp = 1200 N m/rad, Kd = 200 N m s/rad), alpha = 15 N m. A = Ka/J_A from 0 to 0.95
# (the paper's range is not printed; |A| < 1 is required).
title: "Zhang et al. 2018, fig. 4: tau_c and omega_c/2pi versus A, alpha = 15 N m"
preset: zhang2018
parameters: {Kp: 1200.0, Kd: 200.0, alpha: 15.0}
hopf:
  sweep: {name: Ka, start: 0.0, stop: 57.0, num: 200}   # A = Ka/60 from 0 to 0.95
