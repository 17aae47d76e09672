"""Characteristic roots from a Chebyshev discretisation of the infinitesimal generator.

The second, independent method of the project (one dense eigenvalue problem per point),
after Breda, Maset & Vermiglio (2005, SIAM J. Sci. Comput. 27:482), extended to the
neutral term: the history u(theta) = (phi, phi')(t + theta), theta in [-1, 0] (time
scaled by tau), is collocated at n + 1 Chebyshev points; d/dtheta acts at theta < 0 and
the linearised equation (Insperger et al. 2013, eq. 3.7)

    phi'' + beta phi' - alpha phi = -p phi(t-1) - d phi'(t-1) - ka phi''(t-1)

closes the system at theta = 0, with phi''(t-1) the derivative of the collocated
velocity at theta = -1. The eigenvalues approximate the roots s of D(s); they are then
polished by Newton on D itself.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .roots import neutral_bound, newton


@lru_cache(maxsize=8)
def chebyshev_differentiation(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes theta_j = (cos(j pi/n) - 1)/2 on [-1, 0] and the differentiation matrix.

    Trefethen, Spectral Methods in MATLAB (2000), program cheb, mapped to [-1, 0].
    """
    x = np.cos(np.pi * np.arange(n + 1) / n)
    c = np.ones(n + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(n + 1)
    dx = x[:, None] - x[None, :]
    Dm = np.outer(c, 1 / c) / (dx + np.eye(n + 1))
    Dm -= np.diag(Dm.sum(axis=1))
    return (x - 1) / 2, 2 * Dm


def generator_matrix(alpha, beta, p, d, ka, n: int = 48) -> np.ndarray:
    """The 2(n+1) x 2(n+1) matrix whose eigenvalues approximate the roots of D(s)."""
    _, Dm = chebyshev_differentiation(n)
    m = n + 1
    M = np.zeros((2 * m, 2 * m))
    M[1:m, :m] = Dm[1:]  # phi' = d phi / d theta at theta < 0
    M[m + 1:, m:] = Dm[1:]  # v' = d v / d theta at theta < 0
    M[0, m] = 1.0  # phi'(0) = v(0)
    M[m, 0] = alpha  # v'(0) from the equation of motion
    M[m, m] = -beta
    M[m, n] -= p  # phi(-1)
    M[m, m + n] -= d  # v(-1)
    M[m, m:] -= ka * Dm[n]  # v'(-1), the neutral term
    return M


def system_generator_matrix(alpha, beta, p, d, ka, n: int = 40) -> np.ndarray:
    """:func:`generator_matrix` for m joints: alpha, beta, p, d, ka are m x m matrices
    of theta'' + beta theta' - alpha theta = -(p theta + d theta' + ka theta'')(t - 1)
    (the scaled, mass-normalised linearisation, e.g.
    :func:`balancecli.models.ankle_hip.scaled_matrices`). The history (theta, theta')
    is collocated at the n + 1 Chebyshev points, node by node; for m = 1 this is
    :func:`generator_matrix`. Its 2 m (n + 1) eigenvalues approximate the roots of
    det Delta(s)."""
    alpha, beta, p, d, ka = (np.atleast_2d(np.asarray(x, dtype=float))
                             for x in (alpha, beta, p, d, ka))
    m = alpha.shape[0]
    _, Dm = chebyshev_differentiation(n)
    eye = np.eye(m)
    N = (n + 1) * m
    M = np.zeros((2 * N, 2 * N))
    M[m:N, :N] = np.kron(Dm[1:], eye)  # theta' = d theta / d sigma at sigma < 0
    M[N + m:, N:] = np.kron(Dm[1:], eye)  # v' = d v / d sigma at sigma < 0
    M[:m, N:N + m] = eye  # theta'(0) = v(0)
    row = slice(N, N + m)  # v'(0) from the equation of motion
    M[row, :m] = alpha
    M[row, N:N + m] = -beta
    M[row, n * m:N] -= p  # theta(-1)
    M[row, N + n * m:] -= d  # v(-1)
    M[row, N:] -= ka @ np.kron(Dm[n:n + 1], eye)  # v'(-1), the neutral term
    return M


def generator_roots(alpha, beta, p, d, ka, n: int = 48) -> np.ndarray:
    """Roots of D(s) for one point: generator eigenvalues, Newton-polished, deduplicated.

    Returns the distinct roots with Im s >= 0 that polish to a residual-controlled root
    of D, sorted by decreasing real part.
    """
    lam = np.linalg.eigvals(generator_matrix(alpha, beta, p, d, ka, n))
    lam = lam[np.isfinite(lam) & (lam.imag >= -1e-9) & (np.abs(lam) < n)]
    s, ok = newton(lam, alpha, beta, p, d, ka)
    return distinct(s[ok])


def distinct(s) -> np.ndarray:
    """The distinct roots among polished ones, as upper-half-plane representatives
    (Newton may land on a conjugate), sorted by decreasing real part."""
    s = np.where(s.imag < 0, np.conj(s), s)
    s = np.where(np.abs(s.imag) < 1e-9 * (1 + np.abs(s)), s.real + 0j, s)
    s = s[np.argsort(-s.real)]
    out: list[complex] = []
    for z in s:
        if all(abs(z - y) > 1e-7 * (1 + abs(z)) for y in out):
            out.append(complex(z))
    return np.array(out, dtype=complex)


def spectrum(roots, bound: float) -> tuple[complex, float, int]:
    """Rightmost root right of the neutral ``bound``, spectral abscissa and unstable
    count (conjugates included) from the distinct roots of :func:`distinct`."""
    right = roots[roots.real > bound]
    lead = right[0] if right.size else complex(np.nan, np.nan)
    abscissa = max(lead.real, bound) if right.size else bound
    n_unstable = int(sum(1 if z.imag == 0 else 2 for z in roots if z.real > 0))
    return lead, abscissa, n_unstable


def generator_spectrum(alpha, beta, p, d, ka, n: int = 48) -> tuple[complex, float, int]:
    """Rightmost root right of the neutral chain, spectral abscissa and unstable count.

    The per-point dense baseline of the benchmark and the reference of the tests, in
    scaled units. The unstable count includes conjugates.
    """
    return spectrum(generator_roots(alpha, beta, p, d, ka, n), float(neutral_bound(ka)))
