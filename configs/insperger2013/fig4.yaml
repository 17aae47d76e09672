# Insperger, Milton & Stepan 2013, figure 4: stable domains (shaded) of the PD and the
# PDA controller in the plane of the physical gains (Kp, Kd), for the parameters of
# Asai et al. 2009 (2013 table 1: m = 60 kg, l = 1 m, J = 60 kg m^2, k_t = 471 N m/rad,
# b_t = 4 N m s/rad, tau = 0.2 s; a = 0.0784, b = 0.013). PDA: Ka = 54 N m s^2/rad, so
# that ka = Ka/J = 0.9. Dashed: the PD boundary of the first-order Taylor approximation
# of the delayed terms (after Asai et al. 2009). Ranges (unstated in the paper) frame
# the PDA domain, the larger one.
title: "Insperger et al. 2013, fig. 4: PD and PDA, parameters of Asai et al. 2009"
form: physical            # Kp [N m/rad], Kd [N m s/rad], Ka [N m s^2/rad], tau [s]
preset: asai2009
chart:
  x: {name: Kp, start: 0.0, stop: 3600.0, num: 401}
  y: {name: Kd, start: 0.0, stop: 600.0, num: 401}
  panels: {name: Ka, values: [0.0, 54.0]}     # PD, then PDA (ka = 0.9)
  dcurves: true
  taylor: true
plot: {style: shade, columns: 2}
