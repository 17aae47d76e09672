"""The ankle-hip model: a sagittal double inverted pendulum with delayed PDA feedback.

theta1 is the angle of the legs from the vertical at the ankle, theta2 the angle of the
trunk (head, arms and trunk) relative to the legs at the hip. Link 1: mass m1, length l1
(ankle to hip), centre of mass c1 above the ankle, moment of inertia I1 about its centre
of mass; link 2: m2, centre of mass c2 above the hip, I2. Lagrange's equations with the
joint torques T = (T1, T2) as generalised forces (issue 15; the ankle and hip strategies
of quiet standing that Insperger, Milton & Stepan 2013 discuss):

    M(theta) theta'' + h(theta, theta') = g_vec(theta) + T,
    M11 = I1 + m1 c1^2 + I2 + m2 (l1^2 + c2^2 + 2 l1 c2 cos theta2),
    M12 = M21 = I2 + m2 (c2^2 + l1 c2 cos theta2),   M22 = I2 + m2 c2^2,
    h1 = -m2 l1 c2 sin(theta2) (2 theta1' theta2' + theta2'^2),
    h2 = m2 l1 c2 sin(theta2) theta1'^2,
    g1 = g (m1 c1 + m2 l1) sin(theta1) + m2 g c2 sin(theta1 + theta2),
    g2 = m2 g c2 sin(theta1 + theta2),

with delayed PDA feedback through 2 x 2 gain matrices, saturated per joint, and passive
stiffness K and damping B:

    T_i = -alpha_i tanh([Kp theta + Kd theta' + Ka theta'']_i(t - tau) / alpha_i)
          - [K theta + B theta']_i.

Linearised about upright: M0 theta'' + B theta' + (K - G0) theta = -(Kp theta + Kd
theta' + Ka theta'')(t - tau), M0 = M(0), G0 = g [[m1 c1 + m2 (l1 + c2), m2 c2],
[m2 c2, m2 c2]]. In the scaled time of the single-link numerics (s = lambda tau) and
per unit of M0 this is the matrix form of Insperger et al. 2013 eq. (A1),

    Delta(s) = I s^2 + beta s - alpha + (p + d s + ka s^2) exp(-s),

beta = tau M0^-1 B, alpha = tau^2 M0^-1 (G0 - K), p = tau^2 M0^-1 Kp, d = tau M0^-1 Kd,
ka = M0^-1 Ka (:func:`scaled_matrices`); its roots are those of det Delta(s)
(:mod:`balancecli.numerics.spectrum.matrix_roots`) and its neutral chains lie at
Re s = ln |kappa| for the eigenvalues kappa of ka.

This module is the only place these equations are written; :class:`AnkleHipBody` is the
body (:class:`balancecli.models.joints.Body`: M(theta), the generalised forces, the
segment angles) and :class:`AnkleHip` its model (``model: ankle-hip``), whose
linearisation, controller, actuator and analyses are the generic ones of
:mod:`balancecli.models.joints`. Its matrix parameters are given whole (a 2 x 2 list, a
diagonal pair or a scalar times the identity) and stored by their entries, ``Kp[1,1]``
... ``Kp[2,2]`` (row, column; joint 1 the ankle, 2 the hip), which are also the names of
chart axes and sweeps.
"""

from __future__ import annotations

import numpy as np

from . import joints
from .base import G_STANDARD, Linear, Parameter, Scaled

# Winter, Biomechanics and Motor Control of Human Movement (4th ed., 2009), table 4.1:
# segment masses as fractions of the body mass, centres of mass and radii of gyration
# about them as fractions of the segment's length, joint heights as fractions of the
# body height (fig. 4.1). docs/models.md gives the derivation of the preset.
WINTER = {
    "shank": {"mass": 0.0465, "com_from_proximal": 0.433, "gyration": 0.302},
    "thigh": {"mass": 0.100, "com_from_proximal": 0.433, "gyration": 0.323},
    "hat": {"mass": 0.678, "com_from_proximal": 0.626, "gyration": 0.496},
    "height": {"ankle": 0.039, "knee": 0.285, "hip": 0.530, "shoulder": 0.818},
}


