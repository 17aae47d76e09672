"""The ankle-hip model through the jobs and the API (issue 15): its configs, charts and
critical delays, each checked against an independent method.

- the chart's rightmost roots and counts equal those of the Chebyshev discretisation
  of the generator of the matrix equation (n = 64);
- the critical delay along a sweep is, for modal gains (Kp = c G0, Kd = d M0), the
  smaller of the two single-link closed forms (a = mu_i, P = c mu_i, D = d);
- the crossings of det Delta and the scan of the certified count give the same
  switches;
- a simulation through the job is the model's integrator's (itself checked against
  DOP853 in tests/models/test_ankle_hip.py), and a fall is where the trunk passes the angle;
- bad input gets one line naming the key.
"""

from __future__ import annotations

import h5py
import numpy as np
import pytest
import xarray as xr
import yaml

import balancecli
from balancecli.cli import main
from balancecli.config import ConfigError, chart_spec, tau_crit_spec
from balancecli.models import ankle_hip as ah
from balancecli.numerics.spectrum import crossings, matrix_roots, scans

from ..conftest import CONFIGS

BODY = {**ah.winter(70.0, 1.75), "g": 9.81}
M0, G0 = ah.mass_matrix(0.0, BODY), ah.gravity_stiffness(BODY)
MU = np.sort(np.linalg.eigvals(np.linalg.solve(M0, G0)).real)
GAINS = {"Kp": [[950.0, 213.0], [213.0, 213.0]], "Kd": [[831.0, 226.0], [226.0, 85.0]]}


def _run(runner, command, doc, tmp_path, *extra):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(yaml.safe_dump(doc))
    out = tmp_path / "out.h5"
    result = runner.invoke(main, [command, str(cfg), "-o", str(out), "-q", "-j", "1",
                                  "--no-plot", *extra], prog_name="balance")
    assert result.exit_code == 0, result.output
    return out


def test_a_matrix_is_given_whole_and_stored_by_entries():
    m = balancecli.models.get("ankle-hip")
    assert m.expand("Kp", [[1, 2], [3, 4]]) == {"Kp[1,1]": 1.0, "Kp[1,2]": 2.0,
                                                "Kp[2,1]": 3.0, "Kp[2,2]": 4.0}
    assert m.expand("Kd", [5, 6]) == {"Kd[1,1]": 5.0, "Kd[1,2]": 0.0, "Kd[2,1]": 0.0,
                                      "Kd[2,2]": 6.0}
    assert m.expand("Ka", 2.0)["Ka[2,2]"] == 2.0 and m.expand("tau", 0.1) == {"tau": 0.1}
    v = m.resolve({**BODY, **GAINS, "tau": 0.1})
    np.testing.assert_array_equal(ah.matrix_of(v, "Kp"), GAINS["Kp"])
    np.testing.assert_array_equal(ah.matrix_of(v, "K"), np.zeros((2, 2)))


def test_chart_equals_the_generator(runner, tmp_path):
    """Every tenth point of a chart over the ankle gains (with a panel of acceleration
    feedback): the rightmost root [1/s] and the count from the generator (n = 64)."""
    doc = {"model": "ankle-hip", "preset": "winter70", "parameters": {"tau": 0.1, **GAINS},
           "chart": {"x": {"name": "Kp[1,1]", "start": 600, "stop": 1600, "num": 9},
                     "y": {"name": "Kd[1,1]", "start": 500, "stop": 1300, "num": 7},
                     "panels": {"name": "Ka[1,1]", "values": [0.0, 8.0]}}}
    out = _run(runner, "chart", doc, tmp_path)
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert ds["n_unstable"].dims == ("panel", "Kd[1,1]", "Kp[1,1]")
        assert ds["Kp[1,1]"].attrs["units"] == "N m rad-1"
        counts = ds["n_unstable"].values
        root = ds["root_real"].values + 1j * ds["root_imag"].values
        assert (ds["status"].values == 0).all()
        assert {0, 1, 2} <= set(np.unique(counts))  # the chart crosses its boundaries
        checked = 0
        for k, ka in enumerate(ds["Ka[1,1]"].values):
            for j, kd in enumerate(ds["Kd[1,1]"].values):
                for i, kp in enumerate(ds["Kp[1,1]"].values):
                    if (i + j) % 3:
                        continue
                    v = {**BODY, **GAINS, "tau": 0.1, "Ka": [[ka, 0.0], [0.0, 0.0]]}
                    v["Kp"] = [[kp, 213.0], [213.0, 213.0]]
                    v["Kd"] = [[kd, 226.0], [226.0, 85.0]]
                    sc = ah.scaled_matrices(v)
                    r, _, n = matrix_roots.generator_spectrum(*sc[:5], n=64)
                    assert counts[k, j, i] == n
                    assert abs(root[k, j, i] - r / 0.1) < 1e-8 * (1 + abs(r / 0.1))
                    checked += 1
    assert checked > 30


