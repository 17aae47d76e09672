"""The ankle-knee-hip body and the m-joint contract it proves (issue 23).

- the equations of motion equal those derived independently from the Lagrangian
  (kinetic and potential energy of the three segments, differentiated numerically),
  and for two segments the chain reproduces the ankle-hip body;
- modal gains Kp = c G0, Kd = d M0, Ka = k M0 decouple the three modes into one-joint
  equations with a = the eigenvalues of M0^-1 G0: the matrix engine's roots are the
  single-link engine's (1e-9);
- general gains: the certified 3 x 3 engine against the Chebyshev generator;
- the matrix numerics for m = 1 are the single-link engine (its fast path), and
  stability switches hold against the certified count between them;
- a body missing a member is refused when registered, naming it.
"""

from __future__ import annotations

import numpy as np
import pytest

from balancecli import models
from balancecli.models import ankle_hip, joints
from balancecli.models.ankle_knee_hip import AnkleKneeHip
from balancecli.numerics.spectrum import crossings, matrix_roots, roots

MODEL = models.get("ankle-knee-hip")
BODY = MODEL.resolve(MODEL.presets["winter70"])


def positions(theta, v, n=3):
    """Centres of mass (n, 2) of the segments at joint angles theta (x forward, y up)."""
    phi = np.cumsum(theta)
    base = np.zeros(2, dtype=theta.dtype)
    out = []
    for i in range(n):
        unit = np.array([np.sin(phi[i]), np.cos(phi[i])])
        out.append(base + v[f"c{i + 1}"] * unit)
        if i < n - 1:
            base = base + v[f"l{i + 1}"] * unit
    return np.array(out)


def lagrangian(theta, dtheta, v, n=3):
    """L = T - V from the segments' positions alone: T = sum m |r'|^2 / 2 + I phi'^2 / 2
    (r' by the complex step of r along theta'), V = g sum m y."""
    h = 1e-20
    rdot = positions(theta + 1j * h * dtheta, v, n).imag / h
    dphi = np.cumsum(dtheta)
    T = sum(0.5 * v[f"m{i + 1}"] * rdot[i] @ rdot[i] + 0.5 * v[f"I{i + 1}"] * dphi[i] ** 2
            for i in range(n))
    V = sum(v["g"] * v[f"m{i + 1}"] * positions(theta, v, n)[i, 1] for i in range(n))
    return T - V


def kinetic_matrix(theta, v, n=3):
    """M(theta) from the kinetic energy, which is quadratic in theta': M_jk =
    T(e_j + e_k) - T(e_j) - T(e_k) (exact to rounding)."""
    def T(dtheta):
        return lagrangian(theta, dtheta, v, n) - lagrangian(theta, 0 * dtheta, v, n)
    e = np.eye(n)
    return np.array([[T(e[j] + e[k]) - T(e[j]) - T(e[k]) for k in range(n)]
                     for j in range(n)])


def euler_lagrange(theta, dtheta, v, n=3, eps=1e-6):
    """(M, Q) of M theta'' = Q from the Lagrangian: M from the kinetic energy
    (:func:`kinetic_matrix`), Q = dL/dtheta - d(M theta')/dtheta theta' by central
    differences in theta."""
    def d(f):
        return np.array([(f(theta + eps * e) - f(theta - eps * e)) / (2 * eps)
                         for e in np.eye(n)])

    dL = d(lambda y: lagrangian(y, dtheta, v, n))
    dp = d(lambda y: kinetic_matrix(y, v, n) @ dtheta)  # row i: d(M theta')/dtheta_i
    return kinetic_matrix(theta, v, n), dL - dp.T @ dtheta


@pytest.mark.parametrize("seed", range(4))
def test_the_equations_of_motion_are_the_lagrangian_ones(seed):
    rng = np.random.default_rng(seed)
    theta, dtheta = rng.uniform(-0.6, 0.6, 3), rng.uniform(-2, 2, 3)
    M, Q = euler_lagrange(theta, dtheta, BODY)
    body = MODEL.plant
    np.testing.assert_allclose(body.mass_matrix(theta, BODY), M, rtol=1e-12)
    np.testing.assert_allclose(body.forces(theta, dtheta, BODY), Q, rtol=1e-7, atol=1e-7)


def test_two_segments_of_the_chain_are_the_ankle_hip_body():
    """The ankle-hip body's closed forms are the Lagrangian's too (two segments)."""
    v = {**models.get("ankle-hip").presets["winter70"], "g": 9.81}
    rng = np.random.default_rng(7)
    theta, dtheta = rng.uniform(-0.5, 0.5, 2), rng.uniform(-2, 2, 2)
    M, Q = euler_lagrange(theta, dtheta, v, n=2)
    np.testing.assert_allclose(ankle_hip.mass_matrix(theta[1], v), M, rtol=1e-12)
    np.testing.assert_allclose(ankle_hip.forces(theta, dtheta, v), Q, rtol=1e-7, atol=1e-7)


