"""The stick on the fingertip, through every generic path, against closed forms (2013
sec. 4 with a = 3 g/(2 l)), the single-link model's linear verdicts, root tracking and
long simulations of the full equation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import balancecli
from balancecli import models
from balancecli.jobs import tau_crit
from balancecli.models.stick import Stick
from balancecli.numerics import analyses
from balancecli.numerics.integration import integrate
from balancecli.numerics.spectrum import crossings, stabilisability

STICK = models.get("stick")
G = 9.81
H = dict(l=0.32, kp=10.2, kd=2.5, ka=0.1493, u_max=10.0)  # configs/stick/hopf.yaml


def as_single_link(l, kp, kd, ka, tau):
    """The same linear equation in the single-link model's 2018 parameters."""
    B = 1.5 / np.asarray(l, dtype=float)
    return dict(a=B * G, P=B * kp, D=B * kd, A=B * ka, tau=tau)


@given(st.floats(0.15, 1.5), st.floats(0.0, 40.0), st.floats(0.0, 8.0), st.floats(-0.2, 0.2),
       st.floats(0.02, 0.5))
@settings(max_examples=40, deadline=None)
def test_linear_verdicts_equal_the_single_link_models(l, kp, kd, ka, tau):
    """Roots, unstable counts and flags are those of the pendulum with a = 3 g/(2 l) and
    the gains scaled by 3/(2 l): exactly, not approximately."""
    stick = balancecli.model("stick", l=l, kp=kp, kd=kd, ka=ka, tau=tau)
    z = as_single_link(l, kp, kd, ka, tau)
    for name in ("rightmost_root", "count_unstable", "status", "spectral_abscissa"):
        ours, theirs = getattr(stick, name)(), getattr(balancecli, name)(**z)
        assert np.array_equal(ours, theirs, equal_nan=True), name


def test_grid_verdicts_equal_the_single_link_models():
    l, tau = np.meshgrid(np.linspace(0.2, 1.2, 23), np.linspace(0.05, 0.4, 19))
    stick = balancecli.model("stick", l=l, tau=tau, kp=15.0, kd=3.0, ka=0.15)
    z = as_single_link(l, 15.0, 3.0, 0.15, tau)
    assert np.array_equal(stick.count_unstable(), balancecli.count_unstable(**z))
    assert np.array_equal(stick.status(), balancecli.status(**z))
    assert (stick.count_unstable() == 0).any() and (stick.count_unstable() > 0).any()


@pytest.mark.parametrize("ka", [0.0, 0.5, 0.9])
def test_critical_length_and_delay_closed_forms(ka):
    """2013 sec. 4 with a = 3 g/(2 l), b = 0: no gains stabilise once a tau^2 > 2 + 2 ka,
    so l_crit = 3 g tau^2 / (4 (1 + ka)) and tau_crit = sqrt(4 l (1 + ka) / (3 g)); the
    generic root finding on a(l) and the gains search (chart engine) agree."""
    v = STICK.resolve(STICK.presets["milton2016"])
    l_crit = tau_crit.critical_parameter(STICK, v, "l", ka, damped=True)
    assert l_crit == pytest.approx(3 * G * v["tau"] ** 2 / (4 * (1 + ka)), rel=1e-12)
    lin = STICK.linear(v)
    t_closed = float(stabilisability.tau_crit_of_ka(a=lin.a, b=lin.b, ka=ka))
    assert t_closed == pytest.approx(np.sqrt(4 * v["l"] * (1 + ka) / (3 * G)), rel=1e-14)
    assert abs(tau_crit.tau_crit_numeric(STICK, v, ka, damped=True) - t_closed) < 1e-3
    # Just longer than l_crit some gains stabilise; just shorter none do.
    for factor, expect in ((1.02, True), (0.98, False)):
        sc = STICK.scaled({**v, "l": factor * l_crit})
        ok, _ = stabilisability.stabilisable(sc.alpha, sc.beta, ka)
        assert bool(ok[0]) is expect


def test_hopf_point_closed_form_crossing_vs_root_tracking():
    lin = STICK.linear(STICK.resolve(H))
    a, b, P, D, A = (float(x) for x in lin[:5])
    tau_c, omega_c, status = crossings.first_crossing(a, b, P, D, A)
    assert status == crossings.OK
    t, w = (float(x[0]) for x in crossings.critical_delay_numeric(a, b, P, D, A, 2 * tau_c))
    assert t == pytest.approx(float(tau_c), rel=1e-9)
    assert w == pytest.approx(float(omega_c), rel=1e-8)


class StickWithoutTilt(Stick):
    """The stick with the fingertip's push not projected by cos(phi): a wrong model, to
    show that the amplitude check below can fail."""

    name = ""

    def rhs(self, v, geometric=True):
        a = 1.5 * v.get("g", G) / np.asarray(v["l"])
        return lambda phi, dphi, u: a * np.sin(phi) - u


