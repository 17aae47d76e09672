"""Characteristic roots against closed forms, limits and a second method.

Every reference here is independent of the chart engine (Newton + argument principle):
closed forms of Insperger et al. 2013 (section 4, appendix A) and Zhang et al. 2018
(eqs. 3.8-3.16, with the corrected sign of 2AP, docs/deviations.md), and the
Chebyshev discretisation of the infinitesimal generator (balancecli.generator).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import balancecli
from balancecli.numerics.spectrum import dcurves, generator, roots

TOL = 1e-10  # root accuracy promised by docs/models.md section 5


def spectrum(alpha, beta, p, d, ka):
    return roots.rightmost(*(np.atleast_1d(np.asarray(x, dtype=float))
                             for x in (alpha, beta, p, d, ka)))


def test_characteristic_zero_at_known_root():
    # Without control D(s) = s^2 + beta s - alpha: roots (-beta +- sqrt(beta^2 + 4 alpha))/2.
    alpha, beta = 0.7, 0.3
    sp = spectrum(alpha, beta, 0, 0, 0)
    expected = (-beta + np.sqrt(beta**2 + 4 * alpha)) / 2
    assert sp.status[0] == roots.OK
    assert sp.n_unstable[0] == 1
    assert abs(sp.root[0] - expected) < TOL


@pytest.mark.parametrize("a_crit, beta, ka", [
    (2.0, 0.0, 0.0),          # PD, 2013 eq. 4.1
    (2.0 + 2 * 0.3, 0.3, 0.0),  # PD damped, eq. 4.3
    (2.0 + 2 * 0.5, 0.0, 0.5),  # PDA, eq. 4.7 (2 + 2 ka)
    (2.0 + 2 * 0.5 + 2 * 0.2, 0.2, 0.5),  # PDA damped, 2 + 2 ka + 2 b (before eq. 4.11)
])
def test_stable_domain_vanishes_at_a_crit(a_crit, beta, ka):
    """Below a_crit some gains stabilise; the domain shrinks towards (a, a) and is gone
    above a_crit (2013 appendix A.3)."""
    def stable_fraction(alpha, width):
        kp, kd = np.meshgrid(np.linspace(alpha, alpha + 2 * width, 81),
                             np.linspace(alpha - width, alpha + 3 * width, 81))
        sp = roots.rightmost(alpha + 0 * kp, beta + 0 * kp, kp, kd, ka + 0 * kp)
        assert np.all(sp.status != roots.DISAGREE)
        return np.mean(sp.n_unstable == 0)

    # Below a_crit: a window scaled with the distance to a_crit holds stable gains, a
    # shrinking share of it; above a_crit not even a wide window around (a, a) does.
    below = [stable_fraction(f * a_crit, (1 - f) * a_crit) for f in (0.5, 0.75, 0.9)]
    assert below[0] > below[1] > below[2] > 0
    for f in (1.03, 1.1, 1.3):
        assert stable_fraction(f * a_crit, 1.0) == 0


@given(alpha=st.floats(0.01, 3), p_frac=st.floats(0, 1), d=st.floats(-5, 5),
       ka=st.floats(-0.95, 0.95), beta=st.floats(0, 1))
@settings(max_examples=60, deadline=None)
def test_p_below_a_is_never_stable(alpha, p_frac, d, ka, beta):
    """P <= a: D(0) = p - alpha <= 0 and D(+inf) = +inf, so a real root >= 0 (2018 s. 3)."""
    sp = spectrum(alpha, beta, p_frac * alpha, d, ka)
    assert sp.n_unstable[0] != 0
    assert sp.spectral_abscissa[0] >= -1e-12


@pytest.mark.parametrize("ka, flag", [(1.2, roots.NEUTRAL_UNSTABLE), (-1.5, roots.NEUTRAL_UNSTABLE),
                                      (1.0, roots.NEUTRAL_DEGENERATE),
                                      (-1.0, roots.NEUTRAL_DEGENERATE)])
def test_acceleration_gain_beyond_one(ka, flag):
    """|A| > 1: infinitely many unstable roots; |A| = 1: degenerate. No number printed."""
    sp = spectrum(0.1, 0.0, 1.0, 1.0, ka)
    assert sp.status[0] == flag
    assert sp.n_unstable[0] == -1
    assert np.isnan(sp.root[0])


def test_generator_sees_unstable_neutral_chain():
    """Independent check of |A| > 1: generator roots with Re s near ln|A| > 0."""
    r = generator.generator_roots(0.1, 0.0, 1.0, 1.0, 1.5, n=64)
    chain = r[(np.abs(r.real - np.log(1.5)) < 0.05) & (r.imag > 5)]
    assert chain.size >= 3


@given(w=st.floats(0.05, 60), alpha=st.floats(-2, 5), beta=st.floats(-1, 1),
       ka=st.floats(-0.99, 0.99))
@settings(max_examples=200, deadline=None)
def test_dcurves_lie_on_imaginary_roots(w, alpha, beta, ka):
    """On the D-curve (2013 eq. 4.10) D(+-i w) = 0 to rounding; on p = alpha, D(0) = 0."""
    p, d = dcurves.dcurve_pair(np.array([w]), alpha, beta, ka)
    s = 1j * w
    D = roots.characteristic(s, alpha, beta, p, d, ka)
    scale = roots.characteristic_terms(s, alpha, beta, p, d, ka)
    assert abs(D[0]) <= 1e-13 * scale[0]
    assert abs(roots.characteristic(0j, alpha, beta, dcurves.dcurve_real(alpha), 3.0, ka)) == 0


def test_taylor_triangle_matches_its_ode():
    """The Taylor boundary corners make a coefficient of (1-d)x'' + (b+d-p)x' + (p-a)x vanish."""
    alpha, beta = 0.0784, 0.013
    p, d = dcurves.taylor_pd_boundary(alpha, beta)
    for pi, di in zip(p[:3], d[:3]):
        coeffs = np.array([1 - di, beta + di - pi, pi - alpha])
        assert (np.abs(coeffs) < 1e-15).sum() >= 2 or (np.abs(coeffs) < 1e-15).sum() == 1
    # Inside the triangle all coefficients are positive (stable second-order ODE).
    pc, dc = p[:3].mean(), d[:3].mean()
    assert min(1 - dc, beta + dc - pc, pc - alpha) > 0


