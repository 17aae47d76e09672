"""Characteristic roots of the matrix form of the linearised PDA model (m joints).

The scaled, M-normalised characteristic matrix (:mod:`balancecli.models.joints`)

    Delta(s) = I s^2 + beta s - alpha + (p + d s + ka s^2) exp(-s),

m x m matrices per point, has its roots where the quasi-polynomial

    det Delta(s) = c0(s) + c1(s) e^{-s} + ... + cm(s) e^{-ms}

vanishes: with X(s) = I s^2 + beta s - alpha and Y(s) = ka s^2 + d s + p,
det(X + Y z) = sum_k ck(s) z^k, each ck a polynomial of degree 2m
(:func:`det_coefficients`, by Leibniz's formula). For m = 1 this is the single-link
D(s) = s^2 + beta s - alpha + (p + d s + ka s^2) e^{-s} (2013 eq. A1), whose certified
engine (:mod:`.roots`) is the fast path of this general one. The neutral chains lie at
Re s = ln|kappa| for the eigenvalues kappa of ka (det(I + ka e^{-s}) = 0 far out).

Here: the quasi-polynomial, Newton's method on it, and the spectrum from a Chebyshev
discretisation of the infinitesimal generator of the matrix equation
(:func:`balancecli.numerics.spectrum.generator.system_generator_matrix`) polished by that Newton
iteration. Arguments are arrays of matrices (..., m, m) and broadcast.
"""

from __future__ import annotations

import itertools

import numpy as np

from ..engines import kernels
from ..tolerances import SEED_LINE
from . import crossings as roots_crossings
from . import roots
from .generator import distinct, spectrum, system_generator_matrix
from .roots import NEWTON_MAXITER, NEWTON_TOL, RESIDUAL_TOL


def _mul(a, b):
    """Product of polynomials in (s, z), coefficients ascending on the last two axes."""
    shape = np.broadcast_shapes(a.shape[:-2], b.shape[:-2])
    (p1, q1), (p2, q2) = a.shape[-2:], b.shape[-2:]
    out = np.zeros(shape + (p1 + p2 - 1, q1 + q2 - 1), dtype=np.result_type(a, b))
    for i in range(p1):
        for j in range(q1):
            out[..., i:i + p2, j:j + q2] += a[..., i, j, None, None] * b
    return out


def _signed_permutations(m: int):
    """(sign, permutation) of range(m): the terms of Leibniz's formula."""
    for perm in itertools.permutations(range(m)):
        inversions = sum(perm[i] > perm[j] for i in range(m) for j in range(i + 1, m))
        yield (-1) ** inversions, perm


def polynomial_det(E):
    """det of a matrix of polynomials, by Leibniz's formula: ``E`` (..., m, m, p, q) holds
    each entry's coefficients in (s, z), ascending; the result (..., m (p - 1) + 1,
    m (q - 1) + 1) those of the determinant."""
    m = E.shape[-3]
    total = None
    for sign, perm in _signed_permutations(m):
        term = E[..., 0, perm[0], :, :]
        for i in range(1, m):
            term = _mul(term, E[..., i, perm[i], :, :])
        total = sign * term if total is None else total + sign * term
    return total


def det_coefficients(alpha, beta, p, d, ka):
    """(c0, ..., cm): the coefficients (..., 2m + 1), ascending powers of s, of
    det Delta(s) = sum_k ck(s) e^{-ks} (module doc), by Leibniz's formula; for two joints
    by its closed form (:func:`_det_coefficients_2`, the fast path; tests hold the two
    to each other)."""
    alpha, beta, p, d, ka = np.broadcast_arrays(*(np.asarray(x, dtype=float)
                                                  for x in (alpha, beta, p, d, ka)))
    eye = np.broadcast_to(np.eye(alpha.shape[-1]), alpha.shape)
    return pencil_coefficients(np.stack([-alpha, beta, eye], -1), np.stack([p, d, ka], -1))


def pencil_coefficients(X, Y):
    """(c0, ..., cm) of det(X(s) + Y(s) z) = sum_k ck(s) z^k for m x m matrices of
    quadratics in s (..., m, m, 3), each ck (..., 2m + 1): Leibniz's formula, for m = 2 its
    closed form (:func:`_det_coefficients_2`)."""
    if X.shape[-2] == 2:
        return _det_coefficients_2(X, Y)
    c = polynomial_det(np.stack([X, Y], -1))  # (..., 2m + 1, m + 1): in s, z
    return tuple(c[..., k] for k in range(c.shape[-1]))


def _quadratic_product(a, b):
    """Product of polynomials of degree 2 (coefficients ascending, last axis)."""
    return np.stack([a[..., 0] * b[..., 0],
                     a[..., 0] * b[..., 1] + a[..., 1] * b[..., 0],
                     a[..., 0] * b[..., 2] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 0],
                     a[..., 1] * b[..., 2] + a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 2]], -1)


