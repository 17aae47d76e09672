"""The ankle-knee-hip body: a sagittal triple inverted pendulum (shank, thigh, trunk).

Relative joint angles: theta1 the shanks from the vertical at the ankle, theta2 the
thighs relative to the shanks at the knee, theta3 the head, arms and trunk (HAT)
relative to the thighs at the hip; the segments' angles from the vertical are
phi = (theta1, theta1 + theta2, theta1 + theta2 + theta3). Segment i has mass m_i,
centre of mass c_i above its lower joint, moment of inertia I_i about its centre of mass
and length l_i (l3 is not needed). With a_ij the lever of segment i's centre of mass on
angle phi_j (l_j for j < i, c_i for j = i, 0 above), Lagrange's equations in the
absolute angles are those of a serial chain,

    sum_k mu_jk [cos(phi_j - phi_k) phi_k'' + sin(phi_j - phi_k) phi_k'^2]
        = g s_j sin(phi_j) + (joint torques),
    mu_jk = sum_i m_i a_ij a_ik + delta_jk I_j,    s_j = sum_i m_i a_ij,

and in the joint angles (phi = L theta, L lower triangular of ones; generalised forces
L^T): M(theta) = L^T [mu_jk cos(phi_j - phi_k)] L and Q = L^T (g s_j sin phi_j -
sum_k mu_jk sin(phi_j - phi_k) phi_k'^2). For two segments this is the ankle-hip body
(:mod:`balancecli.models.ankle_hip`); tests/models/test_ankle_knee_hip.py derives both from the
Lagrangian independently. The controller, the actuator and every analysis are the
generic ones of :mod:`balancecli.models.joints` (``model: ankle-knee-hip``).

Preset ``winter70``: Winter 2009 (Biomechanics and Motor Control of Human Movement, 4th
ed., table 4.1) for a 70 kg, 1.75 m body, both legs together (docs/models.md section 4b).
"""

from __future__ import annotations

import numpy as np

from .ankle_hip import WINTER
from .base import G_STANDARD, Parameter
from .joints import Body

SEGMENTS = ("shank", "thigh", "hat")


def winter(mass: float = 70.0, height: float = 1.75) -> dict[str, float]:
    """Segment parameters m_i, c_i, I_i, l_i [SI] of a body of ``mass`` [kg] and
    ``height`` [m] from Winter's table (:data:`balancecli.models.ankle_hip.WINTER`):
    both shanks (ankle to knee), both thighs (knee to hip), and the head, arms and trunk
    above the hip; centres of mass at the table's fraction of the length from the upper
    (proximal) joint for the legs, above the hip for the HAT (as the ankle-hip preset)."""
    h = WINTER["height"]
    tops = {"shank": h["knee"], "thigh": h["hip"], "hat": h["shoulder"]}
    bottoms = {"shank": h["ankle"], "thigh": h["knee"], "hat": h["hip"]}
    out = {}
    for i, name in enumerate(SEGMENTS, 1):
        seg = WINTER[name]
        length = (tops[name] - bottoms[name]) * height
        legs = name != "hat"
        m = (2 if legs else 1) * seg["mass"] * mass
        frac = 1 - seg["com_from_proximal"] if legs else seg["com_from_proximal"]
        out.update({f"m{i}": m, f"c{i}": frac * length,
                    f"I{i}": m * (seg["gyration"] * length) ** 2})
        if legs:
            out[f"l{i}"] = length
    return out


def levers(v):
    """(mu, s): the inertia couplings mu_jk (..., 3, 3) and gravity moments s_j (..., 3)
    of the serial chain (module doc)."""
    m = [v[f"m{i}"] for i in (1, 2, 3)]
    c = [v[f"c{i}"] for i in (1, 2, 3)]
    length = [v["l1"], v["l2"]]

    def lever(i, j):  # segment i's centre of mass on angle j
        return length[j] if j < i else (c[i] if j == i else 0.0)

    couplings = [sum(m[i] * lever(i, j) * lever(i, k) for i in range(3))
                 + (v[f"I{j + 1}"] if j == k else 0.0) for j in range(3) for k in range(3)]
    s = [sum(m[i] * lever(i, j) for i in range(3)) for j in range(3)]
    mu = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in couplings))
    return (np.stack(mu, -1).reshape(mu[0].shape + (3, 3)),
            np.stack(np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in s)), -1))


