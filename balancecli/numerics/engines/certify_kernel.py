"""The certified rightmost-root algorithm of both compiled engines, written once.

Point by point, the algorithm of :func:`roots.rightmost` (one joint, the quasi-polynomial
of Insperger, Milton & Stepan 2013, eq. A1) and of :func:`matrix_roots.rightmost` (m
joints, det Delta), whose docstrings give the mathematics: the argument principle along
the imaginary axis and along vertical lines right of the neutral bound ln max|kappa|
(Stepan 1989, lemma 3.9), with seeds at the minima of |D| on them; Newton from the
fixed, chain and line seeds; then the certifying line, reseeded up to ``rounds`` times.
The sample grids (step 0.1 / 2^k, lengths in multiples of ``LENGTH_QUANTUM``), the
tolerances, the seeds and the decisions are those of the numpy paths, so the verdicts
are identical and the roots agree to Newton accuracy (tests/numerics/test_kernels.py).

The loops reach the characteristic function D through its *equation* ``eq``, a
namedtuple whose class names the engine: :class:`.rightmost_kernel.OneJoint` (alpha,
beta, p, d, ka) and :class:`.matrix_kernel.Joints` (the coefficient array of det
Delta), and the neutral term through ``radii``, the moduli of the eigenvalues kappa of
ka (|ka| for one joint). Each engine's module registers, for its class, the few
functions that read an equation (the stubs below: :func:`characteristic`,
:func:`terms`, :func:`joints`, :func:`line_length`, :func:`on_line`, :func:`sample`)
with :func:`implements`; numba picks them by the type of ``eq`` when it compiles a
loop, and inlines them. (``radii`` travel apart from the equation: Newton's steps carry
the equation through inlined code, which counts a reference to each array in it at
every step.) What else tells the engines apart is data: the seeds a point starts from, the
seed lines and the reseeding lines (:func:`rightmost_point`).

Imported by the two engine modules; numba comes from :func:`.kernels._numba`.
"""

from __future__ import annotations

import functools
import inspect
import math

import numpy as np

from .. import tolerances as T
from ..flags import SpectrumStatus as S
from . import kernels

numba = kernels._numba()  # with the cache under the user's cache folder
if numba is None:
    raise ImportError("numba is not installed")
OPTIONS = dict(cache=True, error_model="numpy", nogil=True)
jit = numba.njit(**OPTIONS)
shared = numba.njit(**OPTIONS, inline="always")
"""For the pieces inlined into their callers: numba does not inline a called function
(called, the verdict and the winding count made the one-joint chart 3 % slower, Newton's
step and its settling 8 %)."""

LINE_SAMPLES = 4096  # samples of a line held in the work array (longer ones allocate)
LINE_SEEDS = 8  # seeds taken from the minima of |D| on a reseeding line
OFFSETS = T.LINE_CLEARANCE * np.array([0.0, -1, 1, -2, 2, -3, 3, 4, 5, 6, 8, 10])
FIXED = np.array([3.0, 0.5, -2.0, -0.3 + 1.5j, -0.3 + 4.5j])  # the first three real
RESEED = np.array([0.5, 1.5, 3.0, 6.0])  # real seeds right of a reseeding line
NAN_C = complex(np.nan, np.nan)


# -- what an engine provides: the functions that read its equation ---------------------

def characteristic(s, eq):
    """D(s) and D'(s); at a real s real numbers (D is real on the real axis)."""
    raise NotImplementedError("compiled only: the engine's module implements it")


def terms(s, eq):
    """The sum of the moduli of the terms of D at s (the scale of a residual)."""
    raise NotImplementedError("compiled only: the engine's module implements it")


def joints(eq):
    """The number m of joints: D has degree 2m in s."""
    raise NotImplementedError("compiled only: the engine's module implements it")


def line_length(sigma, eq, radii):
    """Length W of the segment sigma + i[0, W] the argument principle needs."""
    raise NotImplementedError("compiled only: the engine's module implements it")


def on_line(sigma, eq):
    """What the samples of the line Re s = sigma share (made once per chunk of samples,
    for :func:`sample`)."""
    raise NotImplementedError("compiled only: the engine's module implements it")


def sample(eq, line, w, c, sn):
    """D and F = D conj(det(I + ka e^-s)) (the count's function: its argument is that of
    D / det(I + ka e^-s)) at s = sigma + i w, c and sn the cos and sin of w, ``line``
    from :func:`on_line`: (re D, im D, re F, im F)."""
    raise NotImplementedError("compiled only: the engine's module implements it")


