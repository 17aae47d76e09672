"""Stability switches in the delay and the Hopf bifurcation of the saturated PDA model.

Physical time throughout (2018 form): the linearisation (Zhang et al. 2018, eq. 3.2)

    D(lambda) = lambda^2 + b lambda - a + (P + D lambda + A lambda^2) exp(-lambda tau),

and the cubic truncation of the nonlinear equation (2018 eqs. 2.6, 4.2), divided by J,

    L[phi] = phi'' + b phi' - a phi + c(t - tau) = -(g/6) phi^3 + s3 c(t - tau)^3,
    c = P phi + D phi' + A phi'',    g = m g l / J,    s3 = J^2 / (3 alpha^2).

**Crossings** (corrected 2018 eqs. 3.8-3.16, with damping): lambda = i omega solves
D = 0 iff F(omega) = (1 - A^2) omega^4 + (2a + b^2 + 2AP - D^2) omega^2 + a^2 - P^2
= 0 (the printed -2AP is a sign error, SPEC.md section 4), and then
exp(-i omega tau) = (omega^2 - i b omega + a) / (P + i D omega - A omega^2).

**Normal form** by harmonic balance (multiple scales): with phi = r cos(omega t) +
O(r^3) and tau = tau_c + tau_2 r^2, the first harmonic of L[phi] = N(phi) gives
D(i Omega; tau) = 2 r^2 N1, N1 the e^{i theta} coefficient of N(cos theta), so

    tau_2 = -2 Re(N1 / Lambda) / Re(gamma),  Lambda = dD/dlambda,  gamma = dlambda/dtau,

and the bifurcating orbits have amplitude r^2 = kappa (tau - tau_c), kappa = 1/tau_2.
In the convention of the 2018 paper (its table 2, scaled time) the Poincare-Lyapunov
constant is Delta = 8 tau_c N1/Lambda and Re(gamma_scaled) = tau_c Re(gamma), so that
kappa = -4 Re(gamma_scaled) / Re(Delta). The paper's (4.5) prints -8: its constant is
twice ours, and direct simulation sides with ours (tests/test_hopf.py; docs/deviations.md).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import roots

# Status flags of a Hopf computation (CF flag variable).
OK = 0
NO_CROSSING = 1  # no root ever reaches the imaginary axis: no Hopf point
UNSTABLE_AT_ZERO_DELAY = 2  # P <= a, |A| >= 1, ...: no stable equilibrium to lose
DEGENERATE = 3  # Re(Delta) = 0 (to rounding): the cubic term does not decide the sense
FLAG_MEANINGS = "ok no_crossing unstable_at_zero_delay degenerate"

DEGENERATE_TOL = 1e-12
"""|Re(N1/Lambda)| below this times |N1/Lambda| is a degenerate Hopf point."""


def crossing_frequencies(a, b, P, D, A):
    """The (up to two) positive omega with F(omega) = 0, shape (..., 2), NaN if absent.

    F(omega) = (1 - A^2) omega^4 + (2a + b^2 + 2AP - D^2) omega^2 + a^2 - P^2 (the
    corrected 2018 eq. 3.10, with damping); the larger root first (eq. 3.11).
    """
    a, b, P, D, A = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (a, b, P, D, A)))
    c4 = 1 - A**2
    c2 = 2 * a + b**2 + 2 * A * P - D**2
    c0 = a**2 - P**2
    disc = c2**2 - 4 * c4 * c0
    sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
    with np.errstate(invalid="ignore", divide="ignore"):
        z = np.stack([(-c2 + sq) / (2 * c4), (-c2 - sq) / (2 * c4)], axis=-1)
        w = np.where(z > 0, np.sqrt(np.where(z > 0, z, 1.0)), np.nan)
    return w


def crossing_phase(omega, a, b, P, D, A):
    """theta in [0, 2 pi) with omega tau = theta + 2 k pi at a crossing (2018 eqs. 3.8, 3.9).

    From exp(-i omega tau) = (omega^2 - i b omega + a) / (P + i D omega - A omega^2).
    """
    with np.errstate(invalid="ignore", divide="ignore"):
        z = (omega**2 - 1j * b * omega + a) / (P + 1j * D * omega - A * omega**2)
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
    """gamma = d lambda / d tau at the crossing [1/s^2] (2018 eq. 3.13, physical time)."""
    Lam, T = derivatives(omega, tau, a, b, P, D, A)
    return -T / Lam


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


def unstable_at_zero_delay(a, b, P, D, A) -> int:
    """Unstable roots as tau -> 0+ (|A| < 1): those of (1+A) l^2 + (b+D) l + (P - a)."""
    r = np.roots([1 + A, b + D, P - a])
    return int(np.sum(r.real > 0))


class HopfPoint(NamedTuple):
    """The first Hopf point in the delay and its normal form (physical time unless noted).

    ``re_gamma_scaled``, ``re_delta*`` follow 2018 table 2 (time scaled by tau_c).
    """

    tau_c: np.ndarray  # critical delay [s]
    omega_c: np.ndarray  # crossing frequency [rad/s]
    gamma: np.ndarray  # d lambda / d tau at tau_c [1/s^2], complex
    re_gamma_scaled: np.ndarray  # tau_c Re(gamma) [1/s]
    delta_g: np.ndarray  # Poincare-Lyapunov constant, geometric part (2018 convention)
    delta_s: np.ndarray  # saturation part
    amplitude_coefficient: np.ndarray  # kappa [rad^2/s]: max|phi| ~ sqrt(kappa (tau - tau_c))
    status: np.ndarray  # flag, see FLAG_MEANINGS

    @property
    def delta(self):
        return self.delta_g + self.delta_s

    @property
    def re_delta_g(self):
        return self.delta_g.real

    @property
    def re_delta_s(self):
        return self.delta_s.real

    @property
    def re_delta(self):
        return self.delta.real

    @property
    def sense(self):
        """'supercritical' (stable orbits for tau > tau_c) or 'subcritical', per point."""
        s = np.where(self.amplitude_coefficient > 0, "supercritical", "subcritical")
        s = np.where(self.status == OK, s, "undefined")
        return str(s) if s.ndim == 0 else s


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


def cubic_harmonic(omega, tau, P, D, A, g, s3):
    """N1: the e^{i theta} coefficient of -(g/6) phi^3 + s3 c(t - tau)^3 on phi = cos theta.

    With c(t - tau) = Re(H e^{i theta}), H = (P + i D omega - A omega^2) e^{-i omega tau},
    N1 = (3/8) (-g/6 + s3 |H|^2 H), returned as its two parts (geometric, saturation).
    """
    H = (P + 1j * D * omega - A * omega**2) * np.exp(-1j * omega * tau)
    return (3 / 8) * (-g / 6) + 0j * H, (3 / 8) * s3 * np.abs(H) ** 2 * H


def hopf_point(*, J, mgl, k_t, b_t=0.0, Kp, Kd, Ka, alpha) -> HopfPoint:
    """The first Hopf point of the saturated PDA model, closed forms (vectorised).

    Physical parameters (2018 section 2); ``alpha`` = inf gives the linear controller
    with the geometric nonlinearity only. See the module docstring for the formulas.
    """
    J, mgl, k_t, b_t, Kp, Kd, Ka, alpha = np.broadcast_arrays(
        *(np.asarray(x, dtype=float) for x in (J, mgl, k_t, b_t, Kp, Kd, Ka, alpha)))
    a, b, P, D, A = (mgl - k_t) / J, b_t / J, Kp / J, Kd / J, Ka / J
    g, s3 = mgl / J, J**2 / (3 * alpha**2)
    tau_c, omega_c, status = first_crossing(a, b, P, D, A)
    with np.errstate(invalid="ignore", divide="ignore"):  # NaN where there is no point
        Lam, T = derivatives(omega_c, tau_c, a, b, P, D, A)
        gamma = -T / Lam
        Ng, Ns = cubic_harmonic(omega_c, tau_c, P, D, A, g, s3)
        return _normal_form(tau_c, omega_c, gamma, Lam, Ng, Ns, status)


def _normal_form(tau_c, omega_c, gamma, Lam, Ng, Ns, status) -> HopfPoint:
    """Delta (2018 convention), kappa and the degenerate flag from N1 and Lambda."""
    with np.errstate(invalid="ignore", divide="ignore"):
        delta_g, delta_s = 8 * tau_c * Ng / Lam, 8 * tau_c * Ns / Lam
        x = (Ng + Ns) / Lam
        kappa = -gamma.real / (2 * x.real)
    degenerate = (status == OK) & (np.abs(x.real) <= DEGENERATE_TOL * np.abs(x))
    status = np.where(degenerate, DEGENERATE, status).astype(np.int8)
    kappa = np.where(status == OK, kappa, np.nan)
    return HopfPoint(tau_c, omega_c, gamma, tau_c * gamma.real, delta_g, delta_s, kappa, status)


def paper_closed_form(*, J, mgl, k_t, Kp, Kd, Ka, alpha, tau_c, omega_c):
    """2018 eqs. (3.17), (4.7), (4.8) as printed (b = 0; scaled time), for comparison.

    Returns (gamma_scaled, delta_g, delta_s), complex. Eq. (3.17) is the tendency of the
    scaled root s = lambda tau, ds/dtau = i omega_c + tau_c gamma: its real part is
    tau_c Re(gamma) (table 2), its imaginary part is not tau_c Im(gamma). The
    denominators of (4.7), (4.8) cancel the numerator of (3.17).
    """
    a, P, D, A = (mgl - k_t) / J, Kp / J, Kd / J, Ka / J
    tc, w = tau_c, omega_c
    wt = w * tc
    e = np.exp(1j * wt)
    num = -2 * tc * P - 1j * wt * D + 2 * tc * a * e
    den = -tc**2 * P + (1 - 1j * wt) * tc * D + (2j + wt) * wt * A + 2j * wt * e
    gamma = num / den
    delta_g = -mgl * e * tc**2 / (2 * J * num) * gamma
    delta_s = (J**2 * tc**2 * (P**2 + w**2 * (D**2 - 2 * A * P) + w**4 * A**2)
               * (P + 1j * w * D - w**2 * A) / (alpha**2 * num) * gamma)
    return gamma, delta_g, delta_s


# -- the general numerical computation ------------------------------------------------

FOURIER_SAMPLES = 64
CAUCHY_SAMPLES = 32
CAUCHY_RADIUS = 1e-2


def normal_form_numeric(*, a, b, P, D, A, tau_c, omega_c, cubic) -> tuple:
    """Harmonic balance, numerically: N1 by FFT, Lambda and T by Cauchy integrals.

    ``cubic(phi, phi_tau, dphi_tau, ddphi_tau) -> N`` is any cubic nonlinearity of the
    current angle and the delayed state, evaluated on the sampled orbit
    phi = cos(theta); its e^{i theta} coefficient is taken by FFT (exact for a
    polynomial with enough samples). The derivatives of the characteristic function at
    i omega_c come from the Cauchy integral formula on a small circle (trapezoid rule,
    exponentially accurate for analytic D), not from the closed forms.
    Returns (gamma, Lambda, N1) with gamma = d lambda/d tau [1/s^2].
    """
    theta = 2 * np.pi * np.arange(FOURIER_SAMPLES) / FOURIER_SAMPLES
    tau_c, omega_c = np.broadcast_arrays(np.asarray(tau_c, dtype=float),
                                         np.asarray(omega_c, dtype=float))
    wt = omega_c * tau_c
    sh = np.shape(tau_c) + (1,)
    th = theta.reshape((1,) * (len(sh) - 1) + (-1,))
    w = np.reshape(omega_c, sh)
    lag = np.reshape(wt, sh)
    phi = np.cos(th)
    phi_t = np.cos(th - lag)
    dphi_t = -w * np.sin(th - lag)
    ddphi_t = -(w**2) * np.cos(th - lag)
    N = cubic(phi, phi_t, dphi_t, ddphi_t)
    N1 = np.fft.fft(N, axis=-1)[..., 1] / FOURIER_SAMPLES

    def char(lam, tau):
        return lam**2 + b * lam - a + (P + D * lam + A * lam**2) * np.exp(-lam * tau)

    z = CAUCHY_RADIUS * np.exp(2j * np.pi * np.arange(CAUCHY_SAMPLES) / CAUCHY_SAMPLES)
    z = z.reshape((1,) * np.ndim(tau_c) + (-1,))
    lam0 = np.reshape(1j * omega_c, sh)
    tau0 = np.reshape(tau_c, sh)
    a, b, P, D, A = (np.reshape(np.broadcast_to(x, np.shape(tau_c)), sh)
                     for x in (a, b, P, D, A))
    # f'(x0) = mean(f(x0 + z) / z) over the circle; tau scaled to the delay.
    Lam = np.mean(char(lam0 + z, tau0) / z, axis=-1)
    dtau = tau0 * z
    T = np.mean(char(lam0, tau0 + dtau) / dtau, axis=-1)
    return -T / Lam, Lam, N1


def hopf_numeric(*, J, mgl, k_t, b_t=0.0, Kp, Kd, Ka, alpha, tau_c, omega_c,
                 geometric_coefficient=-1 / 6, saturation_coefficient=-1 / 3) -> HopfPoint:
    """The normal form from the Taylor coefficients of the two odd nonlinearities.

    ``geometric_coefficient`` multiplies x^3 in the Taylor series of the gravity
    nonlinearity (sin: -1/6), ``saturation_coefficient`` that of the actuator (tanh:
    -1/3); the critical point (tau_c, omega_c) is taken as given (e.g. from a root
    finder), so the method applies at any parameter point.
    """
    a, b, P, D, A = (mgl - k_t) / J, b_t / J, Kp / J, Kd / J, Ka / J
    g, sat = mgl / J, J / alpha

    shape = np.broadcast_shapes(*(np.shape(x) for x in (P, D, A, sat, tau_c))) + (1,)
    Pc, Dc, Ac, satc, gc = (np.reshape(np.broadcast_to(x, shape[:-1]), shape)
                            for x in (P, D, A, sat, g))

    # phi'' + b phi' - a phi + c = g G3 phi^3 - S3 sat^2 c^3 for g sin -> g (x + G3 x^3)
    # and (1/sat) tanh(sat c) -> c + S3 sat^2 c^3.
    def geo(phi, *_):
        return gc * geometric_coefficient * phi**3

    def sat_part(phi, pt, dpt, ddpt):
        c = Pc * pt + Dc * dpt + Ac * ddpt
        return -saturation_coefficient * satc**2 * c**3

    gamma, Lam, Ng = normal_form_numeric(a=a, b=b, P=P, D=D, A=A, tau_c=tau_c,
                                         omega_c=omega_c, cubic=geo)
    _, _, Ns = normal_form_numeric(a=a, b=b, P=P, D=D, A=A, tau_c=tau_c, omega_c=omega_c,
                                   cubic=sat_part)
    status = np.where(np.isfinite(np.asarray(tau_c, dtype=float)), OK, NO_CROSSING)
    return _normal_form(np.asarray(tau_c, dtype=float), np.asarray(omega_c, dtype=float),
                        gamma, Lam, Ng, Ns, status)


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
