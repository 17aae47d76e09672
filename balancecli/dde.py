"""Integration of the neutral balance equation by the method of steps (RK4).

The saturated PDA model (Zhang, Stepan & Insperger 2018, eq. 2.6), divided by J:

    phi'' = -b phi' - k phi + g sin(phi) - (1/s) tanh(s c(t - tau)),
    c = P phi + D phi' + A phi'',            g = m g l / J, k = k_t / J, s = J / alpha,

(s = 0: the linear controller; ``geometric=False``: sin(phi) -> phi).

The step divides the delay, tau = N h. Then the stage times of step n lie exactly one
delay after those of step n - N, and the delayed state *and its derivative* (the
neutral term phi''(t - tau)) are the stored stage values of that step. This is RK4
applied to the smooth system of the method of steps (one copy of the equation per
delay interval), so it keeps order 4 and honours the breakpoints t = k tau: the jump
of phi'' at t = 0 propagates to every multiple of tau and never smooths out.
Vectorised over trajectories: every argument broadcasts to the batch shape, and each
trajectory may have its own delay (its own step h = tau / N).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Trajectory(NamedTuple):
    """Time histories: arrays (n_out, *batch); ``t`` in units of each trajectory's time."""

    t: np.ndarray
    phi: np.ndarray
    dphi: np.ndarray
    ddphi: np.ndarray


def integrate_pda(*, g, k, b, P, D, A, tau, t_end, phi0, sat=0.0, geometric=True,
                  steps_per_delay: int = 50, every: int = 1) -> Trajectory:
    """Integrate from the constant history phi = phi0 on [-tau, 0] up to ``t_end``.

    ``g``, ``k`` [1/s^2], ``b`` [1/s], ``P`` [1/s^2], ``D`` [1/s], ``A`` [1], ``tau``,
    ``t_end`` [s], ``phi0`` [rad], ``sat`` = J/alpha [1/(N m) * kg m^2]; all broadcast.
    Samples every ``every``-th step; phi'' is the one-sided limit from the right at
    each sample. ``t`` is (n_out, *batch) since the steps differ with tau.
    """
    g, k, b, P, D, A, tau, phi0, sat = np.broadcast_arrays(
        *(np.asarray(x, dtype=float) for x in (g, k, b, P, D, A, tau, phi0, sat)))
    N = int(steps_per_delay)
    h = tau / N
    n_steps = int(np.ceil(np.max(t_end / h)))
    linear = sat == 0
    safe_sat = np.where(linear, 1.0, sat)

    def accel(phi, dphi, c):
        torque = np.where(linear, c, np.tanh(safe_sat * c) / safe_sat)
        restoring = g * (np.sin(phi) if geometric else phi)
        return -b * dphi - k * phi + restoring - torque

    shape = phi0.shape
    # Ring buffer of the last N steps' stage values: state (phi, phi') and phi''.
    ring_phi = np.empty((N, 4) + shape)
    ring_dphi = np.empty((N, 4) + shape)
    ring_dd = np.empty((N, 4) + shape)
    c_hist = P * phi0  # history: phi = phi0, phi' = phi'' = 0
    n_out = n_steps // every + 1
    out_t = np.empty((n_out,) + shape)
    out = np.empty((3, n_out) + shape)
    phi, dphi = phi0.copy(), np.zeros(shape)
    weights = (1.0, 2.0, 2.0, 1.0)
    coef = (0.0, 0.5, 0.5, 1.0)
    for n in range(n_steps + 1):
        slot = n % N
        sum_v = np.zeros(shape)
        sum_a = np.zeros(shape)
        sp, sd = phi, dphi
        kv = ka = sum_v  # set by stage 0 before later stages read them
        for i in range(4):
            if i:
                sp = phi + coef[i] * h * kv
                sd = dphi + coef[i] * h * ka
            if n < N:
                c = c_hist
            else:
                c = P * ring_phi[slot, i] + D * ring_dphi[slot, i] + A * ring_dd[slot, i]
            kv, ka = sd, accel(sp, sd, c)
            ring_phi[slot, i], ring_dphi[slot, i], ring_dd[slot, i] = sp, sd, ka
            sum_v += weights[i] * kv
            sum_a += weights[i] * ka
        if n % every == 0:
            j = n // every
            out_t[j] = n * h
            out[0, j], out[1, j], out[2, j] = phi, dphi, ring_dd[slot, 0]
        if n == n_steps:
            break
        phi = phi + h / 6 * sum_v
        dphi = dphi + h / 6 * sum_a
    return Trajectory(out_t, out[0], out[1], out[2])