def _det_coefficients_2(X, Y):
    """(c0, c1, c2) of det(X + Y z) for 2 x 2 matrices of quadratics in s (..., 2, 2, 3):
    det X, tr(adj(X) Y) and det Y."""
    mul = _quadratic_product
    c0 = mul(X[..., 0, 0, :], X[..., 1, 1, :]) - mul(X[..., 0, 1, :], X[..., 1, 0, :])
    c2 = mul(Y[..., 0, 0, :], Y[..., 1, 1, :]) - mul(Y[..., 0, 1, :], Y[..., 1, 0, :])
    c1 = (mul(X[..., 1, 1, :], Y[..., 0, 0, :]) - mul(X[..., 0, 1, :], Y[..., 1, 0, :])
          - mul(X[..., 1, 0, :], Y[..., 0, 1, :]) + mul(X[..., 0, 0, :], Y[..., 1, 1, :]))
    return c0, c1, c2


def _poly(c, s):
    """c(s) and c'(s) for coefficients c (..., n + 1) ascending; s broadcasts with c[..., 0]."""
    value = c[..., -1]
    slope = np.zeros_like(value)
    for k in range(c.shape[-1] - 2, -1, -1):
        slope = slope * s + value
        value = value * s + c[..., k]
    return value, slope


def characteristic(s, coeffs, with_scale: bool = True):
    """det Delta(s), its derivative, and the sum of the moduli of its terms (the scale of
    a relative residual; None without ``with_scale``), from :func:`det_coefficients`:
    Horner's scheme in z = e^{-s} over the ck(s), with d/ds (ck z^k) = (ck' - k ck) z^k."""
    vs = [_poly(c, s) for c in coeffs]
    e = np.exp(-s)
    m = len(coeffs) - 1
    value, slope = vs[m][0], vs[m][1] - m * vs[m][0]
    for k in range(m - 1, -1, -1):
        value = vs[k][0] + value * e
        slope = (vs[k][1] - k * vs[k][0] if k else vs[k][1]) + slope * e
    if not with_scale:
        return value, slope, None
    ms = [_poly(np.abs(c), np.abs(s))[0] for c in coeffs]
    scale = ms[m]
    for k in range(m - 1, -1, -1):
        scale = ms[k] + scale * np.abs(e)
    return value, slope, scale


def newton(s0, coeffs, maxiter: int = NEWTON_MAXITER):
    """Roots of det Delta by Newton's method from the seeds ``s0`` (broadcast with the
    points of ``coeffs``), with the tolerances of :func:`balancecli.numerics.spectrum.roots.newton`:
    ``(s, converged)``, NaN where a seed diverges, stalls or does not pass the residual
    test. Only the seeds still iterating are stepped."""
    s0 = np.asarray(s0, dtype=complex)
    shape = np.broadcast_shapes(s0.shape, coeffs[0].shape[:-1])
    s = np.array(np.broadcast_to(s0, shape)).ravel()
    n = coeffs[0].shape[-1]
    c = tuple(np.broadcast_to(x, shape + (n,)).reshape(-1, n) for x in coeffs)
    done = np.zeros(s.size, dtype=bool)
    idx = np.nonzero(np.isfinite(s))[0]
    s[~np.isfinite(s)] = np.nan
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for _ in range(maxiter):
            if idx.size == 0:
                break
            cc = tuple(x[idx] for x in c)
            value, slope, _ = characteristic(s[idx], cc, with_scale=False)
            step = value / slope
            new = s[idx] - step
            bad = ~np.isfinite(new) | (np.abs(new) > 1e4) | (new.real < -50)
            small = np.abs(step) <= NEWTON_TOL * (1 + np.abs(new))
            s[idx] = np.where(bad, np.nan, new)
            done[idx[small & ~bad]] = True
            idx = idx[~(small | bad)]
        s[idx] = np.nan
        value, _, scale = characteristic(s, c)
    ok = done & np.isfinite(s) & (np.abs(value) <= RESIDUAL_TOL * scale)
    return np.where(ok, s, np.nan).reshape(shape), ok.reshape(shape)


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
    return distinct(s[ok])


def generator_spectrum(alpha, beta, p, d, ka, n: int = 40) -> tuple[complex, float, int]:
    """Rightmost root right of the neutral chains, spectral abscissa and unstable count
    (conjugates included) at one point, in scaled units, from :func:`generator_roots`."""
    return spectrum(generator_roots(alpha, beta, p, d, ka, n), float(neutral_bound(ka)))


# -- the certified engine: the argument principle and Newton, as for one joint ---------

