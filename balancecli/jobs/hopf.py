"""``balance hopf``: the first Hopf point along a sweep, two ways, and its branches.

At every sweep point: tau_c and omega_c from the closed forms of the linear class and,
again, by root tracking with the chart engine (for several joints: the crossings of det
Delta, and the certified count scanned in tau, with the matrix normal form and the
shape of the critical mode); gamma; the Poincare-Lyapunov constant
(2018 convention) from the model's closed forms where it has them (else the generic
route) and from the numerical normal form of its own cubic part
(:func:`balancecli.numerics.analyses.hopf_generic`); the sense and the amplitude
coefficient; where Re(Delta) changes sign along the sweep, the degenerate parameter
value; optionally the numerically continued branches of periodic orbits. Spec -> tasks
-> solve -> assemble (:mod:`balancecli.jobs`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..config import HopfSpec, hopf_spec
from ..h5io import Group, Variable, index_dimension
from ..numerics import analyses
from ..numerics.bifurcation import orbits
from ..numerics.flags import BranchStatus, CrossingStatus, Stability, cf_attributes
from ..numerics.spectrum import crossings, scans
from ..runner import RangeTask, range_tasks

NAME = "hopf"
TITLE = "Hopf bifurcation"
load_spec = hopf_spec

POINTS_PER_TASK = 100
AGREEMENT_TOL = 1e-8
"""Relative agreement required between the closed forms and the numerical methods."""

SCAN_FACTOR = 3.0
"""Root tracking scans tau up to this many times the largest closed-form tau_c."""


def tasks(spec: HopfSpec) -> list:
    """One task per numerical branch (the longest, so first), then consecutive blocks of
    POINTS_PER_TASK sweep points."""
    n = len(spec.sweep.values) if spec.sweep else 1
    branches = [BranchTask(i) for i in range(n)] if spec.orbits is not None else []
    return branches + range_tasks(n, POINTS_PER_TASK)


def solve(spec: HopfSpec, task) -> dict[str, np.ndarray]:
    """Both computations at the sweep points of one task (or one numerical branch)."""
    if isinstance(task, BranchTask):
        return solve_branch(spec, task)
    model = spec.model_object()
    v = {k: x[task.start:task.stop] for k, x in spec.points().items()}
    closed = analyses.hopf(model, v)
    tau_scan = SCAN_FACTOR * np.nanmax(np.append(closed.tau_c, 0.1))
    if not model.scalar:  # the certified count scanned in tau, then bisected
        a, b, P, D, A, _ = model.linear(v)
        tau_n, omega_n = scans.critical_delay_scan(a, b, P, D, A, tau_scan, model.joints,
                                                  matrix=True)
    else:
        a, b, P, D, A, _ = analyses.linear(model, v)
        tau_n, omega_n = crossings.critical_delay_numeric(a, b, P, D, A, tau_scan)
    numeric = analyses.hopf_generic(model, v, tau_n, omega_n)
    with np.errstate(invalid="ignore", divide="ignore"):
        diff = np.maximum.reduce([
            np.abs(tau_n - closed.tau_c) / closed.tau_c,
            np.abs(numeric.delta - closed.delta) / np.abs(closed.delta),
            np.abs(numeric.gamma - closed.gamma) / np.abs(closed.gamma)])
    sense = np.where(closed.status == crossings.OK,
                     np.where(closed.amplitude_coefficient > 0, 1, -1), 0).astype(np.int8)
    mode = {} if closed.mode is None else {"mode_abs": np.abs(closed.mode),
                                           "mode_phase": np.angle(closed.mode)}
    return {**mode,
        "tau_c": closed.tau_c, "omega_c": closed.omega_c,
        "gamma_real": closed.gamma.real, "gamma_imag": closed.gamma.imag,
        "re_gamma_scaled": closed.re_gamma_scaled, "re_delta_g": closed.re_delta_g,
        "re_delta_s": closed.re_delta_s, "re_delta": closed.re_delta,
        "amplitude_coefficient": closed.amplitude_coefficient, "sense": sense,
        "status": closed.status, "tau_c_numeric": tau_n,
        "method_difference": np.where(closed.status == crossings.OK, diff, np.nan),
    }


def degenerate_points(spec: HopfSpec, re_delta: np.ndarray) -> np.ndarray:
    """Sweep values where Re(Delta) changes sign, refined by Brent's method."""
    from scipy import optimize

    if spec.sweep is None:
        return np.array([])
    x = np.array(spec.sweep.values)
    name = spec.sweep.name

    model = spec.model_object()

    def f(value):
        v = {k: np.array(val) for k, val in spec.system.values.items()}
        model.set_parameter(v, name, np.array(value))
        return float(analyses.hopf(model, v).re_delta)

    s = np.sign(re_delta)
    idx = np.nonzero(np.isfinite(s[:-1]) & np.isfinite(s[1:]) & (s[:-1] * s[1:] < 0))[0]
    return np.array([optimize.brentq(f, x[i], x[i + 1], xtol=1e-14, rtol=1e-14) for i in idx])


