"""Every analysis for any model: the numerics, called through the model contract.

A model (:class:`balancecli.models.base.Model`) says how its parameters map onto the
linear class and what its right-hand side is; these functions do the rest, generically:
the certified spectrum (:func:`rightmost_of`), stability switches (:mod:`.crossings`), the
first Hopf point and its normal form (:mod:`.normal_form`), periodic branches
(:mod:`.orbits`); time histories are :func:`.integrate.simulate`. Where a model has closed forms
(``hopf_closed_form``) they are its fast path; the generic route is always available and
the tests compare the two.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .bifurcation import normal_form, orbits
from .bifurcation.normal_form import HopfPoint
from .spectrum import crossings, matrix_roots, roots

Values = Mapping[str, Any]


def linear(model, v: Values):
    """The linear coefficients (a, b, P, D, A, tau) broadcast to one shape."""
    return tuple(np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in model.linear(v))))


def rightmost_of(scaled) -> tuple[roots.Spectrum, np.ndarray, tuple]:
    """:func:`.roots.rightmost` at scaled coefficients (``alpha, beta, p, d, ka, tau`` fields, e.g.
    :class:`balancecli.models.Scaled`): the spectrum (flat), the delays (flat) to turn
    scaled exponents into physical ones, and the shape of the points. Matrices
    (..., m, m) with delays (...) (a model of m > 1 joints) go to the engine of the
    matrix equation, :func:`balancecli.numerics.spectrum.matrix_roots.rightmost`."""
    args = (scaled.alpha, scaled.beta, scaled.p, scaled.d, scaled.ka)
    if np.ndim(scaled.alpha) > np.ndim(scaled.tau):
        return matrix_roots.rightmost(*args), np.ravel(scaled.tau), np.shape(scaled.tau)
    return roots.rightmost(*args), np.ravel(scaled.tau), np.shape(scaled.alpha)


TAU_SCAN = 10.0
"""s: the delays in which the first Hopf point of a model of several joints is sought."""


def _hopf_joints(model, v: Values, tau_c=None, omega_c=None) -> HopfPoint:
    """The first Hopf point of a model of several joints, point by point (arrays of
    parameters broadcast): the first crossing of det Delta (or the given critical point)
    and the matrix normal form of the model's cubic part
    (:func:`.normal_form.hopf_matrix`), split into its geometric part (linear
    actuators) and the rest."""
    shape = np.broadcast_shapes(*(np.shape(x) for x in v.values()),
                                np.shape(tau_c if tau_c is not None else 0.0))
    out = []
    for idx in np.ndindex(shape):
        vi = {k: float(np.broadcast_to(x, shape)[idx]) for k, x in v.items()}
        a, b, P, D, A, _ = model.linear(vi)
        if tau_c is None:
            tc, wc, status = matrix_roots.critical_delay(*matrices(model, vi), TAU_SCAN)
        else:
            tc, wc = (float(np.broadcast_to(x, shape)[idx]) for x in (tau_c, omega_c))
            status = crossings.OK if np.isfinite(tc) else crossings.NO_CROSSING
        if status != crossings.OK:
            nan = np.array(np.nan)
            out.append(HopfPoint(nan, nan, nan + 0j, nan, nan + 0j, nan + 0j, nan,
                                 np.array(status, dtype=np.int8),
                                 np.full(model.joints, np.nan + 0j)))
            continue
        out.append(normal_form.hopf_matrix(
            a=a, b=b, P=P, D=D, A=A, tau_c=np.array(tc), omega_c=np.array(wc),
            cubic=model.cubic(vi), cubic_geometric=model.cubic(vi, saturated=False),
            status=np.array(status, dtype=np.int8)))
    return HopfPoint(*(np.reshape(np.stack([np.asarray(getattr(h, f)) for h in out]),
                                  shape + np.shape(getattr(out[0], f)))
                       for f in HopfPoint._fields))


def extreme_scales() -> np.errstate:
    """numpy's floating-point warnings a Hopf point ignores: at gains or inertias of 1e150
    and beyond the cubic part, Lambda or gamma overflow (inf, NaN) and the point is
    flagged DEGENERATE, not computable (:func:`.normal_form._normal_form`); the flag says
    it, the warning would say it again, and to the Python API's user only."""
    return np.errstate(over="ignore", invalid="ignore", divide="ignore")


