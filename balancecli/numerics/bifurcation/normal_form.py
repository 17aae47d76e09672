"""The Hopf normal form: sense and amplitude of the orbits born at the first crossing.

For the nonlinear equation of any model (:mod:`balancecli.models.base`) written as

    L[phi] = phi'' + b phi' - a phi + c(t - tau) = N(phi, phi', c(t - tau)),

N the cubic Taylor part of its right-hand side minus the linear part (Zhang et al. 2018,
eqs. 2.6, 4.2 for the single-link model), harmonic balance (multiple scales) with
phi = r cos(omega t) + O(r^3) and tau = tau_c + tau_2 r^2 gives, from the first harmonic,
D(i Omega; tau) = 2 r^2 N1 (N1 the e^{i theta} coefficient of N on phi = cos theta), so

    tau_2 = -2 Re(N1 / Lambda) / Re(gamma),  Lambda = dD/dlambda,  gamma = dlambda/dtau,

and the bifurcating orbits have amplitude r^2 = kappa (tau - tau_c), kappa = 1/tau_2.
In the convention of the 2018 paper (its table 2, scaled time) the Poincare-Lyapunov
constant is Delta = 8 tau_c N1/Lambda and Re(gamma_scaled) = tau_c Re(gamma), so that
kappa = -4 Re(gamma_scaled) / Re(Delta). The paper's (4.5) prints -8: its constant is
twice ours, and direct simulation sides with ours (tests/numerics/test_hopf.py; docs/deviations.md).
Odd models only (phi -> -phi symmetric): there are no quadratic terms to correct N1.

Two routes: :func:`hopf_point`, closed forms for a cubic part g3 phi^3 + c3 c(t - tau)^3
(the single-link model's, 2018 eqs. 3.13-3.16, 4.7, 4.8); :func:`hopf_numeric`, for any
cubic part given as a function (FFT of N on the orbit, Cauchy integrals for Lambda, T).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from ..spectrum.crossings import (
    DEGENERATE,
    NO_CROSSING,
    OK,
    derivatives,
    first_crossing,
    root_tendency,
)

DEGENERATE_TOL = 1e-12
"""|Re(N1/Lambda)| below this times |N1/Lambda| is a degenerate Hopf point."""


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
    mode: Any = None  # several joints: the critical mode q (..., m), q_1 = 1 (hopf_matrix)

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


def cubic_harmonic(omega, tau, P, D, A, g3, c3):
    """N1: the e^{i theta} coefficient of g3 phi^3 + c3 c(t - tau)^3 on phi = cos theta.

    With c(t - tau) = Re(H e^{i theta}), H = (P + i D omega - A omega^2) e^{-i omega tau},
    N1 = (3/8) (g3 + c3 |H|^2 H), returned as its two parts (geometric, saturation).
    """
    H = (P + 1j * D * omega - A * omega**2) * np.exp(-1j * omega * tau)
    return (3 / 8) * g3 + 0j * H, (3 / 8) * c3 * np.abs(H) ** 2 * H


def hopf_point(a, b, P, D, A, g3, c3) -> HopfPoint:
    """The first Hopf point and its normal form in closed form (vectorised).

    Linear coefficients (physical time) and the cubic part g3 phi^3 + c3 c(t - tau)^3 of
    the right-hand side; see the module docstring for the formulas.
    """
    a, b, P, D, A, g3, c3 = np.broadcast_arrays(
        *(np.asarray(x, dtype=float) for x in (a, b, P, D, A, g3, c3)))
    tau_c, omega_c, status = first_crossing(a, b, P, D, A)
    with np.errstate(invalid="ignore", divide="ignore"):  # NaN where there is no point
        Lam = derivatives(omega_c, tau_c, a, b, P, D, A)[0]
        gamma = root_tendency(omega_c, tau_c, a, b, P, D, A)  # -T / Lam, without overflow
        Ng, Ns = cubic_harmonic(omega_c, tau_c, P, D, A, g3, c3)
        return _normal_form(tau_c, omega_c, gamma, Lam, Ng, Ns, status)


def _normal_form(tau_c, omega_c, gamma, Lam, Ng, Ns, status) -> HopfPoint:
    """Delta (2018 convention), kappa and the degenerate flag from N1 and Lambda."""
    with np.errstate(invalid="ignore", divide="ignore"):
        delta_g, delta_s = 8 * tau_c * Ng / Lam, 8 * tau_c * Ns / Lam
        x = (Ng + Ns) / Lam
        kappa = -gamma.real / (2 * x.real)
    # Re x = 0 to rounding, or x or gamma not computable (at extreme scales: kappa would
    # be an overflow's inf or NaN)
    degenerate = (status == OK) & ((np.abs(x.real) <= DEGENERATE_TOL * np.abs(x))
                                   | ~np.isfinite(x) | ~np.isfinite(gamma))
    status = np.where(degenerate, DEGENERATE, status).astype(np.int8)
    kappa = np.where(status == OK, kappa, np.nan)
    return HopfPoint(tau_c, omega_c, gamma, tau_c * gamma.real, delta_g, delta_s, kappa, status)


# -- the general numerical computation ------------------------------------------------

FOURIER_SAMPLES = 64
CAUCHY_SAMPLES = 32
CAUCHY_RADIUS = 1e-2


def orbit_samples(omega, tau, P, D, A):
    """phi = cos theta, phi' and c(t - tau) on FOURIER_SAMPLES phases, arrays (..., n)."""
    theta = 2 * np.pi * np.arange(FOURIER_SAMPLES) / FOURIER_SAMPLES
    w, lag, P, D, A = (np.asarray(x, dtype=float)[..., None] for x in
                       np.broadcast_arrays(omega, omega * np.asarray(tau), P, D, A))
    phi = np.cos(theta) + 0 * w
    dphi = -w * np.sin(theta)
    c = P * np.cos(theta - lag) - D * w * np.sin(theta - lag) - A * w**2 * np.cos(theta - lag)
    return phi, dphi, c