def _flat(coeffs, idx):
    return tuple(c[idx] for c in coeffs)


def line_length(sigma, coeffs, kappa_abs):
    """Length W of the segment sigma + i[0, W] that the argument principle needs.

    The count follows F(s) = det Delta(s) / Q(e^-s), Q(z) = det(I + ka z), which has
    the roots of det Delta right of the neutral chains and no poles there. Write
    det Delta = s^2m Q + r with r = sum_j z^j (c_j minus its s^2m term), of degree 2m - 1
    in s. On the half circle |s - sigma| = W, Re s >= sigma, with u = s - sigma + 1:
    |F/u^2m - 1| <= (1 + |sigma - 1|/(W - 1))^2m - 1 + R(W + |sigma|) / (q (W - 1)^2m),
    where R bounds |r| (the moduli of its coefficients, |z| <= e^-sigma) and
    q = prod(1 - |kappa_i| e^-sigma) bounds |Q| from below. W is taken where that is
    below 1 (no winding on the arc). Requires max|kappa| e^-sigma < 1.
    """
    E = np.exp(-sigma)
    q = np.prod(1 - kappa_abs * E[:, None], axis=1)
    a = np.abs(sigma - 1)
    degree = coeffs[0].shape[-1] - 1

    def excess(W):
        x = W + np.abs(sigma)
        R = sum(E**j * sum(np.abs(c[:, k]) * x**k for k in range(degree))
                for j, c in enumerate(coeffs))
        return (1 + a / (W - 1)) ** degree - 1 + R / (q * (W - 1) ** degree)

    hi = np.full(sigma.shape, 2.0)
    for _ in range(60):  # doubling, then bisection: the bound falls with W
        hi = np.where(excess(hi) < 1, hi, 2 * hi)
    lo = np.maximum(hi / 2, 1.0 + 1e-9)
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        ok = excess(mid) < 1
        hi, lo = np.where(ok, mid, hi), np.where(ok, lo, mid)
    return 1.05 * hi + 1.0


def count_right_of(sigma, coeffs, kappa_abs, n_seeds: int = 3) -> roots.LineCount:
    """Number of roots of det Delta with Re s > sigma, by the argument principle, as
    :func:`balancecli.numerics.spectrum.roots.count_right_of` does for one joint: the winding of
    F(sigma + i w) / (i w + 1)^2m (:func:`line_length`) followed by the quadrant of each
    sample, fixed from the last one; a turn of more than a right angle between
    neighbours is settled by placing that root with Newton, else the point is
    ambiguous. Points are flat; ``coeffs`` (npts, 2m + 1) each, ``kappa_abs`` (npts, m)."""
    sigma = np.asarray(sigma, dtype=float)
    npts = sigma.size
    too_long, blocks = roots.line_blocks(sigma, line_length(sigma, coeffs, kappa_abs),
                                         kappa_abs.max(axis=1))
    quarters = np.zeros(npts, dtype=np.int64)
    theta0, end, w_end = np.zeros(npts), np.zeros(npts), np.zeros(npts)
    ambiguous = too_long.copy()
    seeds = np.full((npts, n_seeds), np.nan + 0j)
    for m, h, ns in blocks:
        (quarters[m], theta0[m], end[m], w_end[m], ambiguous[m],
         seeds[m]) = _count_block(sigma[m], _flat(coeffs, m), h, ns, n_seeds)
    n, undecided = roots.winding_count(theta0, quarters, end, w_end,
                                       degree=coeffs[0].shape[-1] - 1)
    return roots.LineCount(n, ambiguous | undecided, seeds)


def _count_block(sigma, coeffs, h, ns, n_seeds):
    """Winding data of F for a block of points sharing the samples w_j = j h."""
    w = h * np.arange(ns + 1)
    s = sigma[:, None] + 1j * w
    z = np.exp(-s)
    c = [x[:, None, :] for x in coeffs]
    D, Q = _poly(c[-1], s)[0], c[-1][..., -1]  # Q = det(I + ka z): the s^2m terms
    for ck in c[-2::-1]:
        D, Q = _poly(ck, s)[0] + D * z, ck[..., -1] + Q * z
    F = D * np.conj(Q)  # the argument of D / Q
    re, im = F.real, F.imag
    quarters, rows, cols, step_dq = roots.quarter_turns(re, im)
    ambiguous = np.abs(D[:, 0]) <= 1e-12 * characteristic(sigma + 0j, coeffs)[2]
    if rows.size:  # a root within about h of the line: place it with Newton
        mid = sigma[rows] + 1j * (w[cols] + h / 2)
        r, ok = newton(mid, _flat(coeffs, rows))
        side = r.real - sigma[rows]
        decided = ok & (np.abs(r - mid) <= 4 * h) & \
            (np.abs(side) > roots.BOUNDARY_TOL * (1 + np.abs(r))) & (step_dq != 0)
        np.add.at(quarters, rows, np.where(decided, np.where(side > 0, step_dq - 4, step_dq),
                                           0))
        ambiguous[rows[~decided]] = True
    theta0 = np.where(D[:, 0].real < 0, np.pi, 0.0)
    end = np.arctan2(im[:, -1], re[:, -1])
    seeds = np.full((sigma.size, n_seeds), np.nan + 0j)
    if n_seeds:  # the deepest local minima of |D| / |s - sigma + 1|^2m along the line
        seeds = roots.deepest_minima(np.abs(D) ** 2 / (1 + w * w) ** (len(c) - 1), sigma, w,
                                     n_seeds)
    return quarters, theta0, end, np.full(sigma.size, w[-1]), ambiguous, seeds


