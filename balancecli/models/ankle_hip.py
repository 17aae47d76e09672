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
(:mod:`balancecli.numerics.matrix_roots`) and its neutral chains lie at
Re s = ln |kappa| for the eigenvalues kappa of ka.

This module is the only place these equations are written; :class:`AnkleHip` declares
the model to the registry (``model: ankle-hip``). Its matrix parameters are given whole
(a 2 x 2 list, a diagonal pair or a scalar times the identity) and stored by their
entries, ``Kp[1,1]`` ... ``Kp[2,2]`` (row, column; joint 1 the ankle, 2 the hip), which
are also the names of chart axes and sweeps.
"""

from __future__ import annotations

import numpy as np

from .base import G_STANDARD, Linear, Model, Parameter, Scaled, Values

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
    identity), as an array (..., 2, 2)."""
    forms = "a 2 x 2 matrix [[.., ..], [.., ..]], a diagonal pair [.., ..] or a number"
    if np.iscomplexobj(x):  # numpy would drop the imaginary part with a warning only
        raise ValueError(f"must be real: {forms} (got a complex array)")
    try:
        x = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"must be {forms} (got {' '.join(repr(x).split())})") from None
    if x.ndim == 0:
        return x * np.eye(2)
    if x.shape == (2,):
        return np.diag(x)
    if x.shape[-2:] != (2, 2):
        raise ValueError(f"must be {forms} (got shape {x.shape})")
    return x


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


def accelerations(theta, dtheta, torque, v) -> np.ndarray:
    """theta'' from M(theta) theta'' + h = g_vec + torque; the last axis holds the two
    joints of ``theta``, ``dtheta`` and ``torque``."""
    t1, t2 = theta[..., 0], theta[..., 1]
    d1, d2 = dtheta[..., 0], dtheta[..., 1]
    g = v.get("g", G_STANDARD)
    k = v["m2"] * v["l1"] * v["c2"] * np.sin(t2)
    h = np.stack([-k * (2 * d1 * d2 + d2**2), k * d1**2], -1)
    up = np.sin(t1 + t2) * v["m2"] * g * v["c2"]
    gv = np.stack([g * (v["m1"] * v["c1"] + v["m2"] * v["l1"]) * np.sin(t1) + up, up], -1)
    r = gv + torque - h
    # M(theta) (as mass_matrix), solved by Cramer's rule (2 x 2, det M > 0)
    m2, l1, c2, I2 = v["m2"], v["l1"], v["c2"], v["I2"]
    cos = np.cos(t2)
    m22 = I2 + m2 * c2**2
    m12 = m22 + m2 * l1 * c2 * cos
    m11 = v["I1"] + v["m1"] * v["c1"] ** 2 + m22 + m2 * l1 * (l1 + 2 * c2 * cos)
    det = m11 * m22 - m12 * m12
    return np.stack([m22 * r[..., 0] - m12 * r[..., 1], m11 * r[..., 1] - m12 * r[..., 0]],
                    -1) / det[..., None]


ENTRIES = ((1, 1), (1, 2), (2, 1), (2, 2))
MAX_CONDITION = 1e12
"""Condition of M0 beyond which the equations per unit of M0 (M0^-1 ...) keep no digits:
for positive masses, lengths and inertias only parameters of extreme scale reach it."""


def entry(name: str, i: int, j: int) -> str:
    """The parameter name of entry (i, j) of matrix ``name``: ``Kp[1,2]``."""
    return f"{name}[{i},{j}]"


def matrix_of(v, name: str) -> np.ndarray:
    """Matrix parameter ``name`` of ``v`` (..., 2, 2): given whole (:func:`matrix`) or
    by its entries (missing entries 0; arrays broadcast)."""
    if name in v:
        return matrix(v[name])
    e = np.broadcast_arrays(*(np.asarray(v.get(entry(name, i, j), 0.0), dtype=float)
                              for i, j in ENTRIES))
    return np.stack(e, -1).reshape(e[0].shape + (2, 2))


def linear_matrices(v) -> Linear:
    """The linearisation per unit of M0 (module doc), the matrix form of
    :class:`balancecli.models.base.Linear`: a = M0^-1 (G0 - K), b = M0^-1 B, P = M0^-1
    Kp, D = M0^-1 Kd, A = M0^-1 Ka (arrays (..., 2, 2)) and tau (...)."""
    inv = np.linalg.inv(mass_matrix(0.0, v))
    gains = [inv @ matrix_of(v, name) for name in ("Kp", "Kd", "Ka")]
    a = inv @ (gravity_stiffness(v) - matrix_of(v, "K"))
    a, b, P, D, A = np.broadcast_arrays(a, inv @ matrix_of(v, "B"), *gains)
    tau = np.asarray(v.get("tau", np.nan), dtype=float)
    return Linear(a, b, P, D, A, np.broadcast_to(tau, np.broadcast_shapes(tau.shape,
                                                                          a.shape[:-2])))