def test_critical_delay_scan_of_modal_gains_is_the_smaller_single_link_one():
    """Kp = c G0, Kd = d M0 splits det Delta into the single-link equations a = mu_i,
    P = c mu_i, D = d: the critical delay by the certified count alone is the smaller of
    their closed-form first crossings (1e-9 s) at every c and d at once."""
    c, d = np.meshgrid(np.linspace(1.2, 2.4, 4), np.array([6.0, 11.0, 16.0]))
    c, d = c.ravel(), d.ravel()
    model = balancecli.models.get("ankle-hip")
    v = model.resolve({**BODY, "Kp": c[:, None, None] * G0, "Kd": d[:, None, None] * M0})
    tn, wn = scans.critical_delay_scan(*model.linear(v)[:5], 0.5, joints=2)
    single = crossings.first_crossing(MU, 0 * MU, c[:, None] * MU, d[:, None] + 0 * MU,
                                      0 * MU)
    first = np.nanargmin(single[0], axis=1)
    rows = np.arange(c.size)
    np.testing.assert_allclose(tn, single[0][rows, first], atol=1e-9)
    np.testing.assert_allclose(wn, single[1][rows, first], rtol=1e-6)


def test_the_sweep_of_critical_delays_by_both_methods(runner, tmp_path):
    out = _run(runner, "tau-crit", yaml.safe_load((CONFIGS / "anklehip" /
                                                   "critical-delay.yaml").read_text()),
               tmp_path)
    with h5py.File(out) as fh:
        tc, tn = fh["sweep/tau_c"][:], fh["sweep/tau_c_numeric"][:]
    assert np.isfinite(tc).all() and np.all(np.diff(tc) < 0)
    np.testing.assert_allclose(tn, tc, atol=1e-9)


def test_switches_by_crossings_and_by_the_count_agree(runner, tmp_path):
    out = _run(runner, "tau-crit", yaml.safe_load((CONFIGS / "anklehip" / "switches.yaml")
                                                   .read_text()), tmp_path)
    with h5py.File(out) as fh:
        tau, n = fh["switches/tau"][:], fh["switches/n_unstable"][:]
    assert tau.size >= 2 and n[0] == 2
    sw = balancecli.model("ankle-hip", **BODY, **GAINS).critical_delays(0.6)
    np.testing.assert_allclose(sw.tau, tau, rtol=1e-12)
    num, direction = scans.switches_numeric(*balancecli.models.get("ankle-hip").linear(
        balancecli.models.get("ankle-hip").resolve({**BODY, **GAINS}))[:5], 0.6, joints=2)
    np.testing.assert_allclose(num, tau, atol=1e-9)
    assert (direction == 2).all()


def test_the_api_binds_matrices():
    b = balancecli.model("ankle-hip", **BODY, **GAINS, tau=np.array([0.1, 0.11]))
    sc = ah.scaled_matrices({**BODY, **GAINS, "tau": np.array([0.1, 0.11])})
    sp = matrix_roots.rightmost(*sc[:5])
    np.testing.assert_allclose(b.rightmost_root(), sp.root / np.array([0.1, 0.11]))
    np.testing.assert_array_equal(b.count_unstable(), [0, 2])  # tau_c = 0.1046 s between
    hp = balancecli.model("ankle-hip", **BODY, **GAINS, alpha1=150.0, alpha2=100.0).hopf()
    assert hp.tau_c == pytest.approx(0.104643, abs=1e-6) and hp.sense == "supercritical"
    with pytest.raises(ValueError, match="orbits are continued in tau only"):
        balancecli.model("ankle-hip", **BODY, **GAINS, alpha1=50.0).continue_orbits(
            parameter="Kp[1,1]", tau=0.1, p_range=(900, 1000))
    with pytest.raises(ValueError, match="unknown parameter 'Kq'"):
        balancecli.model("ankle-hip", Kq=1.0)