def _delay_free_seeds(alpha, beta, p, d, ka):
    """The roots of (I + ka) s^2 + (beta + d) s + p - alpha = 0, Delta with e^-s = 1:
    where the roots are small against 1 (a short delay) they lie close by."""
    eye = np.broadcast_to(np.eye(alpha.shape[-1]), alpha.shape)
    inv = np.linalg.inv(eye + ka)
    top = np.concatenate([np.zeros_like(alpha), eye], axis=-1)
    bottom = np.concatenate([-inv @ (p - alpha), -inv @ (beta + d)], axis=-1)
    with np.errstate(all="ignore"):
        return np.linalg.eigvals(np.concatenate([top, bottom], axis=-2))


def _chain_seeds(kappa):
    """Two seeds per eigenvalue kappa of ka on its neutral chain, e^-s = -1/kappa."""
    with np.errstate(divide="ignore", invalid="ignore"):
        re = np.log(np.abs(kappa))
        im = np.mod(np.angle(-kappa), 2 * np.pi)
    im = np.where(im == 0, 2 * np.pi, im)
    chain = np.concatenate([re + 1j * im, re + 1j * (im + 2 * np.pi)], axis=1)
    return np.where(np.abs(np.concatenate([kappa, kappa], axis=1)) > 0, chain, np.nan)


FALLBACK_NODES = 48
"""Chebyshev nodes of the generator whose eigenvalues seed the last reseeding round."""