def implements(stub, equation):
    """Decorator: the function (plain Python, the stub's parameters) is ``stub`` for the
    equations of the namedtuple class ``equation``, compiled inlined into its callers
    (numba's overload, chosen by the type of the argument ``eq``)."""
    where = list(inspect.signature(stub).parameters).index("eq")
    options = {k: v for k, v in OPTIONS.items() if k != "cache"}

    def register(impl):
        @functools.wraps(stub)  # numba reads the typing function's signature: the stub's
        def choose(*args):
            if getattr(args[where], "instance_class", None) is equation:
                return impl
            return None

        numba.extending.overload(stub, inline="always", jit_options=options)(choose)
        return impl

    return register


# -- Newton ----------------------------------------------------------------------------

@jit
def mod(z):
    """|z| without the overflow guard of hypot (several times faster; the moduli here
    are far from overflow)."""
    return math.sqrt(z.real * z.real + z.imag * z.imag)


@shared
def newton_step(s, eq):
    """One Newton step on D: the new iterate and the step's size (NaN where D' = 0,
    which numpy's division also makes a bad step). On the real axis D is real, so a
    real iterate stays real; it is stepped in real arithmetic, which gives the same
    numbers as the complex iteration (whose imaginary parts are exact zeros) at a
    fraction of the cost."""
    if s.imag == 0:
        x = s.real
        f, fp = characteristic(x, eq)
        if fp == 0:
            return NAN_C, np.nan
        step = f / fp
        return complex(x - step, 0.0), abs(step)
    f, fp = characteristic(s, eq)
    if fp == 0:
        return NAN_C, np.nan
    step = f / fp
    return s - step, mod(step)


@shared
def settle(s, size, eq):
    """After a Newton step to ``s``: (finished, value). A diverging, non-finite or far
    left iterate finishes as NaN, a converged one as its root if the residual passes
    :data:`roots.RESIDUAL_TOL` (else NaN)."""
    a = mod(s)
    if not (math.isfinite(s.real) and math.isfinite(s.imag)) or a > 1e4 or s.real < -50:
        return True, NAN_C
    if size <= T.NEWTON_TOL * (1 + a):
        res = mod(characteristic(s, eq)[0])
        return True, (s if res <= T.RESIDUAL_TOL * terms(s, eq) else NAN_C)
    return False, s


@jit
def newton(s, eq):
    """:func:`roots.newton` from one seed: its root, or NaN."""
    if not (math.isfinite(s.real) and math.isfinite(s.imag)):
        return NAN_C
    for _ in range(T.NEWTON_MAXITER):
        step, size = newton_step(s, eq)
        finished, s = settle(step, size, eq)
        if finished:
            return s
    return NAN_C


@jit
def polish(z, start, stop, eq, live):
    """:func:`newton` from each seed of ``z[start:stop]``, in place. The iterations are
    independent and run interleaved, so that the processor overlaps them; ``live`` is
    a work array as long as ``z``."""
    remaining = 0
    for i in range(start, stop):
        live[i] = math.isfinite(z[i].real) and math.isfinite(z[i].imag)
        remaining += live[i]
        if not live[i]:
            z[i] = NAN_C
    for _ in range(T.NEWTON_MAXITER):
        if remaining == 0:
            return
        for i in range(start, stop):
            if not live[i]:
                continue
            step, size = newton_step(z[i], eq)
            finished, z[i] = settle(step, size, eq)
            if finished:
                live[i] = False
                remaining -= 1
    for i in range(start, stop):
        if live[i]:
            z[i] = NAN_C


# -- the argument principle along a line -------------------------------------------------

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
def line_samples(sigma, eq, h, level, j0, j1, cos_tab, sin_tab, work):
    """D and F (:func:`sample`) at s = sigma + i j h, j = j0..j1: rows re D, im D, re F,
    im F of ``work`` from column 0. The cos and sin of j h come from the tables at
    ``level`` (h = 0.1 / 2^level) where they reach, as the numpy path computes them.
    Called (inlined into :func:`count`, the one-joint chart was slower), with
    :func:`sample` inlined: the loop has no call in it, and for one joint no branch."""
    line = on_line(sigma, eq)
    re_D, im_D, re_F, im_F = work[0], work[1], work[2], work[3]
    tabled = level < cos_tab.shape[0] and j1 < cos_tab.shape[1]
    for j in range(j0, j1 + 1):
        w = j * h
        if tabled:
            c, sn = cos_tab[level, j], sin_tab[level, j]
        else:
            c, sn = math.cos(w), math.sin(w)
        i = j - j0
        re_D[i], im_D[i], re_F[i], im_F[i] = sample(eq, line, w, c, sn)


