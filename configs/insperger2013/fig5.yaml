# Insperger, Milton & Stepan 2013, figure 5: stable domains of PD and PDA control in the
# (Kp, Kd) plane for the parameters of Loram & Lakie 2002 (2013 table 2): (a) the mean of
# 15 subjects, (b) subject JR, the smallest passive resistance. PDA gains Ka = 57.51 and
# 48.29 N m s^2/rad give ka = Ka/J = 0.9 for both. Dashed: the PD boundary of the
# first-order Taylor approximation. b_t = 4.011 N m s/rad and tau = 0.2 s for both.
# Our panels (a, b) are the paper's (a), and (c, d) its (b): one panel per controller.
title: "Insperger et al. 2013, fig. 5: PD and PDA, parameters of Loram & Lakie 2002"
form: physical
parameters: {b_t: 4.011, tau: 0.2, g: 9.81}
chart:
  x: {name: Kp, start: 0.0, stop: 4000.0, num: 401}
  y: {name: Kd, start: 0.0, stop: 650.0, num: 401}
  panels:                    # m [kg], l [m], J [kg m^2], k_t [N m/rad], Ka [N m s^2/rad]
    - {m: 75.5, l: 0.92, J: 63.9, k_t: 595.5, Ka: 0.0, label: "(a) mean values: PD"}
    - {m: 75.5, l: 0.92, J: 63.9, k_t: 595.5, Ka: 57.51, label: "(b) mean values: PDA, $K_a$ = 57.51 N m s$^2$ rad$^{-1}$"}
    - {m: 70.9, l: 0.87, J: 53.66, k_t: 217.7, Ka: 0.0, label: "(c) subject JR: PD"}
    - {m: 70.9, l: 0.87, J: 53.66, k_t: 217.7, Ka: 48.29, label: "(d) subject JR: PDA, $K_a$ = 48.29 N m s$^2$ rad$^{-1}$"}
  dcurves: true
  taylor: true
plot: {style: shade, columns: 2}