def rightmost(alpha, beta, p, d, ka, rounds: int = 3) -> roots.Spectrum:
    """Rightmost root of det Delta and number of unstable roots, certified, as
    :func:`balancecli.numerics.spectrum.roots.rightmost` for one joint: Newton from fixed
    seeds, the neutral chains and the minima of |det Delta| on the axis; the argument
    principle on a line left of the rightmost root found must count exactly the roots
    found there (else reseeding, up to ``rounds`` times, the last from the eigenvalues
    of the discretised generator); the axis count cross-checks
    the unstable count. Matrices (..., m, m); results flat, statuses of
    :data:`balancecli.numerics.spectrum.roots.FLAG_MEANINGS` (|A| read as max|kappa|)."""
    shape = np.broadcast_shapes(*(np.shape(x) for x in (alpha, beta, p, d, ka)))
    m = shape[-1]
    mats = [np.broadcast_to(np.asarray(x, dtype=float), shape).reshape(-1, m, m)
            for x in (alpha, beta, p, d, ka)]
    with np.errstate(over="ignore", invalid="ignore"):
        coeffs = det_coefficients(*mats)
    finite = np.logical_and.reduce([np.isfinite(c).all(axis=-1) for c in coeffs]
                                   + [np.isfinite(m).all(axis=(-2, -1)) for m in mats])
    if not finite.all():  # an extreme value (tau = 1e300) overflowed: no count, as for one joint
        n = finite.size
        ka_ok = np.isfinite(mats[4]).all(axis=(-2, -1))
        chains = np.full(n, np.nan)
        chains[ka_ok] = neutral_bound(mats[4][ka_ok])  # the abscissa of one joint there
        out = roots.Spectrum(np.full(n, np.nan + 0j), chains, np.full(n, -1, dtype=np.int64),
                             np.full(n, roots.BOUNDARY, dtype=np.int8))
        if finite.any():
            a, b, pp, dd, kk = (m[finite] for m in mats)
            for full, part in zip(out, rightmost(a, b, pp, dd, kk, rounds)):
                full[finite] = part
        return out
    kappa = np.linalg.eigvals(mats[4])
    kabs = np.abs(kappa)
    npts = kabs.shape[0]
    status = np.zeros(npts, dtype=np.int8)
    n_unstable = np.full(npts, -1, dtype=np.int64)
    root = np.full(npts, np.nan + 0j)
    absabscissa = np.full(npts, np.nan)
    rho = kabs.max(axis=1)
    degenerate = np.abs(rho - 1) <= roots.NEUTRAL_TOL
    status[degenerate] = roots.NEUTRAL_DEGENERATE
    status[(rho > 1) & ~degenerate] = roots.NEUTRAL_UNSTABLE
    live = np.nonzero(status == roots.OK)[0]
    if live.size == 0:
        return roots.Spectrum(root, absabscissa, n_unstable, status)
    compiled = kernels.matrix_rightmost(_flat(coeffs, live), kappa[live],
                                        _delay_free_seeds(*(m[live] for m in mats)), rounds)
    if compiled is not None:  # the points that reach the generator round: numpy's path
        root[live], absabscissa[live], n_unstable[live], status[live], dense = compiled
        rest = live[dense]
        if rest.size:
            with kernels.numpy_path():
                a, b, pp, dd, kk = (m[rest] for m in mats)
                sp = rightmost(a, b, pp, dd, kk, rounds=rounds)
            root[rest], absabscissa[rest], n_unstable[rest], status[rest] = sp
        return roots.Spectrum(root, absabscissa, n_unstable, status)
    c, ka_abs = _flat(coeffs, live), kabs[live]
    with np.errstate(divide="ignore"):
        bound = np.log(rho[live])

    def polish(seeds, idx):
        return newton(seeds, tuple(x[idx][:, None, :] for x in coeffs))[0]

    axis = count_right_of(np.zeros(live.size), c, ka_abs)
    fixed = np.broadcast_to(roots._fixed_seeds(np.zeros(1))[:, :5], (live.size, 5))
    right = count_right_of(np.full(live.size, SEED_LINE), c, ka_abs).seeds
    found = roots._merge(polish(np.concatenate([fixed, _chain_seeds(kappa[live]),
                                                _delay_free_seeds(*(m[live] for m in mats)),
                                                axis.seeds, right], axis=1), live))

    def count(line, idx):
        return count_right_of(line, _flat(c, idx), ka_abs[idx], n_seeds=0)

    def reseed(line, idx, last):
        if not last:  # the minima of |det Delta| on three lines, real points right
            return np.concatenate([
                count_right_of(line + shift, _flat(c, idx), ka_abs[idx], n_seeds=8).seeds
                for shift in (0.0, 0.4, 1.0)] + [line[:, None] + np.array([0.5, 1.5, 3.0, 6.0])],
                axis=1)
        lam = []  # the last round: the generator's eigenvalues (a dense method)
        for i in idx:
            a, b, pp, dd, kk = (m[live[i]] for m in mats)
            lam.append(np.linalg.eigvals(system_generator_matrix(a, b, pp, dd, kk,
                                                                 FALLBACK_NODES)))
        out = np.full((idx.size, max(x.size for x in lam)), np.nan + 0j)
        for row, x in enumerate(lam):
            out[row, :x.size] = x
        return out

    found, certified, line = roots.certify(found, bound, count, reseed,
                                           lambda seeds, idx: polish(seeds, live[idx]), rounds)
    root[live], absabscissa[live], n_unstable[live], status[live] = roots.verdicts(
        found, bound, certified, line, axis)
    return roots.Spectrum(root, absabscissa, n_unstable, status)


# -- stability switches in the delay ----------------------------------------------------

def _pencil(omega, M, B, S, Kp, Kd, Ka):
    """(A, C) at lambda = i omega: A = -omega^2 M + i omega B + S, C = Kp + i omega Kd -
    omega^2 Ka, so that Delta(i omega) = A + C z with z = exp(-i omega tau)."""
    w = np.asarray(omega, dtype=float)[..., None, None]
    return -w**2 * M + 1j * w * B + S, Kp + 1j * w * Kd - w**2 * Ka