CHART = {"model": "ankle-hip", "preset": "winter70", "parameters": {"tau": 0.1, **GAINS},
         "chart": {"x": {"name": "Kp[1,1]", "start": 600, "stop": 1600, "num": 5},
                   "y": {"name": "Kd[1,1]", "start": 500, "stop": 1300, "num": 5}}}


@pytest.mark.parametrize("change, key, text", [
    ({"form": "zhang2018"}, "form", "has no reduced forms"),
    ({"parameters": {"tau": 0.1, "Kp": [[1, 2, 3], [4, 5, 6]], "Kd": 1.0}},
     "parameters.Kp", "a 2 x 2 matrix"),
    ({"parameters": {"tau": 0.1, "Kp": [[1, "x"], [1, 2]], "Kd": 1.0}},
     "parameters.Kp[1,2]", "must be a number"),
    ({"parameters": {"tau": 0.1, "Kp": 1000.0}}, "parameters", "'Kd' (a 2 x 2 matrix"),
    ({"chart": {**CHART["chart"], "dcurves": True}}, "chart.dcurves", "scalar equation"),
    ({"chart": {**CHART["chart"], "x": {"name": "Kp[1,3]", "start": 0, "stop": 1, "num": 3}}},
     "chart.x.name", "did you mean"),
    ({"parameters": {"tau": 0.1, **GAINS, "Ka": [[30.0, 0], [0, 0]]}}, "parameters.Ka",
     "rho(M0^-1 Ka)"),
])
def test_bad_chart_input_names_the_key(change, key, text):
    with pytest.raises(ConfigError) as err:
        chart_spec({**CHART, **change})
    assert err.value.path == key and text in err.value.message


def test_what_the_model_does_not_do_yet_is_refused_in_one_line(runner, tmp_path):
    doc = {"model": "ankle-hip", "preset": "winter70",
           "parameters": {**GAINS, "alpha1": 150.0, "alpha2": 100.0},
           "basin": {"x": {"name": "tau", "start": 0.08, "stop": 0.12, "num": 3},
                     "y": {"name": "Ka[1,1]", "start": 0.0, "stop": 8.0, "num": 2},
                     "perturbation": {"shape": "pulse", "range": [0, 10], "duration": 0.1}}}
    cfg = tmp_path / "b.yaml"
    cfg.write_text(yaml.safe_dump(doc))
    result = runner.invoke(main, ["basin", str(cfg)], prog_name="balance")
    assert result.exit_code != 0
    assert result.output.strip().splitlines()[-1] == (
        "Error: basin.perturbation.shape: must be lean or push for the ankle-hip model (got "
        "pulse)")
    from balancecli.config import basin_spec

    doc["basin"]["perturbation"] = {"shape": "lean", "range": [0, 0.2]}
    with pytest.raises(ConfigError, match="with a lean of one joint"):
        basin_spec({**doc, "basin": {**doc["basin"], "compare_orbits": {"y": 0.0}}})
    with pytest.raises(ConfigError, match="largest entry"):
        basin_spec({**doc, "basin": {**doc["basin"], "perturbation": {
            "shape": "push", "range": [0, 1], "direction": [0.5, -0.5]}}})
    assert basin_spec(doc).direction == (1.0, 0.0)  # a lean of the whole body at the ankle
    with pytest.raises(ConfigError, match="needs det\\(Kp \\+ K - G0\\) > 0"):
        tau_crit_spec({"model": "ankle-hip", "switches": {
            "preset": "winter70", "parameters": {**GAINS, "Kp": [[700, 213], [213, 213]]},
            "tau_max": 0.3}})
    with pytest.raises(ConfigError, match="closed forms for the scalar equation only"):
        tau_crit_spec({"model": "ankle-hip", "stabilisability": {}})


