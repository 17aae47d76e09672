"""Periodic orbits of any model of the family: Fourier collocation, pseudo-arclength
continuation from the Hopf point, and Floquet multipliers.

The full nonlinear neutral equation, no Taylor truncation (:mod:`balancecli.models.base`;
for the single-link model Zhang, Stepan & Insperger 2018, eqs. 2.4 and 2.6):

    R[phi](t) = phi'' - f(phi, phi', u(c(t - tau))) = 0,
    c = P phi + D phi' + A phi'',    u(c) = tanh(s c) / s,

with f the model's right-hand side and (P, D, A, tau, s) its linear gains, delay and
saturation (a :class:`System`).

**Orbits.** A T-periodic solution, omega = 2 pi / T, is sampled at N (odd) equispaced
phases theta_j = 2 pi j / N; derivatives and the delay act on its trigonometric
interpolant exactly (multipliers i k omega and exp(-i k omega tau) on harmonic k), so
for these analytic orbits the error falls exponentially with N. Unknowns: the samples,
omega and the continuation parameter; equations: R = 0 at the N phases, the phase
condition Im(phi_1) = 0 (phi ~ r cos(omega t) to first order), and the
pseudo-arclength condition (or, at the first point, a fixed first-harmonic amplitude).
Newton with the exact Jacobian in the samples. The discretisation error is estimated by
the size of the top third of the harmonics and N doubled while it exceeds
``DISCRETISATION_TOL``.

**Floquet multipliers.** The variational equation about the orbit,

    y'' + b(t) y' + q(t) y + w(t) [P y + D y' + A y''](t - tau) = 0,
    q = -df/dphi,  b = -df/dphi',  w = -(df/du) u'(c(t - tau)),  u' = sech^2(s c),

is discretised by piecewise Chebyshev collocation on a mesh of ``pieces`` intervals per
delay (so the delayed argument of one interval is exactly an earlier interval: the
breakpoints t = k tau, where y'' jumps, are mesh points), y and y' continuous, the
equation collocated at Gauss-Legendre points. The monodromy matrix maps the history
segment on [-tau, 0] to the segment on [T - tau, T]; its eigenvalues approximate the
multipliers (Breda, Maset & Vermiglio 2012 describe this kind of approximation for
retarded equations). One multiplier is 1 (the orbit's own phase shift): it is found, its
distance from 1 reported, and it is left out of the count. The neutral term gives an
essential spectrum of radius about exp((1/tau) int_0^T ln|A w(t)| dt) (|A|^(T/tau) in
the linear limit) < 1; the discretised essential spectrum clusters inside it and is
never counted as unstable.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.polynomial import chebyshev as C
from numpy.polynomial import legendre

from ..feedback.actuator import saturated as _u
from ..feedback.actuator import saturated_slope as _du
from ..flags import BranchStatus, meanings

NEWTON_TOL = 1e-11
"""Newton stops when the scaled update is below this."""
RESIDUAL_TOL = 1e-9
"""A point is accepted when max|R| [1/s^2] is below this (the terms are of order 1-10)."""
DISCRETISATION_TOL = 1e-9
"""Largest accepted size of the top third of the harmonics, relative to max|phi|."""
MAX_SAMPLES = 1023
STABILITY_TOL = 1e-6
"""|mu| above 1 + this counts as unstable (the trivial multiplier is excluded)."""
N_LEADING = 6
"""Leading multipliers kept per point."""

# Branch status (defined in flags.py; these names are kept)
COMPLETE = BranchStatus.COMPLETE
NOT_CONVERGED = BranchStatus.NOT_CONVERGED
RETURNED = BranchStatus.RETURNED_TO_ZERO
NO_HOPF = BranchStatus.NO_HOPF_POINT
LONG_PERIOD = BranchStatus.PERIOD_UNBOUNDED
FLAG_MEANINGS = meanings(BranchStatus)
STATUS_TEXT = {COMPLETE: "complete", NOT_CONVERGED: "did not converge",
               RETURNED: "returned to zero amplitude", NO_HOPF: "no Hopf point in range",
               LONG_PERIOD: "period growing without bound (a homoclinic orbit)"}
"""How each branch status reads in the text report."""
PERIOD_LIMIT = 6.0
"""A branch stops when its period exceeds this many times the Hopf period 2 pi/omega_c:
it is approaching an orbit homoclinic to the saddle equilibria where the saturated torque
can no longer hold gravity (docs/method.md)."""


class System(NamedTuple):
    """One parameter point of a model, as the collocation needs it: the gains P, D, A
    [1/s^2, 1/s, 1], the delay tau [s], the actuator's s, and the model's right-hand
    side ``f(phi, phi', u)`` with its partial derivatives ``partials`` (model.rhs,
    model.partials)."""

    P: float
    D: float
    A: float
    tau: float
    s: float
    f: Callable
    partials: Callable

    @property
    def joints(self) -> int:
        return 1


def system(model, v) -> System:
    """The :class:`System` of ``model`` at scalar parameters ``v``."""
    lin = model.linear(v)
    return System(float(lin.P), float(lin.D), float(lin.A), float(lin.tau),
                  float(model.saturation(v)), model.rhs(v), model.partials(v))


def _harmonics(n: int) -> np.ndarray:
    return np.fft.fftfreq(n, 1.0 / n)


def control_argument(phi: np.ndarray, omega: float, m: System) -> np.ndarray:
    """c(t - tau) = (P phi + D phi' + A phi'')(t - tau) at the sample phases."""
    kw = _harmonics(phi.size) * omega
    mult = np.exp(-1j * kw * m.tau) * (m.P + 1j * m.D * kw - m.A * kw**2)
    return np.fft.ifft(mult * np.fft.fft(phi)).real


def _derivatives(phi: np.ndarray, omega: float):
    """phi' and phi'' of the interpolant at the sample phases."""
    kw = _harmonics(phi.size) * omega
    ph = np.fft.fft(phi)
    return np.fft.ifft(1j * kw * ph).real, np.fft.ifft(-kw**2 * ph).real


def residual(phi: np.ndarray, omega: float, m: System) -> np.ndarray:
    """R[phi] at the sample phases [1/s^2]."""
    d1, d2 = _derivatives(phi, omega)
    return d2 - m.f(phi, d1, _u(control_argument(phi, omega, m), m.s))


def _circulant(mult: np.ndarray) -> np.ndarray:
    """The real matrix acting as multiplier ``mult`` on each harmonic."""
    from scipy import linalg

    return linalg.circulant(np.fft.ifft(mult).real)


def jacobian(phi: np.ndarray, omega: float, m: System) -> np.ndarray:
    """dR/dphi (N x N), exact."""
    kw = _harmonics(phi.size) * omega
    d1, _ = _derivatives(phi, omega)
    delayed = _circulant(np.exp(-1j * kw * m.tau) * (m.P + 1j * m.D * kw - m.A * kw**2))
    c = control_argument(phi, omega, m)
    f_phi, f_dphi, f_u = m.partials(phi, d1, _u(c, m.s))
    return (_circulant(-kw**2 + 0j) - f_dphi[:, None] * _circulant(1j * kw)
            - np.diag(f_phi) - (f_u * _du(c, m.s))[:, None] * delayed)


def resample(phi: np.ndarray, n: int) -> np.ndarray:
    """The trigonometric interpolant of ``phi`` sampled at n phases (n odd)."""
    ph = np.fft.fft(phi) / phi.size
    M = (min(n, phi.size) - 1) // 2
    out = np.zeros(n, dtype=complex)
    out[:M + 1] = ph[:M + 1]
    out[n - M:] = ph[phi.size - M:]
    return np.fft.ifft(out * n).real


def evaluate(phi: np.ndarray, theta: np.ndarray, derivative: int = 0) -> np.ndarray:
    """The interpolant (or its derivative in theta) at arbitrary phases."""
    k = _harmonics(phi.size)
    ph = np.fft.fft(phi) / phi.size
    return (np.exp(1j * np.outer(theta, k)) @ (ph * (1j * k) ** derivative)).real


def first_harmonic(phi: np.ndarray) -> float:
    """Amplitude of the first harmonic, 2 |phi_1| [rad]."""
    return 2 * abs(np.fft.fft(phi)[1]) / phi.size


def max_amplitude(phi: np.ndarray) -> float:
    """max |phi| of the interpolant, refined by Newton on phi' = 0 [rad]."""
    fine = resample(phi, 8 * phi.size + 1)
    th = 2 * np.pi * np.array([np.argmax(fine), np.argmin(fine)]) / fine.size
    for _ in range(6):
        th = th - evaluate(phi, th, 1) / evaluate(phi, th, 2)
    return float(np.max(np.abs(evaluate(phi, th))))


def discretisation_error(phi: np.ndarray) -> float:
    """Size of the top third of the harmonics relative to max|phi| (error estimate)."""
    ph = np.abs(np.fft.fft(phi)[: (phi.size + 1) // 2]) * 2 / phi.size
    top = ph[-max(1, len(ph) // 3):]
    return float(top.sum() / max(np.max(np.abs(phi)), 1e-300))


# --- Floquet multipliers --------------------------------------------------------------

class Floquet(NamedTuple):
    """Multipliers sorted by modulus (the trivial one removed), the trivial one's
    distance from 1, the essential spectral radius and the unstable count."""

    multipliers: np.ndarray
    trivial_error: float
    essential_radius: float
    n_unstable: int


def _collocation(n: int, h: float):
    """The collocation of one interval of length h in Chebyshev coefficients of degree
    n: the n - 1 Gauss-Legendre points, the maps from coefficients to the value and the
    first two derivatives there, and to the value and slope at both ends."""
    dc = C.chebder(np.eye(n + 1), axis=0)
    d1 = np.vstack([dc, np.zeros((1, n + 1))]) * (2 / h)
    d2 = np.vstack([C.chebder(np.eye(n + 1), 2, axis=0), np.zeros((2, n + 1))]) * (2 / h) ** 2
    xg, _ = legendre.leggauss(n - 1)
    V, V1, V2 = (C.chebvander(xg, n) @ d for d in (np.eye(n + 1), d1, d2))
    ends = C.chebvander(np.array([-1.0, 1.0]), n)
    return xg, V, V1, V2, ends @ np.eye(n + 1), ends @ d1


def monodromy(coefficients, *, P, D, A, tau, period, degree: int = 16, pieces: int = 4):
    """Monodromy matrix of y'' + b(t) y' + q(t) y + w(t)[P y + D y' + A y''](t - tau) = 0.

    ``coefficients(t) -> (q, b, w)`` at times t (arrays), ``period``-periodic. Piecewise Chebyshev
    collocation of ``degree`` on ``pieces`` intervals per delay (see the module doc);
    the state is the Chebyshev coefficients of y on each interval of [-tau, 0].
    Returns the square matrix (pieces (degree + 1)).
    """
    n, m = degree, pieces
    h = tau / m
    xg, V, V1, V2, E0, E1 = _collocation(n, h)
    cont_new = np.vstack([E0[0], E1[0]])  # value and slope at the left end
    cont_old = np.vstack([E0[1], E1[1]])  # ... equal those of the previous interval's right end
    n_pieces = int(np.ceil(period / h - 1e-9))
    dim = m * (n + 1)
    coef = [np.eye(dim)[j * (n + 1):(j + 1) * (n + 1)] for j in range(m)]  # history pieces
    times = (np.arange(n_pieces)[:, None] + (xg[None, :] + 1) / 2) * h
    qs, bs, ws = (np.broadcast_to(x, times.size).reshape(times.shape)
                  for x in coefficients(times.ravel()))
    for i in range(n_pieces):
        L = np.vstack([cont_new, V2 + bs[i][:, None] * V1 + qs[i][:, None] * V])
        rhs_delay = -ws[i][:, None] * (P * V + D * V1 + A * V2)
        R = np.vstack([cont_old @ coef[-1], rhs_delay @ coef[-m]])
        coef.append(np.linalg.solve(L, R))
    # The segment [T - tau, T], re-expanded on each interval from Chebyshev-Lobatto values.
    xl = np.cos(np.pi * np.arange(n, -1, -1) / n)
    Vl_inv = np.linalg.inv(C.chebvander(xl, n))
    rows = []
    for j in range(m):
        t = period - tau + j * h + h * (xl + 1) / 2
        i = np.clip(np.floor(t / h + 1e-12).astype(int), -m, n_pieces - 1)
        x = 2 * (t - i * h) / h - 1
        vals = np.stack([C.chebvander(x[r], n)[0] @ coef[i[r] + m] for r in range(n + 1)])
        rows.append(Vl_inv @ vals)
    return np.vstack(rows)


def floquet(phi: np.ndarray, omega: float, mdl: System, *, degree: int = 16,
            pieces: int = 4) -> Floquet:
    """Floquet multipliers of the orbit (samples ``phi``, frequency ``omega``)."""
    kw = _harmonics(phi.size) * omega
    cmult = np.exp(-1j * kw * mdl.tau) * (mdl.P + 1j * mdl.D * kw - mdl.A * kw**2)
    ph = np.fft.fft(phi) / phi.size

    def coefficients(t):
        """q, b, w of the variational equation at times t (one trigonometric basis for
        phi, phi' and the delayed control argument)."""
        E = np.exp(1j * omega * np.outer(t, _harmonics(phi.size)))
        x, dx, c = ((E @ (mult * ph)).real for mult in (1.0, 1j * kw, cmult))
        f_phi, f_dphi, f_u = mdl.partials(x, dx, _u(c, mdl.s))
        return -f_phi, -f_dphi, -f_u * _du(c, mdl.s)

    T = 2 * np.pi / omega
    mu = np.linalg.eigvals(monodromy(coefficients, P=mdl.P, D=mdl.D, A=mdl.A, tau=mdl.tau,
                                     period=T, degree=degree, pieces=pieces))
    rest, err = _nontrivial(mu)
    grid = np.linspace(0, T, 512, endpoint=False)
    with np.errstate(divide="ignore"):
        w = coefficients(grid)[2]
        r_ess = float(np.exp(T / mdl.tau * np.mean(np.log(np.abs(mdl.A) * np.abs(w)))))
    n_unstable = int(np.sum(np.abs(rest) > 1 + STABILITY_TOL))
    return Floquet(rest, err, r_ess, n_unstable)


def _nontrivial(mu: np.ndarray) -> tuple[np.ndarray, float]:
    """The multipliers without the trivial one (the nearest to 1), sorted by modulus, a
    conjugate pair with Im > 0 first (the modulus rounded so that the two of a pair tie:
    an order that rounding cannot swap); and the trivial one's distance from 1."""
    trivial = int(np.argmin(np.abs(mu - 1)))
    rest = np.delete(mu, trivial)
    return rest[np.lexsort((-rest.imag, -np.round(np.abs(rest), 10)))], \
        float(abs(mu[trivial] - 1))


# --- continuation ---------------------------------------------------------------------

class Point(NamedTuple):
    """One converged orbit: samples, omega [rad/s], parameter value."""

    phi: np.ndarray
    omega: float
    p: float


class Branch(NamedTuple):
    """A branch of periodic orbits; arrays over its points (see :func:`continue_orbits`)."""

    parameter: str
    p: np.ndarray  # continuation parameter (tau [s], Ka [N m s^2/rad] or alpha [N m])
    period: np.ndarray  # [s]
    amplitude: np.ndarray  # max |phi| [rad]
    amplitude_h1: np.ndarray  # first-harmonic amplitude [rad]
    multipliers: np.ndarray  # (points, N_LEADING) complex, the trivial one removed
    n_unstable: np.ndarray
    stable: np.ndarray
    trivial_error: np.ndarray  # |mu_trivial - 1|
    essential_radius: np.ndarray
    residual: np.ndarray  # max |R| [1/s^2]
    discretisation_error: np.ndarray
    samples: np.ndarray  # N used per point
    folds: np.ndarray  # (n_folds, 2): parameter and amplitude at each fold of cycles
    status: int
    points: list
    hopf: tuple[float, float]  # the start: Hopf parameter value p0 and kappa

    @property
    def tau(self) -> np.ndarray:
        return self.p

    @property
    def amplitude_normal_form(self) -> np.ndarray:
        """sqrt(kappa (p - p0)) at the branch's points (NaN on the wrong side) [rad]."""
        p0, kappa = self.hopf
        with np.errstate(invalid="ignore"):
            return np.sqrt(kappa * (self.p - p0))


class _Scale(NamedTuple):
    phi: float
    omega: float
    p: float


def _residual(phi, omega, ms):
    """The collocation residual of the system's kind: the scalar equation's fast path
    (:class:`System`) or the matrix route of any m (:class:`JointSystem`, m = 1 too)."""
    return residual(phi, omega, ms) if isinstance(ms, System) else \
        joint_residual(phi, omega, ms)


def _jacobian(phi, omega, ms):
    return jacobian(phi, omega, ms) if isinstance(ms, System) else \
        joint_jacobian(phi, omega, ms)


def _resample(phi, n, m):
    return resample(phi, n) if m == 1 else joint_resample(phi, n, m)


def _error(phi, m):
    return discretisation_error(phi) if m == 1 else joint_discretisation_error(phi, m)


def _first(phi, m):
    """The samples of the first joint (whose amplitude and phase the branch follows)."""
    return phi if m == 1 else phi.reshape(m, -1)[0]


def _pack(pt: Point, sc: _Scale) -> np.ndarray:
    return np.concatenate([pt.phi / (sc.phi * np.sqrt(pt.phi.size)),
                           [pt.omega / sc.omega, pt.p / sc.p]])


def _system(pt: Point, build, sc: _Scale):
    """Residual (N) + phase (1) and their Jacobian (N + 1, N + 2) in scaled unknowns."""
    n = pt.phi.size
    m = build(pt.p)
    R = _residual(pt.phi, pt.omega, m)
    Jp = _jacobian(pt.phi, pt.omega, m)
    dw = 1e-6 * pt.omega
    Jw = (_residual(pt.phi, pt.omega + dw, m) - _residual(pt.phi, pt.omega - dw, m)) / (2 * dw)
    dp = 1e-6 * max(abs(pt.p), 1e-3)
    Jq = (_residual(pt.phi, pt.omega, build(pt.p + dp))
          - _residual(pt.phi, pt.omega, build(pt.p - dp))) / (2 * dp)
    N = n // m.joints  # the phase condition is the first joint's
    sin = np.concatenate([np.sin(2 * np.pi * np.arange(N) / N), np.zeros(n - N)])
    F = np.append(R, pt.phi @ sin)
    J = np.zeros((n + 1, n + 2))
    J[:n, :n], J[:n, n], J[:n, n + 1] = Jp, Jw, Jq
    J[n, :n] = sin
    J = J * np.concatenate([np.full(n, sc.phi * np.sqrt(n)), [sc.omega, sc.p]])[None, :]
    return F, J


def _unpack(z: np.ndarray, n: int, sc: _Scale) -> Point:
    return Point(z[:n] * sc.phi * np.sqrt(n), float(z[n] * sc.omega), float(z[n + 1] * sc.p))


def _newton(pt: Point, build, sc: _Scale, extra, max_iter: int = 10):
    """Solve R = 0, phase = 0 and extra(z) = (value, gradient) = 0 from ``pt``.

    Returns (point, iterations) or (None, max_iter) on failure."""
    n = pt.phi.size
    z = _pack(pt, sc)
    for it in range(1, max_iter + 1):
        F, J = _system(_unpack(z, n, sc), build, sc)
        e, grad = extra(z)
        try:
            dz = np.linalg.solve(np.vstack([J, grad]), -np.append(F, e))
        except np.linalg.LinAlgError:  # a singular step (extreme scales): a failure
            return None, it
        z = z + dz
        if not np.all(np.isfinite(z)):
            return None, it
        if np.max(np.abs(dz)) < NEWTON_TOL:
            new = _unpack(z, n, sc)
            if np.max(np.abs(_residual(new.phi, new.omega, build(new.p)))) < RESIDUAL_TOL:
                return new, it
            return None, it
    return None, max_iter


def correct(point: Point, build, samples: int | None = None) -> Point | None:
    """The orbit at the fixed parameter value ``point.p`` by Newton from ``point``,
    resampled to ``samples`` phases first (None if Newton fails)."""
    m = build(point.p).joints
    n = (samples or point.phi.size // m) | 1
    guess = Point(_resample(point.phi, n, m), point.omega, point.p)
    sc = _Scale(float(np.max(np.abs(guess.phi))), point.omega, abs(point.p))
    fixed = np.eye(m * n + 2)[-1]
    return _newton(guess, build, sc, lambda z: (z[-1] - point.p / sc.p, fixed))[0]


def history(point: Point, scale: float = 1.0):
    """t -> (phi, phi', phi'')(t) of the orbit times ``scale``: a start on (or beside) it
    for :func:`balancecli.dde.simulate`."""
    def f(t):
        th = point.omega * np.asarray(t, dtype=float)
        return tuple(scale * point.omega**d * evaluate(point.phi, np.atleast_1d(th), d)
                     .reshape(np.shape(th)) for d in range(3))
    return f


def _tangent(pt: Point, build, sc: _Scale, previous: np.ndarray | None = None) -> np.ndarray:
    """Unit null vector of the (N + 1) x (N + 2) Jacobian, oriented along ``previous``."""
    from scipy import linalg

    _, J = _system(pt, build, sc)
    if previous is None:
        return linalg.svd(J)[2][-1]
    # [J; previous] t = (0, 1): the null direction with a positive component along previous
    t = np.linalg.solve(np.vstack([J, previous]), np.eye(J.shape[1])[-1])
    return t / np.linalg.norm(t)


def continue_orbits(build, *, p0: float, omega0: float, kappa: float, p_range, amplitude_max,
                    parameter: str = "tau", points: int = 50, samples: int = 33,
                    floquet_degree: int = 16, floquet_pieces: int = 4,
                    max_points: int | None = None, mode=None) -> Branch:
    """The branch of periodic orbits born at a Hopf point, by pseudo-arclength continuation.

    ``build(p)`` -> :class:`System` at parameter value p; the Hopf point is at p0 with
    frequency omega0 and normal-form coefficient kappa (max|phi|^2 ~ kappa (p - p0)),
    which gives the first guess only. The branch is followed while p stays in
    ``p_range`` and max|phi| below ``amplitude_max``; the step is chosen so that about
    ``points`` points cover that box, halved on Newton failure and grown after easy
    steps. Folds of cycles (the parameter turning back, where a multiplier passes +1)
    are located where dp/ds changes sign. A model of several joints gives the critical
    ``mode`` q (q_1 = 1): the first guess is r0 Re(q e^{i theta}), and the amplitude and
    phase are those of the first joint (kappa is its).
    """
    lo, hi = p_range
    q = np.ones(1) if mode is None else np.asarray(mode, dtype=complex)
    m = q.size
    sc = _Scale(amplitude_max, omega0, hi - lo)
    n = samples | 1
    ds_max = 1.5 / points
    ds_min = ds_max / 256
    max_points = max_points or 4 * points

    # First point: first-harmonic amplitude fixed at r0 (the normal form guesses p).
    r0 = 0.25 * ds_max * amplitude_max
    cos = np.cos(2 * np.pi * np.arange(n) / n)
    grad = np.zeros(m * n + 2)
    grad[:n] = 2 * cos / n * sc.phi * np.sqrt(m * n)
    p_guess = p0 + r0**2 / kappa if np.isfinite(kappa) and kappa else p0  # degenerate: p0
    guess = r0 * cos if m == 1 else (r0 * q[:, None] * np.exp(
        2j * np.pi * np.arange(n) / n)).real.ravel()
    pt, _ = _newton(Point(guess, omega0, p_guess), build, sc,
                    lambda z: (grad @ z - r0, grad))
    if pt is None:
        return _assemble(parameter, [], [], NOT_CONVERGED, floquet_degree, floquet_pieces,
                         build, (p0, kappa))
    tan = _tangent(pt, build, sc)
    if tan[:n] @ cos < 0:  # away from zero amplitude: the cosine component grows
        tan = -tan
    accepted, slopes = [pt], [tan[-1]]
    ds, status = ds_max / 4, COMPLETE
    while len(accepted) < max_points:
        z1 = _pack(accepted[-1], sc)
        new, iters = _newton(_unpack(z1 + ds * tan, m * n, sc), build, sc,
                             lambda z, z1=z1, t1=tan, ds=ds: (t1 @ (z - z1) - ds, t1))
        if new is None:
            ds /= 2
            if ds < ds_min:
                status = NOT_CONVERGED
                break
            continue
        if _error(new.phi, m) > DISCRETISATION_TOL and n < MAX_SAMPLES:
            # Refine: resample the last point and its tangent and redo the step.
            n = 2 * n + 1
            old = correct(accepted[-1], build, n)
            if old is None:
                status = NOT_CONVERGED
                break
            accepted[-1] = old
            tan = _tangent(old, build, sc, _resample_packed(tan, n, m))
            continue
        accepted.append(new)
        tan = _tangent(new, build, sc, tan)
        slopes.append(tan[-1])
        if iters <= 3:
            ds = min(1.5 * ds, ds_max)
        elif iters >= 6:
            ds = max(ds / 1.5, ds_min)
        amp = max_amplitude(_first(new.phi, m))
        if not lo <= new.p <= hi or amp > amplitude_max:
            break
        if amp < 0.5 * r0:
            status = RETURNED
            break
        if new.omega * PERIOD_LIMIT < omega0:
            status = LONG_PERIOD
            break
    return _assemble(parameter, accepted, slopes, status, floquet_degree, floquet_pieces,
                     build, (p0, kappa))


def _resample_packed(z: np.ndarray, n: int, m: int = 1) -> np.ndarray:
    """A packed vector (samples scaled by 1/sqrt(N), omega, p) carried to n samples
    (per joint)."""
    size = z.size - 2
    return np.concatenate([_resample(z[:size], n, m) * np.sqrt(size / (m * n)), z[size:]])


def _assemble(parameter, accepted, slopes, status, degree, pieces, build, hopf) -> Branch:
    k = len(accepted)
    mult = np.full((k, N_LEADING), np.nan + 0j)
    n_unst = np.zeros(k, dtype=np.int32)
    triv = np.full(k, np.nan)
    ress = np.full(k, np.nan)
    first = build(accepted[0].p) if accepted else None
    m = first.joints if first is not None else 1
    flo = floquet if first is None or isinstance(first, System) else joint_floquet
    for i, pt in enumerate(accepted):
        fl = flo(pt.phi, pt.omega, build(pt.p), degree=degree, pieces=pieces)
        j = min(N_LEADING, fl.multipliers.size)
        mult[i, :j] = fl.multipliers[:j]
        n_unst[i], triv[i], ress[i] = fl.n_unstable, fl.trivial_error, fl.essential_radius
    p = np.array([pt.p for pt in accepted])
    amp = np.array([max_amplitude(_first(pt.phi, m)) for pt in accepted])
    s = np.sign(slopes)
    folds = [_fold(p, amp, i) for i in np.nonzero(s[:-1] * s[1:] < 0)[0]]
    return Branch(
        parameter=parameter, p=p,
        period=np.array([2 * np.pi / pt.omega for pt in accepted]),
        amplitude=amp,
        amplitude_h1=np.array([first_harmonic(_first(pt.phi, m)) for pt in accepted]),
        multipliers=mult, n_unstable=n_unst, stable=n_unst == 0, trivial_error=triv,
        essential_radius=ress,
        residual=np.array([np.max(np.abs(_residual(pt.phi, pt.omega, build(pt.p))))
                           for pt in accepted]),
        discretisation_error=np.array([_error(pt.phi, m) for pt in accepted]),
        samples=np.array([pt.phi.size // m for pt in accepted]),
        folds=np.array(folds).reshape(-1, 2), status=status, points=accepted,
        hopf=(float(hopf[0]), float(hopf[1])))


def _fold(p, amp, i):
    """(p, amplitude) at the fold between points i and i + 1: the vertex of the parabola
    p(amplitude) through the three points around it (amplitude is monotone there)."""
    j = min(max(i, 1), len(p) - 2)
    if len(p) < 3:
        return float(p[i]), float(amp[i])
    c = np.polyfit(amp[j - 1:j + 2], p[j - 1:j + 2], 2)
    a_v = -c[1] / (2 * c[0])
    return float(np.polyval(c, a_v)), float(a_v)


# --- models of several joints -------------------------------------------------------
#
# The orbit of m joints is carried as one flat vector, joint by joint (the N samples of
# theta_1, then those of theta_2, ...), so that the continuation above works on it as
# on one joint: the phase condition and the first-harmonic amplitude are those of
# theta_1 (the first N entries), and the residual, its Jacobian, the resampling, the
# error estimate and the Floquet multipliers below act on the m components.

class JointSystem(NamedTuple):
    """One parameter point of a model of several joints: the gains P, D, A per unit of
    its mass matrix (m x m), the delay tau [s], the right-hand side ``f(theta, theta',
    c) -> theta''`` (joints last, c = (P theta + D theta' + A theta'')(t - tau)) and its
    partial derivatives ``partials`` (each (..., m, m))."""

    P: np.ndarray
    D: np.ndarray
    A: np.ndarray
    tau: float
    f: Callable
    partials: Callable

    @property
    def joints(self) -> int:
        return int(self.P.shape[0])


COMPLEX_STEP = 1e-20


def joint_system(model, v) -> JointSystem:
    """The :class:`JointSystem` of a model of several joints at scalar parameters ``v``:
    its :meth:`linear` gains and :meth:`joint_rhs`, the partials by the complex step
    (the right-hand side is analytic and real on the reals: exact to rounding)."""
    lin = model.linear(v)
    f = model.joint_rhs(v)
    m = model.joints

    def partials(theta, dtheta, c):
        args = [np.asarray(x, dtype=complex) for x in (theta, dtheta, c)]
        out = []
        for i in range(3):
            cols = []
            for k in range(m):
                moved = [x.copy() for x in args]
                moved[i][..., k] += 1j * COMPLEX_STEP
                cols.append(f(*moved).imag / COMPLEX_STEP)
            out.append(np.stack(cols, -1))
        return tuple(out)
    P, D, A = (np.asarray(x, dtype=float) for x in lin[2:5])
    return JointSystem(P, D, A, float(lin.tau), f, partials)


def _columns(phi: np.ndarray, m: int) -> np.ndarray:
    """The flat orbit (joint by joint) as samples x joints."""
    return phi.reshape(m, -1).T


def _joint_operators(X: np.ndarray, omega: float, ms: JointSystem):
    """theta', theta'' and c(t - tau) at the sample phases, and the multiplier of the
    delayed control argument on each harmonic (N, m, m)."""
    kw = _harmonics(X.shape[0]) * omega
    mult = np.exp(-1j * kw * ms.tau)[:, None, None] * (
        ms.P + 1j * kw[:, None, None] * ms.D - (kw**2)[:, None, None] * ms.A)
    Xh = np.fft.fft(X, axis=0)
    d1 = np.fft.ifft(1j * kw[:, None] * Xh, axis=0).real
    d2 = np.fft.ifft(-(kw**2)[:, None] * Xh, axis=0).real
    c = np.fft.ifft(np.einsum("kab,kb->ka", mult, Xh), axis=0).real
    return d1, d2, c, mult


def joint_residual(phi: np.ndarray, omega: float, ms: JointSystem) -> np.ndarray:
    """R = theta'' - f(theta, theta', c(t - tau)) at the sample phases (flat) [1/s^2]."""
    X = _columns(phi, ms.joints)
    d1, d2, c, _ = _joint_operators(X, omega, ms)
    return (d2 - ms.f(X, d1, c)).T.ravel()


def joint_jacobian(phi: np.ndarray, omega: float, ms: JointSystem) -> np.ndarray:
    """dR/dphi (N m x N m, the flat order), exact: theta'' acts by the circulant of
    -k^2 omega^2 on each joint, and f couples the joints through its partials, the
    delayed argument through the circulants of the multiplier's entries."""
    m = ms.joints
    X = _columns(phi, m)
    N = X.shape[0]
    kw = _harmonics(N) * omega
    d1, _, c, mult = _joint_operators(X, omega, ms)
    f_theta, f_dtheta, f_c = ms.partials(X, d1, c)
    C1, C2 = _circulant(1j * kw), _circulant(-kw**2 + 0j)
    delayed = np.stack([np.stack([_circulant(mult[:, a, b]) for b in range(m)], -1)
                        for a in range(m)], -2)  # (N, N, m, m)
    eye = np.eye(m)
    J = (np.einsum("jl,ab->ajbl", C2, eye) - np.einsum("jab,jl->ajbl", f_dtheta, C1)
         - np.einsum("jab,jl->ajbl", f_theta, np.eye(N))
         - np.einsum("jac,jlcb->ajbl", f_c, delayed))
    return J.reshape(m * N, m * N)


def joint_resample(phi: np.ndarray, n: int, m: int) -> np.ndarray:
    """Each joint's interpolant at n phases (flat)."""
    return np.concatenate([resample(x, n) for x in phi.reshape(m, -1)])


def joint_discretisation_error(phi: np.ndarray, m: int) -> float:
    return max(discretisation_error(x) for x in phi.reshape(m, -1))


def joint_monodromy(coefficients, *, P, D, A, tau, period, degree: int = 16,
                    pieces: int = 4):
    """:func:`monodromy` for y'' + B(t) y' + Q(t) y + W(t)[P y + D y' + A y''](t - tau)
    = 0 with y of m components: ``coefficients(t) -> (Q, B, W)`` (each (len(t), m, m)),
    P, D, A (m, m). The state is the Chebyshev coefficients of every component on each
    interval of [-tau, 0] (interval, then component, then degree)."""
    n, k = degree, pieces
    m = P.shape[0]
    h = tau / k
    xg, V, V1, V2, E0, E1 = _collocation(n, h)
    eye = np.eye(m)
    cont_new = np.kron(eye, np.vstack([E0[0], E1[0]]))
    cont_old = np.kron(eye, np.vstack([E0[1], E1[1]]))
    n_pieces = int(np.ceil(period / h - 1e-9))
    size = m * (n + 1)
    coef = [np.eye(k * size)[j * size:(j + 1) * size] for j in range(k)]
    times = (np.arange(n_pieces)[:, None] + (xg[None, :] + 1) / 2) * h
    Qs, Bs, Ws = (np.reshape(x, times.shape + (m, m)) for x in coefficients(times.ravel()))
    delay_ops = [np.einsum("cb,gk->cgbk", G, W_) for G, W_ in ((P, V), (D, V1), (A, V2))]
    delay_op = sum(delay_ops)  # (c, g, b, k): [P y + D y' + A y'']_c at point g
    for i in range(n_pieces):
        L = (np.einsum("ab,gk->agbk", eye, V2) + np.einsum("gab,gk->agbk", Bs[i], V1)
             + np.einsum("gab,gk->agbk", Qs[i], V)).reshape(m * (n - 1), size)
        Rd = -np.einsum("gac,cgbk->agbk", Ws[i], delay_op).reshape(m * (n - 1), size)
        coef.append(np.linalg.solve(np.vstack([cont_new, L]),
                                    np.vstack([cont_old @ coef[-1], Rd @ coef[-k]])))
    xl = np.cos(np.pi * np.arange(n, -1, -1) / n)
    Vl_inv = np.linalg.inv(C.chebvander(xl, n))
    rows = []
    for j in range(k):
        t = period - tau + j * h + h * (xl + 1) / 2
        i = np.clip(np.floor(t / h + 1e-12).astype(int), -k, n_pieces - 1)
        x = 2 * (t - i * h) / h - 1
        for b in range(m):
            block = slice(b * (n + 1), (b + 1) * (n + 1))
            vals = np.stack([C.chebvander(x[r], n)[0] @ coef[i[r] + k][block]
                             for r in range(n + 1)])
            rows.append(Vl_inv @ vals)
    return np.vstack(rows)


def joint_floquet(phi: np.ndarray, omega: float, ms: JointSystem, *, degree: int = 16,
                  pieces: int = 4) -> Floquet:
    """:func:`floquet` for an orbit of several joints (flat samples ``phi``). The
    essential radius is estimated by exp((1/tau) int_0^T ln rho(W(t) A) dt), the scalar
    formula with the spectral radius of the neutral coupling."""
    m = ms.joints
    X = _columns(phi, m)
    kw = _harmonics(X.shape[0]) * omega
    _, _, _, mult = _joint_operators(X, omega, ms)
    Xh = np.fft.fft(X, axis=0) / X.shape[0]
    Ch = np.einsum("kab,kb->ka", mult, Xh)

    def coefficients(t):
        E = np.exp(1j * omega * np.outer(t, _harmonics(X.shape[0])))
        x, dx, c = ((E @ H).real for H in (Xh, 1j * kw[:, None] * Xh, Ch))
        f_theta, f_dtheta, f_c = ms.partials(x, dx, c)
        return -f_theta, -f_dtheta, -f_c

    T = 2 * np.pi / omega
    mu = np.linalg.eigvals(joint_monodromy(coefficients, P=ms.P, D=ms.D, A=ms.A,
                                           tau=ms.tau, period=T, degree=degree,
                                           pieces=pieces))
    rest, err = _nontrivial(mu)
    W = coefficients(np.linspace(0, T, 256, endpoint=False))[2]
    with np.errstate(divide="ignore"):
        rho = np.abs(np.linalg.eigvals(W @ ms.A)).max(axis=-1)
        r_ess = float(np.exp(T / ms.tau * np.mean(np.log(rho))))
    return Floquet(rest, err, r_ess, int(np.sum(np.abs(rest) > 1 + STABILITY_TOL)))
