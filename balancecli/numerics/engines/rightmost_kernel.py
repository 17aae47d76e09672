"""The certified rightmost-root engine of :mod:`balancecli.numerics.spectrum.roots`, compiled.

Point by point, the same algorithm as :func:`roots.rightmost` (whose docstrings give the
mathematics): the argument principle along the imaginary axis with seeds at the minima
of |D|, Newton from the fixed and the axis seeds, then the certifying line, reseeded up
to ``rounds`` times. The sample grids (step 0.1 / 2^k, lengths in multiples of
``LENGTH_QUANTUM``), the tolerances, the seeds and the decisions are those of the numpy
path, so the verdicts are identical and the roots agree to Newton accuracy
(tests/test_kernels.py). Per point nothing is evaluated that the point does not need:
the numpy path evaluates whole blocks of samples and Newton steps in lockstep.

Imported only through :func:`balancecli.numerics.engines.kernels.rightmost` (it needs numba).
"""

from __future__ import annotations

import math

import numpy as np

from .. import tolerances as T
from ..flags import SpectrumStatus as S
from . import kernels

numba = kernels._numba()  # with the cache under the user's cache folder
if numba is None:
    raise ImportError("numba is not installed")
jit = numba.njit(cache=True, error_model="numpy", nogil=True)
shared = numba.njit(cache=True, error_model="numpy", nogil=True, inline="always")
"""For the pieces both engines use (the two-joint one in matrix_kernel.py): inlined."""

NEWTON_TOL = T.NEWTON_TOL
NEWTON_MAXITER = T.NEWTON_MAXITER
RESIDUAL_TOL = T.RESIDUAL_TOL
BOUNDARY_TOL = T.BOUNDARY_TOL
NEUTRAL_TOL = T.NEUTRAL_TOL
CERTIFY_GAP = T.CERTIFY_GAP
CHAIN_MARGIN = T.CHAIN_MARGIN
LINE_CLEARANCE = T.LINE_CLEARANCE
NO_ROOT_LINE = T.NO_ROOT_LINE
LENGTH_QUANTUM = T.LENGTH_QUANTUM
LINE_SAMPLES = 4096  # samples of a line held in the work array (longer ones allocate)
FIRST_SEEDS, RESEEDS = 10, 12  # roots kept per point: first seeds, per reseeding round
MAX_LINE_SAMPLES = T.MAX_LINE_SAMPLES
OFFSETS = LINE_CLEARANCE * np.array([0.0, -1, 1, -2, 2, -3, 3, 4, 5, 6, 8, 10])
FIXED = np.array([3.0, 0.5, -2.0, -0.3 + 1.5j, -0.3 + 4.5j])
RESEED = np.array([0.5, 1.5, 3.0, 6.0])
NAN_C = complex(np.nan, np.nan)


@jit
def mod(z):
    """|z| without the overflow guard of hypot (several times faster; the moduli here
    are far from overflow)."""
    return math.sqrt(z.real * z.real + z.imag * z.imag)


@jit
def terms(s, alpha, beta, p, d, ka):
    """:func:`roots.characteristic_terms` at one point."""
    a = mod(s)
    return (a * a + abs(beta) * a + abs(alpha)
            + (abs(p) + abs(d) * a + abs(ka) * a * a) * math.exp(-s.real))


@jit
def newton_step(s, alpha, beta, p, d, ka):
    """One Newton step on D: the new iterate and the step's size (NaN where D' = 0,
    which numpy's division also makes a bad step). On the real axis D is real, so a
    real iterate stays real; it is stepped in real arithmetic, which gives the same
    numbers as the complex iteration (whose imaginary parts are exact zeros) at a
    fraction of the cost."""
    if s.imag == 0:
        x = s.real
        e = math.exp(-x)
        q = p + d * x + ka * x * x
        f = x * x + beta * x - alpha + q * e
        fp = 2 * x + beta + (d + 2 * ka * x) * e - q * e
        if fp == 0:
            return NAN_C, np.nan
        step = f / fp
        return complex(x - step, 0.0), abs(step)
    e = np.exp(-s)
    q = p + d * s + ka * s * s
    f = s * s + beta * s - alpha + q * e
    fp = 2 * s + beta + (d + 2 * ka * s) * e - q * e
    if fp == 0:
        return NAN_C, np.nan
    step = f / fp
    return s - step, mod(step)


