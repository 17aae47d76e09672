"""The certified engine of the matrix equation (:mod:`balancecli.numerics.spectrum.matrix_roots`),
compiled.

Point by point, the algorithm of :func:`matrix_roots.rightmost` (whose docstrings give
the mathematics): det Delta(s) = sum_k c_k(s) e^-ks, k = 0..m, each c_k of degree 2m
(the rows of one array C (m + 1, 2m + 1) per point), the
argument principle on det Delta / det(I + ka e^-s) along lines sampled on the grids of
the numpy path, Newton from the same seeds (fixed ones, the neutral chains, the roots of
the delay-free equation, the minima of |det Delta| on the axis and on the line
Re s = SEED_LINE), the certifying line and the reseeding rounds, with the same
tolerances and decisions. The last reseeding round of the numpy path takes the
eigenvalues of the discretised generator, a dense method: a point that gets that far is
returned flagged, and :func:`matrix_roots.rightmost` solves it on the numpy path, so
every verdict is the numpy engine's (tests/test_kernels.py). The pieces that do not
depend on the characteristic function (the merge of roots, the certifying line, the
count of roots right of a line, the quadrants) are the single-link kernel's.

Imported only through :func:`balancecli.numerics.engines.kernels.matrix_rightmost` (numba).
"""

from __future__ import annotations

import math

import numpy as np

from .. import tolerances as T
from ..flags import SpectrumStatus as S
from . import kernels
from .rightmost_kernel import (
    FIXED,
    LINE_SAMPLES,
    NAN_C,
    certifying_line,
    merge,
    mod,
    quadrant,
    right_of,
    track_minima,
    verdict,
    winding,
)

numba = kernels._numba()
if numba is None:
    raise ImportError("numba is not installed")
jit = numba.njit(cache=True, error_model="numpy", nogil=True)

NEWTON_TOL, NEWTON_MAXITER, RESIDUAL_TOL = T.NEWTON_TOL, T.NEWTON_MAXITER, T.RESIDUAL_TOL
BOUNDARY_TOL, NEUTRAL_TOL = T.BOUNDARY_TOL, T.NEUTRAL_TOL
LENGTH_QUANTUM, MAX_LINE_SAMPLES = T.LENGTH_QUANTUM, T.MAX_LINE_SAMPLES
SEED_LINE = T.SEED_LINE
SHIFTS = np.array([0.0, 0.4, 1.0])  # the reseeding lines, right of the certifying one
RESEED = np.array([0.5, 1.5, 3.0, 6.0])
RESEEDS = 3 * 8 + 4
# The first round has 11 + 4m seeds: 5 fixed, 2 per chain, 2m delay-free, 3 minima on the
# axis and 3 on the line Re s = SEED_LINE.


@jit
def horner(c, s):
    """c(s) and c'(s), c the coefficients (ascending) of a polynomial."""
    value = c[c.size - 1] + 0.0 * s
    slope = 0.0 * s
    for k in range(c.size - 2, -1, -1):
        slope = slope * s + value
        value = value * s + c[k]
    return value, slope


@jit
def terms(s, C):
    """The sum of the moduli of the terms of det Delta at s (the residual's scale)."""
    a = mod(s)
    e = math.exp(-s.real)
    top = C.shape[1] - 1
    total = 0.0
    for kk in range(C.shape[0] - 1, -1, -1):
        m = abs(C[kk, top])
        for k in range(top - 1, -1, -1):
            m = m * a + abs(C[kk, k])
        total = m if kk == C.shape[0] - 1 else m + total * e
    return total


@jit
def characteristic(s, C):
    """det Delta(s) and its derivative: with z = e^-s, det Delta = sum_k s^k b_k,
    b_k = sum_j C[j, k] z^j, and d b_k/ds = -g_k, g_k = sum_j j C[j, k] z^j, so one
    Horner scheme with its derivative and one for g give both (a real s stays real)."""
    z = np.exp(-s)
    top = C.shape[1] - 1
    value, g = in_z(C, top, z)
    slope = 0.0 * z
    for k in range(top - 1, -1, -1):
        b, gk = in_z(C, k, z)
        slope = slope * s + value
        value = value * s + b
        g = g * s + gk
    return value, slope - g


