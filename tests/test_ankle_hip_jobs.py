"""The ankle-hip model through the jobs and the API (issue 15): its configs, charts and
critical delays, each checked against an independent method.

- the chart's rightmost roots and counts equal those of the Chebyshev discretisation
  of the generator of the matrix equation (n = 64);
- the critical delay along a sweep is, for modal gains (Kp = c G0, Kd = d M0), the
  smaller of the two single-link closed forms (a = mu_i, P = c mu_i, D = d);
- the crossings of det Delta and the scan of the certified count give the same
  switches;
- a simulation through the job is the model's integrator's (itself checked against
  DOP853 in tests/test_ankle_hip.py), and a fall is where the trunk passes the angle;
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
from balancecli.numerics import crossings, matrix_roots

from .conftest import CONFIGS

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
    tn, wn = crossings.critical_delay_scan(*model.linear(v)[:5], 0.5, joints=2)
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
    num, direction = crossings.switches_numeric(*balancecli.models.get("ankle-hip").linear(
        balancecli.models.get("ankle-hip").resolve({**BODY, **GAINS}))[:5], 0.6, joints=2)
    np.testing.assert_allclose(num, tau, atol=1e-9)
    assert (direction == 2).all()


def test_the_api_binds_matrices():
    b = balancecli.model("ankle-hip", **BODY, **GAINS, tau=np.array([0.1, 0.11]))
    sc = ah.scaled_matrices({**BODY, **GAINS, "tau": np.array([0.1, 0.11])})
    sp = matrix_roots.rightmost(*sc[:5])
    np.testing.assert_allclose(b.rightmost_root(), sp.root / np.array([0.1, 0.11]))
    np.testing.assert_array_equal(b.count_unstable(), [0, 2])  # tau_c = 0.1046 s between
    with pytest.raises(ValueError, match="hopf does not analyse this model yet"):
        balancecli.model("ankle-hip", **BODY, **GAINS, tau=0.1, alpha1=50.0).hopf()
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
     "parameters.Kp[0][1]", "must be a number"),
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


def test_other_jobs_refuse_the_model_until_they_analyse_it(runner, tmp_path):
    doc = {"model": "ankle-hip", "hopf": {"preset": "winter70"}}
    cfg = tmp_path / "s.yaml"
    cfg.write_text(yaml.safe_dump(doc))
    result = runner.invoke(main, ["hopf", str(cfg)], prog_name="balance")
    assert result.exit_code != 0
    assert result.output.strip().splitlines()[-1] == (
        "Error: model: balance hopf does not analyse the ankle-hip model yet (it has: "
        "chart, tau-crit, simulate)")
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
    ({"t_end": 1.0, "phi0": 0.1}, "simulate.phi0", "unknown key"),
])
def test_bad_joint_simulation_input_names_the_key(sim, key, text):
    from balancecli.config import simulate_spec

    doc = {"model": "ankle-hip", "preset": "winter70", "parameters": {"tau": 0.1, **GAINS},
           "simulate": sim}
    with pytest.raises(ConfigError) as err:
        simulate_spec(doc)
    assert err.value.path == key and text in err.value.message