def test_the_fast_accelerations_are_the_generic_solve():
    """The ankle-hip body's Cramer's rule is its override of Body.accelerations."""
    body = models.get("ankle-hip").plant
    v = {**models.get("ankle-hip").presets["winter70"], "g": 9.81}
    rng = np.random.default_rng(1)
    th, dth, T = (rng.uniform(-1, 1, (50, 2)) for _ in range(3))
    np.testing.assert_allclose(body.accelerations(th, dth, T, v),
                               joints.Body.accelerations(body, th, dth, T, v), rtol=1e-12)


def test_the_derived_linearisation_is_the_closed_form():
    """G0 by the complex step equals the ankle-hip body's closed form."""
    v = {**models.get("ankle-hip").presets["winter70"], "g": 9.81}
    G0, C0 = joints.stiffness_and_damping(models.get("ankle-hip").plant, v)
    np.testing.assert_allclose(G0, ankle_hip.gravity_stiffness(v), rtol=1e-14)
    assert not C0.any()


@pytest.mark.parametrize("c, d, k, tau", [(1.2, 30.0, 0.4, 0.04), (1.5, 8.0, 0.0, 0.1),
                                          (2.0, 20.0, 0.3, 0.02)])
def test_modal_gains_decouple_into_one_joint_equations(c, d, k, tau):
    M0 = MODEL.plant.mass_matrix(np.zeros(3), BODY)
    G0, _ = joints.stiffness_and_damping(MODEL.plant, BODY)
    v = {**BODY, "tau": tau, "Kp": c * G0, "Kd": d * M0, "Ka": k * M0}
    a = np.linalg.eigvals(np.linalg.solve(M0, G0)).real
    sp1 = roots.rightmost(a * tau**2, 0 * a, c * a * tau**2, d * tau + 0 * a, k + 0 * a)
    sp3 = matrix_roots.rightmost(*MODEL.scaled(v)[:5])
    assert sp3.status[0] == roots.OK and (sp1.status == roots.OK).all()
    assert sp3.n_unstable[0] == sp1.n_unstable.sum()
    lead = sp1.root[np.argmax(sp1.spectral_abscissa)]
    assert abs(sp3.root[0] - lead) <= 1e-9 * (1 + abs(lead))
    # the switches too: the first is the first of the three modes'
    first = min(crossings.first_crossing(ai, 0.0, c * ai, d, k)[0] for ai in a)
    sw = switches_of(v, 0.3)
    assert sw.tau.size and abs(sw.tau[0] - first) <= 1e-9 * first


def switches_of(v, tau_max):
    """The stability switches of the ankle-knee-hip model at ``v``."""
    from balancecli.numerics import analyses

    return analyses.critical_delays(MODEL, v, tau_max)


GENERAL = [
    {"Kp": [[786, 456, 176], [456, 456, 176], [176, 176, 176]],
     "Kd": [[2267, 1411, 617], [1411, 911, 423], [617, 423, 231]],
     "Ka": [[30.2, 18.8, 8.2], [18.8, 12.1, 5.6], [8.2, 5.6, 3.1]]},
    {"Kp": [[900, 300, 100], [400, 500, 150], [150, 200, 180]],
     "Kd": [[2000, 1200, 500], [1300, 900, 400], [600, 400, 250]],
     "Ka": np.zeros((3, 3)), "K": np.diag([0.0, 300.0, 0.0]), "B": np.diag([0.0, 20.0, 5.0])},
]


@pytest.mark.parametrize("gains", GENERAL)
@pytest.mark.parametrize("tau", [0.03, 0.05, 0.08])
def test_general_gains_against_the_generator(gains, tau):
    v = MODEL.resolve({**BODY, **gains, "tau": tau})
    sc = MODEL.scaled(v)
    sp = matrix_roots.rightmost(*sc[:5])
    lead, abscissa, n = matrix_roots.generator_spectrum(*sc[:5], n=80)
    assert sp.status[0] == roots.OK
    assert sp.n_unstable[0] == n
    assert abs(sp.spectral_abscissa[0] - abscissa) <= 1e-9 * (1 + abs(abscissa))


def test_switches_hold_against_the_certified_count():
    v = MODEL.resolve({**BODY, **GENERAL[0]})
    sw = switches_of(v, 0.12)
    assert sw.tau.size >= 3
    edges = np.concatenate([[0.0], sw.tau, [0.12]])
    mids = 0.5 * (edges[1:] + edges[:-1])[1:]
    sp = matrix_roots.rightmost(*MODEL.scaled({**v, "tau": mids})[:5])
    ok = sp.status == roots.OK
    assert ok.sum() >= 3
    np.testing.assert_array_equal(sp.n_unstable[ok], sw.n_unstable[ok])