@jit
def in_z(C, k, z):
    """b_k = sum_j C[j, k] z^j and g_k = sum_j j C[j, k] z^j, by Horner's scheme in z."""
    last = C.shape[0] - 1
    b = C[last, k] + 0.0 * z
    g = last * C[last, k] + 0.0 * z
    for j in range(last - 1, 0, -1):
        b = b * z + C[j, k]
        g = g * z + j * C[j, k]
    return b * z + C[0, k], g * z


@jit
def newton_step(s, C):
    """One Newton step on det Delta: the new iterate and the step's size (NaN where the
    derivative vanishes). A real iterate is stepped in real arithmetic (det Delta is
    real there), which gives the numbers of the complex iteration."""
    if s.imag == 0:
        f, fp = characteristic(s.real, C)
        x = s.real
        if fp == 0:
            return NAN_C, np.nan
        step = f / fp
        return complex(x - step, 0.0), abs(step)
    f, fp = characteristic(s, C)
    if fp == 0:
        return NAN_C, np.nan
    step = f / fp
    return s - step, mod(step)


@jit
def settle(s, size, C):
    """After a Newton step to ``s``: (finished, value), as the single-link kernel's."""
    a = mod(s)
    if not (math.isfinite(s.real) and math.isfinite(s.imag)) or a > 1e4 or s.real < -50:
        return True, NAN_C
    if size <= NEWTON_TOL * (1 + a):
        res = mod(characteristic(s, C)[0])
        return True, (s if res <= RESIDUAL_TOL * terms(s, C) else NAN_C)
    return False, s


@jit
def newton(s, C):
    """:func:`matrix_roots.newton` from one seed: its root, or NaN."""
    if not (math.isfinite(s.real) and math.isfinite(s.imag)):
        return NAN_C
    for _ in range(NEWTON_MAXITER):
        step = newton_step(s, C)
        finished, s = settle(step[0], step[1], C)
        if finished:
            return s
    return NAN_C


@jit
def polish(z, start, stop, C, live):
    """:func:`newton` from each seed of ``z[start:stop]``, in place, interleaved."""
    remaining = 0
    for i in range(start, stop):
        live[i] = math.isfinite(z[i].real) and math.isfinite(z[i].imag)
        remaining += live[i]
        if not live[i]:
            z[i] = NAN_C
    for _ in range(NEWTON_MAXITER):
        if remaining == 0:
            return
        for i in range(start, stop):
            if not live[i]:
                continue
            step = newton_step(z[i], C)
            finished, z[i] = settle(step[0], step[1], C)
            if finished:
                live[i] = False
                remaining -= 1
    for i in range(start, stop):
        if live[i]:
            z[i] = NAN_C


@jit
def line_length(sigma, C, kabs):
    """:func:`matrix_roots.line_length` at one point (kabs the |kappa|)."""
    E = math.exp(-sigma)
    q = 1.0
    for k in kabs:
        q = q * (1 - k * E)
    a = abs(sigma - 1)
    degree = C.shape[1] - 1

    def excess(W):
        x = W + abs(sigma)
        Rs, Ej = 0.0, 1.0
        for j in range(C.shape[0]):
            R, xk = 0.0, 1.0
            for k in range(degree):
                R += abs(C[j, k]) * xk
                xk *= x
            Rs = R if j == 0 else Rs + Ej * R
            Ej = Ej * E if j else E
        return (1 + a / (W - 1)) ** degree - 1 + Rs / (q * (W - 1) ** degree)

    hi = 2.0
    for _ in range(60):
        if excess(hi) < 1:
            break
        hi *= 2
    lo = max(hi / 2, 1.0 + 1e-9)
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        if excess(mid) < 1:
            hi = mid
        else:
            lo = mid
    return 1.05 * hi + 1.0


