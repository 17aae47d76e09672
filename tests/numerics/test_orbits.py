"""Periodic orbits (balancecli.orbits) against independent results: the characteristic
roots, the normal form's limit, long simulations, a second continuation parameter."""

from __future__ import annotations

import numpy as np
import pytest

from balancecli.numerics.bifurcation import orbits
from balancecli.numerics.integration import integrate
from balancecli.numerics.spectrum import generator

from ..helpers import SINGLE_LINK, hopf_branch, hopf_point, system

M_POINT = dict(J=60.0, mgl=600.0, k_t=471.0, b_t=0.0, Kp=1200.0, Kd=200.0, alpha=15.0)


def branch(Ka, **kw):
    return hopf_branch({**M_POINT, "Ka": Ka}, parameter="tau", p_range=(0.1, 0.3),
                              amplitude_max=0.12, **kw)


@pytest.fixture(scope="module")
def pd_branch():
    return branch(0.0)  # A = 0: supercritical, stable orbits


@pytest.fixture(scope="module")
def sub_branch():
    return branch(36.0)  # A = 0.6: subcritical, unstable orbits (2018 fig 7's value)


def test_monodromy_of_the_equilibrium_is_exp_lambda_T():
    """Constant coefficients (the linearisation about upright): the multipliers are
    exp(lambda T) for the characteristic roots, whatever T (here the dominant pair, to
    1e-10); the rest cluster about the neutral radius |A|^(T/tau)."""
    a, P, D, A, tau, T = 129 / 60, 20.0, 10 / 3, 0.6, 0.21, 1.234
    s = generator.generator_roots(a * tau**2, 0.0, P * tau**2, D * tau, A, n=64)
    lam = np.sort_complex(np.asarray(s) / tau)
    lead = lam[np.argmax(lam.real)]
    Mo = orbits.monodromy(lambda t: (np.full_like(t, -a), 0.0, np.ones_like(t)), P=P, D=D,
                          A=A, tau=tau, period=T)
    mu = np.linalg.eigvals(Mo)
    mu = mu[np.argsort(-np.abs(mu))]
    assert mu[0] == pytest.approx(np.exp(lead * T), abs=1e-10) or \
        mu[0] == pytest.approx(np.exp(np.conj(lead) * T), abs=1e-10)
    ess = A ** (T / tau)  # 0.050 here: the discretised cluster sits around it, far below 1
    assert np.all(np.abs(mu[2:]) < 1.25 * ess)
    assert np.median(np.abs(mu[2:12])) == pytest.approx(ess, rel=0.15)


def test_trivial_multiplier_and_accuracy_along_branches(pd_branch, sub_branch):
    for br in (pd_branch, sub_branch):
        assert br.trivial_error.max() < 1e-8
        assert br.residual.max() < orbits.RESIDUAL_TOL
        assert br.discretisation_error.max() < orbits.DISCRETISATION_TOL
        assert np.all(br.essential_radius < 1)
        assert br.status == orbits.LONG_PERIOD
    assert pd_branch.stable.all() and (pd_branch.n_unstable == 0).all()
    assert (sub_branch.n_unstable == 1).all() and not sub_branch.stable.any()


def test_amplitude_tends_to_the_normal_form(pd_branch, sub_branch):
    """Relative difference from sqrt(kappa (tau - tau_c)) shrinks like |tau - tau_c|."""
    for Ka, br in ((0.0, pd_branch), (36.0, sub_branch)):
        hp = hopf_point(**M_POINT, Ka=Ka)
        dtau = br.p[:4] - hp.tau_c
        rel = br.amplitude[:4] / np.sqrt(hp.amplitude_coefficient * dtau) - 1
        ratio = (rel / dtau) / (rel[0] / dtau[0])
        assert abs(rel[0]) < 3e-3
        assert ratio == pytest.approx(1, abs=0.15)