def test_a_push_through_the_job(runner, tmp_path):
    """The job stores the model's own integration (joints last) and stops a trajectory
    at its fall: the trunk angle |theta1 + theta2| is within the fall angle up to the
    last stored sample and past it one step later."""
    doc = yaml.safe_load((CONFIGS / "anklehip" / "push.yaml").read_text())
    doc["simulate"]["t_end"] = 2.0
    out = _run(runner, "simulate", doc, tmp_path)
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert ds["theta"].dims == ("time", "trajectory", "joint")
        theta, fall = ds["theta"].values, ds["fall_time"].values
        assert list(ds["status"].values) == [0, 0, 1]
        assert ds["torque"].attrs["units"] == "N m"
    model = balancecli.models.get("ankle-hip")
    v = model.resolve({**ah.winter(), "tau": 0.1, **GAINS, "Ka": [[8.0, 0], [0, 0]],
                       "alpha1": 150.0, "alpha2": 100.0})
    s = model.simulate(v, t_end=2.0, theta0=np.zeros((3, 2)),
                       dtheta0=np.array([[0.1, -0.1], [0.4, -0.4], [0.45, -0.45]]),
                       fall_angle=0.5)
    np.testing.assert_array_equal(theta[: s.theta.shape[0]], s.theta)
    trunk = np.abs(theta[:, 2].sum(axis=-1))
    last = np.nonzero(np.isfinite(trunk))[0][-1]
    assert trunk[last] <= 0.5 and np.isnan(trunk[last + 1])
    assert fall[2] == pytest.approx((last + 1) * 0.1 / 50)
    assert np.isnan(fall[:2]).all() and np.nanmax(np.abs(theta[:, :2])) < 0.7


@pytest.mark.parametrize("sim, key, text", [
    ({"t_end": 1.0, "theta0": [0.1]}, "simulate.theta0", "a list of 2 values"),
    ({"t_end": 1.0, "dtheta0": [[0.1, 0], [0.2, 0]], "theta0": [[0, 0]] * 3},
     "simulate.dtheta0", "one vector or one per theta0"),
    ({"t_end": 1.0, "dtheta0": [200.0, 0]}, "simulate.dtheta0[0]", "within +-100"),
    ({"t_end": 1.0, "phi0": 0.1}, "simulate.phi0", "give simulate.theta0"),
    ({"t_end": 1.0, "vary": {"name": "m1", "values": [20]}}, "simulate.vary",
     "not available for the ankle-hip model"),
])
def test_bad_joint_simulation_input_names_the_key(sim, key, text):
    from balancecli.config import simulate_spec

    doc = {"model": "ankle-hip", "preset": "winter70", "parameters": {"tau": 0.1, **GAINS},
           "simulate": sim}
    with pytest.raises(ConfigError) as err:
        simulate_spec(doc)
    assert err.value.path == key and text in err.value.message


def _analytic_cubic(v, theta, dtheta, c):
    """The cubic part of theta'' = M(theta)^-1 (g_vec + T - h) by hand: with M = M0 + dM
    (dM quadratic in theta2: cos theta2 - 1 ~ -theta2^2/2), F3 = M0^-1 (N3 - dM F1),
    N3 the cubic part of g_vec + T - h, F1 = a theta - b theta' - c the linear part;
    T = -alpha tanh(M0 c / alpha) has the cubic part (M0 c)^3 / (3 alpha^2)."""
    m1, c1, m2, l1, c2, g = (v[k] for k in ("m1", "c1", "m2", "l1", "c2", "g"))
    M0 = ah.mass_matrix(0.0, v)
    t1, t2 = theta[..., 0], theta[..., 1]
    d1, d2 = dtheta[..., 0], dtheta[..., 1]
    k = m2 * l1 * c2
    up = -m2 * g * c2 * (t1 + t2) ** 3 / 6
    g3 = np.stack([-g * (m1 * c1 + m2 * l1) * t1**3 / 6 + up, up], -1)
    h3 = np.stack([-k * t2 * (2 * d1 * d2 + d2**2), k * t2 * d1**2], -1)
    u = (M0 @ c[..., None])[..., 0]
    alpha = np.array([v["alpha1"], v["alpha2"]])
    lin = balancecli.models.get("ankle-hip").linear(v)
    F1 = (lin.a @ theta[..., None])[..., 0] - (lin.b @ dtheta[..., None])[..., 0] - c
    dM = np.zeros(theta.shape + (2,))
    dM[..., 0, 0], dM[..., 0, 1], dM[..., 1, 0] = -k * t2**2, -k * t2**2 / 2, -k * t2**2 / 2
    N3 = g3 - h3 + u**3 / (3 * alpha**2) - (dM @ F1[..., None])[..., 0]
    return np.linalg.solve(M0, N3[..., None])[..., 0]