def first_harmonic(N):
    """The e^{i theta} coefficient of samples N(theta_j) (last axis)."""
    return np.fft.fft(N, axis=-1)[..., 1] / FOURIER_SAMPLES


def tendency_numeric(*, a, b, P, D, A, tau_c, omega_c) -> tuple:
    """gamma = d lambda/d tau and Lambda = dD/dlambda at i omega_c by Cauchy integrals.

    The derivatives of the characteristic function come from the Cauchy integral
    formula on a small circle (trapezoid rule, exponentially accurate for analytic D),
    not from the closed forms.
    """
    tau_c, omega_c = np.broadcast_arrays(np.asarray(tau_c, dtype=float),
                                         np.asarray(omega_c, dtype=float))
    sh = np.shape(tau_c) + (1,)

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
    return -T / Lam, Lam


def hopf_numeric(*, a, b, P, D, A, tau_c, omega_c, cubic, cubic_geometric=None,
                 status=None) -> HopfPoint:
    """The normal form at a given critical point, for any cubic nonlinearity.

    ``cubic(phi, dphi, c) -> N`` is the cubic part of the right-hand side at the current
    angle and velocity and the delayed control argument, evaluated on the sampled orbit
    phi = cos(theta); its e^{i theta} coefficient is taken by FFT (exact for a
    polynomial with enough samples). ``cubic_geometric``, the same without saturation,
    splits Delta into its geometric and saturation parts (2018 convention). The critical
    point (tau_c, omega_c) is taken as given (e.g. from root tracking), so the method
    applies at any parameter point.
    """
    tau_c, omega_c = (np.asarray(x, dtype=float) for x in (tau_c, omega_c))
    gamma, Lam = tendency_numeric(a=a, b=b, P=P, D=D, A=A, tau_c=tau_c, omega_c=omega_c)
    phi, dphi, c = orbit_samples(omega_c, tau_c, P, D, A)
    N1 = first_harmonic(cubic(phi, dphi, c))
    Ng = first_harmonic(cubic_geometric(phi, dphi, c)) if cubic_geometric else 0 * N1
    if status is None:
        status = np.where(np.isfinite(tau_c), OK, NO_CROSSING)
    return _normal_form(tau_c, omega_c, gamma, Lam, Ng, N1 - Ng, status)


# -- models of several joints ---------------------------------------------------------

CUBIC_RADIUS, CUBIC_SAMPLES, CUBIC_TOL = 1.0, 16, 1e-9
"""The circle of the numerical cubic part (as :meth:`balancecli.models.base.Model.cubic`)."""


