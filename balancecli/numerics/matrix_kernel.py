"""The certified engine of the matrix equation (:mod:`balancecli.numerics.matrix_roots`),
compiled.

Point by point, the algorithm of :func:`matrix_roots.rightmost` (whose docstrings give
the mathematics): det Delta(s) = c0(s) + c1(s) e^-s + c2(s) e^-2s with quartic c_j, the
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

Imported only through :func:`balancecli.numerics.kernels.matrix_rightmost` (numba).
"""

from __future__ import annotations

import math

import numpy as np

from . import kernels
from . import matrix_roots as MR
from . import roots as R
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

NEWTON_TOL, NEWTON_MAXITER, RESIDUAL_TOL = R.NEWTON_TOL, R.NEWTON_MAXITER, R.RESIDUAL_TOL
BOUNDARY_TOL, NEUTRAL_TOL = R.BOUNDARY_TOL, R.NEUTRAL_TOL
LENGTH_QUANTUM, MAX_LINE_SAMPLES = R.LENGTH_QUANTUM, R.MAX_LINE_SAMPLES
SEED_LINE = MR.SEED_LINE
SHIFTS = np.array([0.0, 0.4, 1.0])  # the reseeding lines, right of the certifying one
RESEED = np.array([0.5, 1.5, 3.0, 6.0])
FIRST_SEEDS = 19  # 5 fixed, 4 on the chains, 4 delay-free, 3 axis and 3 line minima
RESEEDS = 3 * 8 + 4


@jit
def horner(c, s):
    """c(s) and c'(s), c the 5 coefficients (ascending) of a quartic."""
    value = c[4] + 0.0 * s
    slope = 0.0 * s
    for k in range(3, -1, -1):
        slope = slope * s + value
        value = value * s + c[k]
    return value, slope


@jit
def terms(s, c0, c1, c2):
    """The sum of the moduli of the terms of det Delta at s (the residual's scale)."""
    a = mod(s)
    e = math.exp(-s.real)
    m0, m1, m2 = abs(c0[4]), abs(c1[4]), abs(c2[4])
    for k in range(3, -1, -1):
        m0 = m0 * a + abs(c0[k])
        m1 = m1 * a + abs(c1[k])
        m2 = m2 * a + abs(c2[k])
    return m0 + (m1 + m2 * e) * e


@jit
def characteristic(s, c0, c1, c2):
    """det Delta(s) and its derivative: with z = e^-s, det Delta = sum_k s^k b_k,
    b_k = c0_k + c1_k z + c2_k z^2, and d b_k/ds = -g_k, g_k = c1_k z + 2 c2_k z^2, so
    one Horner scheme with its derivative and one for g give both (a real s stays
    real)."""
    z = np.exp(-s)
    z2 = z * z
    u, v = c1[4] * z, c2[4] * z2
    value, slope, g = c0[4] + u + v, 0.0 * z, u + 2 * v
    for k in range(3, -1, -1):
        u, v = c1[k] * z, c2[k] * z2
        slope = slope * s + value
        value = value * s + (c0[k] + u + v)
        g = g * s + (u + 2 * v)
    return value, slope - g


@jit
def newton_step(s, c0, c1, c2):
    """One Newton step on det Delta: the new iterate and the step's size (NaN where the
    derivative vanishes). A real iterate is stepped in real arithmetic (det Delta is
    real there), which gives the numbers of the complex iteration."""
    if s.imag == 0:
        f, fp = characteristic(s.real, c0, c1, c2)
        x = s.real
        if fp == 0:
            return NAN_C, np.nan
        step = f / fp
        return complex(x - step, 0.0), abs(step)
    f, fp = characteristic(s, c0, c1, c2)
    if fp == 0:
        return NAN_C, np.nan
    step = f / fp
    return s - step, mod(step)


@jit
def settle(s, size, c0, c1, c2):
    """After a Newton step to ``s``: (finished, value), as the single-link kernel's."""
    a = mod(s)
    if not (math.isfinite(s.real) and math.isfinite(s.imag)) or a > 1e4 or s.real < -50:
        return True, NAN_C
    if size <= NEWTON_TOL * (1 + a):
        res = mod(characteristic(s, c0, c1, c2)[0])
        return True, (s if res <= RESIDUAL_TOL * terms(s, c0, c1, c2) else NAN_C)
    return False, s