@jit
def accept(s, alpha, beta, p, d, ka):
    """``s`` if its residual passes :data:`roots.RESIDUAL_TOL`, else NaN."""
    res = mod(s * s + beta * s - alpha + (p + d * s + ka * s * s) * np.exp(-s))
    return s if res <= RESIDUAL_TOL * terms(s, alpha, beta, p, d, ka) else NAN_C


@jit
def settle(s, size, alpha, beta, p, d, ka):
    """After a Newton step to ``s``: (finished, value). A diverging, non-finite or far
    left iterate finishes as NaN, a converged one as its root if the residual passes
    :data:`roots.RESIDUAL_TOL` (else NaN)."""
    a = mod(s)
    if not (math.isfinite(s.real) and math.isfinite(s.imag)) or a > 1e4 or s.real < -50:
        return True, NAN_C
    if size <= NEWTON_TOL * (1 + a):
        return True, accept(s, alpha, beta, p, d, ka)
    return False, s


@jit
def newton(s, alpha, beta, p, d, ka):
    """:func:`roots.newton` from one seed: its root, or NaN."""
    if not (math.isfinite(s.real) and math.isfinite(s.imag)):
        return NAN_C
    for _ in range(NEWTON_MAXITER):
        finished, s = settle(*newton_step(s, alpha, beta, p, d, ka), alpha, beta, p, d, ka)
        if finished:
            return s
    return NAN_C


@jit
def polish(z, start, stop, alpha, beta, p, d, ka, live):
    """:func:`newton` from each seed of ``z[start:stop]``, in place. The iterations are
    independent and run interleaved, so that the processor overlaps them; ``live`` is
    a work array as long as ``z``."""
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
            finished, z[i] = settle(*newton_step(z[i], alpha, beta, p, d, ka),
                                    alpha, beta, p, d, ka)
            if finished:
                live[i] = False
                remaining -= 1
    for i in range(start, stop):
        if live[i]:
            z[i] = NAN_C


@jit
def line_length(sigma, alpha, beta, p, d, ka):
    """:func:`roots.line_length` at one point."""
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


@jit
def line_samples(sigma, alpha, beta, p, d, ka, h, level, j0, j1, cos_tab, sin_tab, work):
    """D and F = D conj(1 + ka e^{-s}) (the count's function, up to a positive factor)
    at s = sigma + i j h, j = j0..j1, in real arithmetic as :func:`roots._count_block`
    computes them: rows re D, im D, re F, im F of ``work`` from column 0 (loops without
    branches, which the compiler vectorises)."""
    E = math.exp(-sigma)
    kE = ka * E
    q_re0 = p + d * sigma + ka * sigma * sigma
    q_im1 = d + 2 * ka * sigma
    d_re0 = sigma * sigma + beta * sigma - alpha
    d_im1 = 2 * sigma + beta
    re_D, im_D, re_F, im_F = work[0], work[1], work[2], work[3]
    tabled = level < cos_tab.shape[0] and j1 < cos_tab.shape[1]
    for j in range(j0, j1 + 1):
        w = j * h
        if tabled:
            c, sn = cos_tab[level, j], sin_tab[level, j]
        else:
            c, sn = math.cos(w), math.sin(w)
        w2 = w * w
        re_q = q_re0 - ka * w2
        im_q = q_im1 * w
        rd = d_re0 - w2 + E * (re_q * c + im_q * sn)
        id_ = d_im1 * w + E * (im_q * c - re_q * sn)
        re_Q = 1 + kE * c
        im_Q = -kE * sn
        i = j - j0
        re_D[i] = rd
        im_D[i] = id_
        re_F[i] = rd * re_Q + id_ * im_Q
        im_F[i] = id_ * re_Q - rd * im_Q


