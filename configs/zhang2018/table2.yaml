# Zhang, Stepan & Insperger 2018, table 2: characteristic values and sense of the Hopf
# bifurcation for A = 0, 0.2, ..., 0.8 at point M (Kp = 1200 N m/rad, Kd = 200 N m s/rad)
# with saturation limit alpha = 15 N m. Ka = A J_A with J_A = 60 kg m^2.
# `published` holds the printed values (source below), shown beside ours with the
# deviation; see docs/deviations.md for why they differ.
title: "Zhang et al. 2018, table 2: Hopf points at M, alpha = 15 N m"
preset: zhang2018           # mg l = 600 N m, J = 60 kg m^2, k_t = 471 N m/rad, b_t = 0
parameters: {Kp: 1200.0, Kd: 200.0, alpha: 15.0}
hopf:
  sweep: {name: Ka, values: [0.0, 12.0, 24.0, 36.0, 48.0]}   # A = 0, 0.2, 0.4, 0.6, 0.8
published:
  source: "Zhang, Stepan & Insperger 2018, J R Soc Interface 20170771, table 2"
  tau_c: [0.140, 0.168, 0.196, 0.223, 0.251]
  f_c: [0.778, 0.710, 0.659, 0.617, 0.583]
  re_gamma_scaled: [2.259, 2.054, 1.866, 1.693, 1.535]
  re_delta_g: [0.012, 0.0001, -0.014, -0.029, -0.046]
  re_delta_s: [-656.488, -3.945, 311.735, 467.646, 542.313]
  re_delta: [-656.476, -3.945, 311.721, 467.617, 542.267]
  sense: [super, super, sub, sub, sub]
