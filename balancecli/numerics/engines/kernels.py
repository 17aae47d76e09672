"""Compiled kernels (numba) for the hot loops, generic over the model contract.

A model that declares its right-hand side as a scalar ``dynamics(phi, dphi, u, *p)``
(:meth:`balancecli.models.base.Model.dynamics`, plain arithmetic and numpy functions, so
that numpy and numba both run it) gets these kernels with no code of its own: the
kernel takes the jitted ``dynamics`` as an argument. Where numba is missing, or a
model's ``dynamics`` does not compile, the callers fall back to the numpy path, and
:func:`unavailable` says why once.

Compiled code is cached on disk (``cache=True``) under the user's cache directory
(``$XDG_CACHE_HOME/balance/numba``, or ``NUMBA_CACHE_DIR`` if set), so worker processes
and later runs load it instead of compiling again: the chart engine and the models'
dynamics. The simulation kernel is compiled in each run (about 0.6 s), once, before the
workers are forked (:func:`balancecli.jobs.run`, a job's ``prepare``).
"""

from __future__ import annotations

import hashlib
import os
import warnings
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from ..feedback import control
from ..flags import SimulationStatus
from ..integration.tableau import DENOMINATOR, NODES, WEIGHTS

_STATE: dict[object, object] = {}


class KernelNote(UserWarning):
    """A kernel cannot run here; the numpy path runs instead (said once per reason)."""


def _numba():
    """The numba module (its cache directory set first), or None."""
    if "numba" not in _STATE:
        cache = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "balance"
        try:
            import numba as module
        except ImportError:
            module = None  # type: ignore[assignment]
        if module is not None:
            # set here, not in the environment: numba may have been imported (and read
            # its environment) before, and the package's folder may not be writable.
            # numba checks only a kernel's own file for changes, and freezes the
            # constants it reads from others (the tolerances of roots.py): the folder
            # is named after those, so that a change compiles afresh.
            base = os.environ.get("NUMBA_CACHE_DIR") or cache / "numba"
            module.config.CACHE_DIR = str(Path(base) / _constants_tag())  # type: ignore[attr-defined]
        _STATE["numba"] = module
    return _STATE["numba"]


TAGGED_SOURCES = ("tolerances", "flags", "engines/certify_kernel", "engines/rightmost_kernel",
                  "engines/matrix_kernel")
"""The modules (paths under numerics/) whose sources name the kernels' cache folder
(:func:`_constants_tag`)."""


def _constants_tag(folder: Path = Path(__file__).parents[1]) -> str:
    """A digest of the sources the kernels read constants from (:mod:`.tolerances`, the
    flags) and of the kernels' own sources (a kernel inlines functions of the other's
    file), read as files."""
    sources = [(folder / f"{name}.py").read_bytes() for name in TAGGED_SOURCES]
    return "roots-" + hashlib.sha256(b"".join(sources)).hexdigest()[:12]


@contextmanager
def numpy_path():
    """Within the block every caller runs its numpy path (the reference the kernels are
    checked and timed against), without the fallback note."""
    saved = _numba()
    _STATE["numba"] = None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", KernelNote)
            yield
    finally:
        _STATE["numba"] = saved


def unavailable(reason: str) -> None:
    """Say once per process why the numpy path runs instead of a kernel."""
    if reason not in _STATE:
        _STATE[reason] = True
        warnings.warn(f"{reason}; using the numpy path", KernelNote, stacklevel=3)


def jitted(function):
    """``function`` compiled (nopython, cached), or None if numba is missing."""
    numba = _numba()
    if numba is None:
        return None
    key = ("jit", function)
    if key not in _STATE:
        _STATE[key] = numba.njit(cache=True)(function)
    return _STATE[key]


FELL, NONFINITE = int(SimulationStatus.FELL), int(SimulationStatus.NONFINITE)
"""The kernel's stopping flags, as plain ints (numba freezes them as constants)."""