params = st.fixed_dictionaries({
    "alpha": st.floats(0.01, 3.0), "beta": st.floats(0.0, 0.5), "p": st.floats(-2.0, 6.0),
    "d": st.floats(-3.0, 5.0), "ka": st.floats(-0.7, 0.7)})


@given(params)
@settings(max_examples=120, deadline=None)
def test_against_generator(prm):
    """The chart engine against the discretised generator (a second, dense method):
    every reported root is a root, the unstable counts agree, and the spectral abscissae
    agree (neither exceeds the other by more than the tolerance)."""
    args = tuple(prm[k] for k in ("alpha", "beta", "p", "d", "ka"))
    sp = spectrum(*args)
    if sp.status[0] == roots.BOUNDARY:
        return
    assert sp.status[0] == roots.OK
    r = sp.root[0]
    if np.isfinite(r):
        res = abs(roots.characteristic(r, *args))
        assert res <= 1e-10 * roots.characteristic_terms(r, *args)
        assert abs(roots.characteristic(np.conj(r), *args)) <= 1e-10 * (1 + abs(r) ** 2)
    lead, abscissa, n_unstable = generator.generator_spectrum(*args, n=64)
    assert sp.n_unstable[0] == n_unstable
    assert sp.spectral_abscissa[0] <= abscissa + 1e-8
    assert abscissa <= sp.spectral_abscissa[0] + 1e-8


def test_newton_polish_accuracy():
    """Roots are polished to ~1e-12: a Newton step from the result is below 1e-11."""
    sp = spectrum(0.0784, 0.013, 0.5, 0.6, 0.9)
    r = sp.root[0]
    args = (0.0784, 0.013, 0.5, 0.6, 0.9)
    h = 1e-7
    dD = (roots.characteristic(r + h, *args) - roots.characteristic(r - h, *args)) / (2 * h)
    assert abs(roots.characteristic(r, *args) / dD) < 1e-11


def zhang2018_critical(a, P, D, A):
    """omega_c, tau_c from the corrected 2018 eqs. (3.10), (3.11), (3.16) (b = 0)."""
    c2 = 2 * a + 2 * A * P - D**2  # sign of 2AP corrected (docs/deviations.md)
    omega2 = (-c2 + np.sqrt(c2**2 - 4 * (a**2 - P**2) * (1 - A**2))) / (2 * (1 - A**2))
    w = np.sqrt(omega2)
    cos = -(w**4 * A + (a * A - P) * w**2 - a * P) / ((w**2 * A - P) ** 2 + w**2 * D**2)
    return w, np.arccos(cos) / w