def branches(spec: HopfSpec, tau_c, kappa) -> np.ndarray:
    """Amplitude max|phi| ~ sqrt(kappa (tau - tau_c)) on the branch grid [rad]."""
    assert spec.branch_tau is not None
    t = np.linspace(spec.branch_tau[0], spec.branch_tau[1], spec.branch_num)
    r2 = kappa[:, None] * (t[None, :] - tau_c[:, None])
    with np.errstate(invalid="ignore"):
        return np.where(r2 >= 0, np.sqrt(r2), np.nan)


@dataclass(frozen=True)
class BranchTask:
    """The numerical branch from the Hopf point of sweep point ``index``."""

    index: int

    @property
    def key(self) -> str:
        return f"orbits-{self.index:05d}"


def solve_branch(spec: HopfSpec, task: BranchTask) -> dict[str, np.ndarray]:
    """Continue the orbits of one sweep point in tau (balancecli.orbits)."""
    assert spec.orbits is not None and spec.branch_tau is not None
    assert spec.amplitude_max is not None
    values = {k: float(x[task.index]) for k, x in spec.points().items()}
    o = spec.orbits
    br = analyses.continue_orbits(spec.model_object(), values, parameter="tau",
                                  p_range=spec.branch_tau, amplitude_max=spec.amplitude_max,
                                  points=o.points, samples=o.samples,
                                  floquet_degree=o.floquet_degree,
                                  floquet_pieces=o.floquet_pieces)
    return {"tau": br.p, "period": br.period, "amplitude": br.amplitude,
            "amplitude_h1": br.amplitude_h1, "amplitude_normal_form": br.amplitude_normal_form,
            "multiplier_real": br.multipliers.real, "multiplier_imag": br.multipliers.imag,
            "n_unstable": br.n_unstable, "trivial_multiplier_error": br.trivial_error,
            "essential_radius": br.essential_radius, "residual": br.residual,
            "discretisation_error": br.discretisation_error, "samples": br.samples,
            "fold_tau": br.folds[:, 0], "fold_amplitude": br.folds[:, 1],
            "status": np.array(br.status), "tau_c": np.array(br.hopf[0])}


ORBIT_VARIABLES = {
    "tau": ("s", "feedback delay of the orbit"),
    "period": ("s", "period of the orbit"),
    "amplitude": ("rad", "amplitude max|phi| of the orbit"),
    "amplitude_h1": ("rad", "first-harmonic amplitude of phi"),
    "amplitude_normal_form": ("rad", "normal-form amplitude sqrt(kappa (tau - tau_c)) at the "
                                     "orbit's delay"),
    "multiplier_real": ("1", "real part of the leading nontrivial Floquet multipliers"),
    "multiplier_imag": ("1", "imaginary part of the leading nontrivial Floquet multipliers"),
    "trivial_multiplier_error": ("1", "|mu - 1| of the computed trivial multiplier "
                                      "(accuracy check)"),
    "essential_radius": ("1", "radius of the essential (neutral) spectrum of the "
                              "monodromy operator"),
    "residual": ("s-2", "max |R[phi]| of the orbit equation at the collocation phases"),
    "discretisation_error": ("1", "size of the top third of the harmonics / max|phi|"),
}