def _rk4_source(f, law, prm, P, D, A, s, dz, tau, N, n_steps, phi0, dphi0, line, pulse,
                fall, every, settle, out, fall_time, status, last):
    """Stage-aligned RK4 (:mod:`.tableau`) on the method of steps, one trajectory after
    another (the scheme of :func:`balancecli.numerics.integration.integrate.simulate`, ``rk4``): the
    delayed values of stage i of step n are the stored stage i of step n - N, before
    t = 0 the initial line ``line[j, 0] + line[j, 1] t``; ``pulse[j] = (f, end)`` adds f
    over [0, end) (the step holding the end by its covered fraction); ``law`` the
    compiled :func:`balancecli.numerics.feedback.control.point`. Fills ``out`` (4, n_out, B)
    with phi, phi', phi'' and u at every ``every``-th step, NaN once a trajectory has
    stopped: fallen, not finite, or settled (|phi| and tau |phi'| below ``settle[j]``
    for a whole delay, see :func:`integrate.simulate`)."""
    B = phi0.size
    ring = np.empty((N, 4, 3))
    dead = dz[0] > 0.0 or dz[1] > 0.0 or dz[2] > 0.0
    thresholds = (dz[0], dz[1], dz[2])  # a tuple: passed by value, no reference counting
    for j in range(B):
        h = tau[j] / N
        phi = phi0[j]
        dphi = dphi0[j]
        sj = s[j]
        last[j] = n_steps
        quiet = 0
        for n in range(n_steps + 1):
            t = n * h
            slot = n % N
            sum_v = 0.0
            sum_a = 0.0
            kv = 0.0
            ka = 0.0
            u0 = 0.0
            a0 = 0.0
            on = pulse[j, 0] * min(max((pulse[j, 1] - t) / h, 0.0), 1.0)
            for i in range(4):
                if n < N:
                    pd = line[j, 0] + line[j, 1] * (t + NODES[i] * h - tau[j])
                    dd = line[j, 1]
                    ad = 0.0
                else:
                    pd = ring[slot, i, 0]
                    dd = ring[slot, i, 1]
                    ad = ring[slot, i, 2]
                u = law(pd, dd, ad, P[j], D[j], A[j], sj, thresholds, dead)
                if i == 0:
                    sp = phi
                    sd = dphi
                    u0 = u
                else:
                    sp = phi + NODES[i] * h * kv
                    sd = dphi + NODES[i] * h * ka
                kv = sd
                ka = f(sp, sd, u, prm[j]) + on
                if i == 0:
                    a0 = ka
                ring[slot, i, 0] = sp
                ring[slot, i, 1] = sd
                ring[slot, i, 2] = ka
                sum_v += WEIGHTS[i] * kv
                sum_a += WEIGHTS[i] * ka
            if n % every == 0:
                m = n // every
                out[0, m, j] = phi
                out[1, m, j] = dphi
                out[2, m, j] = a0
                out[3, m, j] = u0
            if n == n_steps:
                break
            new_phi = phi + h / DENOMINATOR * sum_v
            new_dphi = dphi + h / DENOMINATOR * sum_a
            if not (np.isfinite(new_phi) and np.isfinite(new_dphi)):
                status[j] = NONFINITE
                fall_time[j] = t
                last[j] = n
                break
            if abs(new_phi) > fall[j]:
                status[j] = FELL
                fall_time[j] = t + h
                last[j] = n
                break
            phi = new_phi
            dphi = new_dphi
            if abs(phi) < settle[j] and abs(dphi) * tau[j] < settle[j]:
                quiet += 1
                if quiet > N:
                    last[j] = n
                    break
            else:
                quiet = 0