def _z_on_axis(omega, M, B, S, Kp, Kd, Ka):
    """The m roots z of q(z) = det(A + C z) = 0 (:func:`_pencil`), sorted by modulus
    (..., m): lambda = i omega is a root at the delays with exp(-i omega tau) = z. q's
    coefficients come from Leibniz's formula (:func:`polynomial_det`; for m = 2 its closed
    form), its roots by the quadratic formula for m <= 2, else as the eigenvalues of its
    companion matrix (a zero leading coefficient, det C = 0, puts a root at infinity)."""
    A, C = _pencil(omega, M, B, S, Kp, Kd, Ka)
    m = A.shape[-1]
    if m == 2:  # the closed form: det A, tr(adj(A) C), det C
        q = np.stack([A[..., 0, 0] * A[..., 1, 1] - A[..., 0, 1] * A[..., 1, 0],
                      A[..., 1, 1] * C[..., 0, 0] - A[..., 0, 1] * C[..., 1, 0]
                      - A[..., 1, 0] * C[..., 0, 1] + A[..., 0, 0] * C[..., 1, 1],
                      C[..., 0, 0] * C[..., 1, 1] - C[..., 0, 1] * C[..., 1, 0]], -1)
    else:
        q = polynomial_det(np.stack([A, C], -1)[..., None, :])[..., 0, :]  # (..., m + 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        if m == 1:
            z = -q[..., :1] / q[..., 1:]
        elif m == 2:
            a0, a1, a2 = q[..., 0], q[..., 1], q[..., 2]
            disc = np.sqrt(a1 * a1 - 4 * a2 * a0 + 0j)
            z = np.stack([(-a1 + disc) / (2 * a2), (-a1 - disc) / (2 * a2)], -1)
        else:
            lead = q[..., -1:]
            ok = np.isfinite(q).all(axis=-1) & (lead[..., 0] != 0)
            comp = np.zeros(q.shape[:-1] + (m, m), dtype=complex)
            comp[..., 1:, :-1] = np.eye(m - 1)
            comp[..., :, -1] = np.where(ok[..., None], -q[..., :-1] / lead, 0)
            z = np.where(ok[..., None], np.linalg.eigvals(comp), np.inf)
    return np.take_along_axis(z, np.argsort(np.abs(z), axis=-1), -1)


def _tendency(omega, tau, M, B, S, Kp, Kd, Ka):
    """d lambda / d tau at the root lambda = i omega (implicit function theorem on
    det Delta(lambda, tau) = sum_k ck(lambda) z^k = 0, z = e^{-lambda tau}, the ck of
    :func:`pencil_coefficients`): d/dtau = sum_k -k lambda ck z^k and d/dlambda =
    sum_k (ck' - k tau ck) z^k."""
    lam = 1j * omega
    z = np.exp(-lam * tau)
    d_lam = d_tau = 0j
    P = np.polynomial.polynomial
    for k, c in enumerate(pencil_coefficients(np.stack([S, B, M], -1),
                                              np.stack([Kp, Kd, Ka], -1))):
        ck = P.polyval(lam, c)
        d_lam += (P.polyval(lam, P.polyder(c)) - k * tau * ck) * z**k
        d_tau += -k * lam * ck * z**k
    return -d_tau / d_lam


def crossing_matrix_coefficients(M, B, S, Kp, Kd, Ka) -> np.ndarray:
    """(K0, ..., K4) (5, m^2, m^2) of K(omega) = sum_j Kj omega^j = A kron conj(A) -
    C kron conj(C) (:func:`_pencil`, omega real).

    lambda = i omega is a root for some delay iff q(z) = det(A + C z) has a root on
    |z| = 1. Such a z is also a root of the reflected pencil conj(C) + conj(A) z (for
    |z| = 1, conj(A + C z) = conj(z) (conj(C) + conj(A) z)), and two pencils
    X1 + z Y1, X2 + z Y2 share an eigenvalue z iff det(X1 kron Y2 - Y1 kron X2) = 0
    (the Kronecker form of their resultant: (v kron w) is in the kernel). So the
    crossing frequencies are among the real roots of det K(omega), a polynomial of
    degree 4 m^2 in omega, even and real (K(-omega) = conj K(omega), a permutation of
    K(omega)); it also vanishes where two roots satisfy z1 conj(z2) = 1 off the circle,
    which :func:`crossing_frequencies` discards. For m = 1 det K is the one-joint
    F(omega) (corrected 2018 eq. 3.10)."""
    A = [S + 0j, 1j * B, -M + 0j]
    C = [Kp + 0j, 1j * Kd, -Ka + 0j]
    N = M.shape[-1] ** 2
    K = np.zeros((5, N, N), dtype=complex)
    for j in range(3):
        for k in range(3):
            K[j + k] += np.kron(A[j], np.conj(A[k])) - np.kron(C[j], np.conj(C[k]))
    return K


NEWTON_REACH = 1e-3
"""Relative step beyond which Newton's method does not move a crossing candidate (the
widest bracket of the bisection that follows)."""
CROSSING_TOL = 1e-7
"""| |z| - 1 | at a polished root of R within which it is a crossing (the rest pair
z1 conj(z2) = 1 off the circle, | |z| - 1 | of order one)."""