def winter(mass: float = 70.0, height: float = 1.75) -> dict[str, float]:
    """Link parameters m1, c1, I1, l1, m2, c2, I2 [SI] of a body of ``mass`` [kg] and
    ``height`` [m] from Winter's segment table (:data:`WINTER`): link 1 is both legs
    (shanks and thighs, without the feet) from the ankle to the hip, link 2 the head,
    arms and trunk (HAT) above the hip."""
    h = WINTER["height"]
    knee, hip = (h["knee"] - h["ankle"]) * height, (h["hip"] - h["ankle"]) * height
    parts = []  # (mass, centre of mass above the ankle, moment of inertia about it)
    for name, top, bottom in (("shank", knee, 0.0), ("thigh", hip, knee)):
        seg = WINTER[name]
        length = top - bottom
        m = 2 * seg["mass"] * mass
        parts.append((m, top - seg["com_from_proximal"] * length,
                      m * (seg["gyration"] * length) ** 2))
    m1 = sum(p[0] for p in parts)
    c1 = sum(p[0] * p[1] for p in parts) / m1
    I1 = sum(p[2] + p[0] * (p[1] - c1) ** 2 for p in parts)
    hat = WINTER["hat"]
    trunk = (h["shoulder"] - h["hip"]) * height
    m2 = hat["mass"] * mass
    return {"m1": m1, "c1": c1, "I1": I1, "l1": hip, "m2": m2,
            "c2": hat["com_from_proximal"] * trunk, "I2": m2 * (hat["gyration"] * trunk) ** 2}


def matrix(x) -> np.ndarray:
    """A gain given as a 2 x 2 nested list, a pair (its diagonal) or a scalar (times the
    identity), as an array (..., 2, 2) (:func:`balancecli.models.joints.matrix`)."""
    return joints.matrix(x, 2)


def segment_angles(theta) -> np.ndarray:
    """The legs' and the trunk's angles from the vertical, theta1 and theta1 + theta2
    (joints last)."""
    return np.stack([theta[..., 0], theta[..., 0] + theta[..., 1]], -1)


def mass_matrix(theta2, v) -> np.ndarray:
    """M(theta) (..., 2, 2), which depends on the hip angle theta2 only."""
    I1, m1, c1, m2, l1, c2, I2 = (np.asarray(v[k], dtype=float)
                                  for k in ("I1", "m1", "c1", "m2", "l1", "c2", "I2"))
    cos = np.cos(theta2)
    m11 = I1 + m1 * c1**2 + I2 + m2 * (l1**2 + c2**2 + 2 * l1 * c2 * cos)
    m12 = I2 + m2 * (c2**2 + l1 * c2 * cos)
    m22 = I2 + m2 * c2**2 + 0 * cos
    m11, m12, m22 = np.broadcast_arrays(m11, m12, m22)
    return np.stack([np.stack([m11, m12], -1), np.stack([m12, m22], -1)], -2)


def gravity_stiffness(v) -> np.ndarray:
    """G0 = d g_vec / d theta at upright (..., 2, 2)."""
    g = np.asarray(v.get("g", G_STANDARD), dtype=float)
    m1, c1, m2, l1, c2 = (np.asarray(v[k], dtype=float) for k in ("m1", "c1", "m2", "l1", "c2"))
    g11, g22 = np.broadcast_arrays(g * (m1 * c1 + m2 * (l1 + c2)), g * m2 * c2)
    return np.stack([np.stack([g11, g22], -1), np.stack([g22, g22], -1)], -2)


def forces(theta, dtheta, v) -> np.ndarray:
    """The generalised forces besides the joint torques, g_vec(theta) - h(theta,
    theta') (module doc), joints last."""
    t1, t2 = theta[..., 0], theta[..., 1]
    d1, d2 = dtheta[..., 0], dtheta[..., 1]
    g = v.get("g", G_STANDARD)
    k = v["m2"] * v["l1"] * v["c2"] * np.sin(t2)
    up = np.sin(t1 + t2) * v["m2"] * g * v["c2"]
    return np.stack([g * (v["m1"] * v["c1"] + v["m2"] * v["l1"]) * np.sin(t1) + up
                     + k * (2 * d1 * d2 + d2**2), up - k * d1**2], -1)