def rk4(dynamics, prm, P, D, A, tau, s, deadzone, N: int, t_end, phi0, dphi0, line, pulse,
        fall, every: int, settle=None):
    """Run the compiled RK4 kernel over a flat batch; None if it cannot run here.
    ``line`` (B, 2): the initial function phi = line0 + line1 t on [-tau, 0); ``pulse``
    (B, 2): an external acceleration f over [0, end).

    Returns (t, out, fall_time, status) as :func:`integrate.simulate` shapes them (flat),
    or None (then the caller runs the numpy path)."""
    numba = _numba()
    if numba is None:
        unavailable("numba is not installed")
        return None
    f = jitted(dynamics)
    if "rk4" not in _STATE:
        # Not cached: its type holds the model's jitted dynamics, a type of its own in
        # each process, so every process would miss the cache and add an entry to it.
        # (Passed as a C function it caches, but the call, no longer inlined, made a
        # step 1.6x slower.) Compiled once per run, before the workers are forked.
        _STATE["rk4"] = numba.njit(_rk4_source)
    B = phi0.size
    n_steps = int(np.ceil(np.max(np.asarray(t_end) / (tau / N))))
    out = np.full((4, n_steps // every + 1, B), np.nan)
    fall_time = np.full(B, np.nan)
    status = np.full(B, SimulationStatus.OK, dtype=np.int8)
    last = np.zeros(B, dtype=np.int64)
    dz = np.zeros(3) if deadzone is None else np.array([float(x) for x in deadzone])
    try:
        settle = np.zeros(B) if settle is None else settle
        _STATE["rk4"](f, jitted(control.point), prm, P, D, A, s, dz, tau, N,  # type: ignore[operator]
                      n_steps, phi0, dphi0, line, pulse, fall, every, settle, out, fall_time,
                      status, last)
    except Exception as exc:  # noqa: BLE001  (a model function numba cannot type)
        unavailable(f"the model's dynamics do not compile ({type(exc).__name__})")
        return None
    if (last < n_steps).all():  # all stopped: the samples end at the last stop, as numpy's
        out = out[:, : int(last.max()) // every + 1]
    h = tau / N
    t = np.arange(out.shape[1])[:, None] * every * h[None, :]
    return t, out, fall_time, status


TABLE_LEVELS, TABLE_SAMPLES = 8, 1 << 14


def _engine(module: str) -> Any:
    """The compiled ``rightmost`` of a root engine's kernel module (imported, and so
    loaded or compiled, once), or None without numba."""
    if _numba() is None:
        unavailable("numba is not installed")
        return None
    if module not in _STATE:
        import importlib

        _STATE[module] = importlib.import_module(f"{__package__}.{module}").rightmost
    return _STATE[module]


def rightmost(alpha, beta, p, d, ka, rounds: int):
    """The compiled :func:`balancecli.numerics.spectrum.roots.rightmost` (no fallback) over flat
    arrays: (root, abscissa, n_unstable, status), or None if it cannot run here."""
    kernel = _engine("rightmost_kernel")
    if kernel is None:
        return None
    cos_tab, sin_tab = _tables()
    n = alpha.size
    out = (np.empty(n, dtype=complex), np.empty(n), np.empty(n, dtype=np.int64),
           np.empty(n, dtype=np.int8))
    kernel(alpha, beta, p, d, ka, rounds, cos_tab, sin_tab, *out)
    return out


def _tables():
    """cos and sin of the sample grids w_j = j h, h = 0.1 / 2^k, as the numpy path
    computes them (a point beyond the table computes its own)."""
    if "tables" not in _STATE:
        w = (0.1 / 2.0 ** np.arange(TABLE_LEVELS))[:, None] * np.arange(TABLE_SAMPLES)
        _STATE["tables"] = (np.cos(w), np.sin(w))
    return _STATE["tables"]


def matrix_rightmost(coeffs, kappa, free, rounds: int):
    """The compiled :func:`balancecli.numerics.spectrum.matrix_roots.rightmost` over points (rows):
    ``coeffs`` the (c0, ..., cm) of det Delta (npts, 2m + 1) each, ``kappa`` the
    eigenvalues of ka (npts, m), ``free`` the delay-free seeds (npts, 2m). Returns (root,
    abscissa, n_unstable, status, needs_generator), or None if it cannot run here."""
    kernel = _engine("matrix_kernel")
    if kernel is None:
        return None
    n = kappa.shape[0]
    out = (np.empty(n, dtype=complex), np.empty(n), np.empty(n, dtype=np.int64),
           np.empty(n, dtype=np.int8), np.empty(n, dtype=np.bool_))
    C = np.ascontiguousarray(np.stack(coeffs, axis=1), dtype=float)  # (npts, m + 1, 2m + 1)
    kernel(C, np.ascontiguousarray(kappa, dtype=complex),
           np.ascontiguousarray(free, dtype=complex), rounds, *_tables(), *out)
    return out