@jit
def quadrant(re, im):
    """Quadrant 0..3 of re + i im, a Gray code of the signs (as :func:`roots._count_block`)."""
    return (2 if im < 0 else 0) + (1 if (re < 0) != (im < 0) else 0)


@shared
def track_minima(mag, j0, j1, best, at):
    """Keep in ``best``/``at`` the deepest local minima of ``mag`` (samples j0..j1 of a
    line, held from column 0) among samples j < j1 (sample 0 compares with sample 1)."""
    for j in range(0 if j0 == 0 else j0 + 1, j1):
        i = j - j0
        if mag[i] <= mag[1 if j == 0 else i - 1] and mag[i] <= mag[i + 1]:
            worst = 0
            for m in range(1, best.size):
                if best[m] > best[worst]:
                    worst = m
            if mag[i] < best[worst]:
                best[worst] = mag[i]
                at[worst] = j


@shared
def winding(theta0, quarters, end, w_end, degree, ambiguous):
    """:func:`roots.winding_count` at one point: (n, ambiguous)."""
    estimate = theta0 + quarters * (math.pi / 2)
    theta_end = end + 2 * math.pi * np.rint((estimate - end) / (2 * math.pi))
    Theta = theta_end - degree * math.atan(w_end)
    kk = np.rint(Theta / (2 * math.pi))
    if abs(Theta - 2 * math.pi * kk) > math.pi / 2:
        ambiguous = True
    n = int(np.rint(theta0 / math.pi - 2 * kk))
    if n < 0:
        ambiguous = True
    return n, ambiguous


@jit
def count(sigma, alpha, beta, p, d, ka, cos_tab, sin_tab, seeds, work):
    """:func:`roots.count_right_of` at one point: (n, ambiguous); the deepest minima of
    |D| along the line go into ``seeds`` (its length is the number wanted; NaN where
    there are fewer). The samples are taken in chunks as long as the scratch ``work``
    (4, m), overlapping by two, so that a long line needs no more memory."""
    rho = min(abs(ka) * math.exp(-sigma), 1 - 1e-3)
    step = min(0.1, 0.5 * (1 - rho) / max(rho, 1e-300))
    level = int(math.ceil(math.log2(0.1 / step)))
    h = 0.1 / 2.0 ** level
    W = line_length(sigma, alpha, beta, p, d, ka)
    long = not W / h <= MAX_LINE_SAMPLES  # compared as floats: W / h may pass 2^63
    ns = 0 if long else int(math.ceil(W / h / LENGTH_QUANTUM)) * LENGTH_QUANTUM
    re_D, mag, re_F, im_F = work[0], work[1], work[2], work[3]
    k = seeds.size
    if long or ns > MAX_LINE_SAMPLES:  # too close to the chain (or too large) to count
        for i in range(k):
            seeds[i] = NAN_C
        return 0, True
    best = np.full(k, np.inf)
    at = np.zeros(k, dtype=np.int64)
    quarters = 0
    ambiguous = False
    D0 = 0.0
    j0 = 0
    while True:
        j1 = min(j0 + work.shape[1] - 1, ns)
        line_samples(sigma, alpha, beta, p, d, ka, h, level, j0, j1, cos_tab, sin_tab, work)
        if j0 == 0:
            D0 = re_D[0]
        # the steps j - 1 -> j not seen in the chunk before: quarter turns of F, except
        # where a root within about h of the line is placed by Newton (_resolve_jumps)
        for j in range(j0 + 1 if j0 == 0 else j0 + 2, j1 + 1):
            i = j - j0
            dq = (quadrant(re_F[i], im_F[i]) - quadrant(re_F[i - 1], im_F[i - 1])) & 3
            if re_F[i] * re_F[i - 1] + im_F[i] * im_F[i - 1] >= 0:
                quarters += ((dq + 1) & 3) - 1
                continue
            z0 = complex(sigma, (j - 1) * h + h / 2)
            r = newton(z0, alpha, beta, p, d, ka)
            side = r.real - sigma
            if abs(r - z0) <= 4 * h and abs(side) > BOUNDARY_TOL * (1 + abs(r)) and dq != 0:
                quarters += dq - 4 if side > 0 else dq
            else:
                ambiguous = True
        if k > 0:
            # the k deepest local minima of |D|^2 / (1 + w^2)^2, j < ns (sample 0
            # compares with sample 1); im D is not needed any more
            for i in range(j1 - j0 + 1):
                w2 = ((j0 + i) * h) ** 2
                mag[i] = (re_D[i] * re_D[i] + mag[i] * mag[i]) / ((1 + w2) * (1 + w2))
            track_minima(mag, j0, j1, best, at)
        if j1 == ns:
            break
        j0 = j1 - 1
    for i in range(k):
        seeds[i] = complex(sigma, at[i] * h) if math.isfinite(best[i]) else NAN_C
    end = math.atan2(im_F[ns - j0], re_F[ns - j0])
    theta0 = math.pi if D0 < 0 else 0.0
    if abs(D0) <= 1e-12 * terms(complex(sigma, 0.0), alpha, beta, p, d, ka):
        ambiguous = True
    return winding(theta0, quarters, end, ns * h, 2, ambiguous)