def crossing_frequencies(M, B, S, Kp, Kd, Ka) -> tuple[np.ndarray, np.ndarray]:
    """(omega, branch): every frequency > 0 at which a root z of det(A + C z) lies on the
    unit circle, and which of the m (sorted by modulus) it is.

    The candidates are the positive real roots of det K(omega)
    (:func:`crossing_matrix_coefficients`), in units of a frequency scale of the
    equation (:func:`_frequency_scale`, so every coefficient is of order one however
    large the gains): the finite eigenvalues of the companion pencil of the matrix
    polynomial K, polished by Newton's method on det K (step 1 / tr(K^-1 K')) and then by
    bisection of | z | - 1 where it changes sign, and kept if the polished | z | is 1 (a
    tangency, where | z | touches 1 without crossing, is kept too: its switch has
    direction 0). No frequency cap: the eigenvalues are all the roots."""
    from scipy import linalg
    from scipy.optimize import brentq

    sigma, mats = _frequency_scale(M, B, S, Kp, Kd, Ka)
    K = crossing_matrix_coefficients(*mats)
    N = K.shape[-1]
    # the companion pencil: x = (v, omega v, omega^2 v, omega^3 v), K(omega) v = 0
    lin_a, lin_b = np.eye(4 * N, k=N, dtype=complex), np.eye(4 * N, dtype=complex)
    lin_a[3 * N:] = -np.concatenate(list(K[:4]), axis=1)
    lin_b[3 * N:, 3 * N:] = K[4]
    with np.errstate(all="ignore"):
        ev = linalg.eigvals(lin_a, lin_b)
    ev = ev[np.isfinite(ev)]
    xs = ev[(np.abs(ev.imag) <= 1e-6 * np.abs(ev)) & (ev.real > 0)].real
    dK = K[1:] * np.arange(1, 5)[:, None, None]
    for _ in range(4):  # Newton on det K (the eigenvalues are accurate relative to |K|
        # only), within the brackets below: near a root K^-1 K' may be rounding alone
        new = []
        for x in xs:
            Kx = np.polynomial.polynomial.polyval(x, K)
            dKx = np.polynomial.polynomial.polyval(x, dK)
            try:
                trace = np.trace(np.linalg.solve(Kx, dKx)).real
            except np.linalg.LinAlgError:  # exactly singular: x is a root
                trace = np.inf
            step = 1 / trace if np.isfinite(trace) and trace != 0 else 0.0
            new.append(x - step if abs(step) <= NEWTON_REACH * x else x)
        xs = np.array(new)
    found: list[tuple[float, int]] = []
    m = M.shape[-1]

    def g(w, b):
        return abs(_z_on_axis(w, *mats)[b]) - 1

    for w0 in np.unique(xs):
        best = None
        for h in (1e-10, 1e-8, 1e-6, 1e-4, 1e-3):
            lo, hi = w0 * (1 - h), w0 * (1 + h)
            for b in range(m):
                if g(lo, b) * g(hi, b) < 0:
                    best = (brentq(g, lo, hi, args=(b,), xtol=1e-14, rtol=1e-15), b)
                    break
            if best:
                break
        if best is None:  # no sign change: a tangency, or a pair off the circle
            gs = [abs(g(w0, b)) for b in range(m)]
            best = (w0, int(np.argmin(gs)))
        if abs(g(*best)) <= CROSSING_TOL and not any(
                abs(best[0] - w) <= 1e-9 * w and b == best[1] for w, b in found):
            found.append(best)
    found.sort()
    return (sigma * np.array([w for w, _ in found]),
            np.array([b for _, b in found], dtype=int))


MAX_FREQUENCY_SCALE = float(np.sqrt(np.finfo(float).max))
"""rad/s: the largest frequency scale whose square (that of S and Kp) is a float."""


def _frequency_scale(M, B, S, Kp, Kd, Ka):
    """(sigma, the matrices in units of sigma): with omega = sigma nu, lambda = sigma l
    and tau = t / sigma the equation keeps its form with B, Kd / sigma and S, Kp /
    sigma^2 (the roots z = e^{-lambda tau} do not change), whose coefficients are of
    order one however large the gains: the crossing polynomial has powers up to 16 of
    them, which overflow from gains of about 1e38. Matrices stacked over points (...,
    m, m) with one M give the largest sigma of them all. OverflowError beyond
    :data:`MAX_FREQUENCY_SCALE` (a damping of 1e300)."""
    mats = [np.asarray(x, dtype=float) for x in (M, B, S, Kp, Kd, Ka)]
    m = np.abs(mats[0]).max()
    sigma = float(max(1.0, *(np.sqrt(np.abs(x).max() / m) for x in (mats[2], mats[3])),
                      *(np.abs(x).max() / m for x in (mats[1], mats[4]))))
    if not sigma <= MAX_FREQUENCY_SCALE:
        raise OverflowError(f"the frequency scale of the crossings, {sigma:.3g} rad/s, is "
                            f"beyond {MAX_FREQUENCY_SCALE:.3g}")
    return sigma, [mats[0], mats[1] / sigma, mats[2] / sigma**2, mats[3] / sigma**2,
                   mats[4] / sigma, mats[5]]


