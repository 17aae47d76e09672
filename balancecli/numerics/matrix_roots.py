"""Characteristic roots of the matrix form of the linearised PDA model (two joints).

The scaled, M-normalised characteristic matrix (:mod:`balancecli.models.ankle_hip`)

    Delta(s) = I s^2 + beta s - alpha + (p + d s + ka s^2) exp(-s),

2 x 2 matrices per point, has its roots where the quasi-polynomial

    det Delta(s) = c0(s) + c1(s) e^{-s} + c2(s) e^{-2s}

vanishes, with c0 = det(I s^2 + beta s - alpha), c2 = det(ka s^2 + d s + p) and
c1 = tr(adj(I s^2 + beta s - alpha) (ka s^2 + d s + p)) (for 2 x 2 matrices
det(X + Y z) = det X + z tr(adj(X) Y) + z^2 det Y), all polynomials of degree 4
(:func:`det_coefficients`). The neutral chains lie at Re s = ln|kappa| for the
eigenvalues kappa of ka (det(I + ka e^{-s}) = 0 far out).

Here: the quasi-polynomial, Newton's method on it, and the spectrum from a Chebyshev
discretisation of the infinitesimal generator of the matrix equation
(:func:`balancecli.numerics.generator.system_generator_matrix`) polished by that Newton
iteration. Arguments are arrays of matrices (..., 2, 2) and broadcast.
"""

from __future__ import annotations

import numpy as np

from .generator import system_generator_matrix
from .roots import NEWTON_MAXITER, NEWTON_TOL, RESIDUAL_TOL


def _mul(a, b):
    """Product of polynomials of degree 2 (coefficients ascending, last axis)."""
    return np.stack([a[..., 0] * b[..., 0],
                     a[..., 0] * b[..., 1] + a[..., 1] * b[..., 0],
                     a[..., 0] * b[..., 2] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 0],
                     a[..., 1] * b[..., 2] + a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 2]], -1)


def det_coefficients(alpha, beta, p, d, ka):
    """(c0, c1, c2): the coefficients (..., 5), ascending powers of s, of det Delta(s)
    = c0(s) + c1(s) e^{-s} + c2(s) e^{-2s} (module doc)."""
    alpha, beta, p, d, ka = np.broadcast_arrays(*(np.asarray(x, dtype=float)
                                                  for x in (alpha, beta, p, d, ka)))
    eye = np.eye(2)
    X = np.stack([-alpha, beta, np.broadcast_to(eye, alpha.shape)], -1)  # (..., 2, 2, 3)
    Y = np.stack([p, d, ka], -1)
    c0 = _mul(X[..., 0, 0, :], X[..., 1, 1, :]) - _mul(X[..., 0, 1, :], X[..., 1, 0, :])
    c2 = _mul(Y[..., 0, 0, :], Y[..., 1, 1, :]) - _mul(Y[..., 0, 1, :], Y[..., 1, 0, :])
    c1 = (_mul(X[..., 1, 1, :], Y[..., 0, 0, :]) - _mul(X[..., 0, 1, :], Y[..., 1, 0, :])
          - _mul(X[..., 1, 0, :], Y[..., 0, 1, :]) + _mul(X[..., 0, 0, :], Y[..., 1, 1, :]))
    return c0, c1, c2


def _poly(c, s):
    """c(s) and c'(s) for coefficients c (..., 5) ascending; s broadcasts with c[..., 0]."""
    value = c[..., 4]
    slope = np.zeros_like(value)
    for k in range(3, -1, -1):
        slope = slope * s + value
        value = value * s + c[..., k]
    return value, slope


def characteristic(s, coeffs):
    """det Delta(s), its derivative, and the sum of the moduli of its terms (the scale of
    a relative residual), from :func:`det_coefficients`."""
    (v0, s0), (v1, s1), (v2, s2) = (_poly(c, s) for c in coeffs)
    e = np.exp(-s)
    value = v0 + (v1 + v2 * e) * e
    slope = s0 + (s1 - v1 + (s2 - 2 * v2) * e) * e
    m0, m1, m2 = (_poly(np.abs(c), np.abs(s))[0] for c in coeffs)
    return value, slope, m0 + (m1 + m2 * np.abs(e)) * np.abs(e)


def newton(s0, coeffs, maxiter: int = NEWTON_MAXITER):
    """Roots of det Delta by Newton's method from the seeds ``s0`` (broadcast with the
    points of ``coeffs``), with the tolerances of :func:`balancecli.numerics.roots.newton`:
    ``(s, converged)``, NaN where a seed diverges, stalls or does not pass the residual
    test."""
    s = np.array(s0, dtype=complex)
    c = tuple(np.broadcast_to(x, s.shape + (5,)) for x in coeffs)
    done = np.zeros(s.shape, dtype=bool)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for _ in range(maxiter):
            value, slope, _ = characteristic(s, c)
            step = np.where(done, 0, value / slope)
            s = s - step
            bad = ~np.isfinite(s) | (np.abs(s) > 1e4) | (s.real < -50)
            done |= np.abs(step) <= NEWTON_TOL * (1 + np.abs(s))
            s = np.where(bad, np.nan, s)
            if (done | bad).all():
                break
        value, _, scale = characteristic(s, c)
    ok = done & np.isfinite(s) & (np.abs(value) <= RESIDUAL_TOL * scale)
    return np.where(ok, s, np.nan), ok


def neutral_bound(ka):
    """ln max|kappa| over the eigenvalues kappa of ka: where the neutral chains lie
    (-inf for ka = 0)."""
    with np.errstate(divide="ignore"):
        return np.log(np.max(np.abs(np.linalg.eigvals(ka)), axis=-1))


def generator_roots(alpha, beta, p, d, ka, n: int = 40) -> np.ndarray:
    """Distinct roots (Im s >= 0, sorted by decreasing real part) of det Delta at one
    point: eigenvalues of the discretised generator polished by :func:`newton`."""
    lam = np.linalg.eigvals(system_generator_matrix(alpha, beta, p, d, ka, n))
    lam = lam[np.isfinite(lam) & (lam.imag >= -1e-9) & (np.abs(lam) < n)]
    s, ok = newton(lam, det_coefficients(alpha, beta, p, d, ka))
    s = s[ok]
    s = np.where(s.imag < 0, np.conj(s), s)
    s = np.where(np.abs(s.imag) < 1e-9 * (1 + np.abs(s)), s.real + 0j, s)
    s = s[np.argsort(-s.real)]
    out: list[complex] = []
    for z in s:
        if all(abs(z - y) > 1e-7 * (1 + abs(z)) for y in out):
            out.append(complex(z))
    return np.array(out, dtype=complex)


def generator_spectrum(alpha, beta, p, d, ka, n: int = 40) -> tuple[complex, float, int]:
    """Rightmost root right of the neutral chains, spectral abscissa and unstable count
    (conjugates included) at one point, in scaled units, from :func:`generator_roots`."""
    roots = generator_roots(alpha, beta, p, d, ka, n)
    bound = float(neutral_bound(ka))
    right = roots[roots.real > bound]
    lead = right[0] if right.size else complex(np.nan, np.nan)
    abscissa = max(lead.real, bound) if right.size else bound
    n_unstable = int(sum(1 if z.imag == 0 else 2 for z in roots if z.real > 0))
    return lead, abscissa, n_unstable
