"""Characteristic roots of the linearised PDA balance model, vectorised over points.

All functions work in the scaled exponent ``s = lambda * tau`` on the characteristic
function of Insperger et al. 2013 (eq. A1, with the damping term of section 4.4)

    D(s) = s^2 + beta s - alpha + (p + d s + ka s^2) exp(-s),

whose coefficients come from :func:`balancecli.models.to_scaled`. Arguments are arrays
of one shape (one entry per parameter point). Two independent methods are combined:

* :func:`count_right_of` -- the argument principle along a vertical line: the number of
  roots to the right of ``Re s = sigma`` from the winding of D(sigma + i w), w >= 0;
* :func:`newton` -- Newton iteration on D from many seeds, polishing roots to ~1e-12.

:func:`rightmost` finds the rightmost root with Newton and certifies it with the
argument principle (no root may lie further right than the one found); points where the
two cannot be reconciled are flagged, never silently decided.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..engines import kernels
from ..flags import SpectrumStatus, meanings
from ..tolerances import (  # the engines' tolerances, defined once
    BOUNDARY_TOL,
    CERTIFY_GAP,
    CHAIN_MARGIN,
    LENGTH_QUANTUM,
    LINE_CLEARANCE,
    MAX_LINE_SAMPLES,
    NEUTRAL_TOL,
    NEWTON_MAXITER,
    NEWTON_TOL,
    NO_ROOT_LINE,
    RESIDUAL_TOL,
)

# The status flags (defined in flags.py; these names are kept for the engines).
OK = SpectrumStatus.OK
BOUNDARY = SpectrumStatus.BOUNDARY
DISAGREE = SpectrumStatus.METHODS_DISAGREE
NEUTRAL_DEGENERATE = SpectrumStatus.NEUTRAL_DEGENERATE
NEUTRAL_UNSTABLE = SpectrumStatus.NEUTRAL_UNSTABLE
FLAG_MEANINGS = meanings(SpectrumStatus)


MAX_BLOCK = 1 << 15
"""Largest (points x samples) block evaluated at once, to bound memory."""


def characteristic(s, alpha, beta, p, d, ka):
    """D(s) of Insperger et al. 2013 eq. (A1) with damping (section 4.4)."""
    return s * s + beta * s - alpha + (p + d * s + ka * s * s) * np.exp(-s)


def characteristic_terms(s, alpha, beta, p, d, ka):
    """Sum of the moduli of the terms of D(s): the scale for a relative residual."""
    return (
        np.abs(s) ** 2
        + np.abs(beta * s)
        + np.abs(alpha)
        + (np.abs(p) + np.abs(d * s) + np.abs(ka) * np.abs(s) ** 2) * np.abs(np.exp(-s))
    )


def neutral_bound(ka):
    """ln|ka|: the real part the chain of neutral roots tends to (-inf for ka = 0).

    Insperger et al. 2013 section 4.3; Stepan 1989 lemma 3.9. In physical time divide
    by tau.
    """
    with np.errstate(divide="ignore"):
        return np.log(np.abs(np.asarray(ka, dtype=float)))


def newton(s0, alpha, beta, p, d, ka, maxiter: int = NEWTON_MAXITER):
    """Polish roots of D by Newton's method from seeds ``s0`` (complex, broadcastable).

    Returns ``(s, converged)``; a seed that diverges, stalls or leaves the region where
    roots can lie is reported as not converged (its ``s`` is NaN).
    """
    shape = np.broadcast_shapes(np.shape(s0), np.shape(alpha))
    s = np.array(np.broadcast_to(s0, shape), dtype=complex).ravel()
    coeffs = [np.ascontiguousarray(np.broadcast_to(x, shape), dtype=float).ravel()
              for x in (alpha, beta, p, d, ka)]
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        done = _newton_loop(s, coeffs, maxiter)
        res = np.abs(characteristic(s, *coeffs))
        scale = characteristic_terms(s, *coeffs)
    converged = done & (res <= RESIDUAL_TOL * scale)
    s = np.where(converged, s, np.nan + 0j)
    return s.reshape(shape), converged.reshape(shape)


def _newton_loop(s, coeffs, maxiter):
    """Newton steps in place on the flat array ``s``; returns which entries converged.

    The still-iterating entries are kept in compact arrays, re-gathered only when a
    quarter of them has finished, so that converged seeds cost nothing more.
    """
    done = np.zeros(s.size, dtype=bool)
    idx = np.nonzero(np.isfinite(s))[0]
    sa = s[idx]
    aa, ba, pa, da, kk = (c[idx] for c in coeffs)
    live = np.ones(idx.size, dtype=bool)
    for _ in range(maxiter):
        if idx.size == 0:
            break
        e = np.exp(-sa)
        q = pa + da * sa + kk * sa * sa
        f = sa * sa + ba * sa - aa + q * e
        fp = 2 * sa + ba + (da + 2 * kk * sa) * e - q * e
        step = f / fp
        sa = sa - step
        small = np.abs(step) <= NEWTON_TOL * (1 + np.abs(sa))
        bad = ~np.isfinite(sa) | (np.abs(sa) > 1e4) | (sa.real < -50)
        finished = (small | bad) & live
        if finished.any():
            s[idx[finished]] = np.where(bad[finished], np.nan, sa[finished])
            done[idx[finished & ~bad]] = True
            live &= ~finished
            if live.sum() < 0.75 * live.size:
                idx, sa = idx[live], sa[live]
                aa, ba, pa, da, kk = aa[live], ba[live], pa[live], da[live], kk[live]
                live = np.ones(idx.size, dtype=bool)
            if not live.any():
                break
    s[idx[live]] = np.nan
    return done


def line_length(sigma, alpha, beta, p, d, ka):
    """Length W of the line segment sigma + i[0, W] that the argument principle needs.

    The count follows F(s) = D(s) / (1 + ka e^{-s}), which has the roots of D right of
    the neutral chain and no poles there. On the half circle |s - sigma| = W,
    Re s >= sigma, F(s)/(s - sigma + 1)^2 - 1 equals
    (sigma - 1)(2 s - sigma + 1)/(s - sigma + 1)^2 + r(s)/((s - sigma + 1)^2 (1 + ka e^{-s}))
    with r(s) = beta s - alpha + (p + d s) e^{-s}; W is taken so that the bound on its
    modulus is below 1 (no winding on the arc). Requires rho = |ka| e^{-sigma} < 1.
    """
    E = np.exp(-sigma)
    rho = np.abs(ka) * E
    sa = np.abs(sigma)
    g = 1 / (1 - rho)
    lin = 2 * np.abs(sigma - 1) + (np.abs(beta) + np.abs(d) * E) * g
    const = (sigma - 1) ** 2 + 2 * np.abs(sigma - 1) * sa + (
        (np.abs(beta) + np.abs(d) * E) * sa + np.abs(alpha) + np.abs(p) * E) * g
    # (W - 1)^2 > lin * W + const  <=>  W^2 - (2 + lin) W + (1 - const) > 0.
    qb = 2 + lin
    W = (qb + np.sqrt(np.maximum(qb * qb - 4 * (1 - const), 0.0))) / 2
    return 1.05 * np.maximum(W, 1.0) + 1.0


def sample_step(sigma, ka):
    """Spacing of the samples along the line: small against the fastest turning of D.

    Far out D(s) ~ s^2 (1 + ka e^{-s}); the argument of the bracket turns at most at the
    rate rho/(1 - rho), rho = |ka| e^{-sigma}, and the delay term at rate 1.
    """
    rho = np.minimum(np.abs(ka) * np.exp(-sigma), 1 - 1e-3)
    return np.minimum(0.1, 0.5 * (1 - rho) / np.maximum(rho, 1e-300))


class LineCount(NamedTuple):
    """Result of :func:`count_right_of`."""

    n: np.ndarray  # int: roots with Re s > sigma (counted with multiplicity)
    ambiguous: np.ndarray  # bool: a root on or too near the line; n unreliable
    seeds: np.ndarray  # complex (..., K): sigma + i w at the deepest minima of |D|


def _count_block(sigma, alpha, beta, p, d, ka, h, n_samples, n_seeds):
    """Winding data for a block of points sharing the samples w_j = j h, j = 0..n.

    D(sigma + i w) is evaluated in real arithmetic with cos, sin of the shared grid, so
    the per-sample work is a few multiply-adds and the quadrant bookkeeping. Returns
    the quarter turns of F = D/(1 + ka e^{-s}) (steps of two quadrants left out), the
    argument at w = 0 and at the end, the rows and positions w of the two-quadrant
    steps, a flag for a root at s = sigma, and Newton seeds at the minima of |D|.
    """
    w = h * np.arange(n_samples + 1)
    c, sn = np.cos(w), np.sin(w)
    col = lambda x: x[:, None]  # noqa: E731
    E = col(np.exp(-sigma))
    w2 = w * w
    re_q = col(p + d * sigma + ka * sigma**2) - col(ka) * w2
    im_q = col(d + 2 * ka * sigma) * w
    re_D = col(sigma**2 + beta * sigma - alpha) - w2 + E * (re_q * c + im_q * sn)
    im_D = col(2 * sigma + beta) * w + E * (im_q * c - re_q * sn)
    # F = D / (1 + ka e^{-s}) up to the positive factor |1 + ka e^{-s}|^2: D conj(Q).
    kE = col(ka) * E
    re_Q, im_Q = 1 + kE * c, -kE * sn
    re = re_D * re_Q + im_D * im_Q
    im = im_D * re_Q - re_D * im_Q
    quarters, jump_rows, jump_cols, step_dq = quarter_turns(re, im)
    D0 = re_D[:, 0]
    theta0 = np.where(D0 < 0, np.pi, 0.0)
    end = np.arctan2(im[:, -1], re[:, -1])
    scale = characteristic_terms(sigma + 0j, alpha, beta, p, d, ka)
    at_root = np.abs(D0) <= 1e-12 * scale
    if n_seeds == 0:
        seeds = np.empty((sigma.size, 0), dtype=complex)
        return (quarters, theta0, end, w[-1], at_root, jump_rows, w[jump_cols] + h / 2,
                step_dq, seeds)
    # Seeds for Newton: the deepest local minima of |D| / |s - sigma + 1|^2 along the line.
    seeds = deepest_minima((re_D * re_D + im_D * im_D) / (1 + w2) ** 2, sigma, w, n_seeds)
    return (quarters, theta0, end, w[-1], at_root, jump_rows, w[jump_cols] + h / 2, step_dq,
            seeds)


def quarter_turns(re, im):
    """Quarter turns of re + i im along each row of samples, and the sharp steps.

    The quadrant 0..3 is a Gray code of the two signs. Between samples the function
    turns by less than a right angle except where a root passes close to the line;
    there (a negative dot product of neighbours) the quadrant step (1, 2 or 3) is
    ambiguous in direction and left out, for the caller to settle. Elsewhere a step of
    1 (3) is a quarter turn forward (back). Returns the turns per row and the rows,
    columns and quadrant steps of the sharp steps."""
    neg_re, neg_im = re < 0, im < 0
    q = (neg_im.view(np.int8) << 1) + (neg_re ^ neg_im).view(np.int8)
    dq = np.diff(q, axis=1) & 3
    sharp = re[:, 1:] * re[:, :-1] + im[:, 1:] * im[:, :-1] < 0
    rows, cols = np.nonzero(sharp)
    step_dq = dq[rows, cols].astype(np.int64)
    quarters = ((dq + 1) & 3).sum(axis=1, dtype=np.int64) - dq.shape[1]
    np.subtract.at(quarters, rows, ((step_dq + 1) & 3) - 1)
    return quarters, rows, cols, step_dq


def deepest_minima(mag, sigma, w, n_seeds: int):
    """sigma + i w at the ``n_seeds`` deepest local minima of ``mag`` along each row
    (w = 0 counts as a minimum when mag rises from it: a real root right of the line),
    NaN where there are fewer."""
    padded = np.concatenate([mag[:, 1:2], mag], axis=1)
    inner = padded[:, 1:-1]
    score = np.where((inner <= padded[:, :-2]) & (inner <= padded[:, 2:]), inner, np.inf)
    take = min(n_seeds, score.shape[1])
    part = np.argpartition(score, take - 1, axis=1)[:, :take]
    picked = np.take_along_axis(score, part, axis=1)
    seeds = np.where(np.isfinite(picked), sigma[:, None] + 1j * w[:-1][part], np.nan)
    return np.pad(seeds, ((0, 0), (0, n_seeds - take)), constant_values=np.nan)


def _resolve_jumps(sigma, w_mid, h, step_dq, alpha, beta, p, d, ka):
    """Quarter turns of F across the sharp steps (neighbours more than 90 degrees apart).

    Such a step means a root r lies within about h of the line near w_mid: F turns by
    more than a right angle, clockwise (as w grows) if Re r > sigma, anticlockwise if
    Re r < sigma. Newton from sigma + i w_mid finds r (it must land within a few steps
    of the seed and off the line by more than rounding); the exact quadrant step
    ``step_dq`` (1, 2 or 3) then gives the turn: step_dq forward or step_dq - 4 back.
    """
    r, ok = newton(sigma + 1j * w_mid, alpha, beta, p, d, ka)
    near = ok & (np.abs(r - (sigma + 1j * w_mid)) <= 4 * h)
    side = r.real - sigma
    decided = near & (np.abs(side) > BOUNDARY_TOL * (1 + np.abs(r))) & (step_dq != 0)
    return np.where(decided, np.where(side > 0, step_dq - 4, step_dq), 0), decided


def line_blocks(sigma, W, ka):
    """The sample grids of the counting lines sigma + i[0, W]: the step quantised to
    0.1 / 2^k (:func:`sample_step`, ka: the largest |neutral coefficient|), the length
    to a multiple of LENGTH_QUANTUM steps, and the points that share both grouped in
    blocks of at most MAX_BLOCK samples, so that a block evaluates one grid. Returns
    the mask of lines too long to sample (MAX_LINE_SAMPLES) and the blocks
    (points, step, samples)."""
    level = np.ceil(np.log2(0.1 / sample_step(sigma, ka))).astype(np.int64)
    samples = W / (0.1 / 2.0**level)
    too_long = ~(samples <= MAX_LINE_SAMPLES)  # as floats: beyond 2^63 an int wraps
    length = np.ceil(np.where(too_long, 0.0, samples) / LENGTH_QUANTUM).astype(np.int64)
    groups = level * (1 << 32) + length
    blocks = []
    for g in np.unique(groups[~too_long]):
        members = np.nonzero((groups == g) & ~too_long)[0]
        ns = int(g & 0xFFFFFFFF) * LENGTH_QUANTUM
        per_block = max(1, MAX_BLOCK // (ns + 1))
        blocks += [(members[i:i + per_block], 0.1 / 2.0 ** (g >> 32), ns)
                   for i in range(0, members.size, per_block)]
    return too_long, blocks


def count_right_of(sigma, alpha, beta, p, d, ka, n_seeds: int = 3) -> LineCount:
    """Number of roots of D with Re s > sigma, by the argument principle.

    The winding of F(sigma + i w)/(i w + 1)^2, F = D/(1 + ka e^{-s}), is followed for
    w in [0, W] (:func:`line_length`) by the quadrant of each sample, then fixed exactly
    from the last sample; conjugate symmetry supplies w < 0. A turn of more than a right
    angle between neighbouring samples (a root within about one step of the line) is
    settled by locating that root with Newton (:func:`_resolve_jumps`); if it cannot
    be, or the root lies on the line, the point is marked ambiguous. ``sigma`` must lie right of
    the neutral chain, ``sigma > ln|ka|``.
    """
    sigma, alpha, beta, p, d, ka = (np.ravel(np.asarray(x, dtype=float)) for x in
                                    np.broadcast_arrays(sigma, alpha, beta, p, d, ka))
    npts = sigma.size
    too_long, blocks = line_blocks(sigma, line_length(sigma, alpha, beta, p, d, ka), ka)
    quarters = np.zeros(npts, dtype=np.int64)
    theta0, end, w_end = np.zeros(npts), np.zeros(npts), np.zeros(npts)
    ambiguous = too_long.copy()
    seeds = np.full((npts, n_seeds), np.nan + 0j)
    jumps_at, jumps_w, jumps_h, jumps_dq = [], [], [], []
    for m, hg, ns in blocks:
        (quarters[m], theta0[m], end[m], w_end[m], ambiguous[m], jr, jw, jdq,
         seeds[m]) = _count_block(sigma[m], alpha[m], beta[m], p[m], d[m], ka[m], hg, ns,
                                  n_seeds)
        jumps_at.append(m[jr])
        jumps_w.append(jw)
        jumps_h.append(np.full(jr.size, hg))
        jumps_dq.append(jdq)
    if jumps_at:
        at = np.concatenate(jumps_at)
        if at.size:
            turn, decided = _resolve_jumps(sigma[at], np.concatenate(jumps_w),
                                           np.concatenate(jumps_h), np.concatenate(jumps_dq),
                                           alpha[at], beta[at], p[at], d[at], ka[at])
            np.add.at(quarters, at, turn)
            ambiguous[at[~decided]] = True
    n, undecided = winding_count(theta0, quarters, end, w_end, degree=2)
    return LineCount(n, ambiguous | undecided, seeds)


def winding_count(theta0, quarters, end, w_end, degree: int):
    """Roots right of the line from the argument of F along sigma + i[0, W]: it starts at
    ``theta0`` (0 or pi), turns by about ``quarters`` right angles, and ends at ``end``
    (mod 2 pi), which fixes the turn exactly. On the closing arc F/(s - sigma + 1)^degree
    stays within distance 1 of 1 (the line length), so the argument of that ratio at
    the end must be a multiple of 2 pi, to within a right angle; with conjugate symmetry
    the count is theta0/pi - 2k. Returns (n, undecided)."""
    estimate = theta0 + quarters * (np.pi / 2)
    theta_end = end + 2 * np.pi * np.round((estimate - end) / (2 * np.pi))
    Theta = theta_end - degree * np.arctan(w_end)
    k = np.round(Theta / (2 * np.pi))
    n = np.round(theta0 / np.pi - 2 * k).astype(np.int64)
    return n, (np.abs(Theta - 2 * np.pi * k) > np.pi / 2) | (n < 0)


def _fixed_seeds(ka, n_chain: int = 2):
    """Seeds that do not depend on sampling: real ones, low-frequency ones, the chain.

    Chosen by coverage on the charts of both papers: every rightmost root there is
    reached from at least two seeds of this set and the axis minima; a root that none
    reaches is caught by the certification and searched for again.
    """
    ka = np.ravel(ka)
    base = np.array([3.0, 0.5, -2.0, -0.3 + 1.5j, -0.3 + 4.5j], dtype=complex)
    base = np.broadcast_to(base, (ka.size, base.size))
    k = np.arange(n_chain)
    with np.errstate(divide="ignore"):
        re = np.log(np.abs(ka))[:, None] + 0.0 * k
    im = np.where(ka[:, None] > 0, (2 * k + 1) * np.pi, (2 * k + 2) * np.pi)
    chain = np.where(ka[:, None] != 0, re + 1j * im, np.nan)
    return np.concatenate([base, chain], axis=1)


def _merge(roots):
    """Upper-half-plane representatives of distinct roots, sorted by real part.

    ``roots`` is (npts, K) complex with NaN for missing; returns the same shape with
    duplicates (and conjugates) replaced by NaN, sorted by decreasing real part.
    """
    r = np.where(roots.imag < 0, np.conj(roots), roots)
    r = np.where(np.abs(r.imag) < 1e-9 * (1 + np.abs(r)), r.real + 0j, r)
    key = np.where(np.isnan(r.real), -np.inf, r.real)
    order = np.argsort(-key, axis=1, kind="stable")
    r = np.take_along_axis(r, order, axis=1)
    for j in range(1, r.shape[1]):
        dup = (np.abs(r[:, :j] - r[:, j:j + 1]) <= 1e-7 * (1 + np.abs(r[:, j:j + 1]))).any(axis=1)
        r[dup, j] = np.nan
    key = np.where(np.isnan(r.real), -np.inf, r.real)
    order = np.argsort(-key, axis=1, kind="stable")
    return np.take_along_axis(r, order, axis=1)


def _certifying_line(found, bound):
    """The line on which the argument principle checks the roots Newton found.

    Preferred: ``CERTIFY_GAP`` left of the rightmost root found, if that is at least
    ``CHAIN_MARGIN`` right of the neutral chain; the count there must equal the found
    roots right of it, which certifies all of them. Nearer the chain, where the count
    would need ever longer lines, the line goes ``LINE_CLEARANCE`` right of the
    rightmost root (but no nearer the chain than ``CHAIN_MARGIN / 2``): the count must
    be zero, which certifies that no root lies further right. The line is then nudged
    until it keeps ``LINE_CLEARANCE`` from every found root.
    """
    lead = np.where(np.isnan(found[:, 0].real), -np.inf, found[:, 0].real)
    re = np.where(np.isnan(found.real), np.inf, found.real)
    left = lead - CERTIFY_GAP >= bound + CHAIN_MARGIN
    base = np.where(left, lead - CERTIFY_GAP,
                    np.maximum(lead + LINE_CLEARANCE, bound + CHAIN_MARGIN / 2))
    # No root found and no chain (Newton failed everywhere): a line that must count 0.
    base = np.where(np.isfinite(base), base, NO_ROOT_LINE)
    offsets = LINE_CLEARANCE * np.array([0, -1, 1, -2, 2, -3, 3, 4, 5, 6, 8, 10])
    cand = base[:, None] + offsets[None, :]
    allowed = np.where(left[:, None], (cand <= lead[:, None] - LINE_CLEARANCE)
                       & (cand >= (bound + CHAIN_MARGIN / 2)[:, None]),
                       cand >= np.maximum(lead + LINE_CLEARANCE, bound + CHAIN_MARGIN / 4)[:, None])
    clear = (np.abs(re[:, None, :] - cand[:, :, None]) >= LINE_CLEARANCE).all(axis=2) & allowed
    first = np.argmax(clear, axis=1)
    chosen = cand[np.arange(cand.shape[0]), first]
    return np.where(clear.any(axis=1), chosen, base)


def _multiplicity_right_of(roots, line):
    """How many roots (conjugates included) of the merged set lie right of ``line``."""
    right = roots.real > line[:, None]
    weight = np.where(roots.imag == 0, 1, 2)
    return np.where(right, weight, 0).sum(axis=1)


class Spectrum(NamedTuple):
    """Rightmost root and unstable count at each point (see :func:`rightmost`)."""

    root: np.ndarray  # complex: rightmost root right of the neutral bound (NaN if none)
    spectral_abscissa: np.ndarray  # max(Re root, ln|ka|), in s units
    n_unstable: np.ndarray  # int: roots with Re s > 0 (-1 where undefined)
    status: np.ndarray  # int8 flag, see FLAG_MEANINGS


def certify(found, bound, count, reseed, polish, rounds: int):
    """The certification of :func:`rightmost`, for any characteristic function: on the
    certifying line (:func:`_certifying_line`) ``count(line, idx)`` (a
    :class:`LineCount`) must equal the multiplicity of the ``found`` roots right of it;
    where it does not, ``polish(reseed(line, idx, last), idx)`` adds roots, up to
    ``rounds`` times (``last`` in the final one). Returns the found roots (merged, sorted),
    which points are certified, and each point's last certifying line."""
    certified = np.zeros(found.shape[0], dtype=bool)
    line = np.zeros(found.shape[0])
    for attempt in range(rounds + 1):
        todo = np.nonzero(~certified)[0]
        if todo.size == 0:
            break
        line[todo] = _certifying_line(found[todo], bound[todo])
        cnt = count(line[todo], todo)
        ok = (cnt.n == _multiplicity_right_of(found[todo], line[todo])) & ~cnt.ambiguous
        certified[todo[ok]] = True
        retry = todo[~ok]
        if retry.size == 0 or attempt == rounds:
            break
        new = polish(reseed(line[retry], retry, attempt == rounds - 1), retry)
        merged = _merge(np.concatenate([found[retry], new], axis=1))
        width = max(found.shape[1], merged.shape[1])
        found = np.pad(found, ((0, 0), (0, width - found.shape[1])), constant_values=np.nan)
        found[retry] = np.pad(merged, ((0, 0), (0, width - merged.shape[1])),
                              constant_values=np.nan)
    return found, certified, line