def accelerations(theta, dtheta, torque, v) -> np.ndarray:
    """theta'' from M(theta) theta'' = Q(theta, theta') + torque (:func:`forces`) by
    Cramer's rule; the last axis holds the two joints of ``theta``, ``dtheta`` and
    ``torque``."""
    r = forces(theta, dtheta, v) + torque
    t2 = theta[..., 1]
    # M(theta) (as mass_matrix), solved by Cramer's rule (2 x 2, det M > 0)
    m2, l1, c2, I2 = v["m2"], v["l1"], v["c2"], v["I2"]
    cos = np.cos(t2)
    m22 = I2 + m2 * c2**2
    m12 = m22 + m2 * l1 * c2 * cos
    m11 = v["I1"] + v["m1"] * v["c1"] ** 2 + m22 + m2 * l1 * (l1 + 2 * c2 * cos)
    det = m11 * m22 - m12 * m12
    return np.stack([m22 * r[..., 0] - m12 * r[..., 1], m11 * r[..., 1] - m12 * r[..., 0]],
                    -1) / det[..., None]


ENTRIES = joints.entries(2)
MAX_CONDITION = joints.MAX_CONDITION
entry = joints.entry


def matrix_of(v, name: str) -> np.ndarray:
    """Matrix parameter ``name`` of ``v`` (..., 2, 2): given whole (:func:`matrix`) or
    by its entries (missing entries 0; arrays broadcast)."""
    return joints.matrix_of(v, name, 2)


class AnkleHipBody(joints.Body):
    """The legs and the trunk (module doc)."""

    name = "ankle-hip"
    title = "ankle-hip double inverted pendulum (sagittal)"
    references = ("issue 15 and docs/models.md section 4a (equations of motion by "
                  "Lagrange); Winter 2009, Biomechanics and Motor Control of Human Movement, "
                  "4th ed., table 4.1 (the preset); the ankle and hip strategies of Insperger, "
                  "Milton & Stepan 2013, J R Soc Interface 10:20120763")
    joints = ("ankle", "hip")
    parameters = {
        "m1": Parameter("kg", "mass of the legs (link 1)", r"$m_1$", True),
        "c1": Parameter("m", "centre of mass of the legs above the ankle", r"$c_1$", True),
        "I1": Parameter("kg m2", "moment of inertia of the legs about their centre of mass",
                        r"$I_1$", True),
        "l1": Parameter("m", "length of the legs, ankle to hip", r"$l_1$", True),
        "m2": Parameter("kg", "mass of head, arms and trunk (link 2)", r"$m_2$", True),
        "c2": Parameter("m", "centre of mass of the trunk above the hip", r"$c_2$", True),
        "I2": Parameter("kg m2", "moment of inertia of the trunk about its centre of mass",
                        r"$I_2$", True),
        "g": Parameter("m s-2", "gravitational acceleration", r"$g$", True),
    }
    presets = {"winter70": winter(70.0, 1.75)}
    preset_sources = {"winter70": "Winter 2009, Biomechanics and Motor Control of Human "
                                  "Movement, 4th ed., table 4.1, for 70 kg and 1.75 m "
                                  "(docs/models.md section 4a)"}
    segments = ("legs", "trunk")
    fall_text = "|theta1| or |theta1 + theta2| passed the fall angle"

    def mass_matrix(self, theta, v):
        return mass_matrix(theta[..., 1], v)

    def forces(self, theta, dtheta, v):
        return forces(theta, dtheta, v)

    def segment_angles(self, theta):
        return segment_angles(theta)

    def accelerations(self, theta, dtheta, torque, v):
        """Cramer's rule (:func:`accelerations`), the fast path of the generic solve."""
        return accelerations(theta, dtheta, torque, v)


AnkleHip = joints.joint_model(AnkleHipBody)
"""The ankle-hip model (the registry's ``ankle-hip``)."""


def linear_matrices(v) -> Linear:
    """The linearisation per unit of M0 (:func:`balancecli.models.joints.linear_matrices`)."""
    return joints.linear_matrices(AnkleHip.plant, v)


def scaled_matrices(v) -> Scaled:
    """The matrices of Delta(s) (module doc) at the parameters ``v``, as the fields of
    :class:`balancecli.models.base.Scaled` (arrays (..., 2, 2), and tau (...)): scalars
    m1, ..., tau, and the gains whole (:func:`matrix`) or by entries (K, B default 0)."""
    return joints.scaled_matrices(AnkleHip.plant, v)


def simulate(v, **options):
    """The full nonlinear equations (:func:`balancecli.models.joints.simulate`): a
    trajectory falls when |theta1| or |theta1 + theta2| (the trunk from the vertical)
    passes ``fall_angle``."""
    return joints.simulate(AnkleHip.plant, v, **options)