def test_amplitude_law_against_simulation():
    """Just above tau_c (supercritical) the stable limit cycle of the full equation
    (sin, cos, tanh) has the generic normal form's amplitude sqrt(kappa (tau - tau_c)):
    within 2 % (0.13 % measured at 1e-4 s, 0.5 % at 4e-4 s, the difference growing in
    proportion), approached from inside and outside. Without the cos(phi) factor the
    cubic coefficient, and so kappa, would be far off."""
    v = STICK.resolve(H)
    h = analyses.hopf(STICK, v)
    assert h.sense == "supercritical"
    dts = np.array([1e-4, 4e-4])
    r = np.sqrt(h.amplitude_coefficient * dts)
    tau = np.repeat(h.tau_c + dts, 2)
    start = np.repeat(r, 2) * np.tile([0.8, 1.25], 2)
    batch = {**{k: np.full(4, x) for k, x in v.items()}, "tau": tau}
    tr = integrate.simulate(STICK, batch, t_end=800.0, phi0=start, steps_per_delay=20)
    late = tr.t > tr.t[-1] - 10
    amp = np.array([np.abs(tr.phi[late[:, j], j]).max() for j in range(4)])
    err = amp / np.repeat(r, 2) - 1
    assert np.all(np.abs(err) < 0.02)
    assert abs(err[0] - err[1]) < 1e-3  # the same orbit from both sides
    assert 2.5 < err[2:].mean() / err[:2].mean() < 6  # ~4 for 4x the distance
    wrong = analyses.hopf_generic(StickWithoutTilt(), v)
    assert abs(wrong.amplitude_coefficient / h.amplitude_coefficient - 1) > 0.2


def test_numerical_branch_starts_on_the_normal_form():
    br = balancecli.model("stick", **H).continue_orbits(p_range=(0.2, 0.26),
                                                         amplitude_max=0.3, points=30)
    assert br.stable[:5].all() and br.residual.max() < 1e-9
    assert br.trivial_error[:10].max() < 1e-9  # (it grows with the period near the end)
    rel = br.amplitude[0] / br.amplitude_normal_form[0] - 1
    assert abs(rel) < 1e-2


def test_linear_decay_rate_is_the_rightmost_root():
    """Small leans (the linear regime) decay at the rightmost root's real part."""
    v = {**STICK.resolve(H), "tau": 0.23}
    lam = balancecli.model("stick", **v).rightmost_root()
    s = integrate.simulate(STICK, v, t_end=20.0, phi0=1e-7, steps_per_delay=40)
    t, phi = s.t.ravel(), np.abs(s.phi.ravel())
    peaks = [i for i in range(1, t.size - 1) if phi[i] >= phi[i - 1] and phi[i] > phi[i + 1]
             and t[i] > 5]
    rate = np.polyfit(t[peaks], np.log(phi[peaks]), 1)[0]
    assert rate == pytest.approx(lam.real, rel=2e-3)


def test_generic_routes_equal_the_single_link_fast_paths():
    """The base class's generic remainder, complex-step partials and numerical cubic part
    against the single-link model's exact overrides (as scipy.stats checks _ppf)."""
    from balancecli.models.base import Model
    from balancecli.numerics.bifurcation.normal_form import orbit_samples

    sl = models.get("single-link")
    v = dict(J=60.0, mgl=600.0, k_t=471.0, b_t=1.0, Kp=1200.0, Kd=200.0, Ka=36.0, alpha=15.0)
    phi, dphi, c = orbit_samples(3.8, 0.2227, 20.0, 10 / 3, 0.6)
    phi, u = 0.1 * phi, 0.3 * c
    assert np.allclose(Model.remainder(sl, v)(phi, dphi, u), sl.remainder(v)(phi, dphi, u),
                       rtol=0, atol=1e-14)
    fp, fd, fu = sl.partials(v)(phi, dphi, u)
    assert np.allclose(fp, 10.0 * np.cos(phi) - 471 / 60, rtol=1e-14)
    assert np.allclose(fd, -1 / 60, rtol=1e-14) and np.allclose(fu, -1.0, rtol=1e-14)
    exact = sl.cubic(v)(phi, dphi, c)
    assert np.allclose(Model.cubic(sl, v)(phi, dphi, c), exact, rtol=0,
                       atol=1e-12 * np.abs(exact).max())


def test_the_stick_has_every_analysis():
    m = balancecli.model("stick", l=0.5, kp=15.0, kd=3.0, ka=0.15, tau=0.15, u_max=10.0)
    assert m.count_unstable() == 0 and m.status() == 0
    assert m.neutral_bound() == pytest.approx(np.log(0.45) / 0.15)
    sw = m.critical_delays(tau_max=1.0)
    assert sw.tau[0] == pytest.approx(float(m.hopf().tau_c), rel=1e-12)
    r = m.simulate(phi0=np.array([0.05, 0.9]), t_end=10.0)
    assert r.status.tolist() == [integrate.OK, integrate.FELL]
    assert np.nanmax(np.abs(r.torque)) <= 10.0 + 1e-12  # the fingertip's limit u_max
