"""Where characteristic roots cross the imaginary axis as the delay varies.

Physical time (2018 form), for the linear class of every model (Zhang et al. 2018,
eq. 3.2; :mod:`balancecli.models.base`):

    D(lambda) = lambda^2 + b lambda - a + (P + D lambda + A lambda^2) exp(-lambda tau).

**Closed forms** (corrected 2018 eqs. 3.8-3.16, with damping): lambda = i omega solves
D = 0 iff F(omega) = (1 - A^2) omega^4 + (2a + b^2 + 2AP - D^2) omega^2 + a^2 - P^2
= 0 (the printed -2AP is a sign error, docs/deviations.md), and then
exp(-i omega tau) = (omega^2 - i b omega + a) / (P + i D omega - A omega^2).

**Root tracking**, independent of them: the certified unstable count of the chart engine
(:func:`balancecli.numerics.spectrum.roots.rightmost`) scanned in tau, the change located by
bisection or refined by Newton on D(i omega, tau) = 0.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..flags import CrossingStatus, meanings
from . import roots

# Status flags of a Hopf computation (defined in flags.py; these names are kept).
OK = CrossingStatus.OK
NO_CROSSING = CrossingStatus.NO_CROSSING
UNSTABLE_AT_ZERO_DELAY = CrossingStatus.UNSTABLE_AT_ZERO_DELAY
DEGENERATE = CrossingStatus.DEGENERATE
FLAG_MEANINGS = meanings(CrossingStatus)



def frequency_scale(a, b, P, D, omega=None):
    """A frequency [1/s] of the equation, max(sqrt|a|, sqrt|P|, |b|, |D|, |omega|) rounded
    up to a power of 2 (1 where all are 0 or one is not finite), elementwise.

    In its units the closed forms below are evaluated on numbers of order 1: dividing
    by a power of 2 is exact, so where nothing overflows the results are the unscaled
    ones bit for bit, and at gains of 1e300 (a^2 - P^2, omega^3 = 1e447) nothing does.
    """
    parts = [np.sqrt(np.abs(a)), np.sqrt(np.abs(P)), np.abs(b), np.abs(D)]
    m = np.maximum.reduce(np.broadcast_arrays(
        *(parts if omega is None else [*parts, np.abs(omega)])))
    m = np.where(np.isfinite(m) & (m > 0), m, 1.0)
    return np.ldexp(1.0, np.minimum(np.frexp(m)[1], 1023))  # (2^1024 is inf)


def crossing_frequencies(a, b, P, D, A):
    """The (up to two) positive omega with F(omega) = 0, shape (..., 2), NaN if absent.

    F(omega) = (1 - A^2) omega^4 + (2a + b^2 + 2AP - D^2) omega^2 + a^2 - P^2 (the
    corrected 2018 eq. 3.10, with damping); the larger root first (eq. 3.11). Evaluated
    in units of :func:`frequency_scale` (a^2 - P^2 overflowed from P = 1e154 1/s^2 on:
    no crossing was found, and none of the 1e148 switches up to 1 s at P = 1e298).
    """
    a, b, P, D, A = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (a, b, P, D, A)))
    s = frequency_scale(a, b, P, D)
    a, b, P, D = a / s / s, b / s, P / s / s, D / s  # exact
    c4 = 1 - A**2
    c2 = 2 * a + b**2 + 2 * A * P - D**2
    c0 = a**2 - P**2
    disc = c2**2 - 4 * c4 * c0
    sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
    with np.errstate(invalid="ignore", divide="ignore"):
        z = np.stack([(-c2 + sq) / (2 * c4), (-c2 - sq) / (2 * c4)], axis=-1)
        w = np.where(z > 0, np.sqrt(np.where(z > 0, z, 1.0)), np.nan)
    return w * s[..., None]


def crossing_phase(omega, a, b, P, D, A):
    """theta in [0, 2 pi) with omega tau = theta + 2 k pi at a crossing (2018 eqs. 3.8, 3.9).

    From exp(-i omega tau) = (omega^2 - i b omega + a) / (P + i D omega - A omega^2),
    a ratio of numbers of order 1 in units of :func:`frequency_scale`.
    """
    s = frequency_scale(a, b, P, D, omega)
    w, a, b, P, D = omega / s, a / s / s, b / s, P / s / s, D / s
    with np.errstate(invalid="ignore", divide="ignore"):
        z = (w**2 - 1j * b * w + a) / (P + 1j * D * w - A * w**2)
    return np.mod(-np.angle(z), 2 * np.pi)


def derivatives(omega, tau, a, b, P, D, A):
    """Lambda = dD/dlambda and T = dD/dtau at lambda = i omega (closed form)."""
    lam = 1j * omega
    E = np.exp(-lam * tau)
    q = P + D * lam + A * lam**2
    Lam = 2 * lam + b + (D + 2 * A * lam) * E - tau * q * E
    T = -lam * q * E
    return Lam, T


def root_tendency(omega, tau, a, b, P, D, A):
    """gamma = d lambda / d tau at the crossing [1/s^2] (2018 eq. 3.13, physical time).

    In units of s = :func:`frequency_scale` (lambda = s mu, tau = sigma / s: dD/dtau =
    s^3 T', dD/dlambda = s Lambda', gamma = s^2 gamma'), where T ~ omega^3 does not
    overflow; only gamma itself may, to inf of the right sign.
    """
    s = frequency_scale(a, b, P, D, omega)
    Lam, T = derivatives(omega / s, np.asarray(tau) * s, a / s / s, b / s, P / s / s, D / s, A)
    with np.errstate(over="ignore"):
        return -T / Lam * s**2


class Switches(NamedTuple):
    """Stability switches for fixed gains, sorted by delay (see :func:`stability_switches`)."""

    tau: np.ndarray  # crossing delays [s]
    omega: np.ndarray  # crossing frequencies [rad/s]
    direction: np.ndarray  # +1: a pair crosses to the right as tau grows, -1: to the left
    n_unstable: np.ndarray  # number of unstable roots just after each switch


def stability_switches(a, b, P, D, A, tau_max: float) -> Switches:
    """Every delay in (0, tau_max] at which a root pair crosses the imaginary axis.

    Scalar parameters. The count starts from tau -> 0+, where the equilibrium is stable
    iff P > a, b + D > 0 and |A| < 1 (the equation (1 + A) lambda^2 + (b + D) lambda
    + P - a = 0 and the neutral chain), and changes by 2 at each crossing.
    """
    taus, omegas, dirs = [], [], []
    for w in crossing_frequencies(a, b, P, D, A):
        if not np.isfinite(w):
            continue
        theta = crossing_phase(w, a, b, P, D, A)
        k = np.arange(int(np.floor((tau_max * w - theta) / (2 * np.pi))) + 1)
        t = (theta + 2 * np.pi * k) / w
        t = t[(t > 0) & (t <= tau_max)]
        g = root_tendency(w, t, a, b, P, D, A)
        taus.append(t)
        omegas.append(np.full(t.size, w))
        dirs.append(np.sign(g.real).astype(int))
    tau = np.concatenate(taus) if taus else np.array([])
    order = np.argsort(tau)
    tau = tau[order]
    omega = np.concatenate(omegas)[order] if taus else np.array([])
    direction = np.concatenate(dirs)[order] if taus else np.array([], dtype=int)
    n0 = unstable_at_zero_delay(a, b, P, D, A)
    return Switches(tau, omega, direction, n0 + 2 * np.cumsum(direction))


ON_AXIS_TOL = 1e-9
"""A delay-free root with |Re| below this (relative to 1 + |root|) lies on the axis; for
one joint, whose real part is -(b + D) / (2 (1 + A)) exactly, a pair whose b + D is below
this relative to |b| + |D| (:func:`unstable_at_zero_delay`)."""


def unstable_at_zero_delay(a, b, P, D, A) -> int:
    """Unstable roots as tau -> 0+ (|A| < 1): those of (1+A) l^2 + (b+D) l + (P - a);
    a pair on the imaginary axis (no damping, b + D = 0) counts where a small delay
    moves it, by the sign of Re d lambda/d tau at tau = 0 (the pure P controller's
    pair moves right: unstable at every delay).

    Counted from the signs of the coefficients (the Routh-Hurwitz conditions of a
    quadratic), not from computed roots: with c2 = 1 + A > 0, a root lies right of the
    axis for c0 = P - a < 0 (one), and for c0 > 0 both do if c1 = b + D < 0. The roots
    of np.roots lost the small one of two of very different sizes (b = -1e300: it
    underflowed to 0; b = -1e100: 1e-97, taken for a root on the axis), counting 1 for
    2. A pair is on the axis where b + D vanishes to ON_AXIS_TOL of |b| + |D| (the
    rounding of the sum), not of |root|: a real part of 5e7 1/s beside 1e149 is not 0."""
    c2, c1, c0 = (float(x) for x in (1 + A, b + D, P - a))
    if c2 <= 0:  # (outside |A| < 1) the quadratic's roots as they are
        r = np.roots([c2, c1, c0])
        return int(np.sum(r.real > 0))
    if c0 <= 0:  # real roots of opposite signs, or 0 (on the axis) and -c1 / c2
        return 1 if c0 < 0 or c1 < 0 else 0
    if abs(c1) <= ON_AXIS_TOL * (abs(float(b)) + abs(float(D))):
        # a pair on the axis (b + D = 0 to rounding, Re = -c1 / (2 c2)): where a delay
        # moves it, at omega = |root| = sqrt(c0 / c2)
        omega = math.sqrt(c0) / math.sqrt(c2)
        return 2 * int(root_tendency(omega, 0.0, a, b, P, D, A).real > 0)
    return 2 if c1 < 0 else 0


def first_crossing(a, b, P, D, A):
    """tau_c and omega_c of the first loss of stability (vectorised), with a status.

    The first delay at which a pair crosses to the right; for b = 0 this is the k = 0
    delay of the larger frequency (2018 eqs. 3.11, 3.16, the corrected forms).
    """
    a, b, P, D, A = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (a, b, P, D, A)))
    w = crossing_frequencies(a, b, P, D, A)
    theta = crossing_phase(w, a[..., None], b[..., None], P[..., None], D[..., None],
                           A[..., None])
    with np.errstate(invalid="ignore"):
        tau = theta / w
        g = root_tendency(w, tau, a[..., None], b[..., None], P[..., None], D[..., None],
                          A[..., None])
    destabilising = np.isfinite(tau) & (g.real > 0)
    tau = np.where(destabilising, tau, np.inf)
    j = np.argmin(tau, axis=-1)[..., None]
    tau_c = np.take_along_axis(tau, j, axis=-1)[..., 0]
    omega_c = np.take_along_axis(w, j, axis=-1)[..., 0]
    stable0 = (P > a) & (b + D > 0) & (np.abs(A) < 1) & (1 + A > 0)
    status = np.where(stable0, np.where(np.isfinite(tau_c), OK, NO_CROSSING),
                      UNSTABLE_AT_ZERO_DELAY)
    tau_c = np.where(status == OK, tau_c, np.nan)
    omega_c = np.where(status == OK, omega_c, np.nan)
    return tau_c, omega_c, status.astype(np.int8)


def critical_delay_numeric(a, b, P, D, A, tau_max, n_grid: int = 64):
    """The first destabilising delay by root tracking, independent of the closed forms.

    Vectorised over parameter arrays: scans tau on a grid in (0, tau_max] with the chart
    engine's certified unstable count, then refines the first change by Newton on
    D(i omega, tau) = 0 (two real equations in omega, tau) from the rightmost root
    there. Returns (tau_c, omega_c), NaN where stability is not lost up to tau_max.
    """
    a, b, P, D, A, tau_max = (np.ravel(x).astype(float) for x in
                              np.broadcast_arrays(a, b, P, D, A, tau_max))
    frac = np.arange(1, n_grid + 1) / n_grid
    tau = tau_max[:, None] * frac
    col = lambda x: x[:, None]  # noqa: E731
    sp = roots.rightmost(col(a) * tau**2, col(b) * tau, col(P) * tau**2, col(D) * tau,
                         col(A) + 0 * tau)
    unstable = (sp.n_unstable != 0).reshape(tau.shape)
    j = np.argmax(unstable, axis=1)
    found = unstable.any(axis=1) & (j > 0)
    rows = np.arange(a.size)
    t = tau[rows, j]
    w = np.abs((sp.root.reshape(tau.shape)[rows, j] / t).imag)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        for _ in range(40):
            lam = 1j * w
            F = lam**2 + b * lam - a + (P + D * lam + A * lam**2) * np.exp(-lam * t)
            Lam, T = derivatives(w, t, a, b, P, D, A)
            # dF = i Lam dw + T dt; Cramer's rule on the 2x2 real system.
            m11, m12, m21, m22 = (1j * Lam).real, T.real, (1j * Lam).imag, T.imag
            det = m11 * m22 - m12 * m21
            dw = (-F.real * m22 + F.imag * m12) / det
            dt = (-F.imag * m11 + F.real * m21) / det
            w, t = w + dw, t + dt
            if np.all(~found | (np.abs(dw) + np.abs(dt) < 1e-14 * (1 + np.abs(w)))):
                break
    ok = found & np.isfinite(t) & (t > 0)
    return np.where(ok, t, np.nan), np.where(ok, w, np.nan)