@pytest.mark.parametrize("A", [0.0, 0.2, 0.4, 0.6, 0.8])
def test_rightmost_root_crosses_at_closed_form_tau_c(A):
    """At the critical delay of the closed form the rightmost root is i omega_c, and it
    crosses from left to right as tau grows (2018 eq. 3.14, 3.15)."""
    a, P, D = 2.15, 20.0, 200 / 60
    omega_c, tau_c = zhang2018_critical(a, P, D, A)
    r = balancecli.rightmost_root(a=a, P=P, D=D, A=A, tau=tau_c)
    assert abs(r.real) < 1e-8
    assert abs(r.imag - omega_c) < 1e-8
    below = balancecli.spectral_abscissa(a=a, P=P, D=D, A=A, tau=tau_c * (1 - 1e-3))
    above = balancecli.spectral_abscissa(a=a, P=P, D=D, A=A, tau=tau_c * (1 + 1e-3))
    assert below < 0 < above
    assert balancecli.count_unstable(a=a, P=P, D=D, A=A, tau=tau_c * (1 + 1e-3)) == 2


def test_table2_critical_delays():
    """2018 table 2 prints tau_c = 0.140, 0.168, 0.196, 0.223, 0.251 s for A = 0 ... 0.8.
    The corrected closed form gives 0.1401, 0.1677, 0.1952, 0.2227, 0.2501 s: within
    0.4 % of print (docs/deviations.md expects about 1 %; see docs/deviations.md)."""
    printed = [0.140, 0.168, 0.196, 0.223, 0.251]
    for A, tau_printed in zip([0.0, 0.2, 0.4, 0.6, 0.8], printed):
        _, tau_c = zhang2018_critical(2.15, 20.0, 200 / 60, A)
        assert abs(tau_c - tau_printed) / tau_printed <= 0.005


def test_neutral_bound_and_api_shapes():
    assert balancecli.neutral_bound(0.0, 0.2) == -np.inf
    assert np.isclose(balancecli.neutral_bound(0.5, 0.2), np.log(0.5) / 0.2)
    P = np.linspace(3, 30, 7)[:, None]
    D = np.linspace(1, 8, 5)[None, :]
    r = balancecli.rightmost_root(a=2.15, P=P, D=D, A=0.6, tau=0.2)
    n = balancecli.count_unstable(a=2.15, P=P, D=D, A=0.6, tau=0.2)
    assert r.shape == n.shape == (7, 5)
    assert n.dtype.kind == "i"
    # The spectral abscissa is never below the neutral bound.
    sa = balancecli.spectral_abscissa(a=2.15, P=P, D=D, A=0.6, tau=0.2)
    assert np.all(sa >= np.log(0.6) / 0.2 - 1e-12)


def test_decay_limited_by_neutral_chain():
    """Where every root right of the chain is gone, the decay rate is the chain's."""
    # Large A, moderate gains: the chain at ln 0.9 = -0.105 is the rightmost structure.
    sp = spectrum(0.0784, 0.013, 0.5, 0.6, 0.9)
    assert sp.spectral_abscissa[0] >= np.log(0.9) - 1e-12
    lead, abscissa, _ = generator.generator_spectrum(0.0784, 0.013, 0.5, 0.6, 0.9, n=96)
    assert abs(abscissa - sp.spectral_abscissa[0]) < 1e-8


def test_argument_principle_counts_polynomial_case():
    """ka = p = d = 0: D is the polynomial s^2 + beta s - alpha with known roots."""
    for sigma in (-2.0, -0.5, 0.0, 0.5, 2.0):
        alpha, beta = 1.0, 0.5
        r = np.roots([1, beta, -alpha])
        cnt = roots.count_right_of(np.array([sigma]), alpha, beta, 0.0, 0.0, 0.0)
        assert cnt.n[0] == np.sum(r.real > sigma)
        assert not cnt.ambiguous[0]


def test_printed_sign_of_2AP_is_wrong():
    """2018 eqs. (3.10)/(3.11) print -2AP; with it the 'critical' root is off the axis
    and tau_c falls with A, against table 2. The corrected +2AP puts it on the axis."""
    a, P, D, A = 2.15, 20.0, 200 / 60, 0.3
    c2 = 2 * a - 2 * A * P - D**2
    w = np.sqrt((-c2 + np.sqrt(c2**2 - 4 * (a**2 - P**2) * (1 - A**2))) / (2 * (1 - A**2)))
    cos = -(w**4 * A + (a * A - P) * w**2 - a * P) / ((w**2 * A - P) ** 2 + w**2 * D**2)
    tau_printed = np.arccos(np.clip(cos, -1, 1)) / w
    r = balancecli.rightmost_root(a=a, P=P, D=D, A=A, tau=tau_printed)
    assert abs(r.real) > 0.1
    _, tau_0 = zhang2018_critical(a, P, D, 0.0)
    assert tau_printed < tau_0 < zhang2018_critical(a, P, D, A)[1]
