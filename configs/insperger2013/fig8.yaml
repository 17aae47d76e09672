# Insperger, Milton & Stepan 2013, figure 8: the panels of figure 7 zoomed on the stable
# domain (shaded, 0 unstable exponents), with the counts of the neighbouring domains;
# as in figure 7: D-curves of eq. (3.7) and the number of
# unstable characteristic exponents in each domain, for several system parameters a and
# acceleration gains ka (b = 0). The stable domain (0, shaded) exists only for
# a < a_crit = 2 + 2 ka (appendix A.3): the columns ka = 0.25, 0.5, 0.75 have
# a_crit = 2.5, 3, 3.5, and the rows a = 1, 2.4, 3.4 show it shrink and vanish.
# The paper's own (a, ka) values and ranges are not printed; these show the phenomenon.
title: "Insperger et al. 2013, fig. 8: zoom on the stable domains, b = 0"
form: insperger2013
parameters: {b: 0.0}
chart:
  x: {name: kp, start: 0.0, stop: 6.0, num: 401}
  y: {name: kd, start: 0.0, stop: 5.0, num: 301}
  panels:
    - {a: 1.0, ka: 0.25}
    - {a: 1.0, ka: 0.5}
    - {a: 1.0, ka: 0.75}
    - {a: 2.4, ka: 0.25}
    - {a: 2.4, ka: 0.5}
    - {a: 2.4, ka: 0.75}
    - {a: 3.4, ka: 0.25}
    - {a: 3.4, ka: 0.5}
    - {a: 3.4, ka: 0.75}
  dcurves: true
plot: {style: shade, counts: true, columns: 3}
