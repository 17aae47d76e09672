# Insperger, Milton & Stepan 2013, figure 3: stability chart of eq. (3.7) in the plane of
# the dimensionless gains (kp, kd) for a = 2, b = 0, ka = 0.5 (PDA controller). D-curves
# (eqs. 4.5, 4.6), the number of unstable characteristic exponents in each domain, and a
# zoom on the stable domain (shaded). The paper does not print its ranges: kp in
# [-40, 40], kd in [-30, 30] shows three turns of the spiral; the zoom frames the stable
# domain, which touches (kp, kd) = (a, a) = (2, 2).
title: "Insperger et al. 2013, fig. 3: a = 2, b = 0, ka = 0.5"
form: insperger2013       # time scaled by the delay: a, b, kp, kd, ka all dimensionless
parameters: {a: 2.0, b: 0.0, ka: 0.5}
chart:
  x: {name: kp, start: -40.0, stop: 40.0, num: 801}
  y: {name: kd, start: -30.0, stop: 30.0, num: 601}
  dcurves: true
  zoom: [[1.8, 2.4, 1.8, 2.8]]   # the stable domain
plot: {style: shade, counts: true, omega: true}
