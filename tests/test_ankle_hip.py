"""The ankle-hip model (issue 15): its linearisation and the matrix characteristic
equation, checked against closed forms and the single-link engine.

- det Delta(s) from its polynomial coefficients equals the determinant of the matrix;
- the generator of the matrix equation is the single-link generator for one joint;
- the nonlinear equations of motion linearise to M0 and G0 (complex step);
- modal decoupling: with Kp = c G0, Kd = d M0, Ka = k M0 the equation splits into two
  single-link equations with a = mu_i, the eigenvalues of M0^-1 G0; the two-link
  rightmost root equals the larger of the certified single-link ones to 1e-10 and the
  unstable counts add up.
"""

from __future__ import annotations

import numpy as np
import pytest

from balancecli.models import ankle_hip as ah
from balancecli.numerics import generator, matrix_roots, roots

BODY = {**ah.winter(70.0, 1.75), "g": 9.81}


def test_winter_preset_is_a_plausible_body():
    """Both legs and the HAT carry 97.1 % of the body mass (the feet stay on the
    ground); the centres of mass lie within their links; upright, both modes fall."""
    assert (BODY["m1"] + BODY["m2"]) / 70.0 == pytest.approx(2 * (0.0465 + 0.100) + 0.678)
    assert BODY["l1"] == pytest.approx((0.530 - 0.039) * 1.75)
    assert 0 < BODY["c1"] < BODY["l1"] and 0 < BODY["c2"] < (0.818 - 0.530) * 1.75
    M0, G0 = ah.mass_matrix(0.0, BODY), ah.gravity_stiffness(BODY)
    assert np.all(np.linalg.eigvalsh(M0) > 0)
    assert np.all(np.linalg.eigvals(np.linalg.solve(M0, G0)).real > 0)


def test_the_equations_of_motion_linearise_to_M0_and_G0():
    """d theta''/d(theta, torque) at upright by the complex step: M0^-1 G0 and M0^-1."""
    M0, G0 = ah.mass_matrix(0.0, BODY), ah.gravity_stiffness(BODY)
    h = 1e-30
    zero = np.zeros(2, dtype=complex)
    J_theta = np.array([ah.accelerations(zero + 1j * h * e, zero, zero, BODY).imag / h
                        for e in np.eye(2)]).T
    J_torque = np.array([ah.accelerations(zero, zero, zero + 1j * h * e, BODY).imag / h
                         for e in np.eye(2)]).T
    np.testing.assert_allclose(J_theta, np.linalg.solve(M0, G0), rtol=1e-13)
    np.testing.assert_allclose(J_torque, np.linalg.inv(M0), rtol=1e-13)
    # velocities enter quadratically only: no linear term
    J_dtheta = np.array([ah.accelerations(zero, zero + 1j * h * e, zero, BODY).imag / h
                         for e in np.eye(2)]).T
    assert np.all(J_dtheta == 0)


def test_the_quasi_polynomial_is_the_determinant():
    rng = np.random.default_rng(15)
    mats = rng.normal(size=(5, 20, 2, 2)) * np.array([30, 1, 40, 5, 0.4])[:, None, None, None]
    coeffs = matrix_roots.det_coefficients(*mats)
    s = rng.normal(size=20) * 3 + 1j * rng.normal(size=20) * 10
    alpha, beta, p, d, ka = mats
    z = s[:, None, None]
    direct = np.linalg.det(np.eye(2) * z**2 + beta * z - alpha + (p + d * z + ka * z**2)
                           * np.exp(-z))
    value, slope, _ = matrix_roots.characteristic(s, coeffs)
    np.testing.assert_allclose(value, direct, rtol=1e-12)
    eps = 1e-7
    numeric = (matrix_roots.characteristic(s + eps, coeffs)[0]
               - matrix_roots.characteristic(s - eps, coeffs)[0]) / (2 * eps)
    np.testing.assert_allclose(slope, numeric, rtol=1e-6)


def test_for_one_joint_the_generator_is_the_single_link_one():
    for point in [(3.0, 0.2, 5.0, 1.5, 0.4), (1.2, 0.0, 2.5, 0.9, -0.6)]:
        np.testing.assert_array_equal(generator.system_generator_matrix(*point, n=24),
                                      generator.generator_matrix(*point, n=24))