def scaled_matrices(v) -> Scaled:
    """The matrices of Delta(s) (module doc) at the parameters ``v``, as the fields of
    :class:`balancecli.models.base.Scaled` (arrays (..., 2, 2), and tau (...)): scalars
    m1, ..., tau, and the gains whole (:func:`matrix`) or by entries (K, B default 0)."""
    lin = linear_matrices(v)
    T = lin.tau[..., None, None]
    return Scaled(T**2 * lin.a, T * lin.b, T**2 * lin.P, T * lin.D, lin.A + 0 * T, lin.tau)


def simulate(v, *, t_end, theta0, dtheta0=None, fall_angle=np.inf, steps_per_delay=50,
             every=1):
    """The full nonlinear equations (M(theta), Coriolis, sin, tanh) from the constant
    history theta = theta0 on [-tau, 0) (joints last), theta'(0) = dtheta0, by the
    stage-aligned RK4 of :func:`balancecli.numerics.integrate_joints.simulate`. A
    trajectory falls when |theta1| or |theta1 + theta2| (the trunk from the vertical)
    passes ``fall_angle``. Parameters ``v`` as in :func:`scaled_matrices` (gains whole
    or by entries): scalars, or arrays of the batch's shape (one point per trajectory)."""
    from ..numerics import integrate_joints

    alpha = np.stack(np.broadcast_arrays(*(np.asarray(v.get(n, np.inf), dtype=float)
                                           for n in ("alpha1", "alpha2"))), -1)

    def fall(theta):
        return (np.abs(segment_angles(theta)) > fall_angle).any(axis=-1)

    return integrate_joints.simulate(
        lambda th, dth, T: accelerations(th, dth, T, v), tau=v["tau"],
        Kp=matrix_of(v, "Kp"), Kd=matrix_of(v, "Kd"), Ka=matrix_of(v, "Ka"), alpha=alpha,
        K=matrix_of(v, "K"), B=matrix_of(v, "B"), t_end=t_end, theta0=theta0, dtheta0=dtheta0,
        steps_per_delay=steps_per_delay, every=every, fall=fall)


MATRICES = {
    "Kp": Parameter("N m rad-1", "proportional gain matrix", "K_{p,"),
    "Kd": Parameter("N m s rad-1", "derivative gain matrix", "K_{d,"),
    "Ka": Parameter("N m s2 rad-1", "acceleration gain matrix", "K_{a,"),
    "K": Parameter("N m rad-1", "passive stiffness matrix", "K_{"),
    "B": Parameter("N m s rad-1", "passive damping matrix", "B_{"),
}
"""The matrix parameters; the latex field is the symbol's stem (an entry adds 'ij}')."""


def _entries() -> dict[str, Parameter]:
    return {entry(name, i, j): Parameter(par.units, f"{par.long_name}, entry ({i},{j})",
                                         f"${par.latex}{i}{j}}}$")
            for name, par in MATRICES.items() for i, j in ENTRIES}