def verdicts(found, bound, certified, line, axis: LineCount):
    """Rightmost root, spectral abscissa, unstable count and status from the certified
    roots and the count on the imaginary axis (the rules of :func:`rightmost`)."""
    lead = found[:, 0]
    right_of_chain = lead.real > bound
    root = np.where(right_of_chain, lead, np.nan + 0j)
    abscissa = np.where(right_of_chain, lead.real, bound)
    # Where the certifying line lies left of the axis, every root right of it is known
    # to Newton accuracy, so the unstable count follows from them; the axis count is the
    # cross-check (ambiguous only when a root lies within ~1e-3 of the axis). Where it
    # lies right of the axis (the rightmost root near the neutral chain) the count is the
    # axis count, which must not fall short of the unstable roots found, nor claim some
    # where every root found is stable (at short delays of a neutral model a cluster of
    # roots within ~tau of the origin misled it).
    known = certified & (line < 0)
    from_roots = _multiplicity_right_of(found, np.zeros(found.shape[0]))
    n_unstable = np.where(known, from_roots, axis.n)
    status = np.where(certified, OK, DISAGREE).astype(np.int8)
    status[known & ~axis.ambiguous & (axis.n != from_roots)] = DISAGREE
    status[certified & ~known & ~axis.ambiguous
           & ((axis.n < from_roots) | ((from_roots == 0) & (axis.n > 0)))] = DISAGREE
    # The axis count is ambiguous only when a root sits on the axis (to rounding, or a
    # multiple root Newton cannot place): then there is no count to certify.
    on_axis = (np.abs(found.real) <= BOUNDARY_TOL * (1 + np.abs(found))).any(axis=1)
    boundary = axis.ambiguous | on_axis
    status[boundary] = BOUNDARY
    n_unstable[boundary] = -1
    return root, abscissa, n_unstable, status


