"""Limits of stabilisability: the critical system parameter and the critical delay.

Insperger, Milton & Stepan 2013, section 4 (time scaled by the delay): no gains (kp, kd)
stabilise eq. (3.7) once the dimensionless a tau^2 of the linearisation exceeds

    a_crit = 2 + 2 ka + 2 b        (eqs. 4.1, 4.3, 4.7, 4.11; PD: ka = 0),

and since |ka| < 1 the PDA limits are 4 and 4 + 2b. Solving a(tau) = a_crit(b(tau))
for tau gives the critical delays (eqs. 4.2, 4.4, 4.8, 4.12)

    tau_crit = b/a + sqrt(b^2/a^2 + c/a)   (a, b in physical time),

c = 2 (PD) or 4 (PDA). :func:`a_crit_numeric` confirms a_crit independently: a
search over the gains (the chart
engine, :func:`stabilisable`) finds stable gains below a_crit and none above.
"""

from __future__ import annotations

import numpy as np

from . import roots


def a_crit(b=0.0, ka=0.0):
    """Critical dimensionless system parameter 2 + 2 ka + 2 b (2013 section 4, A.3)."""
    return 2 + 2 * np.asarray(ka, dtype=float) + 2 * np.asarray(b, dtype=float)


def tau_crit(*, a, b=0.0, controller: str = "PD"):
    """Critical delay [s] beyond which no gains stabilise (2013 eqs. 4.2, 4.4, 4.8, 4.12).

    ``a`` [1/s^2], ``b`` [1/s] of the linearisation in physical time; ``controller``
    "PD" (ka = 0) or "PDA" (the limit |ka| -> 1). Requires a > 0.
    """
    return tau_crit_of_ka(a=a, b=b, ka={"PD": 0.0, "PDA": 1.0}[controller])


def tau_crit_of_ka(*, a, b=0.0, ka=0.0):
    """Critical delay for a given acceleration gain ka: a tau^2 = 2 + 2 ka + 2 b tau,

    tau = b/a + sqrt(b^2/a^2 + (2 + 2 ka)/a).
    """
    a = np.asarray(a, dtype=float)
    r = np.asarray(b, dtype=float) / a
    return r + np.sqrt(r**2 + (2 + 2 * np.asarray(ka, dtype=float)) / a)


CORNER_OFFSET = 1e-7
"""kp - alpha on the searched segment: just right of the D-curve of the zero root."""

KD_OFFSETS = np.logspace(-6, 0.5, 240)
"""kd - (alpha - beta) on the searched segment, dense near the corner."""


def stabilisable(alpha, beta, ka):
    """Whether some gains stabilise, by search along the edge of the stable domain.

    Near a_crit the stable domain is a sliver beside the D-curve kp = alpha, ending at
    the corner (kp, kd) = (alpha, alpha - beta) where that line meets the spiral (2013
    appendix A.3; there D has a double root at 0, a triple one at a_crit). The search
    runs the chart engine on the segment kp = alpha + 1e-7, kd = alpha - beta + KD_OFFSETS,
    for all alphas at once. Returns (bool array, width of the stable kd-interval found).
    """
    alpha = np.atleast_1d(np.asarray(alpha, dtype=float))
    beta = np.broadcast_to(beta, alpha.shape).astype(float)
    ka = np.broadcast_to(ka, alpha.shape).astype(float)
    kd = (alpha - beta)[:, None] + KD_OFFSETS
    col = lambda x: np.broadcast_to(x[:, None], kd.shape)  # noqa: E731
    sp = roots.rightmost(col(alpha), col(beta), col(alpha + CORNER_OFFSET), kd, col(ka))
    stable = ((sp.n_unstable == 0) & (sp.status == roots.OK)).reshape(kd.shape)
    width = np.where(stable, kd, -np.inf).max(axis=1) - np.where(stable, kd, np.inf).min(axis=1)
    return stable.any(axis=1), np.where(stable.any(axis=1), width, 0.0)


def a_crit_numeric(b=0.0, ka=0.0, a_max: float = 8.0, rounds: int = 4, points: int = 17):
    """a_crit from the gains search (:func:`stabilisable`), independent of the closed form.

    Each round tests ``points`` values of a in the current bracket at once and keeps
    the interval where stabilisability is lost; four rounds resolve a_crit to about
    a_max / 16^4.
    """
    lo, hi = 0.0, a_max
    for _ in range(rounds):
        a = np.linspace(lo, hi, points)
        ok, _ = stabilisable(np.maximum(a, 1e-9), b, ka)
        lost = np.nonzero(~ok)[0]
        if lost.size == 0 or lost[0] == 0:
            return np.nan
        lo, hi = a[lost[0] - 1], a[lost[0]]
    return 0.5 * (lo + hi)
