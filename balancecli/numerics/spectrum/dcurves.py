"""D-subdivision curves in the plane of the proportional and derivative gains.

Along a D-curve the characteristic function has a root on the imaginary axis, so the
number of unstable roots can change only there (Insperger et al. 2013, section 4 and
appendix A.1; Stepan 1989). In the scaled exponent s = i w (w = omega tau):

* w = 0 (a real root s = 0):  p = alpha, d arbitrary                     (2013 eq. 4.5)
* w > 0 (a pair s = +-i w):   p = (w^2 + alpha) cos w + beta w sin w + ka w^2,
                              d = (w^2 + alpha) sin(w) / w - beta cos w     (2013 eq. 4.10)

(4.10 reduces to 4.6 for beta = 0.) Also the PD stability boundary of the first-order
Taylor approximation of the delayed terms that 2013 fig. 4 draws dashed (after Asai et
al. 2009): phi(t - tau) ~ phi - tau phi', phi'(t - tau) ~ phi' - tau phi''.
"""

from __future__ import annotations

import numpy as np


def dcurve_real(alpha):
    """The w = 0 D-curve: the scaled proportional gain p = alpha (2013 eq. 4.5)."""
    return np.asarray(alpha, dtype=float)


def dcurve_pair(w, alpha, beta=0.0, ka=0.0):
    """Scaled gains (p, d) at which s = +-i w are roots of D (2013 eq. 4.10).

    ``w`` > 0 is the scaled crossing frequency omega * tau (array).
    """
    w = np.asarray(w, dtype=float)
    c, s = np.cos(w), np.sin(w)
    p = (w * w + alpha) * c + beta * w * s + ka * w * w
    d = (w * w + alpha) * s / w - beta * c
    return p, d


def taylor_pd_boundary(alpha, beta):
    """Corners of the stable triangle of the first-order Taylor approximation (PD).

    With phi(t-1) ~ phi - phi' and phi'(t-1) ~ phi' - phi'' (time scaled by tau) the
    linear equation becomes (1 - d) phi'' + (beta + d - p) phi' + (p - alpha) phi = 0,
    stable (for d < 1) iff p > alpha, d > p - beta and d < 1: a triangle with corners
    (alpha, alpha - beta), (1 + beta, 1) and (alpha, 1) in the scaled (p, d) plane.
    Returns the closed polygon as two arrays (p, d); empty if the triangle is empty.
    """
    if 1 + beta <= alpha:
        return np.array([]), np.array([])
    p = np.array([alpha, 1 + beta, alpha, alpha])
    d = np.array([alpha - beta, 1.0, 1.0, alpha - beta])
    return p, d


def crossing_frequencies(w_max: float, n: int = 4000) -> np.ndarray:
    """A fine grid of scaled frequencies (0, w_max] on which to draw the spiral."""
    return np.linspace(w_max / n, w_max, n)
