"""The certified rightmost-root engine of :mod:`balancecli.numerics.spectrum.roots`, compiled.

One joint: D(s) = s^2 + beta s - alpha + (p + d s + ka s^2) e^-s (Insperger, Milton &
Stepan 2013, eq. A1, with the damping term of section 4.4), given by its equation
:class:`OneJoint`. The algorithm, point by point, is :func:`roots.rightmost`'s, written
once for both engines in :mod:`.certify_kernel` (the argument principle along the
imaginary axis with seeds at the minima of |D|, Newton from the fixed, chain and axis
seeds, then the certifying line, reseeded up to ``rounds`` times from one line); this
module gives it the functions that read the equation. They are the one-joint case of
det Delta (:mod:`.matrix_kernel`, m = 1: the coefficient array [[-alpha, beta, 1],
[p, d, ka]]) written out, a fast path held to that general route
(tests/numerics/test_kernels.py): D in closed form, real arithmetic on the real axis, and the
samples of a line in a loop without branches, which the compiler vectorises. Per point
nothing is evaluated that the point does not need: the numpy path evaluates whole
blocks of samples and Newton steps in lockstep.

Imported only through :func:`balancecli.numerics.engines.kernels.rightmost` (it needs numba).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from . import certify_kernel as K

jit = K.jit

OneJoint = namedtuple("OneJoint", "alpha beta p d ka")
"""The equation of one joint at one point: the scaled coefficients of D."""

SHIFTS = np.array([0.0])  # a reseeding round's line: the certifying one
SEED_LINES = np.empty(0)  # no first seeds but on the axis
FIRST_SEEDS = 10  # 5 fixed, 2 on the chain, 3 minima of |D| on the axis


@K.implements(K.characteristic, OneJoint)
def characteristic(s, eq):
    alpha, beta, p, d, ka = eq
    e = np.exp(-s)
    q = p + d * s + ka * s * s
    return (s * s + beta * s - alpha + q * e,
            2 * s + beta + (d + 2 * ka * s) * e - q * e)


@K.implements(K.terms, OneJoint)
def terms(s, eq):
    """:func:`roots.characteristic_terms` at one point."""
    alpha, beta, p, d, ka = eq
    a = K.mod(s)
    return (a * a + abs(beta) * a + abs(alpha)
            + (abs(p) + abs(d) * a + abs(ka) * a * a) * math.exp(-s.real))


@K.implements(K.joints, OneJoint)
def joints(eq):
    return 1


@K.implements(K.line_length, OneJoint)
def line_length(sigma, eq, radii):
    """:func:`roots.line_length` at one point (|ka| from the equation)."""
    alpha, beta, p, d, ka = eq
    E = math.exp(-sigma)
    rho = abs(ka) * E
    sa = abs(sigma)
    g = 1 / (1 - rho)
    lin = 2 * abs(sigma - 1) + (abs(beta) + abs(d) * E) * g
    const = (sigma - 1) ** 2 + 2 * abs(sigma - 1) * sa + (
        (abs(beta) + abs(d) * E) * sa + abs(alpha) + abs(p) * E) * g
    qb = 2 + lin
    W = (qb + math.sqrt(max(qb * qb - 4 * (1 - const), 0.0))) / 2
    return 1.05 * max(W, 1.0) + 1.0


@K.implements(K.on_line, OneJoint)
def on_line(sigma, eq):
    """e^-sigma, ka e^-sigma and the parts of D's terms that do not depend on w."""
    alpha, beta, p, d, ka = eq
    E = math.exp(-sigma)
    return (E, ka * E, p + d * sigma + ka * sigma * sigma, d + 2 * ka * sigma,
            sigma * sigma + beta * sigma - alpha, 2 * sigma + beta)


@K.implements(K.sample, OneJoint)
def sample(eq, line, w, c, sn):
    """In real arithmetic, as :func:`roots._count_block` computes them (F = D conj(1 +
    ka e^-s)), without branches: the compiler vectorises the loop over the samples."""
    E, kE, q_re0, q_im1, d_re0, d_im1 = line
    w2 = w * w
    re_q = q_re0 - eq.ka * w2
    im_q = q_im1 * w
    rd = d_re0 - w2 + E * (re_q * c + im_q * sn)
    id_ = d_im1 * w + E * (im_q * c - re_q * sn)
    re_Q = 1 + kE * c
    im_Q = -kE * sn
    return rd, id_, rd * re_Q + id_ * im_Q, id_ * re_Q - rd * im_Q


@jit
def rightmost(alpha, beta, p, d, ka, rounds, cos_tab, sin_tab, root, abscissa, n_unstable,
              status):
    """:func:`.certify_kernel.rightmost_point` over flat arrays of points, into the
    output arrays."""
    found, live, none, work = K.scratch(FIRST_SEEDS, SHIFTS, rounds)
    radii = np.abs(ka)
    for i in range(alpha.size):
        given = K.fixed_seeds(found, ka[i:i + 1])
        eq = OneJoint(alpha[i], beta[i], p[i], d[i], ka[i])
        root[i], abscissa[i], n_unstable[i], status[i], _ = K.rightmost_point(
            eq, radii[i:i + 1], rounds, given, SEED_LINES, SHIFTS, False, cos_tab, sin_tab,
            found, live, none, work)
