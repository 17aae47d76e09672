"""The single-link model: the inverted pendulum on the ankle with delayed PDA feedback.

Insperger, Milton & Stepan 2013 (eqs. 3.1-3.6) and Zhang, Stepan & Insperger 2018
(eqs. 2.4, 2.6): the body, angle phi from upright, balanced by the saturated ankle torque

    J phi'' + b_t phi' + k_t phi - m g l sin(phi) = -alpha tanh(Qc(t - tau) / alpha),
    Qc = Kp phi + Kd phi' + Ka phi''.

Divided by J: phi'' = g sin(phi) - k phi - b phi' - u, u = tanh(s c)/s, s = J/alpha,
c = P phi + D phi' + A phi'' with g = m g l/J, k = k_t/J, b = b_t/J, (P, D, A) = (Kp, Kd,
Ka)/J; linearised a = (m g l - k_t)/J. This module is the only place these equations
are written; its closed forms (2013 section 4; corrected 2018 eqs. 3.8-3.17, 4.7-4.8)
live in :mod:`balancecli.numerics` as the model's fast paths and the tests' oracles.
"""

from __future__ import annotations

import numpy as np

from .base import G_STANDARD, Linear, Model, Parameter, Scaled, Values


def mgl_of(values: Values) -> np.ndarray:
    """Gravitational torque coefficient m g l [N m] from ``mgl`` or from ``m``, ``g``, ``l``."""
    if "mgl" in values:
        return np.asarray(values["mgl"], dtype=float)
    return (
        np.asarray(values["m"], dtype=float)
        * np.asarray(values.get("g", G_STANDARD), dtype=float)
        * np.asarray(values["l"], dtype=float)
    )