def test_stable_orbit_agrees_with_a_long_simulation(pd_branch):
    """Started 5 % inside and outside, the simulation settles on the orbit: amplitude
    and period to 1e-3."""
    i = int(np.argmin(np.abs(pd_branch.p - 0.15)))
    tau, amp, T = pd_branch.p[i], pd_branch.amplitude[i], pd_branch.period[i]
    s = integrate.simulate(SINGLE_LINK, {**M_POINT, "Ka": 0.0, "tau": tau}, t_end=150.0,
                           phi0=np.array([0.95, 1.05]) * amp, steps_per_delay=40)
    t, phi = s.t[:, 0], s.phi
    late = t > t[-1] - 2 * T
    assert np.abs(phi[late]).max(axis=0) == pytest.approx([amp, amp], rel=1e-3)
    x = phi[:, 0]
    up = np.nonzero((x[:-1] < 0) & (x[1:] >= 0) & (t[:-1] > t[-1] - 10 * T))[0]
    crossings = t[up] - x[up] * (t[up + 1] - t[up]) / (x[up + 1] - x[up])
    assert np.diff(crossings).mean() == pytest.approx(T, rel=1e-3)


def test_unstable_orbit_separates_decay_from_fall(sub_branch):
    """A = 0.6, tau = 0.21 s (2018 fig 7): from the orbit's own history scaled by 0.97
    the motion decays, by 1.03 it grows past the saddle angle (0.1175 rad, where the
    saturated torque can no longer hold gravity) to a fall; the orbit's amplitude lies between
    fig 7's leans 0.015 rad (recovers) and 0.06 rad (falls)."""
    i = int(np.argmin(np.abs(sub_branch.p - 0.21)))
    pt = sub_branch.points[i]
    pt = orbits.correct(orbits.Point(pt.phi, pt.omega, 0.21), lambda p: system(
        {**M_POINT, "Ka": 36.0}, tau=p))
    amp = orbits.max_amplitude(pt.phi)
    assert 0.015 < amp < 0.06
    out = {}
    for scale in (0.97, 1.03):
        h = orbits.history(pt, scale)
        p0, v0, _ = h(0.0)
        s = integrate.simulate(SINGLE_LINK, {**M_POINT, "Ka": 36.0, "tau": 0.21}, t_end=60.0,
                               phi0=p0, dphi0=v0, steps_per_delay=42, history=h,
                               fall_angle=0.2)
        out[scale] = s
    inside, outside = out[0.97], out[1.03]
    # The equilibrium's decay rate there is only about 0.03 1/s.
    assert inside.status == integrate.OK and np.abs(inside.phi[-800:]).max() < 0.4 * amp
    assert outside.status == integrate.FELL


def test_mesh_refinement_converges(sub_branch):
    """The same orbit with more phases (Fourier) and a finer Floquet mesh: the changes
    fall geometrically to rounding."""
    i = int(np.argmin(np.abs(sub_branch.p - 0.20)))
    base = sub_branch.points[i]

    def build(p):
        return system({**M_POINT, "Ka": 36.0}, tau=p)

    amps = [orbits.max_amplitude(orbits.correct(base, build, n).phi) for n in (15, 21, 31, 45,
                                                                                 135)]
    err = np.abs(np.array(amps[:-1]) - amps[-1])
    assert err[0] > 1e-6 and np.all(np.diff(np.log(err[:3])) < -1.5) and err[-1] < 1e-8
    mus = [abs(orbits.floquet(base.phi, base.omega, build(base.p), degree=d, pieces=2)
               .multipliers[0]) for d in (4, 6, 8, 24)]
    merr = np.abs(np.array(mus[:-1]) - mus[-1])
    assert merr[0] > 1e-8 and merr[2] < 1e-2 * merr[0]


def test_fold_of_cycles_near_the_degenerate_hopf_point():
    """A = 0.2 lies just below the degenerate point A = 0.2016 (Re Delta = 0): the branch
    leaves supercritically (stable) and turns at a fold, where a multiplier passes +1
    and the orbits become unstable."""
    br = branch(12.0)
    assert br.folds.shape == (1, 2)
    k = int(np.argmin(np.abs(br.amplitude - br.folds[0, 1])))
    before, after = br.n_unstable[:max(k - 1, 1)], br.n_unstable[k + 2:]
    assert (before == 0).all() and (after == 1).all()
    near = br.multipliers[k - 1:k + 2, 0]
    assert np.all(np.abs(near - 1) < 0.05) and np.all(np.abs(near.imag) < 1e-9)
    assert br.p.max() == pytest.approx(br.folds[0, 0], abs=2e-6)