class AnkleHip(Model):
    """Ankle-hip double inverted pendulum with delayed PDA feedback (module doc)."""

    name = "ankle-hip"
    title = ("ankle-hip double inverted pendulum (sagittal), delayed PDA feedback through "
             "2 x 2 gain matrices")
    references = ("issue 15 and docs/models.md section 4a (equations of motion by "
                  "Lagrange); Winter 2009, Biomechanics and Motor Control of Human Movement, "
                  "4th ed., table 4.1 (the preset); the ankle and hip strategies of Insperger, "
                  "Milton & Stepan 2013, J R Soc Interface 10:20120763")
    joints = 2
    parameter_forms = ("physical",)
    analyses = ("chart", "tau-crit", "hopf", "simulate", "basin")
    matrices = MATRICES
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
        "tau": Parameter("s", "feedback delay", r"$\tau$", True),
        "alpha1": Parameter("N m", "saturation torque of the ankle", r"$\alpha_1$", True),
        "alpha2": Parameter("N m", "saturation torque of the hip", r"$\alpha_2$", True),
        **_entries(),
    }
    body = ("m1", "c1", "I1", "l1", "m2", "c2", "I2")
    defaults = {"g": G_STANDARD, **{entry(n, i, j): 0.0 for n in ("K", "B", "Ka")
                                    for i, j in ENTRIES}}
    chart_required = body + ("tau",) + tuple(entry(n, i, j) for n in ("Kp", "Kd")
                                             for i, j in ENTRIES)
    gains = ("Kp", "Kd", "Ka")
    saturation_name = "alpha1"
    sweepable = tuple(entry(n, i, j) for n in MATRICES for i, j in ENTRIES) + body
    presets = {"winter70": winter(70.0, 1.75)}
    preset_sources = {"winter70": "Winter 2009, Biomechanics and Motor Control of Human "
                                  "Movement, 4th ed., table 4.1, for 70 kg and 1.75 m "
                                  "(docs/models.md section 4a)"}
    control = ("torque", Parameter("N m", "joint torque T (active and passive)", r"$T$"))
    joint_names = "joint: 1 ankle, 2 hip"
    segments = ("legs", "trunk")
    fall_text = "|theta1| or |theta1 + theta2| passed the fall angle"

    @property
    def limits(self) -> tuple[str, ...]:
        return ("alpha1", "alpha2")

    def stem(self, name: str) -> str:
        head = name.split("[")[0]
        return head if head in self.matrices and name != head else name

    def expand(self, name: str, value) -> dict:
        """A matrix given whole -> its four entries."""
        if name not in self.matrices:
            return {name: value}
        X = matrix(value)
        return {entry(name, i, j): X[..., i - 1, j - 1] if X.ndim > 2 else
                float(X[i - 1, j - 1]) for i, j in ENTRIES}

    def resolve(self, v: Values) -> dict:
        out = dict(self.defaults)
        for name, value in v.items():
            out.update(self.expand(name, value))
        return out

    def missing(self, have, required) -> list[str]:
        """A missing entry is named with its matrix (which is what a config gives)."""
        out = []
        for n in required:
            if n in self.matrices and all(entry(n, i, j) in have for i, j in ENTRIES):
                continue
            if n not in have:
                stem = n.split("[")[0]
                out.append(f"'{stem}' (a 2 x 2 matrix; its entry {n} is not set)"
                           if stem in self.matrices else f"'{n}'")
        return out

    def set_parameter(self, v: dict, name: str, value) -> None:
        v.update(self.expand(name, value))

    def acceleration_gain_text(self) -> str:
        return "rho(M0^-1 Ka)"

    def acceleration_gain(self, v: Values):
        """The spectral radius of M0^-1 Ka: the neutral chains lie at ln|kappa| / tau
        (None where M0 is not a mass matrix: :meth:`check` says why)."""
        if not all(n in v for n in self.body) or self.check(v) is not None:
            return None
        return np.abs(np.linalg.eigvals(linear_matrices(v).A)).max(axis=-1)

    def linear(self, v: Values) -> Linear:
        return linear_matrices(v)

    def scaled(self, v: Values) -> Scaled:
        return scaled_matrices(v)

    def saturation(self, v: Values):
        raise NotImplementedError("the ankle-hip model saturates per joint (alpha1, alpha2)")

    def joint_rhs(self, v: Values, saturated: bool = True):
        """(theta, theta', c) -> theta'' of the full equations, c = M0^-1 (Kp theta + Kd
        theta' + Ka theta'')(t - tau) the control argument per unit of M0 (so that the
        linear part is a theta - b theta' - c, :meth:`linear`); ``saturated=False``:
        linear actuators. Joints last; complex arguments allowed."""
        from ..numerics.integrate_joints import torques

        M0, K, B = mass_matrix(0.0, v), matrix_of(v, "K"), matrix_of(v, "B")
        alpha = np.array([v.get(n, np.inf) if saturated else np.inf for n in self.limits],
                         dtype=float)

        def F(theta, dtheta, c):
            T = torques((M0 @ c[..., None])[..., 0], theta, dtheta, alpha, K, B)
            return accelerations(theta, dtheta, T, v)
        return F

    def cubic(self, v: Values, saturated: bool = True):
        """(theta, theta', c) -> the cubic Taylor part of :meth:`joint_rhs`, numerically
        (:func:`balancecli.numerics.normal_form.cubic_part`)."""
        from ..numerics.normal_form import cubic_part

        F = self.joint_rhs(v, saturated)
        return lambda theta, dtheta, c: cubic_part(F, theta, dtheta, c)

    def segment_angles(self, theta):
        return segment_angles(theta)

    def control_output(self, u, v: Values):
        """The joint torques are the control output already [N m]."""
        return u

    def simulate(self, v: Values, **options):
        """Time histories of the full equations (:func:`simulate`, the same keywords)."""
        return simulate(v, **options)

    def _mass_problem(self, v: Values):
        """(the body parameter of the most extreme scale, why) where M0 overflows or is
        not positive definite to rounding -- which for positive masses, lengths and
        inertias only extreme scales cause -- else None."""
        try:
            with np.errstate(over="ignore", invalid="ignore"):
                M0 = mass_matrix(0.0, v)
        except ValueError:  # arrays that do not broadcast: the caller names them
            return None
        finite = bool(np.isfinite(M0).all())
        if finite:
            w = np.linalg.eigvalsh(M0)
            if np.all(w[..., 0] > w[..., -1] / MAX_CONDITION):
                return None

        def scale(n):
            with np.errstate(divide="ignore"):
                return float(np.max(np.abs(np.log10(np.abs(np.asarray(v[n], dtype=float))))))
        odd = max(self.body, key=scale)
        what = "singular to rounding" if finite else "overflow"
        return odd, (f"makes the body's mass matrix M0 {what} (got "
                     f"{float(np.max(np.abs(v[odd]))):g})")

    def violation(self, v: Values, *, nonlinear: bool = True):
        """As every model's, and for the linear analyses too a finite mass matrix."""
        problem = super().violation(v, nonlinear=nonlinear)
        if problem is None and not nonlinear and all(n in v for n in self.body):
            return self._mass_problem(v)
        return problem

    def check(self, v: Values):
        if not all(n in v for n in self.body):
            return None
        return self._mass_problem(v)
