"""Time histories: order of accuracy, the neutral jump, the linear decay rate, the
semi-discretisation, falls, and bad input."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

import balancecli
from balancecli.cli import main
from balancecli.numerics.integration import integrate

from ..helpers import simulate_reduced

SAT = dict(g=10.0, k=471 / 60, b=0.0, P=20.0, D=200 / 60, A=0.6, tau=0.2, sat=4.0)


def test_rk4_fourth_order_saturated_model():
    ends = [simulate_reduced(**SAT, t_end=2.0, phi0=0.05, steps_per_delay=n).phi[-1]
            for n in (10, 20, 40, 320)]
    e = np.abs(np.array(ends[:3]) - ends[3])
    order = np.log2(e[:-1] / e[1:])
    assert np.all((order > 3.6) & (order < 4.4)), order


def test_semi_discretisation_first_order_and_consistent():
    ref = simulate_reduced(**SAT, t_end=2.0, phi0=0.05, steps_per_delay=320).phi[-1]
    e = [abs(simulate_reduced(**SAT, t_end=2.0, phi0=0.05, steps_per_delay=n,
                          method="semi-discretisation").phi[-1] - ref) for n in (40, 80, 160)]
    order = np.log2(np.array(e[:-1]) / np.array(e[1:]))
    assert np.all((order > 0.9) & (order < 1.1)), order


def test_neutral_jump_propagates_undamped():
    """Constant history phi0: phi'' jumps at t = 0 by J0 = g sin(phi0) - k phi0 - P phi0;
    the neutral term carries it to t = m tau as (-A)^m J0, never smoothed out."""
    N = 400
    kw = dict(SAT, sat=0.0)
    phi0 = 0.01
    s = simulate_reduced(**kw, t_end=0.65, phi0=phi0, steps_per_delay=N, geometric=True)
    J0 = 10.0 * np.sin(phi0) - 471 / 60 * phi0 - 20.0 * phi0
    dd = s.ddphi
    assert abs(dd[0] - J0) < 1e-12  # from 0 (history) to J0 at t = 0+
    for m in (1, 2, 3):
        jump = dd[m * N] - dd[m * N - 1]  # right limit at m tau minus the sample one step before
        assert abs(jump - (-0.6) ** m * J0) < 0.02 * abs(J0) * 0.6**m + 5e-4, (m, jump)


def test_linear_decay_rate_is_rightmost_root():
    s = simulate_reduced(**dict(SAT, sat=0.0), t_end=20.0, phi0=1e-4, geometric=False,
                     steps_per_delay=40)
    t, phi = s.t, s.phi
    pk = np.nonzero((np.abs(phi[1:-1]) > np.abs(phi[:-2])) & (np.abs(phi[1:-1]) >= np.abs(phi[2:]))
                    & (t[1:-1] > 5))[0] + 1
    rate = np.polyfit(t[pk], np.log(np.abs(phi[pk])), 1)[0]
    root = balancecli.rightmost_root(a=2.15, P=20.0, D=200 / 60, A=0.6, tau=0.2)
    assert abs(rate - root.real) < 1e-3 * abs(root.real)


def test_fig7_outcomes_and_batch_equals_single():
    """2018 fig. 7: 0.015 rad recovers, 0.06 rad falls; a batch gives each single run."""
    kw = dict(J=60, mgl=600, k_t=471, Kp=1200, Kd=200, Ka=36, tau=0.21, alpha=15, t_end=20.0,
              dt=0.001)
    batch = balancecli.simulate(**kw, phi0=np.array([0.015, 0.06]))
    assert list(batch.status) == [integrate.OK, integrate.FELL]
    assert np.isnan(batch.fall_time[0]) and 5 < batch.fall_time[1] < 15
    single = balancecli.simulate(**kw, phi0=0.015)
    assert single.fall_time is None
    n = single.phi.shape[0]
    assert np.array_equal(single.phi, batch.phi[:n, 0])
    early = np.abs(single.phi[(single.t > 2) & (single.t < 4)]).max()
    assert np.abs(single.phi[single.t > 18]).max() < 0.8 * early  # decaying to upright


def test_deadzone_methods_agree_and_order():
    """With the dead zone the right-hand side switches inside steps: RK4 drops to about
    first order, like the semi-discretisation, and the two converge to one solution."""
    kw = dict(g=70.9 * 9.81 * 0.87 / 53.66, k=217.7 / 53.66, b=4.011 / 53.66, P=804.9 / 53.66,
              D=268.3 / 53.66, A=48.29 / 53.66, tau=0.2, deadzone=(0.004, 0.004, 0.004),
              phi0=0.001, t_end=1.5)
    ref = simulate_reduced(**kw, steps_per_delay=3200).phi[-1]
    e = [abs(simulate_reduced(**kw, steps_per_delay=n).phi[-1] - ref) for n in (100, 200, 400)]
    order = np.log2(np.array(e[:-1]) / np.array(e[1:]))
    assert np.all((order > 0.5) & (order < 2.5)), order
    sd = simulate_reduced(**kw, steps_per_delay=3200, method="semi-discretisation").phi[-1]
    assert abs(sd - ref) < 0.02 * abs(ref)


def test_nonfinite_stops_and_reports_time():
    s = simulate_reduced(g=10.0, k=0.0, b=0.0, P=0.0, D=0.0, A=0.0, tau=0.5, t_end=2000.0,
                     phi0=1.0, geometric=False, steps_per_delay=2)
    assert s.status == integrate.NONFINITE
    assert 100 < s.fall_time < 2000
    assert np.isfinite(s.phi[:-1]).all() or np.isnan(s.phi[-1])


def run(*args):
    r = CliRunner().invoke(main, list(args), prog_name="balance")
    return r.exit_code, r.output.strip()


SIM = """\
preset: zhang2018
parameters: {Kp: 1200.0, Kd: 200.0, Ka: 36.0, alpha: 15.0, tau: 0.21}
simulate: {t_end: 1.0, dt: 0.0013, phi0: [0.01]}
"""


def test_cli_adjusts_dt_and_says_so(tmp_path):
    cfg = tmp_path / "s.yaml"
    cfg.write_text(SIM)
    code, out = run("simulate", str(cfg), "-o", str(tmp_path / "s.h5"), "--no-plot", "-j", "1")
    assert code == 0, out
    assert out.splitlines()[0] == ("note: dt adjusted from 0.0013 s to 0.0012963 s so that it "
                                   "divides tau = 0.21 s")


@pytest.mark.parametrize("edit, line", [
    ("simulate.t_end=0", "Error: simulate.t_end: must be positive (got 0)"),
    ("simulate.dt=-1", "Error: simulate.dt: must be positive (got -1)"),
    ("simulate.dt=0.5", "Error: simulate.dt: must not exceed the delay tau = 0.21 s (got 0.5)"),
    ("parameters.tau=0", "Error: parameters.tau: must be positive (got 0)"),
    ("simulate.deadzone={phi: -0.1}",
     "Error: simulate.deadzone.phi: a sensory threshold must be >= 0 (got -0.1)"),
    ("simulate.method=euler", "Error: simulate.method: must be one of rk4, semi-discretisation, "
                              "rk4-steps (got 'euler')"),
    ("simulate.t_end=1e7", "Error: simulate: would store 3.09e+10 samples (about 229.9 GiB); "
                           "raise simulate.every or shorten simulate.t_end"),
    ("parameters.Ka=70", "Error: parameters.Ka: needs |Ka/J| < 1: the neutral equation has "
                         "infinitely many unstable roots otherwise (got Ka/J = 1.16667)"),
])
def test_cli_bad_input(tmp_path, edit, line):
    cfg = tmp_path / "s.yaml"
    cfg.write_text(SIM)
    code, out = run("simulate", str(cfg), "-q", "--set", edit)
    assert (code, out) == (2, line)


@pytest.mark.parametrize("steps", [21, 210])  # dense interval map / eigenbasis recurrence
def test_interval_engine_is_the_stepwise_scheme(steps):
    """method rk4 (whole delay intervals at once, fixed point for the geometric term)
    against rk4-steps (the same scheme step by step): the same numbers to 1e-10, the
    same fall step."""
    kw = dict(SAT, tau=0.21, t_end=20.0, phi0=np.array([0.015, 0.06]), steps_per_delay=steps,
              fall_angle=0.5)
    fast = simulate_reduced(**kw)
    ref = simulate_reduced(**kw, method="rk4-steps")
    assert list(fast.status) == list(ref.status)
    assert np.array_equal(fast.fall_time, ref.fall_time, equal_nan=True)
    n = min(fast.phi.shape[0], ref.phi.shape[0])
    for name in ("phi", "dphi", "ddphi", "torque"):
        a, b = getattr(fast, name)[:n], getattr(ref, name)[:n]
        assert np.array_equal(np.isnan(a), np.isnan(b)), name
        assert np.nanmax(np.abs(a - b)) < 1e-10, name
    dz = dict(g=70.9 * 9.81 * 0.87 / 53.66, k=217.7 / 53.66, b=4.011 / 53.66, P=804.9 / 53.66,
              D=268.3 / 53.66, A=48.29 / 53.66, tau=0.2, deadzone=(0.004, 0.004, 0.004),
              phi0=0.001, t_end=3.0, steps_per_delay=200)
    assert np.allclose(simulate_reduced(**dz).phi, simulate_reduced(**dz, method="rk4-steps").phi,
                       rtol=0, atol=1e-12)


def test_batch_over_parameter_sets(tmp_path):
    """simulate.vary: each trajectory its own parameter value, equal to a run alone."""
    cfg = tmp_path / "v.yaml"
    cfg.write_text(SIM.replace("phi0: [0.01]}", "phi0: [0.01, 0.03], vary: {name: alpha, "
                                                 "values: [10.0, 30.0]}}"))
    out = tmp_path / "v.h5"
    code, text = run("simulate", str(cfg), "-o", str(out), "--no-plot", "-j", "1")
    assert code == 0, text
    assert "phi0 = 0.03 rad, alpha = 30:" in text
    import h5py

    with h5py.File(out) as fh:
        assert list(fh["alpha"][()]) == [10.0, 10.0, 30.0, 30.0]
        assert list(fh["phi0"][()]) == [0.01, 0.03, 0.01, 0.03]
        phi = fh["phi"][()]
    alone = balancecli.simulate(J=60, mgl=600, k_t=471, Kp=1200, Kd=200, Ka=36, tau=0.21,
                                alpha=30.0, phi0=0.03, t_end=1.0, dt=0.21 / 162)
    n = alone.phi.shape[0]
    assert np.allclose(phi[:n, 3], alone.phi, rtol=0, atol=1e-10)


def test_all_fall_inside_the_last_interval():
    """Every trajectory falls after the last sample but inside the last delay interval."""
    kw = dict(SAT, tau=0.21, sat=4.0, phi0=np.array([0.06, 0.07]), steps_per_delay=21,
              fall_angle=0.5)
    full = simulate_reduced(**kw, t_end=20.0)
    t_cut = float(np.nanmax(full.fall_time)) - 0.005
    s = simulate_reduced(**kw, t_end=t_cut, every=5)
    assert s.t.shape[0] == s.phi.shape[0]


def test_the_last_sample_of_whole_delays_is_the_compiled_one():
    """At a t_end of whole delays the numpy RK4 by intervals ends on the first sample of
    an interval it does not run: its phi'' and torque come from the last interval's
    stages and equal the compiled kernel's (they were NaN)."""
    from balancecli.numerics.engines import kernels

    if kernels._numba() is None:
        pytest.skip("numba is not installed")
    b = balancecli.model("stick", l=0.32, tau=0.23, kp=10.2, kd=2.5, ka=0.1493, u_max=10.0)
    fast = b.simulate(phi0=[0.05, 0.1], t_end=0.23 * 10)
    with kernels.numpy_path():
        slow = b.simulate(phi0=[0.05, 0.1], t_end=0.23 * 10)
    assert np.isfinite(slow.ddtheta).all() and np.isfinite(slow.torque).all()
    np.testing.assert_allclose(slow.ddtheta, fast.ddtheta, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(slow.torque, fast.torque, rtol=1e-9, atol=1e-12)