def test_continuation_in_Ka_meets_the_tau_branch(sub_branch):
    """The orbit at (tau = 0.21 s, Ka = 36) from a branch in Ka at fixed tau equals the
    one from the branch in tau at fixed Ka."""
    brk = hopf_branch({**M_POINT, "Ka": 36.0}, parameter="Ka", tau=0.21,
                      p_range=(0.0, 59.0), amplitude_max=0.12)
    assert brk.status == orbits.COMPLETE and (brk.n_unstable == 1).all()
    j = int(np.argmin(np.abs(brk.p - 36.0)))

    def by_ka(p):
        return system({**M_POINT, "Ka": p}, tau=0.21)

    def by_tau(p):
        return system({**M_POINT, "Ka": 36.0}, tau=p)

    a = orbits.correct(orbits.Point(brk.points[j].phi, brk.points[j].omega, 36.0), by_ka)
    i = int(np.argmin(np.abs(sub_branch.p - 0.21)))
    b = orbits.correct(orbits.Point(sub_branch.points[i].phi, sub_branch.points[i].omega,
                                    0.21), by_tau)
    assert orbits.max_amplitude(a.phi) == pytest.approx(orbits.max_amplitude(b.phi), rel=1e-9)
    assert a.omega == pytest.approx(b.omega, rel=1e-10)


def test_bad_input():
    none = hopf_branch({**M_POINT, "Ka": 36.0}, p_range=(0.1, 0.2), amplitude_max=0.1)
    assert none.status == orbits.NO_HOPF and none.p.size == 0
    with pytest.raises(ValueError, match="empty parameter range"):
        hopf_branch({**M_POINT, "Ka": 36.0}, p_range=(0.3, 0.1), amplitude_max=0.1)
    with pytest.raises(ValueError, match="parameter must be tau or one of"):
        hopf_branch({**M_POINT, "Ka": 36.0}, parameter="Kq", p_range=(1, 2), amplitude_max=0.1)
    # alpha leaves the linearisation, and so tau_c, unchanged: no Hopf point in it.
    alpha = hopf_branch({**M_POINT, "Ka": 36.0}, parameter="alpha", tau=0.21, p_range=(1, 20),
                        amplitude_max=0.1)
    assert alpha.status == orbits.NO_HOPF


def test_a_branch_that_stops_converging_keeps_what_it_has(monkeypatch):
    calls = {"n": 0}
    real = orbits._newton

    def failing(*args, **kw):
        calls["n"] += 1
        return real(*args, **kw) if calls["n"] <= 6 else (None, 10)

    monkeypatch.setattr(orbits, "_newton", failing)
    br = branch(36.0)
    assert br.status == orbits.NOT_CONVERGED and br.p.size == 6
    assert np.isfinite(br.amplitude).all() and (br.n_unstable == 1).all()


def test_hopf_file_holds_the_branches_per_sweep_value(tmp_path):
    """The API's variables, per A, in the ``orbits`` group, and the table on stdout."""
    import xarray as xr
    from click.testing import CliRunner

    from balancecli.cli import main

    from ..conftest import CONFIGS

    out = tmp_path / "f5.h5"
    res = CliRunner().invoke(main, ["hopf", str(CONFIGS / "zhang2018" / "fig5.yaml"), "-o",
                                    str(out), "-j", "1", "--no-plot", "--set",
                                    "hopf.sweep.values=[0.0, 36.0]", "--set",
                                    "hopf.branches.numerical.points=12"], prog_name="balance")
    assert res.exit_code == 0, res.output
    assert "normal form within 1 % | 10 %" in res.output
    with xr.open_dataset(out, engine="h5netcdf", group="orbits") as ds:
        for name in ("tau", "period", "amplitude", "n_unstable", "stable"):
            assert ds[name].dims == ("Ka", "point"), name
        n = ds["n_points"].values
        assert list(ds["stable"].values[0, :n[0]]) == [1] * n[0]
        assert list(ds["stable"].values[1, :n[1]]) == [0] * n[1]
        assert np.all(ds["tau"].values[1, :n[1]] < 0.2228)