def orbit_group(results: list[dict], coord: Variable, name: str) -> Group:
    """The branches padded into (sweep, point) arrays for the ``orbits`` group."""
    n = max([r["tau"].size for r in results] + [1])
    nf = max([r["fold_tau"].size for r in results] + [1])

    def pad(key, width, fill, dtype=float):
        out = np.full((len(results), width) + results[0][key].shape[1:], fill, dtype=dtype)
        for i, r in enumerate(results):
            out[i, :r[key].shape[0]] = r[key]
        return out

    v: dict[str, Variable] = {
        name: coord, "point": index_dimension("point", n, "index along the branch"),
        "multiplier": Variable(("multiplier",), np.arange(orbits.N_LEADING, dtype=np.int32),
                               "1", "rank by modulus"),
        "fold": index_dimension("fold", nf, "index of the fold")}
    for key, (units, long_name) in ORBIT_VARIABLES.items():
        d = (name, "point", "multiplier") if key.startswith("multiplier") else (name, "point")
        v[key] = Variable(d, pad(key, n, np.nan), units, long_name, {"_FillValue": np.nan})
    n_unst = pad("n_unstable", n, -1, np.int32)
    v["n_unstable"] = Variable((name, "point"), n_unst, "1", "number of Floquet multipliers "
                               "outside the unit circle (trivial one excluded; -1: no point)",
                               {"_FillValue": -1})
    stable = np.where(n_unst == 0, Stability.STABLE, Stability.UNSTABLE)
    v["stable"] = Variable((name, "point"), np.where(n_unst < 0, -1, stable).astype(np.int8),
                           "1", "orbit is stable", {"_FillValue": -1,
                                                    **cf_attributes(Stability)})
    v["samples"] = Variable((name, "point"), pad("samples", n, 0, np.int32), "1",
                            "phases per period (Fourier collocation)")
    v["fold_tau"] = Variable((name, "fold"), pad("fold_tau", nf, np.nan), "s",
                             "delay at a fold of cycles", {"_FillValue": np.nan})
    v["fold_amplitude"] = Variable((name, "fold"), pad("fold_amplitude", nf, np.nan), "rad",
                                   "amplitude at a fold of cycles", {"_FillValue": np.nan})
    v["n_points"] = Variable((name,), np.array([r["tau"].size for r in results], np.int32),
                             "1", "points on the branch")
    v["branch_status"] = Variable((name,), np.array([int(r["status"]) for r in results],
                                                    dtype=np.int8), "1", "how the branch ended",
                                  cf_attributes(BranchStatus))
    return Group(v)


VARIABLES = {
    "tau_c": ("s", "critical delay of the first Hopf point"),
    "omega_c": ("rad s-1", "angular frequency at the Hopf point"),
    "f_c": ("Hz", "frequency omega_c / (2 pi) at the Hopf point"),
    "gamma_real": ("s-2", "real part of the root tendency d lambda / d tau"),
    "gamma_imag": ("s-2", "imaginary part of the root tendency d lambda / d tau"),
    "re_gamma_scaled": ("s-1", "tau_c Re(d lambda/d tau), time scaled by tau_c (2018 table 2)"),
    "re_delta_g": ("1", "Re Delta_g, geometric part of the Poincare-Lyapunov constant "
                        "(2018 table 2 convention)"),
    "re_delta_s": ("1", "Re Delta_s, saturation part of the Poincare-Lyapunov constant"),
    "re_delta": ("1", "Re Delta = Re Delta_g + Re Delta_s"),
    "amplitude_coefficient": ("rad2 s-1", "kappa: max|phi| ~ sqrt(kappa (tau - tau_c)) (of "
                                          "the first joint for several)"),
    "sense": ("1", "sense of the Hopf bifurcation: 1 supercritical, -1 subcritical, "
                   "0 undefined"),
    "tau_c_numeric": ("s", "critical delay by root tracking (chart engine + Newton)"),
    "method_difference": ("1", "largest relative difference between closed forms and "
                               "numerical methods (tau_c, gamma, Delta)"),
}