def test_one_joint_matrices_are_the_single_link_engine():
    """The general matrix route for m = 1 against its fast path, the scalar engine."""
    rng = np.random.default_rng(0)
    n = 300
    alpha, beta, p, d, ka = (rng.uniform(0, 3, n), rng.uniform(-0.2, 0.5, n),
                             rng.uniform(0, 5, n), rng.uniform(0, 3, n),
                             rng.uniform(-0.9, 0.9, n))
    a = roots.rightmost(alpha, beta, p, d, ka)
    b = matrix_roots.rightmost(*(x[:, None, None] for x in (alpha, beta, p, d, ka)))
    np.testing.assert_array_equal(a.status, b.status)
    np.testing.assert_array_equal(a.n_unstable, b.n_unstable)
    ok = a.status == roots.OK
    np.testing.assert_allclose(b.root[ok], a.root[ok], rtol=1e-10)
    for _ in range(20):
        a_, b_, P, D, A = (rng.uniform(1, 20), rng.uniform(0, 1), rng.uniform(20, 200),
                           rng.uniform(1, 30), rng.uniform(-0.8, 0.8))
        one = crossings.stability_switches(a_, b_, P, D, A, 2.0)
        gen = matrix_roots.stability_switches(*(np.array([[x]]) for x in
                                                (1.0, b_, -a_, P, D, A)), 2.0)
        np.testing.assert_allclose(gen.tau, one.tau, rtol=1e-12)
        np.testing.assert_array_equal(gen.n_unstable, one.n_unstable)


def test_det_coefficients_are_the_determinant():
    rng = np.random.default_rng(2)
    mats = [rng.normal(size=(3, 3)) for _ in range(5)]
    coeffs = matrix_roots.det_coefficients(*mats)
    for s in (0.3 + 1.1j, -0.7 + 4j):
        alpha, beta, p, d, ka = mats
        delta = np.eye(3) * s**2 + beta * s - alpha + (p + d * s + ka * s**2) * np.exp(-s)
        value = matrix_roots.characteristic(np.array(s), coeffs)[0]
        assert abs(value - np.linalg.det(delta)) <= 1e-12 * abs(np.linalg.det(delta)) + 1e-12


def test_a_body_missing_a_member_is_refused_naming_it():
    class NoForces(joints.Body):
        name, title, references = "broken", "a body", "none"
        parameters = {"m1": AnkleKneeHip.parameters["m1"]}
        joints = ("ankle",)

        def mass_matrix(self, theta, v):
            return np.ones(theta.shape + (1,))

        def segment_angles(self, theta):
            return theta

    with pytest.raises(TypeError, match="forces"):
        models.register(NoForces)
    assert "broken" not in models.models()


def test_the_model_has_every_analysis_and_the_preset():
    assert MODEL.joints == 3 and MODEL.limits == ("alpha1", "alpha2", "alpha3")
    assert set(MODEL.analyses) == {"chart", "tau-crit", "hopf", "simulate", "basin"}
    assert {"Kp[3,3]", "l2", "I3"} <= set(MODEL.parameters)
    w = BODY
    assert w["m1"] + w["m2"] + w["m3"] == pytest.approx(70 * (2 * 0.0465 + 2 * 0.100 + 0.678))


def test_the_compiled_engine_is_the_numpy_one_for_three_joints():
    """The compiled matrix kernel serves any m: identical verdicts to the numpy engine
    on points around the configs' controller (stable and unstable, several delays)."""
    from balancecli.numerics.engines import kernels

    if kernels._numba() is None:
        pytest.skip("numba is not installed")
    rng = np.random.default_rng(5)
    base = MODEL.resolve({**BODY, **GENERAL[0]})
    n = 60
    v = {**base, "tau": rng.uniform(0.02, 0.08, n), "Kp[1,1]": rng.uniform(700, 1400, n),
         "Kd[1,1]": rng.uniform(2200, 2400, n)}
    sc = MODEL.scaled(v)
    fast = matrix_roots.rightmost(*sc[:5])
    with kernels.numpy_path():
        slow = matrix_roots.rightmost(*sc[:5])
    np.testing.assert_array_equal(fast.status, slow.status)
    np.testing.assert_array_equal(fast.n_unstable, slow.n_unstable)
    ok = fast.status == roots.OK
    assert ok.sum() > n // 2 and len(set(fast.n_unstable[ok])) > 1
    np.testing.assert_allclose(fast.root[ok], slow.root[ok], rtol=1e-9)


def test_the_two_joint_closed_forms_are_the_general_route():
    """Two joints keep closed forms (det X, tr(adj X Y), det Y; the pencil's quadratic in
    z): the fast paths of Leibniz's formula and of the companion matrix."""
    rng = np.random.default_rng(4)
    X, Y = rng.normal(size=(50, 2, 2, 3)), rng.normal(size=(50, 2, 2, 3))
    fast = matrix_roots.pencil_coefficients(X, Y)
    general = matrix_roots.polynomial_det(np.stack([X, Y], -1))
    for k in range(3):
        np.testing.assert_allclose(fast[k], general[..., k], rtol=1e-12, atol=1e-13)
    mats = [rng.normal(size=(2, 2)) for _ in range(6)]
    omega = rng.uniform(0.1, 5, 20)
    z = matrix_roots._z_on_axis(omega, *mats)
    A, C = matrix_roots._pencil(omega, *mats)
    for zw, a, c in zip(z, A, C):
        companion = np.sort_complex(np.linalg.eigvals(-np.linalg.solve(c, a)))
        np.testing.assert_allclose(np.sort_complex(zw), companion, rtol=1e-10)