def test_the_numerical_cubic_part_is_the_hand_expansion():
    model = balancecli.models.get("ankle-hip")
    v = model.resolve({**BODY, **GAINS, "B": [[3.0, 0], [0, 1.0]], "alpha1": 150.0,
                       "alpha2": 60.0})
    rng = np.random.default_rng(7)
    theta, dtheta, c = (rng.normal(size=(20, 2)) * s for s in (0.1, 0.5, 5.0))
    np.testing.assert_allclose(model.cubic(v)(theta, dtheta, c),
                               _analytic_cubic(v, theta, dtheta, c), rtol=1e-8, atol=1e-12)


def test_the_matrix_normal_form_of_one_joint_is_the_closed_form():
    """hopf_matrix with 1 x 1 matrices and the single-link model's cubic part equals the
    closed forms of 2018 eqs. 3.13-3.16, 4.7, 4.8 (gamma, Delta, kappa) at random points."""
    from balancecli.numerics.bifurcation import normal_form as nf

    sl = balancecli.models.get("single-link")
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(40):
        v = {"J": rng.uniform(40, 80), "mgl": rng.uniform(400, 900), "k_t": rng.uniform(0, 300),
             "b_t": rng.uniform(0, 10), "Kp": 0.0, "Kd": rng.uniform(50, 400),
             "Ka": 0.0, "alpha": rng.uniform(5, 200)}
        v["Kp"] = (v["mgl"] - v["k_t"]) * rng.uniform(1.1, 3.0)
        v["Ka"] = rng.uniform(-0.4, 0.8) * v["J"]
        closed = sl.hopf_closed_form(v)
        if closed is None or closed.status != nf.OK:
            continue
        a, b, P, D, A, _ = (np.array([[float(x)]]) for x in sl.linear(v))
        cubic, geometric = sl.cubic(v), sl.cubic({**v, "alpha": np.inf})

        def one(f):
            return lambda th, dth, c: f(th[..., 0], dth[..., 0], c[..., 0])[..., None]
        h = nf.hopf_matrix(a=a, b=b, P=P, D=D, A=A, tau_c=closed.tau_c,
                           omega_c=closed.omega_c, cubic=one(cubic),
                           cubic_geometric=one(geometric))
        assert abs(h.gamma - closed.gamma) <= 1e-9 * abs(closed.gamma)
        assert abs(h.delta - closed.delta) <= 1e-8 * abs(closed.delta)
        assert abs(h.delta_g - closed.delta_g) <= 1e-8 * abs(closed.delta)
        assert h.amplitude_coefficient == pytest.approx(closed.amplitude_coefficient,
                                                        rel=1e-8)
        checked += 1
    assert checked >= 20


def _hopf_point(v):
    from balancecli.numerics import analyses

    return analyses.hopf(balancecli.models.get("ankle-hip"), v)


def test_the_hopf_point_of_the_ankle_hip_model(runner, tmp_path):
    """tau_c by both methods of the job, gamma against the adjugate formula of the
    switches, the mode and the sense; the report names the two methods."""
    out = _run(runner, "hopf", yaml.safe_load((CONFIGS / "anklehip" / "hopf.yaml")
                                               .read_text()), tmp_path)
    assert "crossings of det Delta vs the certified count: largest relative difference" in \
        out.with_suffix(".txt").read_text()
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert (ds["method_difference"].values < 1e-8).all()
        assert (ds["sense"].values == 1).all()
        np.testing.assert_allclose(ds["mode_abs"].values[:, 0], 1.0)
        assert (np.abs(np.abs(ds["mode_phase"].values[:, 1]) - np.pi) < 0.2).all()  # antiphase
        tau_c, gamma = ds["tau_c"].values[0], ds["gamma_real"].values[0] + \
            1j * ds["gamma_imag"].values[0]
    model = balancecli.models.get("ankle-hip")
    v = model.resolve({**BODY, **GAINS})
    mats = (np.eye(2), *(x for x in (model.linear(v).b, -model.linear(v).a,
                                      *model.linear(v)[2:5])))
    w = matrix_roots.critical_delay(*mats, 1.0)[1]
    assert gamma == pytest.approx(matrix_roots._tendency(w, tau_c, *mats), rel=1e-10)