@jit
def merge(found, nfound):
    """:func:`roots._merge` on ``found[:nfound]`` in place; returns the roots kept."""
    for i in range(nfound):
        r = found[i]
        if r.imag < 0:
            r = r.conjugate()
        if abs(r.imag) < 1e-9 * (1 + mod(r)):
            r = complex(r.real, 0.0)
        found[i] = r
    # stable insertion sort by decreasing real part, NaN last
    for i in range(1, nfound):
        r = found[i]
        key = r.real if r.real == r.real else -np.inf
        j = i - 1
        while j >= 0:
            kj = found[j].real if found[j].real == found[j].real else -np.inf
            if kj >= key:
                break
            found[j + 1] = found[j]
            j -= 1
        found[j + 1] = r
    kept = 0
    for i in range(nfound):
        r = found[i]
        if r.real != r.real:
            break
        dup = False
        for j in range(kept):
            if mod(found[j] - r) <= 1e-7 * (1 + mod(r)):
                dup = True
                break
        if not dup:
            found[kept] = r
            kept += 1
    for i in range(kept, nfound):
        found[i] = NAN_C
    return kept


@jit
def right_of(found, nfound, line):
    """:func:`roots._multiplicity_right_of` for one point."""
    n = 0
    for i in range(nfound):
        if found[i].real > line:
            n += 1 if found[i].imag == 0 else 2
    return n


@jit
def certifying_line(found, nfound, bound):
    """:func:`roots._certifying_line` for one point."""
    lead = found[0].real if nfound > 0 else -np.inf
    left = lead - CERTIFY_GAP >= bound + CHAIN_MARGIN
    if left:
        base = lead - CERTIFY_GAP
    else:
        base = max(lead + LINE_CLEARANCE, bound + CHAIN_MARGIN / 2)
    if not math.isfinite(base):
        base = NO_ROOT_LINE
    for off in OFFSETS:
        cand = base + off
        if left:
            allowed = cand <= lead - LINE_CLEARANCE and cand >= bound + CHAIN_MARGIN / 2
        else:
            allowed = cand >= max(lead + LINE_CLEARANCE, bound + CHAIN_MARGIN / 4)
        if not allowed:
            continue
        clear = True
        for i in range(nfound):
            if abs(found[i].real - cand) < LINE_CLEARANCE:
                clear = False
                break
        if clear:
            return cand
    return base