def hopf_generic(model, v: Values, tau_c=None, omega_c=None) -> HopfPoint:
    """The first Hopf point by the generic route: the crossing of the linear class (or the
    given critical point, e.g. from root tracking) and the numerical normal form of the
    model's own cubic part (:meth:`Model.cubic`), split into its geometric part (the
    model without saturation) and the rest."""
    with extreme_scales():
        if not model.scalar:
            return _hopf_joints(model, v, tau_c, omega_c)
        return _hopf_generic(model, v, tau_c, omega_c)


def _hopf_generic(model, v: Values, tau_c, omega_c) -> HopfPoint:
    a, b, P, D, A, _ = linear(model, v)
    if tau_c is None:
        tau_c, omega_c, status = crossings.first_crossing(a, b, P, D, A)
    else:
        tau_c, omega_c = np.broadcast_arrays(np.asarray(tau_c, dtype=float),
                                             np.asarray(omega_c, dtype=float))
        status = np.where(np.isfinite(tau_c), crossings.OK, crossings.NO_CROSSING)
    # every parameter's shape, also of those the linearisation does not see (a limit)
    shape = np.broadcast_shapes(np.shape(tau_c), *(np.shape(x) for x in v.values()))
    a, b, P, D, A, tau_c, omega_c, status = (np.array(np.broadcast_to(x, shape)) for x in (
        a, b, P, D, A, tau_c, omega_c, status))
    vv = {k: np.broadcast_to(np.asarray(x, dtype=float), shape)[..., None]
          for k, x in v.items()}
    geometric = {**vv, model.saturation_name: np.full(shape + (1,), np.inf)}
    return normal_form.hopf_numeric(a=a, b=b, P=P, D=D, A=A, tau_c=tau_c, omega_c=omega_c,
                                    cubic=model.cubic(vv),
                                    cubic_geometric=model.cubic(geometric), status=status)


def hopf(model, v: Values) -> HopfPoint:
    """The first Hopf point of ``model`` at ``v``: closed forms where the model has them,
    else the generic route."""
    with extreme_scales():
        closed = model.hopf_closed_form(v)
    return closed if closed is not None else hopf_generic(model, v)
    # (a model of several joints: the crossings of det Delta, then the matrix normal form)


def matrices(model, v: Values) -> tuple[Any, Any, Any, Any, Any, Any]:
    """(M, B, S, Kp, Kd, Ka) of M lambda^2 + B lambda + S + (Kp + Kd lambda + Ka
    lambda^2) e^{-lambda tau} for a model of several joints, per unit of its mass
    matrix (M = I, S = -a)."""
    a, b, P, D, A, _ = model.linear(v)
    return np.eye(model.joints), b, -a, P, D, A


def frequency_scale(model, v: Values) -> float:
    """The frequency scale [rad/s] in whose units the crossings of a model of several
    joints are found (:func:`.matrix_roots._frequency_scale`), the largest over the
    points of ``v`` (arrays: a whole sweep at once); OverflowError where its square is
    beyond the floats."""
    from .spectrum import matrix_roots

    return matrix_roots._frequency_scale(*matrices(model, v))[0]


def crossing_frequencies(model, v: Values) -> np.ndarray:
    """Every frequency [rad/s] at which a root crosses the imaginary axis for some delay
    (scalar parameters): the closed form of one joint (corrected 2018 eq. 3.10), the
    crossing polynomial of several (:func:`.matrix_roots.crossing_frequencies`)."""
    if not model.scalar:
            return matrix_roots.crossing_frequencies(*matrices(model, v))[0]
    a, b, P, D, A, _ = linear(model, v)
    w = crossings.crossing_frequencies(a, b, P, D, A)
    return w[np.isfinite(w)]


def critical_delays(model, v: Values, tau_max: float) -> crossings.Switches:
    """Every stability switch in the delay up to ``tau_max`` (scalar parameters)."""
    if not model.scalar:
            return matrix_roots.stability_switches(*matrices(model, v), float(tau_max))
    a, b, P, D, A, _ = (float(x) for x in model.linear(v))
    return crossings.stability_switches(a, b, P, D, A, float(tau_max))