LOWER = np.tril(np.ones((3, 3)))
"""L: the segments' angles from the joint angles, phi = L theta."""


class AnkleKneeHip(Body):
    """Shanks, thighs and HAT (module doc)."""

    name = "ankle-knee-hip"
    title = "ankle-knee-hip triple inverted pendulum (sagittal)"
    references = ("issue 23 and docs/models.md section 4b (equations of motion by Lagrange); "
                  "Winter 2009, Biomechanics and Motor Control of Human Movement, 4th ed., "
                  "table 4.1 (the preset)")
    joints = ("ankle", "knee", "hip")
    segments = ("shanks", "thighs", "trunk")
    parameters = {
        "m1": Parameter("kg", "mass of the shanks (segment 1)", r"$m_1$", True),
        "c1": Parameter("m", "centre of mass of the shanks above the ankle", r"$c_1$", True),
        "I1": Parameter("kg m2", "moment of inertia of the shanks about their centre of mass",
                        r"$I_1$", True),
        "l1": Parameter("m", "length of the shanks, ankle to knee", r"$l_1$", True),
        "m2": Parameter("kg", "mass of the thighs (segment 2)", r"$m_2$", True),
        "c2": Parameter("m", "centre of mass of the thighs above the knee", r"$c_2$", True),
        "I2": Parameter("kg m2", "moment of inertia of the thighs about their centre of mass",
                        r"$I_2$", True),
        "l2": Parameter("m", "length of the thighs, knee to hip", r"$l_2$", True),
        "m3": Parameter("kg", "mass of head, arms and trunk (segment 3)", r"$m_3$", True),
        "c3": Parameter("m", "centre of mass of the trunk above the hip", r"$c_3$", True),
        "I3": Parameter("kg m2", "moment of inertia of the trunk about its centre of mass",
                        r"$I_3$", True),
        "g": Parameter("m s-2", "gravitational acceleration", r"$g$", True),
    }
    presets = {"winter70": winter(70.0, 1.75)}
    preset_sources = {"winter70": "Winter 2009, Biomechanics and Motor Control of Human "
                                  "Movement, 4th ed., table 4.1, for 70 kg and 1.75 m "
                                  "(docs/models.md section 4b)"}

    def segment_angles(self, theta):
        return np.cumsum(theta, axis=-1)

    def mass_matrix(self, theta, v):
        return chain_mass_matrix(theta, levers(v)[0])

    def forces(self, theta, dtheta, v):
        mu, s = levers(v)
        return chain_forces(theta, dtheta, mu, s, v.get("g", G_STANDARD))

    def accelerations(self, theta, dtheta, torque, v):
        """The generic solve with the chain's levers made once (the integrators call this
        at every stage; :func:`levers` is a third of its cost)."""
        mu, s = levers(v)
        M = chain_mass_matrix(theta, mu)
        rhs = chain_forces(theta, dtheta, mu, s, v.get("g", G_STANDARD)) + torque
        return np.linalg.solve(M, rhs[..., None])[..., 0]


def chain_mass_matrix(theta, mu):
    """M(theta) = L^T [mu_jk cos(phi_j - phi_k)] L (module doc)."""
    phi = np.cumsum(theta, axis=-1)
    return LOWER.T @ (mu * np.cos(phi[..., :, None] - phi[..., None, :])) @ LOWER


def chain_forces(theta, dtheta, mu, s, g):
    """Q = L^T (g s_j sin phi_j - sum_k mu_jk sin(phi_j - phi_k) phi_k'^2) (module doc)."""
    phi, dphi = np.cumsum(theta, axis=-1), np.cumsum(dtheta, axis=-1)
    h = np.sum(mu * np.sin(phi[..., :, None] - phi[..., None, :]) * dphi[..., None, :]**2,
               axis=-1)
    return ((np.asarray(g)[..., None] * s * np.sin(phi) - h)[..., None, :] @ LOWER)[..., 0, :]