@shared
def verdict(found, nfound, bound, certified, line, n_axis, axis_ambiguous):
    """:func:`roots.verdicts` at one point: (root, abscissa, n_unstable, status)."""
    lead = found[0] if nfound > 0 else NAN_C
    if lead.real > bound:
        root, abscissa = lead, lead.real
    else:
        root, abscissa = NAN_C, bound
    known = certified and line < 0
    from_roots = right_of(found, nfound, 0.0)
    n_unstable = from_roots if known else n_axis
    status = S.OK if certified else S.METHODS_DISAGREE
    if known and not axis_ambiguous and n_axis != from_roots:
        status = S.METHODS_DISAGREE
    if certified and not known and not axis_ambiguous and (
            n_axis < from_roots or (from_roots == 0 and n_axis > 0)):
        status = S.METHODS_DISAGREE
    for i in range(nfound):
        if abs(found[i].real) <= BOUNDARY_TOL * (1 + mod(found[i])):
            axis_ambiguous = True
    if axis_ambiguous:
        status = S.BOUNDARY
        n_unstable = -1
    return root, abscissa, n_unstable, status


@jit
def rightmost_point(alpha, beta, p, d, ka, rounds, cos_tab, sin_tab, found, live, none,
                    work):
    """:func:`roots.rightmost` at one point: (root, abscissa, n_unstable, status).
    ``found`` (room for every round's roots), ``live`` (as long), ``none`` (empty) and ``work`` (of
    :func:`count`) are work arrays."""
    if abs(abs(ka) - 1) <= NEUTRAL_TOL:
        return NAN_C, np.nan, -1, S.NEUTRAL_DEGENERATE
    if abs(ka) > 1:
        return NAN_C, np.nan, -1, S.NEUTRAL_UNSTABLE
    bound = math.log(abs(ka)) if ka != 0 else -np.inf
    # seeds: the fixed ones, the neutral chain, the minima of |D| on the axis
    found[:5] = FIXED
    n = 5
    if ka != 0:
        for k in range(2):
            found[n] = complex(bound, (2 * k + 1 if ka > 0 else 2 * k + 2) * math.pi)
            n += 1
    n_axis, axis_ambiguous = count(0.0, alpha, beta, p, d, ka, cos_tab, sin_tab,
                                   found[n:n + 3], work)
    polish(found, 0, 3, alpha, beta, p, d, ka, live)  # the real ones apart: no branching
    polish(found, 3, n + 3, alpha, beta, p, d, ka, live)
    nfound = merge(found, n + 3)
    certified = False
    line = 0.0
    for attempt in range(rounds + 1):
        line = certifying_line(found, nfound, bound)
        n, ambiguous = count(line, alpha, beta, p, d, ka, cos_tab, sin_tab, none, work)
        if n == right_of(found, nfound, line) and not ambiguous:
            certified = True
            break
        if attempt == rounds:
            break
        # reseed from the minima of |D| on the line and from real points right of it
        count(line, alpha, beta, p, d, ka, cos_tab, sin_tab, found[nfound:nfound + 8],
              work)
        for i, x in enumerate(RESEED):
            found[nfound + 8 + i] = line + x
        polish(found, nfound, nfound + 12, alpha, beta, p, d, ka, live)
        nfound = merge(found, nfound + 12)
    return verdict(found, nfound, bound, certified, line, n_axis, axis_ambiguous)


@jit
def rightmost(alpha, beta, p, d, ka, rounds, cos_tab, sin_tab, root, abscissa, n_unstable,
              status):
    """:func:`rightmost_point` over flat arrays of points, into the output arrays."""
    capacity = FIRST_SEEDS + RESEEDS * max(rounds, 0)
    found = np.empty(capacity, dtype=np.complex128)
    live = np.empty(capacity, dtype=np.bool_)
    none = np.empty(0, dtype=np.complex128)
    work = np.empty((4, LINE_SAMPLES))
    for i in range(alpha.size):
        root[i], abscissa[i], n_unstable[i], status[i] = rightmost_point(
            alpha[i], beta[i], p[i], d[i], ka[i], rounds, cos_tab, sin_tab, found, live,
            none, work)
