"""Stability switches and critical delays by the certified count alone, scanned in the
delay: the independent check of the crossing closed forms (:mod:`.crossings`) and of the
crossings of det Delta (:mod:`.matrix_roots`), for one joint or m.

The chart engine's verdict (:func:`.roots.rightmost`, :func:`.matrix_roots.rightmost`)
at a grid of delays, then bisection on the count: no formula for the crossings enters.
"""

from __future__ import annotations

import numpy as np

from . import roots
from .matrix_roots import rightmost as matrix_rightmost

SCAN_POINTS = 4000
"""Delays scanned for the numerical switches (certified counts)."""


def unstable_counts(a, b, P, D, A, tau, joints: int = 1, known: bool = False,
                    matrix: bool | None = None):
    """The certified number of unstable roots (with ``known``, -1 where the engine flags
    the point) and the rightmost root (physical time) at
    the delays ``tau`` of the linearisation (a, b, P, D, A), the chart engine's verdict:
    scalars broadcasting with ``tau``, or with ``matrix`` (default: joints > 1) m x m
    matrices broadcasting with tau[..., None, None]
    (:mod:`balancecli.numerics.spectrum.matrix_roots`; m = 1 included)."""
    matrix = joints > 1 if matrix is None else matrix
    tau = np.asarray(tau, dtype=float)
    T = tau[..., None, None] if matrix else tau
    alpha, beta, p, d, ka = np.broadcast_arrays(a * T**2, b * T, P * T**2, D * T, A + 0 * T)
    if matrix:
        sp = matrix_rightmost(alpha, beta, p, d, ka)
    else:
        sp = roots.rightmost(alpha, beta, p, d, ka)
    n = np.where(sp.status == roots.OK, sp.n_unstable, -1) if known else sp.n_unstable
    return n.reshape(tau.shape), (sp.root / tau.ravel()).reshape(tau.shape)


def switches_numeric(a, b, P, D, A, tau_max: float, joints: int = 1,
                     part: slice = slice(None), matrix: bool | None = None):
    """Stability switches by scanning the certified unstable count in tau (bisection).

    ``part``: only the switches between the scan delays of that slice of the grid and
    the delay before it, so that a long scan splits into independent pieces whose
    switches, concatenated in order, are those of the whole scan."""
    start, stop, _ = part.indices(SCAN_POINTS)
    tau = np.linspace(tau_max / SCAN_POINTS, tau_max, SCAN_POINTS)[max(start - 1, 0):stop]
    n = unstable_counts(a, b, P, D, A, tau, joints, known=True, matrix=matrix)[0]
    keep = n >= 0  # a count the engine flags is unknown: the neighbours bracket the switch
    tau, n = tau[keep], n[keep]
    idx = np.nonzero(n[1:] != n[:-1])[0]
    out = []
    for i in idx:
        lo, hi = tau[i], tau[i + 1]
        n_lo = n[i]
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            if unstable_counts(a, b, P, D, A, np.array([mid]), joints, known=True,
                               matrix=matrix)[0][0] == n_lo:
                lo = mid
            else:
                hi = mid
        out.append((0.5 * (lo + hi), int(n[i + 1]) - int(n_lo)))
    return np.array([t for t, _ in out]), np.array([d for _, d in out], dtype=int)


def critical_delay_scan(a, b, P, D, A, tau_max: float, joints: int = 1, n_grid: int = 200,
                        bisections: int = 48, matrix: bool | None = None):
    """The first destabilising delay by the certified count alone, vectorised over the
    points (leading axis of the coefficients): stable just above tau -> 0 (the first of
    ``n_grid`` delays in (0, tau_max]), the first unstable delay of the grid brackets
    tau_c, and bisection on the count narrows it; omega_c is |Im| of the rightmost root
    at the upper end. Independent of the crossing closed forms. (tau_c, omega_c), NaN
    where no loss of stability is found."""
    matrix = joints > 1 if matrix is None else matrix
    lead = (slice(None), None) + ((slice(None), slice(None)) if matrix else ())
    a, b, P, D, A = (np.asarray(x, dtype=float)[lead] for x in (a, b, P, D, A))

    def counts(tau):
        return unstable_counts(a, b, P, D, A, tau, joints, matrix=matrix)
    npts = a.shape[0]
    tau = tau_max * np.arange(1, n_grid + 1) / n_grid * np.ones((npts, 1))
    n = counts(tau)[0]
    unstable = n != 0
    j = np.argmax(unstable, axis=1)
    found = unstable.any(axis=1) & (j > 0) & (n[:, 0] == 0)
    rows = np.arange(npts)
    lo = np.where(found, tau[rows, np.maximum(j - 1, 0)], np.nan)
    hi = np.where(found, tau[rows, j], np.nan)
    for _ in range(bisections):
        mid = 0.5 * (lo + hi)
        bad = counts(np.where(found, mid, tau_max)[:, None])[0][:, 0] != 0
        lo, hi = np.where(bad, lo, mid), np.where(bad, mid, hi)
    root = counts(np.where(found, hi, tau_max)[:, None])[1][:, 0]
    return np.where(found, 0.5 * (lo + hi), np.nan), np.where(found, np.abs(root.imag), np.nan)
