"""The delayed PDA feedback of the family, written once: each level's one function.

The control argument is the proportional-derivative-acceleration feedback of the delayed
signals (Insperger, Milton & Stepan 2013, eqs. 3.1-3.5; Zhang, Stepan & Insperger 2018,
eq. 2.6),

    c = P phi(t - tau) + D phi'(t - tau) + A phi''(t - tau),

where with a sensory dead zone (2013, the model of its fig. 6) each term is switched off
while its delayed signal is below its threshold, and the actuator turns it into
u(c) = tanh(s c)/s (:func:`balancecli.numerics.feedback.actuator.saturated`; s = 0: linear).
Two levels:

* arrays (the numpy integrators): :func:`argument` (c, also for gain matrices) and
  :func:`law` (u as a function of the delayed signals, its actuator branch decided once
  per batch);
* one point in plain scalar arithmetic, for the compiled kernel (numba): :func:`point`.

The two levels do the same operations in the same order: the same numbers, but for
tanh, which numpy's loops and the compiled code may round 1 ulp apart
(tests/numerics/test_rules.py; tests/numerics/test_kernels.py compares the integrators they serve).
"""

from __future__ import annotations

import numpy as np

from .actuator import saturation


def dead_zone(x, threshold):
    """x where |x| >= threshold, else 0 (arrays broadcast)."""
    return np.where(np.abs(x) >= threshold, x, 0.0)


def argument(phi, dphi, ddphi, P, D, A, thresholds=None, apply=np.multiply):
    """c = P phi + D phi' + A phi'' of delayed signals (arrays broadcast), each term off
    below its threshold where ``thresholds`` = (phi_s, dphi_s, ddphi_s) [rad, rad/s,
    rad/s^2] is given. ``apply(gain, signal)``: how a gain acts (for several joints the
    matrix product over the last axis,
    :func:`balancecli.numerics.integration.integrate_joints.apply`)."""
    if thresholds is not None:
        phi, dphi, ddphi = (dead_zone(x, t) for x, t in zip((phi, dphi, ddphi), thresholds))
    return apply(P, phi) + apply(D, dphi) + apply(A, ddphi)


def law(P, D, A, s, thresholds=None):
    """u(phi, phi', phi'') of the delayed signals: :func:`argument` through the actuator
    of saturation ``s`` (arrays of the batch shape; each element's branch, linear or
    tanh, decided here once)."""
    actuator = saturation(s)

    def u(phi, dphi, ddphi):
        return actuator(argument(phi, dphi, ddphi, P, D, A, thresholds))
    return u


def point(phi, dphi, ddphi, P, D, A, s, thresholds, dead):
    """:func:`law` at one point, for the compiled kernel: scalars, ``thresholds`` a
    sequence of three and ``dead`` whether any of them is positive (without a dead zone
    the signals pass as they are, NaN included)."""
    if dead:
        phi = phi if abs(phi) >= thresholds[0] else 0.0
        dphi = dphi if abs(dphi) >= thresholds[1] else 0.0
        ddphi = ddphi if abs(ddphi) >= thresholds[2] else 0.0
    c = P * phi + D * dphi + A * ddphi
    return c if s == 0.0 else np.tanh(s * c) / s
