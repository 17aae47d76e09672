# Insperger, Milton & Stepan 2013, figure 8: the panels of figure 7 zoomed on the stable
# domain (shaded, 0 unstable exponents), with the counts of the neighbouring domains;
# as in figure 7: D-curves of eq. (3.7) and the number of
# unstable characteristic exponents in each domain, for several system parameters a and
# acceleration gains ka (b = 0). The stable domain (0, shaded) exists only for
# a < a_crit = 2 + 2 ka (appendix A.3): the columns ka = 0.25, 0.5, 0.75 have
# a_crit = 2.5, 3, 3.5, and the rows a = 1, 2.4, 3.4 show it shrink and vanish.
# The paper's own (a, ka) values and ranges are not printed; these show the phenomenon.
# Each panel has its own window around its stable domain (chart.zoom with a panel): near
# a_crit the domain is a sliver beside kp = a below the corner (a, a), 1.6e-3 wide at
# (2.4, 0.25) and 1.7e-3 at (3.4, 0.75); (3.4, 0.25) and (3.4, 0.5) have none. The main
# grid, the common window of figure 7's panels, is computed too (plot.views: zoom
# leaves it out of the figure; `balance plot` of it shows both).
title: "Insperger et al. 2013, fig. 8: zoom on the stable domains, b = 0"
form: insperger2013
parameters: {b: 0.0}
chart:
  x: {name: kp, start: 0.0, stop: 6.0, num: 201}
  y: {name: kd, start: 0.0, stop: 5.0, num: 161}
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
  zoom:                                       # [kp0, kp1, kd0, kd1] per panel
    - {panel: 0, window: [0.9, 1.45, 0.85, 2.25]}
    - {panel: 1, window: [0.9, 1.8, 0.85, 2.45]}
    - {panel: 2, window: [0.85, 2.15, 0.85, 2.45]}
    - {panel: 3, window: [2.3996, 2.4022, 2.39, 2.485]}
    - {panel: 4, window: [2.39, 2.47, 2.37, 2.83]}
    - {panel: 5, window: [2.36, 2.64, 2.35, 3.07]}
    - {panel: 6, window: [3.3, 3.6, 3.2, 3.7]}
    - {panel: 7, window: [3.3, 3.6, 3.2, 3.7]}
    - {panel: 8, window: [3.3996, 3.4022, 3.39, 3.47]}
plot: {style: shade, counts: true, columns: 3, views: zoom}