@jit
def count(sigma, eq, radii, cos_tab, sin_tab, seeds, work):
    """:func:`roots.count_right_of` (:func:`matrix_roots.count_right_of`) at one point:
    (n, ambiguous), the winding of F(sigma + i w) / (i w + 1)^2m over [0, W]; the deepest
    minima of |D| / |s - sigma + 1|^2m along the line go into ``seeds`` (its length is
    the number wanted; NaN where there are fewer). The samples are taken in chunks as
    long as the scratch ``work`` (4, LINE_SAMPLES), overlapping by two, so that a long line
    needs no more memory. The sample step is fine enough for the neutral radius
    max ``radii`` e^-sigma (the line may lie close to the chains)."""
    rho = min(radii.max() * math.exp(-sigma), 1 - 1e-3)
    m = joints(eq)
    step = min(0.1, 0.5 * (1 - rho) / max(rho, 1e-300))
    level = int(math.ceil(math.log2(0.1 / step)))
    h = 0.1 / 2.0 ** level
    W = line_length(sigma, eq, radii)
    long = not W / h <= T.MAX_LINE_SAMPLES  # compared as floats: W / h may pass 2^63
    ns = 0 if long else int(math.ceil(W / h / T.LENGTH_QUANTUM)) * T.LENGTH_QUANTUM
    re_D, mag, re_F, im_F = work[0], work[1], work[2], work[3]
    k = seeds.size
    if long or ns > T.MAX_LINE_SAMPLES:  # too close to the chain (or too large) to count
        for i in range(k):
            seeds[i] = NAN_C
        return 0, True
    best = np.full(k, np.inf)
    at = np.zeros(k, dtype=np.int64)
    quarters = 0
    ambiguous = False
    D0 = 0.0  # D(sigma), real: the imaginary part of the sample at w = 0 is an exact zero
    j0 = 0
    while True:
        j1 = min(j0 + work.shape[1] - 1, ns)
        line_samples(sigma, eq, h, level, j0, j1, cos_tab, sin_tab, work)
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
            r = newton(z0, eq)
            side = r.real - sigma
            if abs(r - z0) <= 4 * h and abs(side) > T.BOUNDARY_TOL * (1 + abs(r)) and dq != 0:
                quarters += dq - 4 if side > 0 else dq
            else:
                ambiguous = True
        if k > 0:
            # the k deepest local minima of |D|^2 / (1 + w^2)^2m, j < ns (sample 0
            # compares with sample 1); im D is not needed any more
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
    theta0 = math.pi if D0 < 0 else 0.0
    if abs(D0) <= 1e-12 * terms(complex(sigma, 0.0), eq):
        ambiguous = True
    return winding(theta0, quarters, end, ns * h, 2 * m, ambiguous)


# -- the roots found, the certifying line, the verdict -----------------------------------

@jit
def chain_seed(kappa, k):
    """Seed k (0, 1) on the neutral chain of the eigenvalue kappa of ka, e^-s = -1/kappa
    (NaN for kappa = 0): :func:`matrix_roots._chain_seeds`, and for one joint (kappa =
    ka, real) :func:`roots._fixed_seeds`' two chain seeds."""
    if kappa == 0:
        return NAN_C
    im = math.atan2(-kappa.imag, -kappa.real) % (2 * math.pi)
    if im == 0:
        im = 2 * math.pi
    return complex(math.log(abs(kappa)), im + 2 * math.pi * k)