@jit
def line_samples(sigma, C, h, level, j0, j1, cos_tab, sin_tab, work):
    """det Delta and F = det Delta conj(det(I + ka e^-s)) at s = sigma + i j h,
    j = j0..j1: rows re D, im D, re F, im F of ``work`` from column 0."""
    E = math.exp(-sigma)
    top, m = C.shape[1] - 1, C.shape[0] - 1
    re_D, im_D, re_F, im_F = work[0], work[1], work[2], work[3]
    tabled = level < cos_tab.shape[0] and j1 < cos_tab.shape[1]
    zp = np.empty(m + 1, dtype=np.complex128)  # the powers of z at one sample
    for j in range(j0, j1 + 1):
        w = j * h
        if tabled:
            c, sn = cos_tab[level, j], sin_tab[level, j]
        else:
            c, sn = math.cos(w), math.sin(w)
        s = complex(sigma, w)
        z = complex(E * c, -E * sn)
        # det Delta = sum_k s^k (sum_i C[i, k] z^i): one Horner scheme in s over the
        # powers of z, made once a sample; the s^2m terms are Q = det(I + ka z)
        zp[1] = z
        for i in range(2, m + 1):
            zp[i] = zp[i - 1] * z
        D = C[0, top] + C[1, top] * z
        for i in range(2, m + 1):
            D = D + C[i, top] * zp[i]
        Q = D
        for k in range(top - 1, -1, -1):
            b = C[0, k] + C[1, k] * z
            for i in range(2, m + 1):
                b = b + C[i, k] * zp[i]
            D = D * s + b
        F = D * Q.conjugate()
        i = j - j0
        re_D[i] = D.real
        im_D[i] = D.imag
        re_F[i] = F.real
        im_F[i] = F.imag


@jit
def count(sigma, C, kabs, cos_tab, sin_tab, seeds, work):
    """:func:`matrix_roots.count_right_of` at one point: (n, ambiguous), the deepest
    minima of |det Delta| / |s - sigma + 1|^2m into ``seeds``; in chunks of ``work``."""
    rho = min(kabs.max() * math.exp(-sigma), 1 - 1e-3)
    m = C.shape[0] - 1
    step = min(0.1, 0.5 * (1 - rho) / max(rho, 1e-300))
    level = int(math.ceil(math.log2(0.1 / step)))
    h = 0.1 / 2.0 ** level
    W = line_length(sigma, C, kabs)
    long = not W / h <= MAX_LINE_SAMPLES  # compared as floats: W / h may pass 2^63
    ns = 0 if long else int(math.ceil(W / h / LENGTH_QUANTUM)) * LENGTH_QUANTUM
    re_D, mag, re_F, im_F = work[0], work[1], work[2], work[3]
    k = seeds.size
    if long or ns > MAX_LINE_SAMPLES:
        for i in range(k):
            seeds[i] = NAN_C
        return 0, True
    best = np.full(k, np.inf)
    at = np.zeros(k, dtype=np.int64)
    quarters = 0
    ambiguous = False
    D0 = 0j
    j0 = 0
    while True:
        j1 = min(j0 + work.shape[1] - 1, ns)
        line_samples(sigma, C, h, level, j0, j1, cos_tab, sin_tab, work)
        if j0 == 0:
            D0 = complex(re_D[0], mag[0])
        for j in range(j0 + 1 if j0 == 0 else j0 + 2, j1 + 1):
            i = j - j0
            dq = (quadrant(re_F[i], im_F[i]) - quadrant(re_F[i - 1], im_F[i - 1])) & 3
            if re_F[i] * re_F[i - 1] + im_F[i] * im_F[i - 1] >= 0:
                quarters += ((dq + 1) & 3) - 1
                continue
            z0 = complex(sigma, (j - 1) * h + h / 2)
            r = newton(z0, C)
            side = r.real - sigma
            if abs(r - z0) <= 4 * h and abs(side) > BOUNDARY_TOL * (1 + abs(r)) and dq != 0:
                quarters += dq - 4 if side > 0 else dq
            else:
                ambiguous = True
        if k > 0:
            for i in range(j1 - j0 + 1):
                w2 = ((j0 + i) * h) ** 2
                g = 1.0
                for _ in range(m):
                    g = g * (1 + w2)
                mag[i] = (re_D[i] * re_D[i] + mag[i] * mag[i]) / (g * g)
            track_minima(mag, j0, j1, best, at)
        if j1 == ns:
            break
        j0 = j1 - 1
    for i in range(k):
        seeds[i] = complex(sigma, at[i] * h) if math.isfinite(best[i]) else NAN_C
    end = math.atan2(im_F[ns - j0], re_F[ns - j0])
    theta0 = math.pi if D0.real < 0 else 0.0
    if mod(D0) <= 1e-12 * terms(complex(sigma, 0.0), C):
        ambiguous = True
    return winding(theta0, quarters, end, ns * h, 2 * m, ambiguous)


