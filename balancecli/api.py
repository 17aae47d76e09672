"""The notebook API: ``model(name, **params)`` and the single-link shortcuts.

``balancecli.model("stick", l=0.5, tau=0.23, kp=..., ...)`` binds parameters (arrays
broadcast) to a registered model and offers every analysis on it (:class:`BoundModel`).
The functions below it are the API of the single-link model written before there was a
registry: the linear ones in the 2018 physical-time parameters ``a`` [1/s^2], ``b``
[1/s], ``P`` [1/s^2], ``D`` [1/s], ``A`` [1], ``tau`` [s] (Zhang, Stepan & Insperger
2018, eqs. 3.2-3.5), the nonlinear ones in physical parameters; their signatures are
kept.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from . import models as _models
from .models import forms
from .numerics import roots


class SimulationResult(NamedTuple):
    """:meth:`BoundModel.simulate` output: arrays (n_t, *batch) except ``t`` (n_t,) [s];
    ``torque``, the model's control output (N m for the single-link model);
    ``fall_time`` [s] None (scalar input) or NaN where the body did not fall."""

    t: np.ndarray
    phi: np.ndarray
    dphi: np.ndarray
    ddphi: np.ndarray
    torque: np.ndarray
    fall_time: object
    status: np.ndarray


class BoundModel:
    """A registered model with parameters bound: every analysis it supports.

    ``form`` names the parameterisation of ``params``: ``physical`` (the model's own
    names, the default), or the linear-class forms ``zhang2018`` / ``insperger2013``
    (linear analyses only). Arrays broadcast, as in the single-link functions.
    """

    def __init__(self, model: _models.Model, form: str = "physical", **params: Any):
        if form not in model.parameter_forms:
            raise ValueError(f"form must be one of {', '.join(model.parameter_forms)} (got "
                             f"{form!r})")
        names = model.inputs() if form == "physical" else forms.parameters(model, form)
        for key in params:
            if key not in names:
                raise ValueError(f"{model.name}: unknown parameter {key!r} (valid: "
                                 f"{', '.join(names)})")
            stem = model.stem(key)
            if stem != key and stem in params:
                raise ValueError(f"{model.name}: {key} is also set by {stem} (give the matrix "
                                 f"or its entries, not both)")
        self.model, self.form = model, form
        try:
            self.params = model.resolve(params) if form == "physical" else dict(params)
        except (TypeError, ValueError) as exc:  # a matrix that is not one
            bad = next((k for k in params if k in model.matrices), "")
            raise ValueError(f"{model.name}: {bad}: {exc}") from None
        _check(model, self.params, nonlinear=False)

    def __repr__(self) -> str:
        return f"<{self.model.name} model at {self.params}>"

    def _physical(self, job: str | None = None) -> dict[str, Any]:
        if job is not None and job not in self.model.analyses:
            raise ValueError(f"{self.model.name}: {job} does not analyse this model yet (it "
                             f"has: {', '.join(self.model.analyses)})")
        if self.form != "physical":
            raise ValueError("nonlinear analyses need the model's physical parameters "
                             "(form='physical')")
        _check(self.model, self.params, nonlinear=True)
        return self.params

    def _spectrum(self):
        return roots.rightmost_of(forms.to_scaled(self.model, self.form, self.params))

    def rightmost_root(self):
        """The characteristic root of largest real part right of the neutral bound
        (complex [1/s; 1 in the 2013 form], Im >= 0; NaN if none, or |A| >= 1)."""
        sp, tau, shape = self._spectrum()
        return (sp.root / tau).reshape(shape)

    def spectral_abscissa(self):
        """max(Re rightmost_root, neutral_bound); NaN where |A| >= 1."""
        sp, tau, shape = self._spectrum()
        return (sp.spectral_abscissa / tau).reshape(shape)

    def count_unstable(self):
        """Number of characteristic roots with positive real part (-1: undefined)."""
        sp, _, shape = self._spectrum()
        return sp.n_unstable.reshape(shape)

    def status(self):
        """Flag per point: 0 ok, 1 boundary, 2 methods disagree, 3 |A| = 1, 4 |A| > 1."""
        sp, _, shape = self._spectrum()
        return sp.status.reshape(shape)

    def neutral_bound(self):
        """ln|A| / tau: where the chain of neutral roots accumulates (-inf for A = 0)."""
        sc = forms.to_scaled(self.model, self.form, self.params)
        if self.model.joints > 1:  # the chains of the eigenvalues kappa of ka
            rho = np.abs(np.linalg.eigvals(sc.ka)).max(axis=-1)
            return roots.neutral_bound(rho) / sc.tau
        return roots.neutral_bound(sc.ka) / sc.tau

    def critical_delays(self, tau_max: float):
        """Every stability switch in the delay up to ``tau_max`` [s] (scalars)."""
        from .numerics import analyses

        return analyses.critical_delays(self.model, self._physical("tau-crit"), tau_max)

    def hopf(self):
        """The first Hopf point and its normal form (:class:`HopfPoint`)."""
        from .numerics import analyses

        return analyses.hopf(self.model, self._physical("hopf"))

    def hopf_generic(self):
        """The same by the generic route (numerical normal form), closed forms aside."""
        from .numerics import analyses

        return analyses.hopf_generic(self.model, self._physical("hopf"))

    def continue_orbits(self, *, parameter: str = "tau", p_range=(0.1, 0.3), tau=None,
                        amplitude_max: float = 0.12, points: int = 50):
        """The branch of periodic orbits from the first Hopf point (:class:`Branch`)."""
        from .numerics import analyses

        if self.model.joints > 1 and parameter != "tau":
            raise ValueError(f"{self.model.name}: orbits are continued in tau only")
        return analyses.continue_orbits(self.model, self._physical("hopf"), parameter=parameter,
                                        p_range=p_range, tau=tau, amplitude_max=amplitude_max,
                                        points=points)

    def simulate(self, *, phi0=None, t_end, dt=None, deadzone=None, fall_angle=0.5,
                 geometric=True, method="rk4", theta0=None, dtheta0=None):
        """Time history from phi = phi0 on [-tau, 0]; ``dt`` [s] is rounded to divide tau
        (default tau/50); ``deadzone`` = (phi_s, dphi_s, ddphi_s). A model of several
        joints takes ``theta0`` (joints last; a batch along the leading axes) and
        ``dtheta0`` instead and returns
        :class:`balancecli.numerics.integrate_joints.JointSimulation`."""
        v = self._physical("simulate")
        tau = float(v["tau"])
        if tau <= 0 or t_end <= 0:
            raise ValueError("tau and t_end must be positive")
        steps = 50 if dt is None else max(1, round(tau / float(dt)))
        if self.model.joints > 1:
            if theta0 is None and dtheta0 is None:
                raise ValueError(f"{self.model.name}: give theta0 and/or dtheta0 (one value "
                                 f"per joint, joints last)")
            start = np.asarray(theta0 if theta0 is not None else 0 * np.asarray(dtheta0),
                               dtype=float)
            return self.model.simulate(v, t_end=t_end, theta0=start, dtheta0=dtheta0,
                                       fall_angle=fall_angle, steps_per_delay=steps)
        if phi0 is None:
            raise ValueError("simulate needs phi0")
        from .numerics import integrate

        s = integrate.simulate(self.model, v, t_end=t_end, phi0=phi0, geometric=geometric,
                              deadzone=deadzone, fall_angle=fall_angle,
                              steps_per_delay=steps, method=method)
        t = s.t.reshape(s.t.shape[0], -1)[:, 0]
        fall: Any = s.fall_time
        if np.ndim(fall) == 0:
            fall = None if np.isnan(fall) else float(fall)
        out = {k: np.broadcast_to(x, np.shape(s.phi)[1:]) for k, x in v.items()}
        return SimulationResult(t, s.phi, s.dphi, s.ddphi,
                                self.model.control_output(s.torque, out), fall, s.status)


def _check(model: _models.Model, params, nonlinear: bool) -> None:
    """The checks every config goes through (:meth:`Model.violation`), as a ConfigError
    (a ValueError) naming the parameter."""
    from .config import ConfigError

    problem = model.violation(params, nonlinear=nonlinear)
    if problem is not None:
        raise ConfigError(f"{model.name}: {problem[0]}" if problem[0] else model.name,
                          problem[1])


def model(name: str = _models.DEFAULT, form: str = "physical", **params: Any) -> BoundModel:
    """The registered model ``name`` with parameters bound (``balancecli.models()``
    lists the names)."""
    return BoundModel(_models.get(name), form, **params)


# -- the single-link shortcuts (signatures as before the registry) ----------------------

def _linear(a, P, D, A, tau, b):
    return model(form="zhang2018", a=a, b=b, P=P, D=D, A=A, tau=tau)


def neutral_bound(A, tau):
    """ln|A| / tau [1/s]: where the chain of neutral roots accumulates (-inf for A = 0)."""
    return roots.neutral_bound(A) / np.asarray(tau, dtype=float)


def rightmost_root(*, a, P, D, A=0.0, tau, b=0.0):
    """The characteristic root of largest real part right of ``neutral_bound(A, tau)``.

    Complex array [1/s] with Im >= 0; NaN where no root lies right of the bound (then
    the spectral abscissa is the bound), or where |A| >= 1. See
    :func:`spectral_abscissa` and :func:`status` for the rest of the verdict.
    """
    return _linear(a, P, D, A, tau, b).rightmost_root()


def spectral_abscissa(*, a, P, D, A=0.0, tau, b=0.0):
    """max(Re rightmost_root, neutral_bound) [1/s]; NaN where |A| >= 1."""
    return _linear(a, P, D, A, tau, b).spectral_abscissa()


def count_unstable(*, a, P, D, A=0.0, tau, b=0.0):
    """Number of characteristic roots with positive real part (int array).

    -1 where it is not a finite, certain number: |A| >= 1 (infinitely many for |A| > 1)
    or a root on the imaginary axis (status ``boundary``).
    """
    return _linear(a, P, D, A, tau, b).count_unstable()


def status(*, a, P, D, A=0.0, tau, b=0.0):
    """Status flag per point: 0 ok, 1 boundary, 2 methods disagree, 3 |A| = 1, 4 |A| > 1."""
    return _linear(a, P, D, A, tau, b).status()


def critical_delays(*, a, P, D, A=0.0, b=0.0, tau_max):
    """Every stability switch in the delay up to ``tau_max`` [s] for fixed gains.

    Scalars in the 2018 parameters. Returns :class:`balancecli.numerics.crossings.Switches`:
    the crossing delays ``tau`` [s], frequencies ``omega`` [rad/s], the ``direction``
    (+1: a pair crosses to the right as tau grows) and ``n_unstable`` just after each
    switch (corrected 2018 eqs. 3.8-3.16, with damping).
    """
    from .numerics import crossings

    return crossings.stability_switches(float(a), float(b), float(P), float(D), float(A),
                                        float(tau_max))


def hopf(*, J, mgl, k_t, b_t=0.0, Kp, Kd, Ka, alpha):
    """The first Hopf point of the saturated PDA model and its normal form.

    Physical parameters (J [kg m^2], mgl [N m], k_t [N m/rad], b_t [N m s/rad], Kp, Kd,
    Ka, alpha [N m]), arrays broadcast. Returns :class:`balancecli.numerics.normal_form.
    HopfPoint` with ``tau_c`` [s], ``omega_c`` [rad/s], ``gamma`` (complex d lambda/d tau
    [1/s^2]), ``re_gamma_scaled``, ``re_delta_g``, ``re_delta_s``, ``re_delta`` (2018
    table 2 convention), ``sense`` and ``amplitude_coefficient`` kappa [rad^2/s]:
    max|phi| ~ sqrt(kappa (tau - tau_c)).
    """
    return model(J=J, mgl=mgl, k_t=k_t, b_t=b_t, Kp=Kp, Kd=Kd, Ka=Ka, alpha=alpha).hopf()


def simulate(*, J, mgl, k_t, b_t=0.0, Kp, Kd, Ka=0.0, tau, alpha=np.inf, phi0, t_end,
             dt=None, deadzone=None, fall_angle=0.5, geometric=True, method="rk4"):
    """Time history of the saturated (or dead-zone) PDA model from phi = phi0 on [-tau, 0].

    Physical parameters; array-valued ``phi0`` or gains run a batch (all with the one
    delay ``tau``). ``dt`` [s] is rounded so that it divides tau (default tau/50).
    ``deadzone`` = (phi_s, dphi_s, ddphi_s). See :mod:`balancecli.numerics.integrate`.
    """
    return model(J=J, mgl=mgl, k_t=k_t, b_t=b_t, Kp=Kp, Kd=Kd, Ka=Ka, tau=tau,
                 alpha=alpha).simulate(phi0=phi0, t_end=t_end, dt=dt, deadzone=deadzone,
                                       fall_angle=fall_angle, geometric=geometric,
                                       method=method)


def continue_orbits(*, J, mgl, k_t, b_t=0.0, Kp, Kd, Ka, alpha, parameter="tau",
                    p_range=(0.1, 0.3), tau=None, amplitude_max=0.12, points=50):
    """The branch of periodic orbits born at the first Hopf point, continued numerically.

    Scalar physical parameters; ``parameter`` is ``"tau"`` (range in s) or ``"Ka"`` (at
    the fixed delay ``tau``; range in N m s^2/rad). Full nonlinear equation (tanh, sin),
    Fourier collocation with pseudo-arclength continuation, Floquet multipliers by
    piecewise Chebyshev collocation of the monodromy operator
    (:mod:`balancecli.numerics.orbits`). Returns :class:`balancecli.numerics.orbits.Branch`:
    arrays ``tau`` (or ``p``) [s], ``period`` [s], ``amplitude`` (max|phi|) and
    ``amplitude_h1`` [rad], ``multipliers``, ``n_unstable``, ``stable``, accuracy checks,
    ``folds`` and a ``status``.
    """
    return model(J=J, mgl=mgl, k_t=k_t, b_t=b_t, Kp=Kp, Kd=Kd, Ka=Ka, alpha=alpha).\
        continue_orbits(parameter=parameter, p_range=p_range, tau=tau,
                        amplitude_max=amplitude_max, points=points)