MAX_SWITCHES = 100000
"""Switches per crossing frequency at most (the configs and the API refuse more in all,
:func:`balancecli.config.tau_crit.check_switch_count`)."""


def stability_switches(M, B, S, Kp, Kd, Ka, tau_max: float, first: bool = False):
    """Every delay in (0, tau_max] at which a root pair of
    det(M lambda^2 + B lambda + S + (Kp + Kd lambda + Ka lambda^2) e^{-lambda tau})
    crosses the imaginary axis (physical time; S = K - G0 for the ankle-hip model), as
    :func:`balancecli.numerics.spectrum.crossings.stability_switches` gives them for one joint.

    lambda = i omega is a root iff a root z of det(A + C z) (:func:`_z_on_axis`) has
    |z| = 1; the crossing frequencies are the roots of a
    polynomial (:func:`crossing_frequencies`), the delays are tau = (-arg z + 2 pi k) /
    omega, and the direction is the sign of Re d lambda / d tau. The count starts from
    tau -> 0+, the roots of (M + Ka) lambda^2 + (B + Kd) lambda + S + Kp (the neutral
    chains stable when max|kappa(M^-1 Ka)| < 1), and changes by 2 at each crossing.
    With ``first`` only each frequency's first switch is made (the first of all is
    among them; the counts then hold up to it only).
    """
    mats = [np.asarray(x, dtype=float) for x in (M, B, S, Kp, Kd, Ka)]
    sigma, scaled = _frequency_scale(*mats)  # z and the tendency in units of sigma
    taus, omegas, dirs = [], [], []
    for w, branch in zip(*crossing_frequencies(*mats)):
        nu = w / sigma
        z = _z_on_axis(nu, *scaled)[branch]
        theta = np.mod(-np.angle(z), 2 * np.pi)
        k = np.arange(min(int(np.floor((tau_max * w - theta) / (2 * np.pi))) + 1,
                          2 if first else MAX_SWITCHES))
        t = (theta + 2 * np.pi * k) / w
        for tk in t[(t > 0) & (t <= tau_max)][:1 if first else None]:
            taus.append(tk)
            omegas.append(w)
            dirs.append(int(np.sign(_tendency(nu, tk * sigma, *scaled).real)))
    order = np.argsort(taus)
    tau, om = np.array(taus)[order], np.array(omegas)[order]
    direction = np.array(dirs, dtype=int)[order]
    n0 = unstable_at_zero_delay(*mats)
    return roots_crossings.Switches(tau, om, direction, n0 + 2 * np.cumsum(direction))


def unstable_at_zero_delay(M, B, S, Kp, Kd, Ka) -> int:
    """Unstable roots as tau -> 0+: those of (M + Ka) l^2 + (B + Kd) l + S + Kp = 0 (a
    quadratic eigenvalue problem, solved as its companion pencil), as
    :func:`balancecli.numerics.spectrum.crossings.unstable_at_zero_delay` counts them (a pair on
    the axis by its tendency at tau = 0)."""
    M2, M1, M0 = M + Ka, B + Kd, S + Kp
    inv, m = np.linalg.inv(M2), M.shape[-1]
    comp = np.block([[np.zeros((m, m)), np.eye(m)], [-inv @ M0, -inv @ M1]])
    r = np.linalg.eigvals(comp)
    on = np.abs(r.real) <= roots_crossings.ON_AXIS_TOL * (1 + np.abs(r))
    # a pair on the imaginary axis (an undamped mode) goes where a small delay moves it
    moving = [_tendency(x.imag, 0.0, M, B, S, Kp, Kd, Ka).real for x in r[on & (r.imag > 0)]]
    return int(np.sum((r.real > 0) & ~on)) + 2 * int(np.sum(np.array(moving) > 0))


def critical_delay(M, B, S, Kp, Kd, Ka, tau_max: float):
    """(tau_c, omega_c, status): the first delay in (0, tau_max] at which the upright
    loses stability, with the flags of :mod:`balancecli.numerics.spectrum.crossings` (OK,
    NO_CROSSING up to tau_max, UNSTABLE_AT_ZERO_DELAY, which includes neutral chains
    that are not stable), from :func:`stability_switches`."""
    kappa = np.abs(np.linalg.eigvals(np.linalg.solve(M, Ka)))
    if unstable_at_zero_delay(M, B, S, Kp, Kd, Ka) or kappa.max() >= 1:
        return np.nan, np.nan, roots_crossings.UNSTABLE_AT_ZERO_DELAY
    sw = stability_switches(M, B, S, Kp, Kd, Ka, tau_max, first=True)
    if sw.tau.size == 0:
        return np.nan, np.nan, roots_crossings.NO_CROSSING
    return float(sw.tau[0]), float(sw.omega[0]), roots_crossings.OK