@jit
def fixed_seeds(found, kappa):
    """The first seeds of a point into ``found`` from 0: the five fixed ones (the first
    three real) and two on the chain of each eigenvalue kappa of ka (:func:`chain_seed`;
    for one joint ka itself), first the first seed of each; returns their number."""
    m = kappa.size
    found[:5] = FIXED
    for e in range(m):
        found[5 + e] = chain_seed(kappa[e], 0)
        found[5 + m + e] = chain_seed(kappa[e], 1)
    return 5 + 2 * m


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
    left = lead - T.CERTIFY_GAP >= bound + T.CHAIN_MARGIN
    if left:
        base = lead - T.CERTIFY_GAP
    else:
        base = max(lead + T.LINE_CLEARANCE, bound + T.CHAIN_MARGIN / 2)
    if not math.isfinite(base):
        base = T.NO_ROOT_LINE
    for off in OFFSETS:
        cand = base + off
        if left:
            allowed = cand <= lead - T.LINE_CLEARANCE and cand >= bound + T.CHAIN_MARGIN / 2
        else:
            allowed = cand >= max(lead + T.LINE_CLEARANCE, bound + T.CHAIN_MARGIN / 4)
        if not allowed:
            continue
        clear = True
        for i in range(nfound):
            if abs(found[i].real - cand) < T.LINE_CLEARANCE:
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
        if abs(found[i].real) <= T.BOUNDARY_TOL * (1 + mod(found[i])):
            axis_ambiguous = True
    if axis_ambiguous:
        status = S.BOUNDARY
        n_unstable = -1
    return root, abscissa, n_unstable, status


# -- one point -----------------------------------------------------------------------------

@jit
def rightmost_point(eq, radii, rounds, given, seed_lines, shifts, dense_last, cos_tab,
                    sin_tab, found, live, none, work):
    """:func:`roots.rightmost` (:func:`matrix_roots.rightmost`) at one point: (root,
    abscissa, n_unstable, status, needs_dense); the chains accumulate at Re s = ln max
    ``radii`` (the neutral bound). Newton starts from the ``given`` seeds in
    ``found`` (the three fixed real ones first, :func:`fixed_seeds`), the three deepest
    minima of |D| on the axis (whose count is the unstable count) and three on each of
    the lines Re s = ``seed_lines``. A round reseeds from the minima of |D| on the lines
    ``certifying line + shifts`` and from real points right of it; with ``dense_last``
    the numpy path's last round takes a dense method (the generator's eigenvalues), and
    a point that gets that far is returned flagged (``needs_dense``) for the numpy path.
    ``found`` (room for every round's roots), ``live`` (as long), ``none`` (empty) and
    ``work`` (of :func:`count`) are work arrays (:func:`scratch`)."""
    rho = radii.max()
    if abs(rho - 1) <= T.NEUTRAL_TOL:
        return NAN_C, np.nan, -1, S.NEUTRAL_DEGENERATE, False
    if rho > 1:
        return NAN_C, np.nan, -1, S.NEUTRAL_UNSTABLE, False
    bound = math.log(rho) if rho != 0 else -np.inf
    n_axis, axis_ambiguous = count(0.0, eq, radii, cos_tab, sin_tab, found[given:given + 3], work)
    first = given + 3
    for x in seed_lines:
        count(x, eq, radii, cos_tab, sin_tab, found[first:first + 3], work)
        first += 3
    polish(found, 0, 3, eq, live)  # the real ones apart: no branching
    polish(found, 3, first, eq, live)
    nfound = merge(found, first)
    lines = LINE_SEEDS * shifts.size
    reseeds = lines + RESEED.size
    certified = False
    line = 0.0
    for attempt in range(rounds + 1):
        line = certifying_line(found, nfound, bound)
        n, ambiguous = count(line, eq, radii, cos_tab, sin_tab, none, work)
        if n == right_of(found, nfound, line) and not ambiguous:
            certified = True
            break
        if attempt == rounds:
            break
        if dense_last and attempt == rounds - 1:
            return NAN_C, np.nan, -1, S.METHODS_DISAGREE, True
        for i, shift in enumerate(shifts):
            at = nfound + LINE_SEEDS * i
            count(line + shift, eq, radii, cos_tab, sin_tab, found[at:at + LINE_SEEDS], work)
        for i, x in enumerate(RESEED):
            found[nfound + lines + i] = line + x
        polish(found, nfound, nfound + reseeds, eq, live)
        nfound = merge(found, nfound + reseeds)
    return verdict(found, nfound, bound, certified, line, n_axis, axis_ambiguous) + (False,)


@jit
def scratch(first, shifts, rounds):
    """The work arrays of :func:`rightmost_point`: (found, live, none, work), for
    ``first`` seeds in the first round and ``rounds`` reseeding rounds on ``shifts``."""
    capacity = first + (LINE_SEEDS * shifts.size + RESEED.size) * max(rounds, 0)
    return (np.empty(capacity, dtype=np.complex128), np.empty(capacity, dtype=np.bool_),
            np.empty(0, dtype=np.complex128), np.empty((4, LINE_SAMPLES)))