class SingleLink(Model):
    """The inverted pendulum on the ankle (single link), saturated PDA feedback."""

    name = "single-link"
    title = "inverted pendulum on the ankle, delayed saturated PDA feedback"
    references = ("Insperger, Milton & Stepan 2013, J R Soc Interface 10:20120763; "
                  "Zhang, Stepan & Insperger 2018, J R Soc Interface 20170771")
    parameters = {
        "m": Parameter("kg", "body mass", r"$m$", True),
        "l": Parameter("m", "distance of the centre of gravity from the ankle", r"$l$", True),
        "g": Parameter("m s-2", "gravitational acceleration", r"$g$", True),
        "mgl": Parameter("N m", "gravitational torque coefficient m g l", r"$mgl$"),
        "J": Parameter("kg m2", "moment of inertia about the ankle", r"$J_A$", True),
        "k_t": Parameter("N m rad-1", "passive ankle stiffness", r"$k_t$"),
        "b_t": Parameter("N m s rad-1", "passive ankle damping", r"$b_t$"),
        "Kp": Parameter("N m rad-1", "proportional gain", r"$K_p$"),
        "Kd": Parameter("N m s rad-1", "derivative gain", r"$K_d$"),
        "Ka": Parameter("N m s2 rad-1", "acceleration gain", r"$K_a$"),
        "tau": Parameter("s", "feedback delay", r"$\tau$", True),
        "alpha": Parameter("N m", "saturation limit of the active torque", r"$\alpha$"),
    }
    body = ("mgl", "J", "k_t")
    defaults = {"b_t": 0.0}
    chart_required = ("J", "k_t", "Kp", "Kd", "tau", "mgl")
    chart_defaults = {"b_t": 0.0, "Ka": 0.0}
    acceleration_gain_depends = ("J",)
    proportional_threshold_text = "m g l - k_t"
    gains = ("Kp", "Kd", "Ka")
    aliases = {"A": "Ka"}
    sweepable = ("Kp", "Kd", "Ka", "alpha", "k_t", "b_t", "J", "mgl")
    presets = {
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
    preset_sources = {
        "zhang2018": "Zhang, Stepan & Insperger 2018, section 3 (point M)",
        "asai2009": "Insperger, Milton & Stepan 2013, table 1 (after Asai et al. 2009)",
        "loram-mean": "Insperger, Milton & Stepan 2013, table 2 (Loram & Lakie 2002, mean)",
        "loram-jr": "Insperger, Milton & Stepan 2013, table 2 (Loram & Lakie 2002, subject JR)",
    }

    def resolve(self, v: Values) -> dict:
        """m g l from m, g, l when it is not given; g defaults to 9.81 m/s^2."""
        out = {**self.defaults, **v}
        if "mgl" not in out and {"m", "l"} <= set(out):
            out.setdefault("g", G_STANDARD)
            mgl = mgl_of(out)
            out["mgl"] = float(mgl) if mgl.ndim == 0 else mgl
        return out

    def merge(self, base: Values, given: Values) -> dict:
        """Given m or l (without mgl) replace the preset's m g l."""
        out = {**base, **given}
        if ("m" in given or "l" in given) and "mgl" not in given:
            out.pop("mgl", None)
        return out

    def missing(self, have, required) -> list[str]:
        """m g l may be given as m and l."""
        return [("m and l (or mgl)" if n == "mgl" else f"'{n}'") for n in required
                if n not in have and not (n == "mgl" and {"m", "l"} <= set(have))]

    def check(self, v: Values):
        if "mgl" in v and "k_t" in v and np.any(np.asarray(v["mgl"]) <= np.asarray(v["k_t"])):
            return None, (f"needs m g l > k_t (an upright position that is unstable without "
                          f"control; got m g l = {float(np.max(v['mgl'])):g}, k_t = "
                          f"{float(np.min(v['k_t'])):g})")
        return None

    def acceleration_gain_text(self) -> str:
        return "Ka/J"

    def linear(self, v: Values) -> Linear:
        J = np.asarray(v["J"], dtype=float)
        return Linear((mgl_of(v) - v["k_t"]) / J, v.get("b_t", 0.0) / J, v.get("Kp", 0.0) / J,
                      v.get("Kd", 0.0) / J, v.get("Ka", 0.0) / J,
                      np.asarray(v.get("tau", np.nan), dtype=float))

    def scaled(self, v: Values) -> Scaled:
        """2013 eqs. 3.8, 3.9, in the order of operations the charts were made with."""
        J = np.asarray(v["J"], dtype=float)
        tau = np.asarray(v["tau"], dtype=float)
        return Scaled(*np.broadcast_arrays(
            (mgl_of(v) - v["k_t"]) * tau**2 / J, v.get("b_t", 0.0) * tau / J,
            v.get("Kp", 0.0) * tau**2 / J, v.get("Kd", 0.0) * tau / J,
            v.get("Ka", 0.0) / J + 0.0 * tau, tau))

    def saturation(self, v: Values):
        return np.asarray(v["J"], dtype=float) / np.asarray(v.get("alpha", np.inf), dtype=float)

    @staticmethod
    def dynamics(phi, dphi, u, p):
        """g G(phi) - k phi - b phi' - u (2018 eq. 2.6 over J), p = (g, k, b, geometric):
        G = sin, or the identity where p[3] = 0 (both exact: the other term is 0)."""
        return p[0] * (p[3] * np.sin(phi) + (1.0 - p[3]) * phi) - p[1] * phi - p[2] * dphi - u

    def dynamics_parameters(self, v: Values, geometric: bool = True):
        J = np.asarray(v["J"], dtype=float)
        return (np.asarray(mgl_of(v), dtype=float) / J, np.asarray(v["k_t"], dtype=float) / J,
                np.asarray(v.get("b_t", 0.0), dtype=float) / J, float(geometric))

    def remainder(self, v: Values, geometric: bool = True):
        """g (sin(phi) - phi): exact, without the cancellation of the generic route."""
        if not geometric:
            return super().remainder(v, geometric)
        g = mgl_of(v) / np.asarray(v["J"], dtype=float)

        def r(phi, dphi, u):
            return g * (np.sin(phi) - phi)
        return r

    def cubic(self, v: Values):
        """-(g/6) phi^3 + (s^2/3) c^3: the Taylor terms of g sin(phi) and -tanh(s c)/s."""
        g = mgl_of(v) / np.asarray(v["J"], dtype=float)
        s = self.saturation(v)

        def n3(phi, dphi, c):
            return g * (-1 / 6) * phi**3 + s**2 / 3 * c**3
        return n3

    def control_output(self, u, v: Values):
        return u * np.asarray(v["J"], dtype=float)

    def pulse_acceleration(self, size, v: Values):
        return size / np.asarray(v["J"], dtype=float)

    def set_parameter(self, v: dict, name: str, value) -> None:
        """Also A: the dimensionless acceleration gain Ka/J."""
        if name == "A":
            v["Ka"] = value * v["J"]
        else:
            v[name] = value

    def axis_parameter(self, name: str) -> Parameter:
        if name == "A":
            return Parameter("1", "acceleration gain A = Ka/J", r"$A$")
        return self.parameters[name]

    def axis_names(self) -> tuple[str, ...]:
        return self.sweepable + ("tau", "A")

    def hopf_closed_form(self, v: Values):
        """Corrected 2018 closed forms (eqs. 3.8-3.16, 4.7, 4.8, with damping): the cubic
        part is -(g/6) phi^3 + (s^2/3) c^3."""
        from ..numerics.bifurcation import normal_form

        lin = self.linear(v)
        g = mgl_of(v) / np.asarray(v["J"], dtype=float)
        s = self.saturation(v)
        return normal_form.hopf_point(lin.a, lin.b, lin.P, lin.D, lin.A, -g / 6, s**2 / 3)


def paper_closed_form(*, J, mgl, k_t, Kp, Kd, Ka, alpha, tau_c, omega_c):
    """2018 eqs. (3.17), (4.7), (4.8) as printed (b = 0; scaled time), for comparison.

    Returns (gamma_scaled, delta_g, delta_s), complex. Eq. (3.17) is the tendency of the
    scaled root s = lambda tau, ds/dtau = i omega_c + tau_c gamma: its real part is
    tau_c Re(gamma) (table 2), its imaginary part is not tau_c Im(gamma). The
    denominators of (4.7), (4.8) cancel the numerator of (3.17).
    """
    a, P, D, A = (mgl - k_t) / J, Kp / J, Kd / J, Ka / J
    tc, w = tau_c, omega_c
    wt = w * tc
    e = np.exp(1j * wt)
    num = -2 * tc * P - 1j * wt * D + 2 * tc * a * e
    den = -tc**2 * P + (1 - 1j * wt) * tc * D + (2j + wt) * wt * A + 2j * wt * e
    gamma = num / den
    delta_g = -mgl * e * tc**2 / (2 * J * num) * gamma
    delta_s = (J**2 * tc**2 * (P**2 + w**2 * (D**2 - 2 * A * P) + w**4 * A**2)
               * (P + 1j * w * D - w**2 * A) / (alpha**2 * num) * gamma)
    return gamma, delta_g, delta_s
