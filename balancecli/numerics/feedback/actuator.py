"""The actuator of the family: u(c) = tanh(s c) / s, saturating at |u| = 1/s.

Zhang, Stepan & Insperger 2018, eq. 2.6 (alpha tanh(Qc / alpha), divided by J, so that
s = J / alpha); the stick's hand is the same with s = 1/(B u_max). s = 0 is the linear
actuator u = c. The bodies of several joints keep the torque form alpha tanh(c / alpha)
(:func:`saturated_torque`), which rounds differently. Arrays broadcast.
"""

from __future__ import annotations

import numpy as np


def saturated(c, s):
    """u(c) = tanh(s c)/s (c where s = 0)."""
    s = np.asarray(s, dtype=float)
    if s.ndim == 0:
        return np.tanh(s * c) / s if s else c
    return saturation(s)(c)


def saturation(s):
    """The actuator of saturation ``s`` as a function c -> u(c), the branch of each
    element (linear where s = 0, tanh elsewhere) decided once, for the step loops."""
    s = np.asarray(s, dtype=float)
    linear = s == 0
    safe = np.where(linear, 1.0, s)

    def u(c):
        return np.where(linear, c, np.tanh(safe * c) / safe)
    return u


def saturated_torque(c, alpha):
    """alpha tanh(c / alpha) (c where alpha = inf): the actuator with its limit alpha in
    the units of c (the joint torques of
    :mod:`balancecli.numerics.integration.integrate_joints`)."""
    alpha = np.asarray(alpha, dtype=float)
    finite = np.isfinite(alpha)
    safe = np.where(finite, alpha, 1.0)
    return np.where(finite, safe * np.tanh(c / safe), c)


def saturated_slope(c, s):
    """du/dc = sech^2(s c)."""
    return 1.0 / np.cosh(np.asarray(s, dtype=float) * c) ** 2