@jit
def newton(s, c0, c1, c2):
    """:func:`matrix_roots.newton` from one seed: its root, or NaN."""
    if not (math.isfinite(s.real) and math.isfinite(s.imag)):
        return NAN_C
    for _ in range(NEWTON_MAXITER):
        step = newton_step(s, c0, c1, c2)
        finished, s = settle(step[0], step[1], c0, c1, c2)
        if finished:
            return s
    return NAN_C


@jit
def polish(z, start, stop, c0, c1, c2, live):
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
            step = newton_step(z[i], c0, c1, c2)
            finished, z[i] = settle(step[0], step[1], c0, c1, c2)
            if finished:
                live[i] = False
                remaining -= 1
    for i in range(start, stop):
        if live[i]:
            z[i] = NAN_C


@jit
def line_length(sigma, c0, c1, c2, k0, k1):
    """:func:`matrix_roots.line_length` at one point (k0, k1 the |kappa|)."""
    E = math.exp(-sigma)
    q = (1 - k0 * E) * (1 - k1 * E)
    a = abs(sigma - 1)

    def excess(W):
        x = W + abs(sigma)
        R0 = R1 = R2 = 0.0
        xk = 1.0
        for k in range(4):
            R0 += abs(c0[k]) * xk
            R1 += abs(c1[k]) * xk
            R2 += abs(c2[k]) * xk
            xk *= x
        Rs = R0 + E * R1 + E * E * R2
        return (1 + a / (W - 1)) ** 4 - 1 + Rs / (q * (W - 1) ** 4)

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
def line_samples(sigma, c0, c1, c2, h, level, j0, j1, cos_tab, sin_tab, work):
    """det Delta and F = det Delta conj(det(I + ka e^-s)) at s = sigma + i j h,
    j = j0..j1: rows re D, im D, re F, im F of ``work`` from column 0."""
    E = math.exp(-sigma)
    t1, t2 = c1[4], c2[4]  # tr ka and det ka
    re_D, im_D, re_F, im_F = work[0], work[1], work[2], work[3]
    tabled = level < cos_tab.shape[0] and j1 < cos_tab.shape[1]
    for j in range(j0, j1 + 1):
        w = j * h
        if tabled:
            c, sn = cos_tab[level, j], sin_tab[level, j]
        else:
            c, sn = math.cos(w), math.sin(w)
        s = complex(sigma, w)
        z = complex(E * c, -E * sn)
        z2 = z * z
        # det Delta = sum_k s^k (c0_k + c1_k z + c2_k z^2): one Horner scheme in s
        D = c0[4] + c1[4] * z + c2[4] * z2
        for k in range(3, -1, -1):
            D = D * s + (c0[k] + c1[k] * z + c2[k] * z2)
        Q = 1 + t1 * z + t2 * z2
        F = D * Q.conjugate()
        i = j - j0
        re_D[i] = D.real
        im_D[i] = D.imag
        re_F[i] = F.real
        im_F[i] = F.imag