@jit
def chain_seed(kappa, k):
    """Seed k (0, 1) on the neutral chain of the eigenvalue kappa (NaN for kappa = 0)."""
    if kappa == 0:
        return NAN_C
    im = math.atan2(-kappa.imag, -kappa.real) % (2 * math.pi)
    if im == 0:
        im = 2 * math.pi
    return complex(math.log(abs(kappa)), im + 2 * math.pi * k)


@jit
def rightmost_point(C, kappa, free, rounds, cos_tab, sin_tab, found, live, none, work):
    """:func:`matrix_roots.rightmost` at one point: (root, abscissa, n_unstable, status,
    needs_generator)."""
    m = kappa.size
    kabs = np.abs(kappa)
    rho = kabs.max()
    if abs(rho - 1) <= NEUTRAL_TOL:
        return NAN_C, np.nan, -1, S.NEUTRAL_DEGENERATE, False
    if rho > 1:
        return NAN_C, np.nan, -1, S.NEUTRAL_UNSTABLE, False
    bound = math.log(rho) if rho > 0 else -np.inf
    first = 11 + 4 * m
    axis = 5 + 4 * m  # where the axis minima go, then the line's
    n_axis, axis_ambiguous = count(0.0, C, kabs, cos_tab, sin_tab, found[axis:axis + 3],
                                   work)
    count(SEED_LINE, C, kabs, cos_tab, sin_tab, found[axis + 3:axis + 6], work)
    found[:5] = FIXED
    for e in range(m):  # the chains: per eigenvalue, then the second seed of each
        found[5 + e] = chain_seed(kappa[e], 0)
        found[5 + m + e] = chain_seed(kappa[e], 1)
    found[5 + 2 * m:axis] = free
    polish(found, 0, first, C, live)
    nfound = merge(found, first)
    certified = False
    line = 0.0
    for attempt in range(rounds + 1):
        line = certifying_line(found, nfound, bound)
        n, ambiguous = count(line, C, kabs, cos_tab, sin_tab, none, work)
        if n == right_of(found, nfound, line) and not ambiguous:
            certified = True
            break
        if attempt == rounds:
            break
        if attempt == rounds - 1:  # the numpy path's last round: the generator
            return NAN_C, np.nan, -1, S.METHODS_DISAGREE, True
        for i, shift in enumerate(SHIFTS):
            count(line + shift, C, kabs, cos_tab, sin_tab,
                  found[nfound + 8 * i:nfound + 8 * i + 8], work)
        for i, x in enumerate(RESEED):
            found[nfound + 24 + i] = line + x
        polish(found, nfound, nfound + RESEEDS, C, live)
        nfound = merge(found, nfound + RESEEDS)
    return verdict(found, nfound, bound, certified, line, n_axis, axis_ambiguous) + (False,)


@jit
def rightmost(C, kappa, free, rounds, cos_tab, sin_tab, root, abscissa, n_unstable, status,
              fallback):
    """:func:`rightmost_point` over the points (leading axis of the arrays), into the
    outputs: ``C`` (npts, m + 1, 2m + 1), ``kappa`` (npts, m), ``free`` (npts, 2m)."""
    capacity = 11 + 4 * kappa.shape[1] + RESEEDS * max(rounds, 0)
    found = np.empty(capacity, dtype=np.complex128)
    live = np.empty(capacity, dtype=np.bool_)
    none = np.empty(0, dtype=np.complex128)
    work = np.empty((4, LINE_SAMPLES))
    for i in range(C.shape[0]):
        (root[i], abscissa[i], n_unstable[i], status[i],
         fallback[i]) = rightmost_point(C[i], kappa[i], free[i], rounds, cos_tab, sin_tab,
                                        found, live, none, work)
