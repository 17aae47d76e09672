"""The certified engine of the matrix equation (:mod:`balancecli.numerics.spectrum.matrix_roots`),
compiled.

m joints: det Delta(s) = sum_k c_k(s) e^-ks, k = 0..m, each c_k of degree 2m (the rows
of one array C (m + 1, 2m + 1) per point, its equation :class:`Joints`), with the
eigenvalues kappa of ka (the neutral chains; their moduli bound the lines) and the
roots of the delay-free equation per point. The algorithm,
point by point, is :func:`matrix_roots.rightmost`'s, written once for both engines in
:mod:`.certify_kernel`: the argument principle on det Delta / det(I + ka e^-s) along
lines sampled on the grids of the numpy path (right of the neutral bound ln max|kappa|),
Newton from the same seeds (fixed ones, the neutral chains, the roots of the delay-free
equation, the minima of |det Delta| on the axis and on the line Re s = SEED_LINE), the
certifying line and the reseeding rounds (from three lines), with the same tolerances
and decisions; this module gives it the functions that read the equation. The last
reseeding round of the numpy path takes the eigenvalues of the discretised generator, a
dense method: a point that gets that far is returned flagged, and
:func:`matrix_roots.rightmost` solves it on the numpy path, so every verdict is the
numpy engine's (tests/numerics/test_kernels.py).

Imported only through :func:`balancecli.numerics.engines.kernels.matrix_rightmost` (numba).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from .. import tolerances as T
from . import certify_kernel as K

jit = K.jit

Joints = namedtuple("Joints", "C")
"""The equation of m joints at one point: the coefficients C (m + 1, 2m + 1) of det
Delta."""

SHIFTS = np.array([0.0, 0.4, 1.0])  # the reseeding lines, right of the certifying one
SEED_LINES = np.array([T.SEED_LINE])  # first seeds also from the minima on this line
# The first round has 11 + 4m seeds: 5 fixed, 2 per chain, 2m delay-free, 3 minima on the
# axis and 3 on the line Re s = SEED_LINE.


@K.implements(K.characteristic, Joints)
def characteristic(s, eq):
    return det_delta(s, eq.C)


@jit
def det_delta(s, C):
    """det Delta(s) and its derivative: with z = e^-s, det Delta = sum_k s^k b_k,
    b_k = sum_j C[j, k] z^j, and d b_k/ds = -g_k, g_k = sum_j j C[j, k] z^j, so one
    Horner scheme with its derivative and one for g give both (a real s stays real).
    Called, not inlined: inlined twice (into Newton's step, into its loops) numba warns
    of this loop's variables."""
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


@K.implements(K.terms, Joints)
def terms(s, eq):
    C = eq.C
    a = K.mod(s)
    e = math.exp(-s.real)
    top = C.shape[1] - 1
    total = 0.0
    for kk in range(C.shape[0] - 1, -1, -1):
        m = abs(C[kk, top])
        for k in range(top - 1, -1, -1):
            m = m * a + abs(C[kk, k])
        total = m if kk == C.shape[0] - 1 else m + total * e
    return total


@K.implements(K.joints, Joints)
def joints(eq):
    return eq.C.shape[0] - 1


@K.implements(K.line_length, Joints)
def line_length(sigma, eq, radii):
    """:func:`matrix_roots.line_length` at one point."""
    C = eq.C
    E = math.exp(-sigma)
    q = 1.0
    for k in radii:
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


@K.implements(K.on_line, Joints)
def on_line(sigma, eq):
    """sigma, e^-sigma and room for the powers of z at one sample."""
    return sigma, math.exp(-sigma), np.empty(eq.C.shape[0], dtype=np.complex128)


@K.implements(K.sample, Joints)
def sample(eq, line, w, c, sn):
    """det Delta = sum_k s^k (sum_i C[i, k] z^i): one Horner scheme in s over the powers
    of z, made once a sample; the s^2m terms are Q = det(I + ka z)."""
    sigma, E, zp = line
    C = eq.C
    top, m = C.shape[1] - 1, C.shape[0] - 1
    s = complex(sigma, w)
    z = complex(E * c, -E * sn)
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
    return D.real, D.imag, F.real, F.imag


@jit
def rightmost(C, kappa, free, rounds, cos_tab, sin_tab, root, abscissa, n_unstable, status,
              fallback):
    """:func:`.certify_kernel.rightmost_point` over the points (leading axis of the
    arrays), into the outputs: ``C`` (npts, m + 1, 2m + 1), ``kappa`` (npts, m),
    ``free`` (npts, 2m)."""
    found, live, none, work = K.scratch(11 + 4 * kappa.shape[1], SHIFTS, rounds)
    radii = np.abs(kappa)
    for i in range(C.shape[0]):
        given = K.fixed_seeds(found, kappa[i])
        found[given:given + free.shape[1]] = free[i]  # the delay-free roots
        (root[i], abscissa[i], n_unstable[i], status[i],
         fallback[i]) = K.rightmost_point(Joints(C[i]), radii[i], rounds,
                                          given + free.shape[1], SEED_LINES, SHIFTS, True,
                                          cos_tab, sin_tab, found, live, none, work)