@jit
def count(sigma, c0, c1, c2, k0, k1, cos_tab, sin_tab, seeds, work):
    """:func:`matrix_roots.count_right_of` at one point: (n, ambiguous), the deepest
    minima of |det Delta| / |s - sigma + 1|^4 into ``seeds``; in chunks of ``work``."""
    rho = min(max(k0, k1) * math.exp(-sigma), 1 - 1e-3)
    step = min(0.1, 0.5 * (1 - rho) / max(rho, 1e-300))
    level = int(math.ceil(math.log2(0.1 / step)))
    h = 0.1 / 2.0 ** level
    W = line_length(sigma, c0, c1, c2, k0, k1)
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
        line_samples(sigma, c0, c1, c2, h, level, j0, j1, cos_tab, sin_tab, work)
        if j0 == 0:
            D0 = complex(re_D[0], mag[0])
        for j in range(j0 + 1 if j0 == 0 else j0 + 2, j1 + 1):
            i = j - j0
            dq = (quadrant(re_F[i], im_F[i]) - quadrant(re_F[i - 1], im_F[i - 1])) & 3
            if re_F[i] * re_F[i - 1] + im_F[i] * im_F[i - 1] >= 0:
                quarters += ((dq + 1) & 3) - 1
                continue
            z0 = complex(sigma, (j - 1) * h + h / 2)
            r = newton(z0, c0, c1, c2)
            side = r.real - sigma
            if abs(r - z0) <= 4 * h and abs(side) > BOUNDARY_TOL * (1 + abs(r)) and dq != 0:
                quarters += dq - 4 if side > 0 else dq
            else:
                ambiguous = True
        if k > 0:
            for i in range(j1 - j0 + 1):
                w2 = ((j0 + i) * h) ** 2
                g = (1 + w2) * (1 + w2)
                mag[i] = (re_D[i] * re_D[i] + mag[i] * mag[i]) / (g * g)
            track_minima(mag, j0, j1, best, at)
        if j1 == ns:
            break
        j0 = j1 - 1
    for i in range(k):
        seeds[i] = complex(sigma, at[i] * h) if math.isfinite(best[i]) else NAN_C
    end = math.atan2(im_F[ns - j0], re_F[ns - j0])
    theta0 = math.pi if D0.real < 0 else 0.0
    if mod(D0) <= 1e-12 * terms(complex(sigma, 0.0), c0, c1, c2):
        ambiguous = True
    return winding(theta0, quarters, end, ns * h, 4, ambiguous)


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
def rightmost_point(c0, c1, c2, kappa, free, rounds, cos_tab, sin_tab, found, live, none,
                    work):
    """:func:`matrix_roots.rightmost` at one point: (root, abscissa, n_unstable, status,
    needs_generator)."""
    k0, k1 = abs(kappa[0]), abs(kappa[1])
    rho = max(k0, k1)
    if abs(rho - 1) <= NEUTRAL_TOL:
        return NAN_C, np.nan, -1, R.NEUTRAL_DEGENERATE, False
    if rho > 1:
        return NAN_C, np.nan, -1, R.NEUTRAL_UNSTABLE, False
    bound = math.log(rho) if rho > 0 else -np.inf
    n_axis, axis_ambiguous = count(0.0, c0, c1, c2, k0, k1, cos_tab, sin_tab,
                                   found[13:16], work)
    count(SEED_LINE, c0, c1, c2, k0, k1, cos_tab, sin_tab, found[16:19], work)
    found[:5] = FIXED
    for e in range(2):  # the chains: per eigenvalue, then the second seed of each
        found[5 + e] = chain_seed(kappa[e], 0)
        found[7 + e] = chain_seed(kappa[e], 1)
    found[9:13] = free
    polish(found, 0, FIRST_SEEDS, c0, c1, c2, live)
    nfound = merge(found, FIRST_SEEDS)
    certified = False
    line = 0.0
    for attempt in range(rounds + 1):
        line = certifying_line(found, nfound, bound)
        n, ambiguous = count(line, c0, c1, c2, k0, k1, cos_tab, sin_tab, none, work)
        if n == right_of(found, nfound, line) and not ambiguous:
            certified = True
            break
        if attempt == rounds:
            break
        if attempt == rounds - 1:  # the numpy path's last round: the generator
            return NAN_C, np.nan, -1, R.DISAGREE, True
        for m, shift in enumerate(SHIFTS):
            count(line + shift, c0, c1, c2, k0, k1, cos_tab, sin_tab,
                  found[nfound + 8 * m:nfound + 8 * m + 8], work)
        for i, x in enumerate(RESEED):
            found[nfound + 24 + i] = line + x
        polish(found, nfound, nfound + RESEEDS, c0, c1, c2, live)
        nfound = merge(found, nfound + RESEEDS)
    return verdict(found, nfound, bound, certified, line, n_axis, axis_ambiguous) + (False,)


@jit
def rightmost(c0, c1, c2, kappa, free, rounds, cos_tab, sin_tab, root, abscissa,
              n_unstable, status, fallback):
    """:func:`rightmost_point` over the points (rows of the arrays), into the outputs."""
    capacity = FIRST_SEEDS + RESEEDS * max(rounds, 0)
    found = np.empty(capacity, dtype=np.complex128)
    live = np.empty(capacity, dtype=np.bool_)
    none = np.empty(0, dtype=np.complex128)
    work = np.empty((4, LINE_SAMPLES))
    for i in range(c0.shape[0]):
        (root[i], abscissa[i], n_unstable[i], status[i],
         fallback[i]) = rightmost_point(c0[i], c1[i], c2[i], kappa[i], free[i], rounds,
                                        cos_tab, sin_tab, found, live, none, work)