def unstable_at_zero_delay(model, v: Values) -> int:
    """Unstable roots as tau -> 0+ (scalar parameters)."""
    if not model.scalar:
            return matrix_roots.unstable_at_zero_delay(*matrices(model, v))
    a, b, P, D, A, _ = (float(x) for x in model.linear(v))
    return crossings.unstable_at_zero_delay(a, b, P, D, A)


def continue_orbits(model, values: Values, *, parameter: str = "tau", p_range,
                    amplitude_max: float, tau: float | None = None,
                    **options) -> orbits.Branch:
    """The orbits born at the first Hopf point of ``model`` at scalar ``values``,
    continued in ``parameter`` (the delay, or any other parameter at the fixed delay
    ``tau``).

    In tau the Hopf point is tau_c; in another parameter p it is the p with
    tau_c(p) = tau (Brent's method) and the normal-form coefficient becomes
    -kappa dtau_c/dp. Returns a branch with status NO_HOPF if there is no Hopf point
    inside ``p_range``.
    """
    if parameter != "tau" and parameter not in model.parameters:
        raise ValueError(f"parameter must be tau or one of {', '.join(model.parameters)} "
                         f"(got {parameter!r})")
    lo, hi = p_range
    if not lo < hi:
        raise ValueError(f"empty parameter range [{lo:g}, {hi:g}]")
    values = {k: float(x) for k, x in values.items()}

    def point(**kw):
        hp = hopf(model, {**values, **kw})
        ok = int(hp.status) in (crossings.OK, crossings.DEGENERATE)
        return (float(hp.tau_c), float(hp.omega_c), float(hp.amplitude_coefficient)) \
            if ok else None

    empty = orbits._assemble(parameter, [], [], orbits.NO_HOPF, 0, 0, None, (np.nan, np.nan))
    if not model.scalar:  # in the delay, from the critical mode (orbits.JointSystem)
        if parameter != "tau":
            raise ValueError(f"{model.name}: orbits are continued in tau only")
        hp = hopf(model, values)
        if int(hp.status) not in (crossings.OK, crossings.DEGENERATE) or \
                not lo <= float(hp.tau_c) <= hi:
            return empty
        return orbits.continue_orbits(
            lambda p: orbits.joint_system(model, {**values, "tau": p}), p0=float(hp.tau_c),
            omega0=float(hp.omega_c), kappa=float(hp.amplitude_coefficient),
            p_range=p_range, amplitude_max=amplitude_max, parameter=parameter,
            mode=hp.mode, **options)
    if parameter == "tau":
        hp = point()
        if hp is None or not lo <= hp[0] <= hi:
            return empty
        p0, omega0, kappa = hp

        def build(p):
            return orbits.system(model, {**values, "tau": p})
    else:
        if tau is None:
            raise ValueError(f"continuation in {parameter} needs the fixed delay tau")

        def gap(x):
            hp = point(**{parameter: x})
            return np.nan if hp is None else hp[0] - tau

        grid = np.linspace(lo, hi, 41)
        g = np.array([gap(x) for x in grid])
        idx = np.nonzero(np.isfinite(g[:-1]) & np.isfinite(g[1:]) & (g[:-1] * g[1:] <= 0))[0]
        if not idx.size:
            return empty
        from scipy import optimize

        p0 = optimize.brentq(gap, grid[idx[0]], grid[idx[0] + 1], xtol=1e-13, rtol=1e-14)
        found = point(**{parameter: p0})
        assert found is not None
        _, omega0, kappa_tau = found
        d = 1e-4 * (hi - lo)
        slope = (gap(p0 + d) - gap(p0 - d)) / (2 * d)
        kappa = -kappa_tau * slope

        def build(p):
            return orbits.system(model, {**values, "tau": tau, parameter: p})
    return orbits.continue_orbits(build, p0=p0, omega0=omega0, kappa=kappa, p_range=p_range,
                                  amplitude_max=amplitude_max, parameter=parameter, **options)
