"""One joint is the case m = 1 of the general code: the single-link model's equations
written as a body (:class:`balancecli.models.joints.Body`, one joint) take the matrix
route of every analysis -- det Delta and its engines, the crossings of K(omega), the
matrix normal form, the joints' integrator and collocation -- and agree with the
single-link model's fast path (closed forms, the one-joint engines and integrator)."""

from __future__ import annotations

import numpy as np
import pytest

import balancecli
from balancecli.api import BoundModel
from balancecli.models.joints import Body, joint_model
from balancecli.parameters import Parameter


class Pendulum(Body):
    """J theta'' = m g l sin(theta) + T: the body of the single-link model (its passive
    k_t and b_t are the actuator's K and B, its alpha the limit alpha1)."""

    name = "pendulum"
    title = "inverted pendulum on the ankle"
    references = "Zhang, Stepan & Insperger 2018 (eq. 2.4), as a body of one joint"
    parameters = {"J": Parameter("kg m2", "moment of inertia about the ankle", "$J$", True),
                  "mgl": Parameter("N m", "gravitational torque coefficient", "$mgl$", True)}
    joints = ("ankle",)

    def mass_matrix(self, theta, v):
        return np.asarray(v["J"], dtype=float)[..., None, None] + 0 * theta[..., None]

    def forces(self, theta, dtheta, v):
        return np.asarray(v["mgl"], dtype=float)[..., None] * np.sin(theta)

    def segment_angles(self, theta):
        return theta


GENERAL = joint_model(Pendulum)()
BODY = dict(J=60.0, mgl=600.0)
GAINS = dict(Kp=1200.0, Kd=200.0, Ka=36.0)


def pair(tau=None, **over):
    """(the single-link model's fast path, the body's matrix route) at the same point."""
    sl = {**BODY, **GAINS, "k_t": 471.0, "b_t": 0.0, "alpha": 15.0, **over}
    tau_ = {} if tau is None else {"tau": tau}
    general = {**BODY, **GAINS, "K": sl["k_t"], "B": sl["b_t"], "alpha1": sl["alpha"]}
    general.update({k: sl[k] for k in ("J", "mgl", "Kp", "Kd", "Ka")})
    return (balancecli.model("single-link", **sl, **tau_), BoundModel(GENERAL, **general, **tau_))


def test_the_body_takes_the_matrix_route():
    assert not GENERAL.scalar and GENERAL.joints == 1
    assert balancecli.models.get("single-link").scalar


@pytest.mark.parametrize("tau", [0.05, 0.15, 0.21, 0.3])
@pytest.mark.parametrize("Kd", [60.0, 200.0])
def test_the_spectrum(tau, Kd):
    s, g = pair(tau, Kd=Kd)
    assert complex(g.rightmost_root()) == pytest.approx(complex(s.rightmost_root()), rel=1e-9)
    assert int(g.status()) == int(s.status())
    assert int(g.count_unstable()) == int(s.count_unstable())
    assert float(g.neutral_bound()) == pytest.approx(float(s.neutral_bound()), rel=1e-12)


def test_the_critical_delays():
    s, g = pair(Kd=100.0)
    a, b = s.critical_delays(2.0), g.critical_delays(2.0)
    np.testing.assert_allclose(b.tau, a.tau, rtol=1e-9)
    np.testing.assert_allclose(b.omega, a.omega, rtol=1e-9)
    np.testing.assert_array_equal(b.direction, a.direction)


def test_the_hopf_point_and_its_orbits():
    """The closed forms of one joint (2018 eqs. 3.8-3.17, 4.7-4.8) against the matrix
    normal form and the joints' collocation of the same orbits."""
    s, g = pair()
    hs, hg = s.hopf(), g.hopf()
    for name in ("tau_c", "omega_c", "amplitude_coefficient"):
        assert float(np.real(getattr(hg, name))) == pytest.approx(
            float(np.real(getattr(hs, name))), rel=1e-9), name
    bs = s.continue_orbits(p_range=(0.1, 0.3), amplitude_max=0.05, points=8)
    bg = g.continue_orbits(p_range=(0.1, 0.3), amplitude_max=0.05, points=8)
    assert bs.p.size == bg.p.size > 3
    np.testing.assert_allclose(bg.period, bs.period, rtol=1e-8)
    np.testing.assert_allclose(bg.amplitude, bs.amplitude, rtol=1e-7)
    np.testing.assert_array_equal(bg.n_unstable, bs.n_unstable)


def test_the_simulation_and_the_fall_risk():
    s, g = pair(tau=0.21)
    rs = s.simulate(phi0=[0.05, 0.2], t_end=3.0)
    rg = g.simulate(theta0=[[0.05], [0.2]], t_end=3.0)
    np.testing.assert_allclose(rg.theta[..., 0], rs.theta, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(rg.status, rs.status)
    cs = s.critical_perturbation("lean", (0.0, 0.15), tol=1e-3, horizon=5.0)
    cg = g.critical_perturbation("lean", (0.0, 0.15), tol=1e-3, horizon=5.0)
    assert float(cg.critical_size) == pytest.approx(float(cs.critical_size), rel=1e-12)
