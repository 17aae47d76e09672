"""Time histories of the neutral balance models, vectorised over trajectories.

The models (divided by J; Zhang, Stepan & Insperger 2018, eq. 2.6; Insperger, Milton &
Stepan 2013, eqs. 3.1-3.5):

    phi'' = -b phi' - k phi + g G(phi) - u(c),    c = P phi_tau + D phi'_tau + A phi''_tau

with g = m g l / J, k = k_t / J, G = sin (``geometric=True``) or the identity, and the
actuator u(c) = tanh(s c)/s (saturation, s = J/alpha; s = 0: linear). With a dead zone
(2013) each term of c is switched off while its delayed signal is below its threshold.
The control torque is Q = J u(c) [N m].

Two methods:

* ``rk4`` (default): the step divides the delay, tau = N h. Then the stage times of
  step n lie exactly one delay after those of step n - N, and the delayed state and
  *its derivative* (the neutral term phi''(t - tau)) are that step's stored stage
  values. This is RK4 applied to the smooth system of the method of steps, so it keeps
  order 4 and honours the breakpoints t = k tau: the jump of phi'' at t = 0 propagates
  to every multiple of tau and never smooths out. With a dead zone the right-hand
  side switches inside steps and the order drops to one (measured in the tests); the
  switching is sharp in the model itself.
* ``semi-discretisation``: the zeroth-order semi-discretisation of Insperger & Stepan
  (2011), as the 2013 paper used for its fig. 6: over each step the delayed terms and
  the geometric remainder g (G(phi) - phi) are frozen and the linear part
  phi'' + b phi' - a phi is solved exactly (matrix exponential). First order.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.linalg import expm

OK = 0
FELL = 1  # |phi| exceeded the fall angle
NONFINITE = 2  # the solution stopped being finite (stopped there)
FLAG_MEANINGS = "ok fell nonfinite"
METHODS = ("rk4", "semi-discretisation")


class Simulation(NamedTuple):
    """Samples (n_out, *batch) of t [s], phi [rad], phi' [rad/s], phi'' [rad/s^2] and
    the control torque per J [1/s^2] (times J: N m); ``fall_time`` [s] (NaN if none)
    and ``status`` per trajectory."""

    t: np.ndarray
    phi: np.ndarray
    dphi: np.ndarray
    ddphi: np.ndarray
    torque: np.ndarray
    fall_time: np.ndarray
    status: np.ndarray


def simulate(*, g, k, b, P, D, A, tau, t_end, phi0, dphi0=0.0, sat=0.0, geometric=True,
             deadzone=None, fall_angle=np.inf, steps_per_delay: int = 50, every: int = 1,
             method: str = "rk4") -> Simulation:
    """Integrate from the history phi(t) = phi0 + dphi0 t on [-tau, 0] to ``t_end``.

    All parameters broadcast to the batch shape; each trajectory has its own step
    h = tau / steps_per_delay. ``deadzone`` = (phi_s, dphi_s, ddphi_s) thresholds
    [rad, rad/s, rad/s^2] or None. Samples every ``every``-th step; phi'' and the
    torque are the limits from the right at each sample. A trajectory stops (its
    samples are NaN from then on) when |phi| > fall_angle or the solution is no longer
    finite.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)} (got {method!r})")
    g, k, b, P, D, A, tau, phi0, dphi0, sat, fall = np.broadcast_arrays(
        *(np.asarray(x, dtype=float) for x in (g, k, b, P, D, A, tau, phi0, dphi0, sat,
                                                fall_angle)))
    N = int(steps_per_delay)
    h = tau / N
    n_steps = int(np.ceil(np.max(np.asarray(t_end) / h)))
    linear = sat == 0
    safe = np.where(linear, 1.0, sat)
    thresholds = None if deadzone is None else [np.asarray(x, dtype=float) for x in deadzone]

    def control(pt, dpt, ddpt):
        if thresholds is not None:
            pt = np.where(np.abs(pt) >= thresholds[0], pt, 0.0)
            dpt = np.where(np.abs(dpt) >= thresholds[1], dpt, 0.0)
            ddpt = np.where(np.abs(ddpt) >= thresholds[2], ddpt, 0.0)
        c = P * pt + D * dpt + A * ddpt
        return np.where(linear, c, np.tanh(safe * c) / safe)

    def gravity(phi):
        return g * (np.sin(phi) if geometric else phi) - k * phi

    def history(t):
        """phi, phi', phi'' of the initial function at t <= 0."""
        return phi0 + dphi0 * t, dphi0, np.zeros_like(phi0)

    step = _rk4_step if method == "rk4" else _sd_stepper(g, k, b, h, geometric)
    shape = phi0.shape
    ring = np.empty((3, N, 4) + shape)  # stage values of the last N steps: phi, phi', phi''
    n_out = n_steps // every + 1
    out = np.full((4, n_out) + shape, np.nan)
    out_t = np.empty((n_out,) + shape)
    phi, dphi = phi0.copy(), dphi0.copy()
    alive = np.ones(shape, dtype=bool)
    status = np.zeros(shape, dtype=np.int8)
    fall_time = np.full(shape, np.nan)
    # Overflow is data here (status NONFINITE), not an error to warn about.
    with np.errstate(over="ignore", invalid="ignore"):
        for n in range(n_steps + 1):
            t = n * h
            slot = n % N
            if n < N:
                delayed = [history(t + c * h - tau) for c in STAGE_NODES]
            else:
                delayed = [(ring[0, slot, i], ring[1, slot, i], ring[2, slot, i]) for i in range(4)]
            new_phi, new_dphi, stages = step(phi, dphi, h, delayed, control, gravity, b)
            for i, (sp, sd, sa) in enumerate(stages):
                ring[0, slot, i], ring[1, slot, i], ring[2, slot, i] = sp, sd, sa
            if n % every == 0:
                j = n // every
                out_t[j] = t
                u0 = control(*delayed[0])
                out[:, j] = np.where(alive, [phi, dphi, stages[0][2], u0], np.nan)
            if n == n_steps:
                break
            bad = alive & ~(np.isfinite(new_phi) & np.isfinite(new_dphi))
            fell = alive & ~bad & (np.abs(new_phi) > fall)
            status[bad], status[fell] = NONFINITE, FELL
            fall_time = np.where(fell, t + h, np.where(bad, t, fall_time))
            alive &= ~(bad | fell)
            phi = np.where(alive | fell, new_phi, phi)
            dphi = np.where(alive | fell, new_dphi, dphi)
            if not alive.any():
                out = out[:, : n // every + 1]
                out_t = out_t[: n // every + 1]
                break
    return Simulation(out_t, out[0], out[1], out[2], out[3], fall_time, status)


STAGE_NODES = (0.0, 0.5, 0.5, 1.0)
_WEIGHTS = (1.0, 2.0, 2.0, 1.0)


def _rk4_step(phi, dphi, h, delayed, control, gravity, b):
    """One RK4 step with the delayed terms at the stage times (stage-aligned)."""
    stages = []
    sum_v = np.zeros_like(phi)
    sum_a = np.zeros_like(phi)
    kv = ka = sum_v
    for i, c in enumerate(STAGE_NODES):
        sp = phi + c * h * kv if i else phi
        sd = dphi + c * h * ka if i else dphi
        kv, ka = sd, gravity(sp) - b * sd - control(*delayed[i])
        stages.append((sp, sd, ka))
        sum_v += _WEIGHTS[i] * kv
        sum_a += _WEIGHTS[i] * ka
    return phi + h / 6 * sum_v, dphi + h / 6 * sum_a, stages


def _sd_stepper(g, k, b, h, geometric):
    """The zeroth-order semi-discretisation step (Insperger & Stepan 2011, ch. 3).

    With a = g - k, x = (phi, phi'): x' = M x + (0, f), M = [[0, 1], [a, -b]], f frozen
    over the step; x_{n+1} = Phi x_n + Gamma f_n, Phi = e^{M h}, Gamma = int_0^h e^{M s}
    ds (0, 1)^T, from one matrix exponential of the augmented 3x3 matrix per trajectory.
    """
    a = g - k
    shape = np.shape(a)
    Phi = np.empty(shape + (2, 2))
    Gam = np.empty(shape + (2,))
    for idx in np.ndindex(shape):
        Maug = np.zeros((3, 3))
        Maug[0, 1] = 1.0
        Maug[1, 0], Maug[1, 1], Maug[1, 2] = a[idx], -b[idx], 1.0
        E = expm(Maug * h[idx])
        Phi[idx], Gam[idx] = E[:2, :2], E[:2, 2]

    def step(phi, dphi, h_, delayed, control, gravity, b_):
        remainder = gravity(phi) - a * phi  # g (G(phi) - phi)
        f = remainder - control(*delayed[0])
        acc = a * phi - b_ * dphi + f
        new_phi = Phi[..., 0, 0] * phi + Phi[..., 0, 1] * dphi + Gam[..., 0] * f
        new_dphi = Phi[..., 1, 0] * phi + Phi[..., 1, 1] * dphi + Gam[..., 1] * f
        stage = (phi, dphi, acc)
        return new_phi, new_dphi, [stage] * 4

    return step


class Trajectory(NamedTuple):
    """Time histories of :func:`integrate_pda` (kept for the tests of issue 3)."""

    t: np.ndarray
    phi: np.ndarray
    dphi: np.ndarray
    ddphi: np.ndarray


def integrate_pda(*, g, k, b, P, D, A, tau, t_end, phi0, sat=0.0, geometric=True,
                  steps_per_delay: int = 50, every: int = 1) -> Trajectory:
    """:func:`simulate` with the default RK4 and a constant history (no fall angle)."""
    s = simulate(g=g, k=k, b=b, P=P, D=D, A=A, tau=tau, t_end=t_end, phi0=phi0, sat=sat,
                 geometric=geometric, steps_per_delay=steps_per_delay, every=every)
    return Trajectory(s.t, s.phi, s.dphi, s.ddphi)