def cubic_part(F, *args):
    """The cubic Taylor part of F at ``args`` (arrays, broadcasting): F(z args) is
    analytic in the amplitude z, so its z^3 coefficient is the mean of F(z args) / z^3
    over a circle |z| = r (exact up to the aliased z^(3 + n) term); r is halved from
    CUBIC_RADIUS until two radii agree to CUBIC_TOL, which brings the circle inside the
    radius of convergence. The circle's samples run along a new leading axis, so F may
    keep any meaning for the last axes (the joints). Odd F only (no quadratic part)."""
    z = np.exp(2j * np.pi * np.arange(CUBIC_SAMPLES) / CUBIC_SAMPLES)

    def part(r):
        zz = (r * z).reshape((-1,) + (1,) * max(np.ndim(x) for x in args))
        return np.mean(F(*(zz * np.asarray(x, dtype=float) for x in args)) / zz**3,
                       axis=0).real

    r = CUBIC_RADIUS
    prev = part(r)
    for _ in range(40):
        r /= 2
        cur = part(r)
        if np.all(np.abs(cur - prev) <= CUBIC_TOL * np.max(np.abs(cur), initial=0.0)):
            return cur
        prev = cur
    # At extreme scales (gains of 1e12) no circle both lies inside the radius of
    # convergence and keeps the linear part's cancellation above rounding: NaN, which
    # the normal form flags DEGENERATE (the cubic term cannot decide the sense).
    return np.full_like(cur, np.nan)


def matrix_characteristic(lam, tau, a, b, P, D, A):
    """Delta(lambda) = lambda^2 I + b lambda - a + (P + D lambda + A lambda^2)
    exp(-lambda tau), per unit of the mass matrix (physical time; matrices (..., m, m),
    lam and tau (...)) -- and its derivatives in lambda and in tau."""
    lam = np.asarray(lam)[..., None, None]
    tau = np.asarray(tau, dtype=float)[..., None, None]
    eye = np.eye(np.shape(a)[-1])
    e = np.exp(-lam * tau)
    C = P + D * lam + A * lam**2
    delta = lam**2 * eye + lam * b - a + C * e
    d_lam = 2 * lam * eye + b + (D + 2 * lam * A) * e - tau * C * e
    return delta, d_lam, -lam * C * e


def null_vectors(delta):
    """(q, p): Delta q = 0 and p^T Delta = 0 at a simple root (the singular vectors of
    the smallest singular value), q scaled so that q_1 = 1 (the first joint's amplitude
    is the orbit's)."""
    U, _, Vh = np.linalg.svd(delta)
    q, p = np.conj(Vh[..., -1, :]), np.conj(U[..., :, -1])
    return q / q[..., :1], p


def hopf_matrix(*, a, b, P, D, A, tau_c, omega_c, cubic, cubic_geometric=None,
                status=None) -> HopfPoint:
    """The normal form of a model of several joints at a given critical point: the
    matrix form of :func:`hopf_numeric` (module doc). With theta = r Re(q e^{i theta})
    (q the critical mode, q_1 = 1) and p the left null vector, the first harmonic
    gives p^T Delta(i Omega; tau) q = 2 r^2 p^T N1, so N1 / Lambda becomes
    p^T N1 / (p^T Delta_lambda q) and gamma = -(p^T Delta_tau q) / (p^T Delta_lambda q).
    ``cubic(theta, dtheta, c) -> N`` (joints last; c = (P theta + D theta' + A
    theta'')(t - tau)) is the model's cubic part. kappa is that of the first joint:
    max|theta_1|^2 ~ kappa (tau - tau_c); joint k has |q_k| times its amplitude (q is
    the HopfPoint's ``mode``)."""
    tau_c, omega_c = (np.asarray(x, dtype=float) for x in (tau_c, omega_c))
    delta, d_lam, d_tau = matrix_characteristic(1j * omega_c, tau_c, a, b, P, D, A)
    q, p = null_vectors(delta)

    def project(M, x):  # p^T M x, or p^T x
        return np.einsum("...i,...i->...", p, x if M is None else (M @ x[..., None])[..., 0])
    Lam = project(d_lam, q)
    gamma = -project(d_tau, q) / Lam
    phase = np.exp(2j * np.pi * np.arange(FOURIER_SAMPLES) / FOURIER_SAMPLES)[:, None]
    mode = q[..., None, :] * phase  # (..., n, m): q e^{i theta}
    w = omega_c[..., None, None]
    lag = np.exp(-1j * omega_c * tau_c)[..., None, None]
    gains = P + 1j * omega_c[..., None, None] * D - omega_c[..., None, None] ** 2 * A
    ctrl = (gains[..., None, :, :] @ mode[..., None])[..., 0] * lag
    args = (mode.real, (1j * w * mode).real, ctrl.real)

    def harmonic(N):  # the e^{i theta} coefficient along the phases (axis -2)
        return np.fft.fft(N, axis=-2)[..., 1, :] / FOURIER_SAMPLES
    N1 = harmonic(cubic(*args))
    Ng = harmonic(cubic_geometric(*args)) if cubic_geometric else 0 * N1
    if status is None:
        status = np.where(np.isfinite(tau_c), OK, NO_CROSSING)
    return _normal_form(tau_c, omega_c, gamma, Lam, project(None, Ng),
                        project(None, N1 - Ng), status)._replace(mode=q)