def rightmost(alpha, beta, p, d, ka, rounds: int = 3, fallback=None) -> Spectrum:
    """Rightmost characteristic root and number of unstable roots, certified.

    1. Count the roots right of the imaginary axis (:func:`count_right_of`, sigma = 0).
    2. Newton from seeds: fixed ones, the neutral chain, the minima of |D| on the axis.
    3. Certify: on the line ``CERTIFY_GAP`` left of the rightmost root found (but at
       least ``CHAIN_MARGIN`` right of the chain) the argument principle must count
       exactly the roots found there. If not, Newton is reseeded from the minima of |D|
       on that line, up to ``rounds`` times, then ``fallback(alpha, beta, p, d, ka)``
       (a dense eigenvalue method returning candidate roots, shape (K,)) is tried.
    4. Where the line through the axis lies left of the certifying line, the unstable
       count must also equal the number of certified roots with Re s > 0.

    Arguments are arrays of one shape; results are flattened to 1-D. Without a
    ``fallback`` the compiled engine runs (:func:`kernels.rightmost`, the same algorithm
    point by point) where numba is available.
    """
    alpha, beta, p, d, ka = (np.ascontiguousarray(np.ravel(np.asarray(x, dtype=float)))
                             for x in np.broadcast_arrays(alpha, beta, p, d, ka))
    if fallback is None:
        compiled = kernels.rightmost(alpha, beta, p, d, ka, rounds)
        if compiled is not None:
            return Spectrum(*compiled)
    npts = alpha.size
    status = np.full(npts, OK, dtype=np.int8)
    n_unstable = np.full(npts, -1, dtype=np.int64)
    root = np.full(npts, np.nan + 0j)
    bound = neutral_bound(ka)
    absabscissa = np.full(npts, np.nan)
    degenerate = np.abs(np.abs(ka) - 1) <= NEUTRAL_TOL
    status[degenerate] = NEUTRAL_DEGENERATE
    status[(np.abs(ka) > 1) & ~degenerate] = NEUTRAL_UNSTABLE
    live = np.nonzero(status == OK)[0]
    if live.size == 0:
        return Spectrum(root, absabscissa, n_unstable, status)
    a, b, pp, dd, kk = alpha[live], beta[live], p[live], d[live], ka[live]
    bl = bound[live]

    axis = count_right_of(np.zeros(live.size), a, b, pp, dd, kk)
    seeds = np.concatenate([_fixed_seeds(kk), axis.seeds], axis=1)
    found, _ = newton(seeds, a[:, None], b[:, None], pp[:, None], dd[:, None], kk[:, None])
    found = _merge(found)

    def count(line, idx):
        return count_right_of(line, a[idx], b[idx], pp[idx], dd[idx], kk[idx], n_seeds=0)

    def reseed(line, idx, last):
        # the minima of |D| on the line and real points right of it; in the last round
        # the fallback's candidate roots instead, if given
        if last and fallback is not None:
            extra = [np.asarray(fallback(a[i], b[i], pp[i], dd[i], kk[i]), dtype=complex)
                     for i in idx]
            out = np.full((idx.size, max(e.size for e in extra)), np.nan + 0j)
            for row, e in enumerate(extra):
                out[row, :e.size] = e
            return out
        return np.concatenate([
            count_right_of(line, a[idx], b[idx], pp[idx], dd[idx], kk[idx], n_seeds=8).seeds,
            line[:, None] + np.array([0.5, 1.5, 3.0, 6.0])], axis=1)

    def polish(seeds, idx):
        return newton(seeds, a[idx, None], b[idx, None], pp[idx, None], dd[idx, None],
                      kk[idx, None])[0]

    found, certified, line = certify(found, bl, count, reseed, polish, rounds)
    root[live], absabscissa[live], n_unstable[live], status[live] = verdicts(
        found, bl, certified, line, axis)
    return Spectrum(root, absabscissa, n_unstable, status)
