"""Parameter sets, presets and the two scalings of the linearised balance model.

The linearisation about upright of the inverted pendulum with delayed PDA feedback
(Insperger, Milton & Stepan 2013, eq. 3.6; Zhang, Stepan & Insperger 2018, eq. 3.1) is

    J phi'' + b_t phi' + (k_t - m g l) phi = -Kp phi(t-tau) - Kd phi'(t-tau) - Ka phi''(t-tau).

Three equivalent parameter forms are in use; every function here converts to the one
the numerics work in, the *scaled coefficients* of the characteristic function in the
scaled exponent ``s = lambda * tau`` (2013, eqs. 3.7-3.9 and A1):

    D(s) = s^2 + beta s - alpha + (p + d s + ka s^2) exp(-s).

============  ================================  ==========================================
form          parameters                         relation to the scaled coefficients
============  ================================  ==========================================
physical      m, l, g (or mgl), J, k_t, b_t,     alpha = (mgl - k_t) tau^2 / J,
              Kp, Kd, Ka, tau                    beta = b_t tau / J, p = Kp tau^2 / J,
                                                 d = Kd tau / J, ka = Ka / J
zhang2018     a, b, P, D, A, tau                 alpha = a tau^2, beta = b tau, p = P tau^2,
                                                 d = D tau, ka = A
insperger2013 a, b, kp, kd, ka (time unit tau)   identity; tau = 1
============  ================================  ==========================================
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

G_STANDARD = 9.81  # m/s^2, the value both papers use

FORMS: dict[str, tuple[str, ...]] = {
    "physical": ("m", "l", "g", "mgl", "J", "k_t", "b_t", "Kp", "Kd", "Ka", "tau", "alpha"),
    "zhang2018": ("a", "b", "P", "D", "A", "tau", "alpha"),
    "insperger2013": ("a", "b", "kp", "kd", "ka"),
}
"""Parameter names accepted by each form (``alpha`` is the saturation torque limit)."""

GAINS: dict[str, tuple[str, str, str]] = {
    "physical": ("Kp", "Kd", "Ka"),
    "zhang2018": ("P", "D", "A"),
    "insperger2013": ("kp", "kd", "ka"),
}
"""The proportional, derivative and acceleration gain of each form."""


@dataclass(frozen=True)
class Parameter:
    """Units and description of one named parameter (in one form)."""

    units: str
    long_name: str
    latex: str


PARAMETERS: dict[str, dict[str, Parameter]] = {
    "physical": {
        "m": Parameter("kg", "body mass", r"$m$"),
        "l": Parameter("m", "distance of the centre of gravity from the ankle", r"$l$"),
        "g": Parameter("m s-2", "gravitational acceleration", r"$g$"),
        "mgl": Parameter("N m", "gravitational torque coefficient m g l", r"$mgl$"),
        "J": Parameter("kg m2", "moment of inertia about the ankle", r"$J_A$"),
        "k_t": Parameter("N m rad-1", "passive ankle stiffness", r"$k_t$"),
        "b_t": Parameter("N m s rad-1", "passive ankle damping", r"$b_t$"),
        "Kp": Parameter("N m rad-1", "proportional gain", r"$K_p$"),
        "Kd": Parameter("N m s rad-1", "derivative gain", r"$K_d$"),
        "Ka": Parameter("N m s2 rad-1", "acceleration gain", r"$K_a$"),
        "tau": Parameter("s", "feedback delay", r"$\tau$"),
        "alpha": Parameter("N m", "saturation limit of the active torque", r"$\alpha$"),
    },
    "zhang2018": {
        "a": Parameter("s-2", "system parameter (mgl - k_t)/J", r"$a$"),
        "b": Parameter("s-1", "damping parameter b_t/J", r"$b$"),
        "P": Parameter("s-2", "proportional gain Kp/J", r"$P$"),
        "D": Parameter("s-1", "derivative gain Kd/J", r"$D$"),
        "A": Parameter("1", "acceleration gain Ka/J", r"$A$"),
        "tau": Parameter("s", "feedback delay", r"$\tau$"),
        "alpha": Parameter("N m", "saturation limit of the active torque", r"$\alpha$"),
    },
    "insperger2013": {
        "a": Parameter("1", "dimensionless system parameter (mgl - k_t) tau^2/J", r"$a$"),
        "b": Parameter("1", "dimensionless damping b_t tau/J", r"$b$"),
        "kp": Parameter("1", "dimensionless proportional gain Kp tau^2/J", r"$k_p$"),
        "kd": Parameter("1", "dimensionless derivative gain Kd tau/J", r"$k_d$"),
        "ka": Parameter("1", "dimensionless acceleration gain Ka/J", r"$k_a$"),
    },
}

RATE_UNITS = {"physical": "s-1", "zhang2018": "s-1", "insperger2013": "1"}
"""Units of a characteristic exponent (and so of the spectral abscissa) in each form."""

PRESETS: dict[str, dict[str, float]] = {
    # Zhang et al. 2018 section 3: mg = 600 N, l = 1 m, J_A = 60 kg m^2, k_t = 471 N m/rad,
    # b_t neglected, tau = 0.2 s for the charts; a = (600 - 471)/60 = 2.15 1/s^2.
    "zhang2018": {"mgl": 600.0, "J": 60.0, "k_t": 471.0, "b_t": 0.0, "tau": 0.2},
    # Insperger et al. 2013 table 1 (after Asai et al. 2009).
    "asai2009": {"m": 60.0, "l": 1.0, "J": 60.0, "k_t": 471.0, "b_t": 4.0, "tau": 0.2},
    # Insperger et al. 2013 table 2 (after Loram & Lakie 2002): mean of 15 subjects.
    "loram-mean": {"m": 75.5, "l": 0.92, "J": 63.9, "k_t": 595.5, "b_t": 4.011, "tau": 0.2},
    # Insperger et al. 2013 table 2: subject JR, the smallest passive resistance.
    "loram-jr": {"m": 70.9, "l": 0.87, "J": 53.66, "k_t": 217.7, "b_t": 4.011, "tau": 0.2},
}


class Scaled(NamedTuple):
    """Coefficients of D(s) = s^2 + beta s - alpha + (p + d s + ka s^2) exp(-s), s = lambda tau.

    ``tau`` [s] converts scaled exponents back to physical time (lambda = s / tau); it is 1
    in the 2013 form, whose time unit is the delay itself.
    """

    alpha: np.ndarray
    beta: np.ndarray
    p: np.ndarray
    d: np.ndarray
    ka: np.ndarray
    tau: np.ndarray


def mgl_of(values: Mapping[str, Any]) -> np.ndarray:
    """Gravitational torque coefficient m g l [N m] from ``mgl`` or from ``m``, ``g``, ``l``."""
    if "mgl" in values:
        return np.asarray(values["mgl"], dtype=float)
    return (
        np.asarray(values["m"], dtype=float)
        * np.asarray(values.get("g", G_STANDARD), dtype=float)
        * np.asarray(values["l"], dtype=float)
    )


def scaled_from_physical(values: Mapping[str, np.ndarray]) -> Scaled:
    """Scaled coefficients from physical parameters (2013 eqs. 3.8, 3.9)."""
    J = np.asarray(values["J"], dtype=float)
    tau = np.asarray(values["tau"], dtype=float)
    return Scaled(
        alpha=(mgl_of(values) - values["k_t"]) * tau**2 / J,
        beta=values.get("b_t", 0.0) * tau / J,
        p=values.get("Kp", 0.0) * tau**2 / J,
        d=values.get("Kd", 0.0) * tau / J,
        ka=values.get("Ka", 0.0) / J + 0.0 * tau,
        tau=tau,
    )


def scaled_from_zhang2018(values: Mapping[str, np.ndarray]) -> Scaled:
    """Scaled coefficients from the 2018 physical-time parameters (2018 eqs. 3.2-3.4)."""
    tau = np.asarray(values["tau"], dtype=float)
    return Scaled(
        alpha=values["a"] * tau**2,
        beta=values.get("b", 0.0) * tau,
        p=values.get("P", 0.0) * tau**2,
        d=values.get("D", 0.0) * tau,
        ka=values.get("A", 0.0) + 0.0 * tau,
        tau=tau,
    )


def scaled_from_insperger2013(values: Mapping[str, np.ndarray]) -> Scaled:
    """Scaled coefficients from the 2013 dimensionless parameters (identity; tau = 1)."""
    a = np.asarray(values["a"], dtype=float)
    return Scaled(
        alpha=a,
        beta=values.get("b", 0.0) + 0.0 * a,
        p=values.get("kp", 0.0) + 0.0 * a,
        d=values.get("kd", 0.0) + 0.0 * a,
        ka=values.get("ka", 0.0) + 0.0 * a,
        tau=np.ones_like(a),
    )


SCALERS = {
    "physical": scaled_from_physical,
    "zhang2018": scaled_from_zhang2018,
    "insperger2013": scaled_from_insperger2013,
}


def to_scaled(form: str, values: Mapping[str, np.ndarray | float]) -> Scaled:
    """Scaled coefficients of the characteristic function from parameters in ``form``.

    Parameters broadcast against each other, so a grid of points is converted at once.
    """
    try:
        scaler = SCALERS[form]
    except KeyError:
        raise ValueError(f"form must be one of {', '.join(SCALERS)} (got {form!r})") from None
    arrays = {k: np.asarray(v, dtype=float) for k, v in values.items()}
    out = scaler(arrays)
    return Scaled(*np.broadcast_arrays(*out))


def gains_from_scaled(
    form: str, p: np.ndarray, d: np.ndarray, values: Mapping[str, float]
) -> tuple[np.ndarray, np.ndarray]:
    """Proportional and derivative gains of ``form`` from the scaled ``p``, ``d``.

    The inverse of :func:`to_scaled` for the gains; ``values`` supplies ``tau`` and ``J``.
    """
    if form == "insperger2013":
        return p, d
    tau = float(values["tau"])
    if form == "zhang2018":
        return p / tau**2, d / tau
    J = float(values["J"])
    return J * p / tau**2, J * d / tau


def physical_from_preset(name: str) -> dict[str, float]:
    """The physical parameters of a named preset (SPEC.md section 2), with g filled in."""
    values = dict(PRESETS[name])
    if "mgl" not in values:
        values.setdefault("g", G_STANDARD)
    return values


def form_values_from_physical(form: str, phys: Mapping[str, float]) -> dict[str, float]:
    """Express a preset's system parameters (and delay) in ``form``: a, b (and tau)."""
    if form == "physical":
        return dict(phys)
    mgl = float(mgl_of(phys))
    J, k_t, b_t, tau = phys["J"], phys["k_t"], phys.get("b_t", 0.0), phys["tau"]
    if form == "zhang2018":
        return {"a": (mgl - k_t) / J, "b": b_t / J, "tau": tau}
    return {"a": (mgl - k_t) * tau**2 / J, "b": b_t * tau / J}