def test_the_amplitude_law_against_a_long_simulation():
    """1 % above tau_c the orbit a simulation of the full equations settles on has the
    normal form's amplitude within 2 %, at the ankle and at the hip (the mode's |q_2|);
    started on the predicted orbit, run for 45 s (the orbit attracts at 2 Re(gamma)
    (tau - tau_c), 0.18 1/s)."""
    model = balancecli.models.get("ankle-hip")
    v = model.resolve({**BODY, **GAINS, "alpha1": 150.0, "alpha2": 100.0})
    hp = _hopf_point(v)
    tau = float(hp.tau_c) * 1.01
    r = np.sqrt(hp.amplitude_coefficient * (tau - hp.tau_c))
    q = hp.mode
    s = model.simulate({**v, "tau": tau}, t_end=45.0, theta0=r * q.real,
                       dtheta0=r * (1j * hp.omega_c * q).real, steps_per_delay=25, every=5)
    amp = np.abs(s.theta[s.t > 40]).max(axis=0)
    np.testing.assert_allclose(amp, r * np.abs(q), rtol=0.02)


def test_a_fall_risk_map_of_pushes(runner, tmp_path):
    """A small map over tau and Ka[1,1]: the upright is unstable exactly beyond the
    crossing tau_c of each row; and at every bisected point the bracket holds with a
    four times finer step (no fall at ``lower``, a fall at ``upper``)."""
    doc = yaml.safe_load((CONFIGS / "anklehip" / "basin-push.yaml").read_text())
    doc["basin"].update({"x": {"name": "tau", "start": 0.09, "stop": 0.13, "num": 3},
                         "y": {"name": "Ka[1,1]", "start": 0.0, "stop": 8.0, "num": 2},
                         "horizon": 5.0})
    doc["basin"]["perturbation"]["tol"] = 0.01
    out = _run(runner, "basin", doc, tmp_path)
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        tau, ka = ds["tau"].values, ds["Ka[1,1]"].values
        n_unst, status = ds["n_unstable"].values, ds["status"].values
        lower, upper, tau_c = ds["lower"].values, ds["upper"].values, ds["tau_c"].values
    np.testing.assert_array_equal(n_unst > 0, tau[None, :] > tau_c[:, None])
    assert (status == 0).any() and (n_unst > 0).any()
    model = balancecli.models.get("ankle-hip")
    for j, i in zip(*np.nonzero(status == 0)):
        v = model.resolve({**BODY, **GAINS, "alpha1": 150.0, "alpha2": 100.0,
                           "tau": tau[i], "Ka": [[ka[j], 0.0], [0.0, 0.0]]})
        s = model.simulate(v, t_end=5.0, theta0=np.zeros((2, 2)),
                           dtheta0=np.array([lower[j, i], upper[j, i]])[:, None] * [1, -1],
                           fall_angle=0.5, steps_per_delay=80)
        assert list(s.status) == [0, 1]