@pytest.mark.parametrize("seed", range(4))
def test_modal_decoupling(seed):
    """Kp = c G0, Kd = dg M0, Ka = k M0 (K = B = 0): modes with a = mu_i."""
    rng = np.random.default_rng(seed)
    M0, G0 = ah.mass_matrix(0.0, BODY), ah.gravity_stiffness(BODY)
    mu = np.linalg.eigvals(np.linalg.solve(M0, G0)).real
    for _ in range(6):
        c, dg, k, tau = rng.uniform(0.8, 3.0), rng.uniform(0.1, 2.0), rng.uniform(-0.7, 0.7), \
            rng.uniform(0.05, 0.3)
        v = {**BODY, "tau": tau, "Kp": c * G0, "Kd": dg * M0, "Ka": k * M0}
        sc = ah.scaled_matrices(v)
        lead, abscissa, n_two = matrix_roots.generator_spectrum(*sc[:5], n=48)
        single = roots.rightmost(tau**2 * mu, 0.0, c * tau**2 * mu, dg * tau, k)
        assert (single.status == roots.OK).all()
        best = np.argmax(single.spectral_abscissa)
        assert abs(abscissa - single.spectral_abscissa[best]) <= 1e-10
        if np.isfinite(single.root[best]):
            assert abs(lead - single.root[best]) <= 1e-10 * (1 + abs(lead))
        assert n_two == single.n_unstable.sum()


def modal_gains(rng, n, stable_only=False):
    """(c, d, k, tau) of the modal form, drawn at random (optionally where both modes
    are stable, by the single-link engine), and the parameters they give."""
    M0, G0 = ah.mass_matrix(0.0, BODY), ah.gravity_stiffness(BODY)
    mu = np.linalg.eigvals(np.linalg.solve(M0, G0)).real
    out = []
    for _ in range(100 * n):  # a quarter of the draws is stable
        if len(out) == n:
            break
        tau = rng.uniform(0.05, 0.2)
        c, dg, k = rng.uniform(1.0, 2.0), rng.uniform(0.2, 1.5) / tau, rng.uniform(-0.5, 0.7)
        single = roots.rightmost(tau**2 * mu, 0.0, c * tau**2 * mu, dg * tau, k)
        if stable_only and single.n_unstable.max() != 0:
            continue
        out.append(((c, dg, k, tau), single,
                    {**BODY, "tau": tau, "Kp": c * G0, "Kd": dg * M0, "Ka": k * M0}))
    assert len(out) == n
    return out


def stack(points):
    mats = [ah.scaled_matrices(v) for v in points]
    return [np.array([m[i] for m in mats]) for i in range(5)]


def test_modal_decoupling_of_the_certified_engine():
    """The certified two-joint engine (argument principle and Newton on det Delta) at
    120 random modal points: the rightmost root of the larger mode to 1e-10, the counts
    added, every point certified."""
    draws = modal_gains(np.random.default_rng(150), 120)
    sp = matrix_roots.rightmost(*stack([v for _, _, v in draws]))
    assert (sp.status == roots.OK).all()
    for i, (_, single, _) in enumerate(draws):
        best = np.argmax(single.spectral_abscissa)
        assert abs(sp.spectral_abscissa[i] - single.spectral_abscissa[best]) <= 1e-10
        if np.isfinite(single.root[best]):
            assert abs(sp.root[i] - single.root[best]) <= 1e-10 * (1 + abs(sp.root[i]))
        assert sp.n_unstable[i] == single.n_unstable.sum()


def test_the_certified_engine_against_the_generator_on_general_gains():
    """Full 2 x 2 gain matrices (the modal ones of stable points perturbed by 5 %, with
    passive stiffness and damping): the spectral abscissa equals the generator's (n = 64)
    to 1e-8 and the unstable counts agree, at points stable and unstable."""
    rng = np.random.default_rng(151)
    draws = modal_gains(rng, 40, stable_only=True) + modal_gains(rng, 20)
    points = []
    for _, _, v in draws:
        w = dict(v)
        for name in ("Kp", "Kd", "Ka"):
            w[name] = v[name] * (1 + 0.05 * rng.normal(size=(2, 2)))
        w["K"], w["B"] = np.abs(rng.normal(size=(2, 2))) * 30, np.abs(rng.normal(size=(2, 2)))
        points.append(w)
    mats = stack(points)
    sp = matrix_roots.rightmost(*mats)
    assert (sp.status == roots.OK).all()
    reference = [matrix_roots.generator_spectrum(*(m[i] for m in mats), n=64)
                 for i in range(len(points))]
    np.testing.assert_allclose(sp.spectral_abscissa, [r[1] for r in reference], atol=1e-8)
    np.testing.assert_array_equal(sp.n_unstable, [r[2] for r in reference])
    assert 10 <= np.sum(sp.n_unstable == 0) < len(points)


def test_neutral_chains_beyond_the_axis_are_flagged():
    """max|kappa| > 1: infinitely many unstable roots; = 1: the degenerate boundary."""
    (_, _, v), = modal_gains(np.random.default_rng(3), 1)
    M0 = ah.mass_matrix(0.0, BODY)
    cases = [{**v, "Ka": M0 @ np.diag([0.5, 1.3])}, {**v, "Ka": M0 @ np.diag([1.0, 0.2])}]
    sp = matrix_roots.rightmost(*stack(cases))
    assert list(sp.status) == [roots.NEUTRAL_UNSTABLE, roots.NEUTRAL_DEGENERATE]
