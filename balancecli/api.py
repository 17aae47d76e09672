"""The notebook API: vectorised functions in the 2018 physical-time parameters.

``a`` [1/s^2], ``b`` [1/s], ``P`` [1/s^2], ``D`` [1/s], ``A`` [1], ``tau`` [s]
(Zhang, Stepan & Insperger 2018, eqs. 3.2-3.5). Arguments broadcast against each other.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import models, roots


def _spectrum(a, P, D, A, tau, b):
    sc = models.to_scaled("zhang2018", {"a": a, "b": b, "P": P, "D": D, "A": A, "tau": tau})
    shape = sc.alpha.shape
    sp = roots.rightmost(sc.alpha, sc.beta, sc.p, sc.d, sc.ka)
    return sp, sc.tau.ravel(), shape


def neutral_bound(A, tau):
    """ln|A| / tau [1/s]: where the chain of neutral roots accumulates (-inf for A = 0)."""
    return roots.neutral_bound(A) / np.asarray(tau, dtype=float)


def rightmost_root(*, a, P, D, A=0.0, tau, b=0.0):
    """The characteristic root of largest real part right of ``neutral_bound(A, tau)``.

    Complex array [1/s] with Im >= 0; NaN where no root lies right of the bound (then
    the spectral abscissa is the bound), or where |A| >= 1. See
    :func:`spectral_abscissa` and :func:`status` for the rest of the verdict.
    """
    sp, tau, shape = _spectrum(a, P, D, A, tau, b)
    return (sp.root / tau).reshape(shape)


def spectral_abscissa(*, a, P, D, A=0.0, tau, b=0.0):
    """max(Re rightmost_root, neutral_bound) [1/s]; NaN where |A| >= 1."""
    sp, tau, shape = _spectrum(a, P, D, A, tau, b)
    return (sp.spectral_abscissa / tau).reshape(shape)


def count_unstable(*, a, P, D, A=0.0, tau, b=0.0):
    """Number of characteristic roots with positive real part (int array).

    -1 where it is not a finite, certain number: |A| >= 1 (infinitely many for |A| > 1)
    or a root on the imaginary axis (status ``boundary``).
    """
    sp, _, shape = _spectrum(a, P, D, A, tau, b)
    return sp.n_unstable.reshape(shape)


def status(*, a, P, D, A=0.0, tau, b=0.0):
    """Status flag per point: 0 ok, 1 boundary, 2 methods disagree, 3 |A| = 1, 4 |A| > 1."""
    sp, _, shape = _spectrum(a, P, D, A, tau, b)
    return sp.status.reshape(shape)


def critical_delays(*, a, P, D, A=0.0, b=0.0, tau_max):
    """Every stability switch in the delay up to ``tau_max`` [s] for fixed gains.

    Scalars in the 2018 parameters. Returns :class:`balancecli.hopf.Switches`: the
    crossing delays ``tau`` [s], frequencies ``omega`` [rad/s], the ``direction`` (+1:
    a pair crosses to the right as tau grows) and ``n_unstable`` just after each switch
    (corrected 2018 eqs. 3.8-3.16, with damping).
    """
    from . import normal_form as _hopf

    return _hopf.stability_switches(float(a), float(b), float(P), float(D), float(A),
                                    float(tau_max))


def hopf(*, J, mgl, k_t, b_t=0.0, Kp, Kd, Ka, alpha):
    """The first Hopf point of the saturated PDA model and its normal form.

    Physical parameters (J [kg m^2], mgl [N m], k_t [N m/rad], b_t [N m s/rad], Kp, Kd,
    Ka, alpha [N m]), arrays broadcast. Returns :class:`balancecli.hopf.HopfPoint` with
    ``tau_c`` [s], ``omega_c`` [rad/s], ``gamma`` (complex d lambda/d tau [1/s^2]),
    ``re_gamma_scaled``, ``re_delta_g``, ``re_delta_s``, ``re_delta`` (2018 table 2
    convention), ``sense`` and ``amplitude_coefficient`` kappa [rad^2/s]:
    max|phi| ~ sqrt(kappa (tau - tau_c)).
    """
    from . import normal_form as _hopf

    return _hopf.hopf_point(J=J, mgl=mgl, k_t=k_t, b_t=b_t, Kp=Kp, Kd=Kd, Ka=Ka, alpha=alpha)


class SimulationResult(NamedTuple):
    """:func:`simulate` output: arrays (n_t, *batch) except ``t`` (n_t,) [s]; ``torque`` in
    N m; ``fall_time`` [s] None (scalar input) or NaN where the body did not fall."""

    t: np.ndarray
    phi: np.ndarray
    dphi: np.ndarray
    ddphi: np.ndarray
    torque: np.ndarray
    fall_time: object
    status: np.ndarray


def simulate(*, J, mgl, k_t, b_t=0.0, Kp, Kd, Ka=0.0, tau, alpha=np.inf, phi0, t_end,
             dt=None, deadzone=None, fall_angle=0.5, geometric=True, method="rk4"):
    """Time history of the saturated (or dead-zone) PDA model from phi = phi0 on [-tau, 0].

    Physical parameters; array-valued ``phi0`` or gains run a batch (all with the one
    delay ``tau``). ``dt`` [s] is rounded so that it divides tau (default tau/50).
    ``deadzone`` = (phi_s, dphi_s, ddphi_s). See :mod:`balancecli.dde`.
    """
    from . import dde

    tau = float(tau)
    if tau <= 0 or t_end <= 0:
        raise ValueError("tau and t_end must be positive")
    steps = 50 if dt is None else max(1, round(tau / float(dt)))
    s = dde.simulate(g=np.asarray(mgl) / J, k=np.asarray(k_t) / J, b=np.asarray(b_t) / J,
                     P=np.asarray(Kp) / J, D=np.asarray(Kd) / J, A=np.asarray(Ka) / J, tau=tau,
                     t_end=t_end, phi0=phi0, sat=J / np.asarray(alpha, dtype=float),
                     geometric=geometric, deadzone=deadzone, fall_angle=fall_angle,
                     steps_per_delay=steps, method=method)
    t = s.t.reshape(s.t.shape[0], -1)[:, 0]
    fall = s.fall_time
    if np.ndim(fall) == 0:
        fall = None if np.isnan(fall) else float(fall)
    return SimulationResult(t, s.phi, s.dphi, s.ddphi, s.torque * J, fall, s.status)


def continue_orbits(*, J, mgl, k_t, b_t=0.0, Kp, Kd, Ka, alpha, parameter="tau",
                    p_range=(0.1, 0.3), tau=None, amplitude_max=0.12, points=50):
    """The branch of periodic orbits born at the first Hopf point, continued numerically.

    Scalar physical parameters; ``parameter`` is ``"tau"`` (range in s) or ``"Ka"`` (at
    the fixed delay ``tau``; range in N m s^2/rad). Full nonlinear equation (tanh, sin),
    Fourier collocation with pseudo-arclength continuation, Floquet multipliers by
    piecewise Chebyshev collocation of the monodromy operator (:mod:`balancecli.orbits`).
    Returns :class:`balancecli.orbits.Branch`: arrays ``tau`` (or ``p``) [s], ``period``
    [s], ``amplitude`` (max|phi|) and ``amplitude_h1`` [rad], ``multipliers``,
    ``n_unstable``, ``stable``, accuracy checks, ``folds`` and a ``status``.
    """
    from . import orbits

    values = {"J": J, "mgl": mgl, "k_t": k_t, "b_t": b_t, "Kp": Kp, "Kd": Kd, "Ka": Ka,
              "alpha": alpha}
    return orbits.hopf_branch({k: float(v) for k, v in values.items()}, parameter=parameter,
                              p_range=p_range, tau=tau, amplitude_max=amplitude_max,
                              points=points)