def test_the_orbit_code_for_joints_is_the_scalar_code_for_one():
    """The single-link model written as a one-joint JointSystem: on an orbit of its branch
    the residual, the Jacobian and the Floquet multipliers of the vector code equal the
    scalar code's."""
    from balancecli.numerics import analyses
    from balancecli.numerics.bifurcation import orbits
    from balancecli.numerics.feedback.actuator import saturated

    sl = balancecli.models.get("single-link")
    v = {"J": 60.0, "mgl": 600.0, "k_t": 471.0, "Kp": 1200.0, "Kd": 200.0, "Ka": 0.0,
         "alpha": 60.0, "b_t": 0.0}
    br = analyses.continue_orbits(sl, v, parameter="tau", p_range=(0.1, 0.2),
                                  amplitude_max=0.1, points=8)
    pt = br.points[len(br.points) // 2]
    ms = orbits.system(sl, {**v, "tau": pt.p})

    def F(th, dth, c):
        return ms.f(th[..., 0], dth[..., 0], saturated(c[..., 0], ms.s))[..., None]
    js = orbits.JointSystem(*(np.array([[x]]) for x in (ms.P, ms.D, ms.A)), ms.tau, F,
                            lambda th, dth, c: tuple(x[..., None, None] for x in ms.partials(
                                th[..., 0], dth[..., 0], saturated(c[..., 0], ms.s))))
    # the partial in c is df/du times u'(c): the JointSystem's f takes c itself
    from balancecli.numerics.feedback.actuator import saturated_slope

    def partials(th, dth, c):
        f_th, f_dth, f_u = ms.partials(th[..., 0], dth[..., 0], saturated(c[..., 0], ms.s))
        return (f_th[..., None, None], f_dth[..., None, None],
                (f_u * saturated_slope(c[..., 0], ms.s))[..., None, None])
    js = js._replace(partials=partials)
    np.testing.assert_allclose(orbits.joint_residual(pt.phi, pt.omega, js),
                               orbits.residual(pt.phi, pt.omega, ms), atol=1e-12)
    J1, J2 = orbits.jacobian(pt.phi, pt.omega, ms), orbits.joint_jacobian(pt.phi, pt.omega, js)
    np.testing.assert_allclose(J2, J1, atol=1e-10 * np.abs(J1).max())
    f1, f2 = orbits.floquet(pt.phi, pt.omega, ms), orbits.joint_floquet(pt.phi, pt.omega, js)
    np.testing.assert_allclose(f2.multipliers[:6], f1.multipliers[:6], atol=1e-10)
    assert f2.trivial_error < 1e-8


def _ankle_branch(points=12):
    from balancecli.numerics import analyses

    model = balancecli.models.get("ankle-hip")
    v = model.resolve({**BODY, **GAINS, "alpha1": 150.0, "alpha2": 100.0})
    return model, v, analyses.continue_orbits(model, v, parameter="tau", p_range=(0.1, 0.13),
                                              amplitude_max=0.08, points=points)


def test_the_joint_jacobian_is_the_derivative_of_the_residual():
    from balancecli.numerics.bifurcation import orbits

    model, v, br = _ankle_branch(6)
    pt = br.points[-1]
    ms = orbits.joint_system(model, {**v, "tau": pt.p})
    J = orbits.joint_jacobian(pt.phi, pt.omega, ms)
    h = 1e-6
    rng = np.random.default_rng(4)
    for k in rng.choice(pt.phi.size, 6, replace=False):
        e = np.zeros(pt.phi.size)
        e[k] = h
        fd = (orbits.joint_residual(pt.phi + e, pt.omega, ms)
              - orbits.joint_residual(pt.phi - e, pt.omega, ms)) / (2 * h)
        np.testing.assert_allclose(J[:, k], fd, atol=1e-6 * np.abs(J).max())


def test_the_continued_orbits_of_the_ankle_hip_model():
    """From the Hopf point: the amplitude is the normal form's within 0.5 % of tau_c (1 %); the
    leading nontrivial Floquet multiplier is exp(-2 Re(gamma) (tau - tau_c) T) there, the
    amplitude's relaxation (2 % of 1 - |mu|); the trivial one is 1 (1e-8); and a
    simulation of the full equations from a point of the orbit stays on it: after 30 s
    its ankle and hip amplitudes and its period are the branch's (1e-3)."""
    from balancecli.numerics.bifurcation import orbits

    model, v, br = _ankle_branch()
    hp = _hopf_point(v)
    assert br.status == orbits.COMPLETE and (br.residual < 1e-9).all()
    assert (br.trivial_error < 1e-8).all() and (br.n_unstable == 0).all()
    near = (br.p - hp.tau_c) < 0.005 * hp.tau_c
    assert near.sum() >= 3
    np.testing.assert_allclose(br.amplitude[near], br.amplitude_normal_form[near], rtol=0.01)
    relax = np.exp(-2 * hp.gamma.real * (br.p - hp.tau_c) * br.period)
    i = np.nonzero(near & (br.amplitude > 0.01))[0]
    np.testing.assert_allclose(1 - np.abs(br.multipliers[i, 0]), 1 - relax[i], rtol=0.02)
    pt = br.points[-1]
    X = pt.phi.reshape(2, -1)
    s = model.simulate({**v, "tau": pt.p}, t_end=30.0, theta0=X[:, 0],
                       dtheta0=np.array([orbits.evaluate(x, np.zeros(1), 1)[0] for x in X])
                       * pt.omega)
    tail = s.t > 30.0 - 2 * br.period[-1]
    amp = np.abs(s.theta[tail]).max(axis=0)
    np.testing.assert_allclose(amp[0], br.amplitude[-1], rtol=1e-3)
    np.testing.assert_allclose(amp[1], np.abs(X[1]).max(), rtol=2e-3)
    crossings_up = np.nonzero((s.theta[:-1, 0] < 0) & (s.theta[1:, 0] >= 0))[0]
    period = np.diff(s.t[crossings_up])[-3:].mean()
    assert period == pytest.approx(br.period[-1], rel=1e-3)


def test_an_undamped_mode_counts_where_a_small_delay_moves_it():
    """Without damping (Kd = B = 0) the delay-free roots lie on the imaginary axis; a
    small delay moves them right (as for the pure P controller of one joint), so the
    count as tau -> 0+ is that of the certified engine at a short delay, not 0."""
    from balancecli.numerics import analyses
    from balancecli.numerics.spectrum import roots

    model = balancecli.models.get("ankle-hip")
    v = model.resolve({**BODY, **GAINS, "Kd": 0.0})
    n0 = analyses.unstable_at_zero_delay(model, v)
    short = matrix_roots.rightmost(*model.scaled({**v, "tau": 1e-3})[:5])
    assert n0 == short.n_unstable[0] == 4
    a, P = 2.15, 20.0  # one joint: P control alone
    assert crossings.unstable_at_zero_delay(a, 0.0, P, 0.0, 0.0) == 2
    sp = roots.rightmost(a * 1e-6, 0.0, P * 1e-6, 0.0, 0.0)
    assert sp.n_unstable[0] == 2


HOPF = {"model": "ankle-hip", "preset": "winter70",
        "parameters": {**GAINS, "alpha1": 150.0, "alpha2": 100.0}}


@pytest.mark.parametrize("build, doc, key, text", [
    ("hopf", {**HOPF, "hopf": {"sweep": {"name": "Ka[1,1]", "values": [0, 40]}}},
     "hopf.sweep", "rho(M0^-1 Ka)"),
    ("chart", {**CHART, "chart": {**CHART["chart"], "panels": {"name": "Ka[1,1]",
                                                               "values": [0, 40]}}},
     "chart.panels[1].Ka[1,1]", "rho(M0^-1 Ka)"),
    ("tau-crit", {"model": "ankle-hip", "switches": {
        "preset": "winter70", "parameters": GAINS, "tau_max": 0.3,
        "sweep": {"name": "c2", "values": [0.3, 1.0]}}}, "switches.sweep", "det(Kp + K - G0)"),
    ("basin", {**HOPF, "basin": {"x": {"name": "tau", "start": 0.08, "stop": 0.12, "num": 3},
                                 "y": {"name": "Ka[1,1]", "start": 0.0, "stop": 40.0,
                                       "num": 3},
                                 "perturbation": {"shape": "push", "range": [0, 1]}}},
     "basin.y", "on the whole grid"),
    ("chart", {**CHART, "parameters": {**CHART["parameters"], "Kp[2,2]": 5000.0}},
     "parameters.Kp[2,2]", "also set by parameters.Kp"),
    ("basin", {**HOPF, "basin": {"x": {"name": "tau", "start": 0.08, "stop": 0.12, "num": 3},
                                 "y": {"name": "Ka[1,1]", "start": 0.0, "stop": 8.0, "num": 3},
                                 "perturbation": {"shape": "push", "range": [0, 1],
                                                  "direction": [[1, -1], [1, 0]]}}},
     "basin.perturbation.direction", "one list of 2 values"),
    ("hopf", {**HOPF, "parameters": {**GAINS, "alpha1": 150.0}}, "parameters",
     "'alpha2'"),
])
def test_the_error_names_the_key_that_is_wrong(build, doc, key, text):
    from balancecli.config import basin_spec, hopf_spec

    spec_of = {"hopf": hopf_spec, "chart": chart_spec, "tau-crit": tau_crit_spec,
               "basin": basin_spec}[build]
    with pytest.raises(ConfigError) as err:
        spec_of(doc)
    assert err.value.path.startswith(key) and text in err.value.message, str(err.value)


def test_a_body_parameter_sweeps():
    """Masses and lengths broadcast through the mass matrix (a sweep of m1, l1)."""
    for name, values in (("m1", [15.0, 20.0, 25.0]), ("l1", [0.8, 0.86])):
        b = balancecli.model("ankle-hip", **{**BODY, name: np.array(values)}, **GAINS,
                             tau=0.1)
        assert b.count_unstable().shape == (len(values),)
