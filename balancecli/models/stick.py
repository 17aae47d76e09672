"""The stick balanced on the fingertip: a cart pendulum with delayed PDA feedback.

A uniform stick of length l stands on a fingertip that moves horizontally with
acceleration u; phi is the stick's angle from upright. Insperger, Milton & Stepan (2013)
note that their eq. (1.1) holds for this cart pendulum as for the pinned one. The
fingertip's acceleration follows the delayed PDA law through a limit u_max:

    phi'' = (3 g / (2 l)) sin(phi) - (3 / (2 l)) cos(phi) u(t - tau),
    u = u_max tanh((kp phi + kd phi' + ka phi'') / u_max),

with kp [m s^-2 rad^-1], kd [m s^-1 rad^-1], ka [m rad^-1]. Per unit of the control's
effect B = 3/(2 l): the linearisation is the 2013 equation with a = 3 g/(2 l), b = 0,
(P, D, A) = B (kp, kd, ka), and the actuator is tanh(s c)/s with s = 1/(B u_max). This
module is the only place these equations are written (docs/models.md).
"""

from __future__ import annotations

import numpy as np

from .base import G_STANDARD, Linear, Model, Parameter, Values


class Stick(Model):
    """A stick balanced on the fingertip, delayed saturated PDA control of the hand."""

    name = "stick"
    title = "stick balanced on the fingertip, delayed PDA control of the hand's acceleration"
    references = ("Insperger, Milton & Stepan 2013, J R Soc Interface 10:20120763 (eq. 1.1, "
                  "the cart pendulum); Milton, Meyer, Zhvanetsky, Ridge & Insperger 2016, "
                  "J R Soc Interface 13:20160212; Insperger & Milton 2014, Biol Cybern "
                  "108:85-101")
    parameters = {
        "l": Parameter("m", "length of the stick", r"$l$", True),
        "g": Parameter("m s-2", "gravitational acceleration", r"$g$", True),
        "kp": Parameter("m s-2 rad-1", "proportional gain of the fingertip", r"$k_p$"),
        "kd": Parameter("m s-1 rad-1", "derivative gain of the fingertip", r"$k_d$"),
        "ka": Parameter("m rad-1", "acceleration gain of the fingertip", r"$k_a$"),
        "tau": Parameter("s", "reaction delay", r"$\tau$", True),
        "u_max": Parameter("m s-2", "largest fingertip acceleration", r"$u_{max}$", True),
    }
    body = ("l",)
    defaults = {"g": G_STANDARD}
    chart_required = ("l", "kp", "kd", "tau")
    chart_defaults = {"ka": 0.0}
    gains = ("kp", "kd", "ka")
    sweepable = ("kp", "kd", "ka", "u_max", "l")
    saturation_name = "u_max"
    acceleration_gain_depends = ("l",)
    proportional_threshold_text = "g"
    control = ("fingertip_acceleration",
               Parameter("m s-2", "horizontal acceleration of the fingertip u", r"$u$"))
    pulse = Parameter("rad s-2", "external angular acceleration pulse", r"$\ddot\varphi_e$")
    angle_long_name = "stick angle from upright"
    presets = {
        # Seated expert balancers: delay 0.23 s, the shortest stick balanced for 240 s.
        "milton2016": {"l": 0.32, "tau": 0.23, "u_max": 10.0},
        # The shortest stick of the range experts balance, with the delay the model
        # paper takes (0.25-0.5 m when tau ~ 0.08 s).
        "insperger2014": {"l": 0.25, "tau": 0.08, "u_max": 10.0},
    }
    preset_sources = {
        "milton2016": "Milton, Meyer, Zhvanetsky, Ridge & Insperger 2016, J R Soc Interface "
                      "13:20160212 (seated experts: tau = 0.23 s, shortest stick 0.32 m)",
        "insperger2014": "Insperger & Milton 2014, Biol Cybern 108:85-101 (sticks of "
                         "0.25-0.5 m with tau ~ 0.08 s)",
    }
    """u_max = 10 m/s^2 (about g) is our choice, not a measured value (docs/models.md)."""

    def acceleration_gain_text(self) -> str:
        return "3 ka/(2 l)"

    def linear(self, v: Values) -> Linear:
        B = 1.5 / np.asarray(v["l"], dtype=float)
        return Linear(B * v.get("g", G_STANDARD), 0.0 * B, B * v.get("kp", 0.0),
                      B * v.get("kd", 0.0), B * v.get("ka", 0.0),
                      np.asarray(v.get("tau", np.nan), dtype=float))

    def saturation(self, v: Values):
        return np.asarray(v["l"], dtype=float) / (1.5 * np.asarray(v.get("u_max", np.inf),
                                                                   dtype=float))

    @staticmethod
    def dynamics(phi, dphi, u, p):
        """(3 g/(2 l)) sin(phi) - cos(phi) u, u = (3/(2 l)) x fingertip acceleration;
        p = (3 g/(2 l), geometric): with p[1] = 0 the linearised body a phi - u."""
        return p[0] * (p[1] * np.sin(phi) + (1.0 - p[1]) * phi) - \
            (p[1] * np.cos(phi) + (1.0 - p[1])) * u

    def dynamics_parameters(self, v: Values, geometric: bool = True):
        return (1.5 * np.asarray(v.get("g", G_STANDARD), dtype=float) / np.asarray(v["l"]),
                float(geometric))

    def control_output(self, u, v: Values):
        return u * np.asarray(v["l"], dtype=float) / 1.5

    def pulse_acceleration(self, size, v: Values):
        return np.asarray(size, dtype=float)
