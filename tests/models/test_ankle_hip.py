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

import balancecli
from balancecli.models import ankle_hip as ah
from balancecli.numerics.spectrum import generator, matrix_roots, roots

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


# -- simulation of the full equations -------------------------------------------------

def stable_point():
    """A stable modal point with full gain matrices, saturated torques and passive terms."""
    (_, single, v), = modal_gains(np.random.default_rng(31), 1, stable_only=True)
    return {**v, "Kp": v["Kp"] * [[1.0, 1.03], [0.97, 1.0]], "K": np.diag([40.0, 10.0]),
            "B": np.diag([4.0, 1.0]), "alpha1": 120.0, "alpha2": 60.0}


def dop853_reference(v, t_end, theta0, dtheta0):
    """The method of steps with SciPy's DOP853 (rtol 1e-12), interval by interval: the
    delayed state from the dense output of the interval before, the delayed acceleration
    from the equations there (recursively), the history at rest before t = 0."""
    from scipy.integrate import solve_ivp

    tau = v["tau"]
    Kp, Kd, Ka = (ah.matrix(v[k]) for k in ("Kp", "Kd", "Ka"))
    K, B = ah.matrix(v["K"]), ah.matrix(v["B"])
    alpha = np.array([v["alpha1"], v["alpha2"]])
    pieces = []

    def state(t):
        if t < 0 or not pieces:
            return np.asarray(theta0, float), np.zeros(2)
        y = pieces[min(int(t // tau), len(pieces) - 1)](t)
        return y[:2], y[2:]

    def acc(t):
        """theta''(t) on the computed solution (0 before t = 0)."""
        if t < 0:
            return np.zeros(2)
        th, dth = state(t)
        return rhs_at(t, th, dth)

    def rhs_at(t, th, dth):
        pd, dd = state(t - tau)
        c = Kp @ pd + Kd @ dd + Ka @ acc(t - tau)
        T = -alpha * np.tanh(c / alpha) - K @ th - B @ dth
        return ah.accelerations(th, dth, T, v)

    y = np.concatenate([theta0, dtheta0])
    for k in range(int(np.ceil(t_end / tau - 1e-9))):
        sol = solve_ivp(lambda t, y: np.concatenate([y[2:], rhs_at(t, y[:2], y[2:])]),
                        (k * tau, (k + 1) * tau), y, method="DOP853", rtol=1e-12,
                        atol=1e-14, dense_output=True)
        pieces.append(sol.sol)
        y = sol.y[:, -1]
    return state


def test_simulation_against_a_second_integrator():
    """The stage-aligned RK4 against DOP853 on the method of steps, neutral case
    (Ka != 0) with saturation and passive terms: fourth order, and within 1e-9 rad at
    h = tau/64 over 1.5 s."""
    v = stable_point()
    t_end, theta0, dtheta0 = 1.5, np.array([0.02, -0.03]), np.array([0.05, 0.1])
    ref = dop853_reference(v, t_end, theta0, dtheta0)
    errors = []
    for N in (16, 32, 64):
        s = ah.simulate(v, t_end=t_end, theta0=theta0, dtheta0=dtheta0, steps_per_delay=N)
        err = max(np.max(np.abs(s.theta[j] - ref(t)[0])) for j, t in enumerate(s.t)
                  if t <= t_end - 1e-9)
        errors.append(err)
    assert errors[-1] < 1e-9
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 3.5) & (orders < 4.6)), orders


def test_small_motions_decay_at_the_rightmost_root():
    """In the linear range the sway decays at Re lambda of the certified rightmost root:
    the envelope of |theta| over the last delays, fitted, within 2 %."""
    v = stable_point()
    sp = matrix_roots.rightmost(*ah.scaled_matrices(v)[:5])
    rate = sp.spectral_abscissa[0] / v["tau"]
    assert sp.status[0] == roots.OK and rate < 0
    t_end = 12 / -rate
    s = ah.simulate(v, t_end=t_end, theta0=np.array([1e-6, -1e-6]), steps_per_delay=20)
    amp = np.linalg.norm(np.concatenate([s.theta, s.dtheta * v["tau"]], axis=-1), axis=-1)
    period = 2 * np.pi * v["tau"] / max(abs(sp.root[0].imag), 1e-9)
    window = int(min(period, t_end / 24) / (s.t[1] - s.t[0])) + 1
    env = np.array([amp[j:j + window].max() for j in range(0, amp.size - window, window)])
    tt = s.t[: env.size * window: window]
    half = env.size // 2
    fit = np.polyfit(tt[half:], np.log(env[half:]), 1)[0]
    assert fit == pytest.approx(rate, rel=0.02)


def test_a_push_that_is_too_strong_falls():
    """The same point recovers from a small push at the hip and falls from a large one
    (|theta1 + theta2| passes the fall angle); the fall stops the trajectory."""
    v = stable_point()
    s = ah.simulate(v, t_end=5.0, theta0=np.zeros((2, 2)),
                    dtheta0=np.array([[0.0, 0.05], [0.0, 20.0]]), fall_angle=0.5)
    assert list(s.status) == [0, 1]
    assert np.isnan(s.theta[-1, 1]).all() and np.isfinite(s.fall_time[1])
    assert np.abs(s.theta[-1, 0]).max() < 0.05


# -- stability switches in the delay ----------------------------------------------------

def physical(v):
    """M0, B, S = K - G0, Kp, Kd, Ka of a parameter set."""
    return (ah.mass_matrix(0.0, v), ah.matrix(v.get("B", 0.0)),
            ah.matrix(v.get("K", 0.0)) - ah.gravity_stiffness(v),
            *(ah.matrix(v[k]) for k in ("Kp", "Kd", "Ka")))


def test_modal_switches_are_those_of_the_two_single_link_equations():
    """Kp = c G0, Kd = d M0, Ka = k M0: the crossing delays of det Delta are those of
    the two modes' single-link equations (closed forms, corrected 2018 eqs. 3.8-3.16)."""
    from balancecli.numerics.spectrum import crossings

    M0, G0 = ah.mass_matrix(0.0, BODY), ah.gravity_stiffness(BODY)
    mu = np.linalg.eigvals(np.linalg.solve(M0, G0)).real
    for (c, dg, k, _), _, v in modal_gains(np.random.default_rng(40), 8):
        sw = matrix_roots.stability_switches(*physical(v), tau_max=1.0)
        single = [crossings.stability_switches(m, 0.0, c * m, dg, k, 1.0) for m in mu]
        expected = np.sort(np.concatenate([s.tau for s in single]))
        np.testing.assert_allclose(sw.tau, expected, rtol=1e-10)
        n0 = sum(crossings.unstable_at_zero_delay(m, 0.0, c * m, dg, k) for m in mu)
        assert sw.n_unstable[-1] == n0 + 2 * sw.direction.sum()


def test_switch_counts_agree_with_the_certified_engine():
    """General gain matrices with passive terms: between consecutive switches the
    certified engine counts the unstable roots the switches predict."""
    rng = np.random.default_rng(41)
    checked = 0
    for _, _, v in modal_gains(rng, 6, stable_only=True):
        w = {**v, "K": np.diag([30.0, 5.0]), "B": np.diag([3.0, 0.5])}
        for name in ("Kp", "Kd", "Ka"):
            w[name] = v[name] * (1 + 0.05 * rng.normal(size=(2, 2)))
        sw = matrix_roots.stability_switches(*physical(w), tau_max=0.6)
        edges = np.concatenate([[0.0], sw.tau, [0.6]])
        mids = 0.5 * (edges[:-1] + edges[1:])
        expect = np.concatenate([[sw.n_unstable[0] - 2 * sw.direction[0]] if sw.tau.size
                                 else [matrix_roots.unstable_at_zero_delay(*physical(w))],
                                 sw.n_unstable])
        sc = ah.scaled_matrices({**w, "tau": mids})
        sp = matrix_roots.rightmost(*sc[:5])
        ok = sp.status == roots.OK
        np.testing.assert_array_equal(sp.n_unstable[ok], expect[ok])
        checked += ok.sum()
    assert checked >= 12


EXTREME_GAINS = [  # crossing frequencies above 400 rad/s, the cap main had (issue 21)
    (np.diag([1e8, 1e8]), np.array([[831.0, 226.0], [226.0, 85.0]])),  # 1109, 7159 rad/s
    (np.diag([4e6, 1e6]), np.diag([3e4, 1e4])),                        # 342, 5898 rad/s
    (np.array([[2e6, 5e5], [5e5, 5e5]]), np.array([[2e3, 500.0], [500.0, 300.0]])),  # 427
]


@pytest.mark.parametrize("Kp, Kd", EXTREME_GAINS)
def test_switches_at_extreme_gains_hold_against_the_certified_count(Kp, Kd):
    """Gains so high that the crossing frequencies lie far above any fixed search range:
    the switches come from the roots of the crossing polynomial, with no cap, and the
    certified engine counts, between consecutive switches, the unstable roots they
    predict (main, capped at 400 rad/s, gave "stable for 0 < tau < 0.6 s" for the first
    gains while the certified count at 0.1 s is 264)."""
    v = {**BODY, "Kp": Kp, "Kd": Kd, "Ka": np.zeros((2, 2))}
    sw = matrix_roots.stability_switches(*physical(v), tau_max=0.6)
    edges = np.concatenate([[0.0], sw.tau, [0.6]])
    mids = 0.5 * (edges[:-1] + edges[1:])
    expect = np.concatenate([[matrix_roots.unstable_at_zero_delay(*physical(v))],
                             sw.n_unstable])
    pick = np.unique(np.r_[0:6, np.linspace(0, mids.size - 1, 10).astype(int)])
    sp = matrix_roots.rightmost(*ah.scaled_matrices({**v, "tau": mids[pick]})[:5])
    ok = sp.status == roots.OK
    assert ok.sum() >= 6 and expect[pick][ok].max() >= 20
    np.testing.assert_array_equal(sp.n_unstable[ok], expect[pick][ok])
    # every crossing frequency makes the crossing matrix K(omega) singular, with |z| = 1
    w = np.unique(sw.omega)
    assert w.max() > 400
    sigma, mats = matrix_roots._frequency_scale(*physical(v))
    K = matrix_roots.crossing_matrix_coefficients(*mats)
    for nu in w / sigma:
        sv = np.linalg.svd(np.polynomial.polynomial.polyval(nu, K),
                           compute_uv=False)
        assert sv[-1] <= 1e-9 * sv[0]
    z = np.abs(matrix_roots._z_on_axis(w, *physical(v)))
    assert np.all(np.min(np.abs(z - 1), axis=-1) < 1e-9)


@pytest.mark.parametrize("Kp, Kd", EXTREME_GAINS)
def test_the_first_hopf_point_at_extreme_gains(Kp, Kd):
    """The first Hopf point is the first switch, and the certified count is 0 just
    below it and 2 just above (main reported a later crossing, status ok, for the last
    two gains and none for the first)."""
    m = balancecli.model("ankle-hip", **BODY, Kp=Kp, Kd=Kd)
    h = m.hopf()
    assert h.status == 0
    v = {**BODY, "Kp": Kp, "Kd": Kd, "Ka": np.zeros((2, 2))}
    sw = matrix_roots.stability_switches(*physical(v), tau_max=0.6)
    assert h.tau_c == pytest.approx(sw.tau[0], rel=1e-12)
    sp = matrix_roots.rightmost(*ah.scaled_matrices(
        {**v, "tau": h.tau_c * np.array([0.95, 1.05])})[:5])
    counts = [n if s == roots.OK else None for n, s in zip(sp.n_unstable, sp.status)]
    assert counts[1] == 2 and counts[0] in (0, None)


def test_a_root_cluster_at_a_short_delay_is_not_counted_unstable():
    """Acceleration feedback and delays of 1-2 ms: three roots within ~tau of the origin
    misled the axis count into 2 unstable roots, status ok, where every root is stable
    (the generator's count, and the switches: the first is at 4.2 ms). Both engines now
    give the generator's count or flag the point."""
    from balancecli.numerics.engines import kernels

    v = {**BODY, "Kp": np.array([[1578.06, 66.57], [66.57, 2229.94]]),
         "Kd": np.diag([197.91, 748.88]), "Ka": np.diag([2.439, 1.4706])}
    assert matrix_roots.stability_switches(*physical(v), tau_max=0.01).tau[0] > 0.004
    taus = np.array([1e-3, 2e-3, 3e-3])
    sc = ah.scaled_matrices({**v, "tau": taus})
    truth = [matrix_roots.generator_spectrum(*(m[i] if np.ndim(m) == 3 else m
                                               for m in sc[:5]), n=64)[2]
             for i in range(taus.size)]
    assert truth == [0, 0, 0]
    spectra = [matrix_roots.rightmost(*sc[:5])]
    with kernels.numpy_path():
        spectra.append(matrix_roots.rightmost(*sc[:5]))
    for sp in spectra:
        ok = sp.status == roots.OK
        assert ok[-1]
        np.testing.assert_array_equal(sp.n_unstable[ok], np.array(truth)[ok])


def test_short_delays():
    """tau = 0.02 s with diagonal ankle and hip gains (scaled roots small against 1,
    where the delay-free roots seed Newton): spectral abscissae and counts as the
    generator's, stable and unstable points both present."""
    rng = np.random.default_rng(42)
    n = 30
    Kp = np.zeros((n, 2, 2))
    Kd = np.zeros((n, 2, 2))
    Kp[:, 0, 0], Kp[:, 1, 1] = rng.uniform(0, 3000, n), 400.0
    Kd[:, 0, 0], Kd[:, 1, 1] = rng.uniform(0, 600, n), 60.0
    M0 = ah.mass_matrix(0.0, BODY)
    sc = ah.scaled_matrices({**BODY, "tau": np.full(n, 0.02), "Kp": Kp, "Kd": Kd,
                             "Ka": 0.2 * M0})
    mats = [np.broadcast_to(m, (n, 2, 2)) for m in sc[:5]]
    sp = matrix_roots.rightmost(*mats)
    reference = [matrix_roots.generator_spectrum(*(m[i] for m in mats), n=64) for i in range(n)]
    assert (sp.status == roots.OK).all()
    np.testing.assert_allclose(sp.spectral_abscissa, [r[1] for r in reference], atol=1e-8)
    np.testing.assert_array_equal(sp.n_unstable, [r[2] for r in reference])
    assert 0 < np.sum(sp.n_unstable == 0) < n


def test_critical_delay_is_the_first_mode_to_lose_stability():
    """Modal gains: tau_c of the two-joint body is the smaller of the two modes'
    closed-form critical delays (corrected 2018 eqs. 3.11-3.16); beyond it the certified
    engine finds a pair in the right half-plane, before it none."""
    from balancecli.numerics.spectrum import crossings

    M0, G0 = ah.mass_matrix(0.0, BODY), ah.gravity_stiffness(BODY)
    mu = np.linalg.eigvals(np.linalg.solve(M0, G0)).real
    for (c, dg, k, _), _, v in modal_gains(np.random.default_rng(43), 6, stable_only=True):
        tau_c, omega_c, status = matrix_roots.critical_delay(*physical(v), tau_max=2.0)
        single = crossings.first_crossing(mu, 0.0, c * mu, dg, k)
        assert status == crossings.OK and (single[2] == crossings.OK).all()
        assert tau_c == pytest.approx(np.min(single[0]), rel=1e-10)
        assert omega_c == pytest.approx(single[1][np.argmin(single[0])], rel=1e-10)
        sc = ah.scaled_matrices({**v, "tau": np.array([0.999 * tau_c, 1.001 * tau_c])})
        assert list(matrix_roots.rightmost(*sc[:5]).n_unstable) == [0, 2]
    unstable = {**BODY, "tau": 0.1, "Kp": 0.5 * G0, "Kd": 10 * M0, "Ka": 0 * M0}
    assert matrix_roots.critical_delay(*physical(unstable), 1.0)[2] == \
        crossings.UNSTABLE_AT_ZERO_DELAY
