"""Critical delays and the Hopf normal form against closed forms, root tracking,
finite differences and direct simulation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import balancecli
from balancecli.models.single_link import paper_closed_form
from balancecli.numerics.analyses import hopf_generic
from balancecli.numerics.bifurcation import normal_form as nf
from balancecli.numerics.spectrum import crossings, stabilisability

from ..helpers import SINGLE_LINK, hopf_point, simulate_reduced

M = {"J": 60.0, "mgl": 600.0, "k_t": 471.0, "Kp": 1200.0, "Kd": 200.0}  # 2018 point M


def reduced(J, mgl, k_t, Kp, Kd, Ka, b_t=0.0):
    return (mgl - k_t) / J, b_t / J, Kp / J, Kd / J, Ka / J


phys = st.fixed_dictionaries({
    "J": st.floats(30, 90), "mgl": st.floats(400, 900), "k_t": st.floats(0, 350),
    "b_t": st.floats(0, 20), "Kp": st.floats(0, 3000), "Kd": st.floats(20, 600),
    "A": st.floats(-0.5, 0.9), "alpha": st.floats(3, 200)})


@given(phys)
@settings(max_examples=60, deadline=None)
def test_closed_form_tau_c_matches_root_tracking(p):
    """Corrected eqs. 3.8-3.16 (with damping) against the certified count in tau."""
    a, b, P, D, A = reduced(p["J"], p["mgl"], p["k_t"], p["Kp"], p["Kd"], p["A"] * p["J"],
                            p["b_t"])
    assume(P > a * 1.05)
    tau_c, omega_c, status = crossings.first_crossing(a, b, P, D, A)
    assume(status == nf.OK and tau_c < 5)
    t, w = crossings.critical_delay_numeric(a, b, P, D, A, 2 * tau_c)
    assert abs(t - tau_c) <= 1e-9 * tau_c
    assert abs(w - omega_c) <= 1e-8 * omega_c


@given(phys)
@settings(max_examples=60, deadline=None)
def test_normal_form_closed_vs_numeric(p):
    """Closed forms (ours and the paper's 3.17, 4.7, 4.8 as corrected) against the
    numerical normal form (FFT of the cubic terms, Cauchy-integral derivatives)."""
    args = {**{k: p[k] for k in ("J", "mgl", "k_t", "Kp", "Kd", "alpha")}, "Ka": p["A"] * p["J"]}
    a, b, P, D, A = reduced(args["J"], args["mgl"], args["k_t"], args["Kp"], args["Kd"],
                            args["Ka"])
    assume(P > 1.05 * a)
    h = hopf_point(**args)
    assume(h.status == nf.OK)
    n = hopf_generic(SINGLE_LINK, args, h.tau_c, h.omega_c)
    assert abs(n.delta - h.delta) <= 1e-8 * abs(h.delta)
    assert abs(n.gamma - h.gamma) <= 1e-8 * abs(h.gamma)
    g, dg, ds = paper_closed_form(**args, tau_c=h.tau_c, omega_c=h.omega_c)
    # The paper's (3.17) is the tendency of the scaled root s = lambda tau:
    # ds/dtau = i omega + tau gamma; only its real part is tau_c Re(gamma).
    assert abs(g - (1j * h.omega_c + h.tau_c * h.gamma)) <= 1e-10 * abs(g)
    assert abs(dg + ds - h.delta) <= 1e-9 * abs(h.delta)


def test_gamma_matches_finite_differences_of_the_root():
    """gamma = d lambda/d tau (2018 eq. 3.13) against the rightmost root at tau_c +- h."""
    for Ka in (0.0, 24.0, 48.0):
        h = balancecli.hopf(**M, Ka=Ka, alpha=15.0)
        a, _, P, D, A = reduced(**M, Ka=Ka)
        dt = 1e-6
        rp = balancecli.rightmost_root(a=a, P=P, D=D, A=A, tau=h.tau_c + dt)
        rm = balancecli.rightmost_root(a=a, P=P, D=D, A=A, tau=h.tau_c - dt)
        fd = (rp - rm) / (2 * dt)
        assert abs(fd - h.gamma) <= 1e-6 * abs(h.gamma)


def test_table2_against_print():
    """2018 table 2: our values within 1 % of print, except where docs/deviations.md says
    why not (f_c 0.6-0.8 % high in print; Re Delta near its sign change at A = 0.2)."""
    h = balancecli.hopf(**M, Ka=60.0 * np.array([0, 0.2, 0.4, 0.6, 0.8]), alpha=15.0)
    printed = {"tau_c": [0.140, 0.168, 0.196, 0.223, 0.251],
               "re_gamma_scaled": [2.259, 2.054, 1.866, 1.693, 1.535],
               "re_delta": [-656.476, -3.945, 311.721, 467.617, 542.267]}
    for key, vals in printed.items():
        ours = getattr(h, key)
        for i, v in enumerate(vals):
            if key == "re_delta" and i == 1:
                assert np.sign(ours[i]) == np.sign(v)  # -3.45 vs -3.945: sign and sense agree
                continue
            assert abs(ours[i] - v) <= 0.01 * abs(v), (key, i)
    f = h.omega_c / (2 * np.pi)
    assert np.all(np.abs(f / np.array([0.778, 0.710, 0.659, 0.617, 0.583]) - 1) < 0.01)
    assert list(h.sense) == ["supercritical"] * 2 + ["subcritical"] * 3


def test_amplitude_law_against_simulation():
    """At A = 0 just above tau_c the stable limit cycle of the full equation (sin, tanh)
    has the normal-form amplitude sqrt(kappa (tau - tau_c)): within 2 % at 2.5e-4 s, the
    difference growing about in proportion to tau - tau_c (docs/deviations.md)."""
    h = balancecli.hopf(**M, Ka=0.0, alpha=15.0)
    dts = np.array([2.5e-4, 1e-3])
    r = np.sqrt(h.amplitude_coefficient * dts)
    # Start each delay below and above the predicted orbit; both must converge to it.
    tau = np.repeat(h.tau_c + dts, 2)
    start = np.repeat(r, 2) * np.tile([0.8, 1.25], 2)
    tr = simulate_reduced(g=10.0, k=471 / 60, b=0.0, P=20.0, D=200 / 60, A=0.0, tau=tau,
                           t_end=800.0, phi0=start, sat=60 / 15, steps_per_delay=20)
    late = tr.t > tr.t[-1] - 10
    amp = np.array([np.abs(tr.phi[late[:, j], j]).max() for j in range(4)])
    err = amp / np.repeat(r, 2) - 1
    assert np.all(np.abs(err[:2]) < 0.02)
    assert abs(err[0] - err[1]) < 0.002  # converged from both sides
    ratio = err[2:].mean() / err[:2].mean()
    assert 2.5 < ratio < 6  # ~4 for a 4x larger tau - tau_c
    # The paper's (4.5) with -8 instead of -4 would be sqrt(2) too large.
    assert np.all(np.abs(amp[:2] / (np.sqrt(2) * r[0]) - 1) > 0.25)


def test_degenerate_point_and_alpha_scaling():
    """Re Delta = 0 between A = 0.2 and 0.4 (2018 table 2); along alpha only Delta_s
    changes, as 1/alpha^2, so the sense switches at alpha* = sqrt(-Re Delta_s alpha^2 /
    Re Delta_g)."""
    from scipy.optimize import brentq

    A_star = brentq(lambda A: float(balancecli.hopf(**M, Ka=60 * A, alpha=15.0).re_delta),
                    0.2, 0.4, xtol=1e-14)
    assert 0.2 < A_star < 0.21
    assert abs(balancecli.hopf(**M, Ka=60 * A_star, alpha=15.0).re_delta) < 1e-9
    h1 = balancecli.hopf(**M, Ka=12.0, alpha=15.0)
    h2 = balancecli.hopf(**M, Ka=12.0, alpha=30.0)
    assert h1.re_delta_g == pytest.approx(h2.re_delta_g, rel=1e-14)
    assert h2.re_delta_s == pytest.approx(h1.re_delta_s / 4, rel=1e-12)
    alpha_star = np.sqrt(-h1.re_delta_s * 15.0**2 / h1.re_delta_g)
    assert abs(balancecli.hopf(**M, Ka=12.0, alpha=alpha_star).re_delta) < 1e-9 * abs(
        h1.re_delta_s)


def test_status_flags():
    h = hopf_point(J=60, mgl=600, k_t=471, Kp=100, Kd=200, Ka=0, alpha=15)  # P < a
    assert h.status == crossings.UNSTABLE_AT_ZERO_DELAY and np.isnan(h.tau_c)
    assert h.sense == "undefined"
    h = hopf_point(J=60, mgl=600, k_t=471, Kp=1200, Kd=200, Ka=66, alpha=15)  # |A| > 1
    assert h.status == crossings.UNSTABLE_AT_ZERO_DELAY


def test_switches_closed_vs_tracking():
    """All switches up to 3 s for a damped system, both ways, and regained stability."""
    from balancecli.jobs.tau_crit import intervals
    from balancecli.numerics.spectrum.scans import switches_numeric

    a, b, P, D, A = 2.15, 0.3, 20.0, 200 / 60, 0.6
    sw = balancecli.critical_delays(a=a, b=b, P=P, D=D, A=A, tau_max=3.0)
    tn, dn = switches_numeric(a, b, P, D, A, 3.0)
    assert np.allclose(sw.tau, tn, rtol=1e-9)
    assert list(sw.direction * 2) == list(dn)
    assert intervals(sw.tau, sw.n_unstable, 0, 3.0)[0] == (0.0, sw.tau[0])
    # With P > a > 0 F has one positive root, so stability once lost is never regained.
    # With a stiff ankle (a < 0) there are two frequencies and it is (Stepan 1989).
    sw = balancecli.critical_delays(a=-4.0, P=1.0, D=0.5, A=0.0, tau_max=10.0)
    assert list(sw.direction[:3]) == [1, -1, 1]
    ivs = intervals(sw.tau, sw.n_unstable, 0, 10.0)
    assert len(ivs) == 2 and ivs[1] == (sw.tau[1], sw.tau[2])
    tn, dn = switches_numeric(-4.0, 0.0, 1.0, 0.5, 0.0, 10.0)
    assert np.allclose(sw.tau, tn, rtol=1e-8)
    assert list(dn) == list(2 * sw.direction)


@pytest.mark.parametrize("b, ka", [(0.0, 0.0), (0.3, 0.0), (0.0, 0.5), (0.2, 0.5)])
def test_a_crit_numeric(b, ka):
    """The gains search finds stable gains up to a_crit = 2 + 2 ka + 2 b, none above."""
    assert abs(stabilisability.a_crit_numeric(b, ka) - stabilisability.a_crit(b, ka)) < 2e-3


def test_tau_crit_closed_forms():
    """2013 eqs. 4.2, 4.4, 4.8, 4.12: the delay at which a = a_crit, and
    tau_crit,PDA = sqrt(2) tau_crit,PD undamped; the gains search agrees."""
    from balancecli.jobs.tau_crit import tau_crit_numeric

    v = {"J": 53.66, "mgl": 70.9 * 9.81 * 0.87, "k_t": 217.7, "b_t": 4.011}  # loram-jr
    a0, b0 = (v["mgl"] - v["k_t"]) / v["J"], v["b_t"] / v["J"]
    pd = stabilisability.tau_crit(a=a0)
    pda = stabilisability.tau_crit(a=a0, controller="PDA")
    assert pda == pytest.approx(np.sqrt(2) * pd, rel=1e-14)
    for controller, c in (("PD", 2), ("PDA", 4)):
        t = stabilisability.tau_crit(a=a0, b=b0, controller=controller)
        a, b = (v["mgl"] - v["k_t"]) * t**2 / v["J"], v["b_t"] * t / v["J"]
        assert a == pytest.approx(c + 2 * b, rel=1e-12)
    t_num = tau_crit_numeric(SINGLE_LINK, {**v, "tau": 0.2}, 0.0, damped=True)
    assert abs(t_num - stabilisability.tau_crit(a=a0, b=b0)) < 1e-3