def assemble(spec: HopfSpec, load) -> tuple[dict[str, Group], dict[str, Any], dict]:
    model = spec.model_object()
    todo = tasks(spec)
    parts = [load(t) for t in todo if isinstance(t, RangeTask)]
    res: dict[str, Any] = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    res["f_c"] = res["omega_c"] / (2 * np.pi)
    res["degenerate"] = degenerate_points(spec, res["re_delta"])
    name = spec.sweep.name if spec.sweep else "point"
    values = np.array(spec.sweep.values) if spec.sweep else np.array([0.0])
    par = model.parameters.get(name)
    coord = Variable((name,), values, par.units if par else "1",
                     par.long_name if par else "parameter point")
    v: dict[str, Variable] = {name: coord}
    v.update({k: Variable((name,), res[k], u, ln) for k, (u, ln) in VARIABLES.items()})
    v["status"] = Variable((name,), res["status"], "1", "status of the point",
                           cf_attributes(CrossingStatus))
    if "mode_abs" in res:  # several joints: the shape of the critical mode
        v["joint"] = Variable(("joint",), np.arange(1, model.joints + 1, dtype=np.int32), "1",
                              model.joint_names)
        v["mode_abs"] = Variable((name, "joint"), res["mode_abs"], "1",
                                 "amplitude of each joint relative to the first's on the "
                                 "critical mode (the orbits' shape near the Hopf point)")
        v["mode_phase"] = Variable((name, "joint"), res["mode_phase"], "rad",
                                   "phase of each joint relative to the first's")
    if name == model.gains[2]:
        res["A"] = np.broadcast_to(analyses.linear(model, spec.points())[4], values.shape)
        v["A"] = Variable((name,), res["A"], "1",
                          f"acceleration gain A = {model.acceleration_gain_text()}")
    if spec.branch_tau is not None:
        tgrid = np.linspace(spec.branch_tau[0], spec.branch_tau[1], spec.branch_num)
        v["tau"] = Variable(("tau",), tgrid, "s", "feedback delay")
        res["amplitude"] = branches(spec, res["tau_c"], res["amplitude_coefficient"])
        res["tau"] = tgrid
        v["amplitude"] = Variable((name, "tau"), res["amplitude"], "rad",
                                  "amplitude max|phi| of the bifurcating periodic orbits, "
                                  "normal form (NaN: no orbit)")
    groups = {"/": Group(v)}
    published = {k: x for k, x in spec.published.items() if k != "source"}
    if published:  # the paper's printed values beside ours, in a group of their own
        pv: dict[str, Variable] = {name: coord}
        for key, x in published.items():
            if key == "sense":
                pv[key] = Variable((name,), np.array([{"super": 1, "sub": -1}.get(str(s_), 0)
                                                      for s_ in x], dtype=np.int8), "1",
                                   VARIABLES[key][1] + " (as printed)")
            else:
                pv[key] = Variable((name,), np.array(x, dtype=float), VARIABLES[key][0],
                                   VARIABLES[key][1] + " (as printed)")
        groups["published"] = Group(pv)
    if spec.orbits is not None:
        res["orbits"] = [load(t) for t in todo if isinstance(t, BranchTask)]
        groups["orbits"] = orbit_group(res["orbits"], coord, name)
    attrs: dict[str, Any] = {"sweep": name, "degenerate": res["degenerate"]}
    if spec.published.get("source"):
        attrs["published_source"] = str(spec.published["source"])
    return groups, attrs, res
