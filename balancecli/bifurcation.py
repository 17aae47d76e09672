"""``balance hopf``: the first Hopf point along a sweep, two ways, and its branches.

At every sweep point: tau_c and omega_c from the corrected closed forms and, again, by
root tracking with the chart engine; gamma; the Poincare-Lyapunov constant (2018
convention) from the closed forms and from the numerical normal form
(:func:`balancecli.hopf.hopf_numeric`); the sense and the amplitude coefficient; where
Re(Delta) changes sign along the sweep, the degenerate parameter value. Spec -> tasks ->
solve -> assemble, through the shared runner.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import optimize

from . import normal_form as hopf
from . import orbits
from .analysis_config import HopfSpec
from .runner import RangeTask, range_tasks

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


def _reduced(v):
    return (v["mgl"] - v["k_t"]) / v["J"], v["b_t"] / v["J"], v["Kp"] / v["J"], \
        v["Kd"] / v["J"], v["Ka"] / v["J"]


def solve(spec: HopfSpec, task) -> dict[str, np.ndarray]:
    """Both computations at the sweep points of one task (or one numerical branch)."""
    if isinstance(task, BranchTask):
        return solve_branch(spec, task)
    v = {k: x[task.start:task.stop] for k, x in spec.points().items()}
    phys = {k: v[k] for k in ("J", "mgl", "k_t", "b_t", "Kp", "Kd", "Ka", "alpha")}
    closed = hopf.hopf_point(**phys)
    a, b, P, D, A = _reduced(v)
    tau_scan = SCAN_FACTOR * np.nanmax(np.append(closed.tau_c, 0.1))
    tau_n, omega_n = hopf.critical_delay_numeric(a, b, P, D, A, tau_scan)
    numeric = hopf.hopf_numeric(**phys, tau_c=tau_n, omega_c=omega_n)
    with np.errstate(invalid="ignore", divide="ignore"):
        diff = np.maximum.reduce([
            np.abs(tau_n - closed.tau_c) / closed.tau_c,
            np.abs(numeric.delta - closed.delta) / np.abs(closed.delta),
            np.abs(numeric.gamma - closed.gamma) / np.abs(closed.gamma)])
    sense = np.where(closed.status == hopf.OK,
                     np.where(closed.amplitude_coefficient > 0, 1, -1), 0).astype(np.int8)
    return {
        "tau_c": closed.tau_c, "omega_c": closed.omega_c,
        "gamma_real": closed.gamma.real, "gamma_imag": closed.gamma.imag,
        "re_gamma_scaled": closed.re_gamma_scaled, "re_delta_g": closed.re_delta_g,
        "re_delta_s": closed.re_delta_s, "re_delta": closed.re_delta,
        "amplitude_coefficient": closed.amplitude_coefficient, "sense": sense,
        "status": closed.status, "tau_c_numeric": tau_n,
        "method_difference": np.where(closed.status == hopf.OK, diff, np.nan),
    }


def degenerate_points(spec: HopfSpec, re_delta: np.ndarray) -> np.ndarray:
    """Sweep values where Re(Delta) changes sign, refined by Brent's method."""
    if spec.sweep is None:
        return np.array([])
    x = np.array(spec.sweep.values)
    name = spec.sweep.name

    def f(value):
        v = {k: np.array(val) for k, val in spec.system.values.items()}
        v[name] = np.array(value)
        phys = {k: v[k] for k in ("J", "mgl", "k_t", "b_t", "Kp", "Kd", "Ka", "alpha")}
        return float(hopf.hopf_point(**phys).re_delta)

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
    br = orbits.hopf_branch(values, parameter="tau", p_range=spec.branch_tau,
                            amplitude_max=spec.amplitude_max, points=o.points,
                            samples=o.samples, floquet_degree=o.floquet_degree,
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


def orbit_group(results: list[dict], name: str, coord, coord_attrs) -> tuple[dict, dict]:
    """The branches padded into (sweep, point) arrays for the ``orbits`` group."""
    n = max([r["tau"].size for r in results] + [1])
    nf = max([r["fold_tau"].size for r in results] + [1])

    def pad(key, width, fill, dtype=float):
        out = np.full((len(results), width) + results[0][key].shape[1:], fill, dtype=dtype)
        for i, r in enumerate(results):
            out[i, :r[key].shape[0]] = r[key]
        return out

    dims = {name: (coord, coord_attrs),
            "point": (np.arange(n, dtype=np.int32), {"units": "1",
                                                     "long_name": "index along the branch"}),
            "multiplier": (np.arange(orbits.N_LEADING, dtype=np.int32),
                           {"units": "1", "long_name": "rank by modulus"}),
            "fold": (np.arange(nf, dtype=np.int32), {"units": "1",
                                                     "long_name": "index of the fold"})}
    variables: dict[str, Any] = {}
    for key, (units, long_name) in ORBIT_VARIABLES.items():
        d = (name, "point", "multiplier") if key.startswith("multiplier") else (name, "point")
        variables[key] = (d, pad(key, n, np.nan), {"units": units, "long_name": long_name,
                                                    "_FillValue": np.nan})
    n_unst = pad("n_unstable", n, -1, np.int32)
    variables["n_unstable"] = ((name, "point"), n_unst, {
        "units": "1", "long_name": "number of Floquet multipliers outside the unit circle "
                                   "(trivial one excluded; -1: no point)", "_FillValue": -1})
    variables["stable"] = ((name, "point"), np.where(n_unst < 0, -1, n_unst == 0).astype(np.int8),
                           {"units": "1", "long_name": "orbit is stable", "_FillValue": -1,
                            "flag_values": np.array([0, 1], dtype=np.int8),
                            "flag_meanings": "unstable stable"})
    variables["samples"] = ((name, "point"), pad("samples", n, 0, np.int32),
                            {"units": "1", "long_name": "phases per period (Fourier collocation)"})
    variables["fold_tau"] = ((name, "fold"), pad("fold_tau", nf, np.nan),
                             {"units": "s", "long_name": "delay at a fold of cycles",
                              "_FillValue": np.nan})
    variables["fold_amplitude"] = ((name, "fold"), pad("fold_amplitude", nf, np.nan),
                                   {"units": "rad", "long_name": "amplitude at a fold of cycles",
                                    "_FillValue": np.nan})
    variables["n_points"] = ((name,), np.array([r["tau"].size for r in results], dtype=np.int32),
                             {"units": "1", "long_name": "points on the branch"})
    variables["branch_status"] = ((name,), np.array([int(r["status"]) for r in results],
                                                    dtype=np.int8),
                                  {"units": "1", "long_name": "how the branch ended",
                                   "flag_values": np.arange(5, dtype=np.int8),
                                   "flag_meanings": orbits.FLAG_MEANINGS})
    return dims, variables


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
    "amplitude_coefficient": ("rad2 s-1", "kappa: max|phi| ~ sqrt(kappa (tau - tau_c))"),
    "sense": ("1", "sense of the Hopf bifurcation: 1 supercritical, -1 subcritical, "
                   "0 undefined"),
    "tau_c_numeric": ("s", "critical delay by root tracking (chart engine + Newton)"),
    "method_difference": ("1", "largest relative difference between closed forms and "
                               "numerical methods (tau_c, gamma, Delta)"),
}


def compute(spec: HopfSpec, out_path, *, config_text: str, command: str, jobs: int = 2,
            resume: bool = True, progress: bool | None = None, executor=None) -> dict[str, Any]:
    """Run through the shared runner and write the HDF5 file; returns the results."""
    from pathlib import Path

    from . import h5io, runner
    from .h5io import provenance

    out_path = Path(out_path)
    todo = tasks(spec)
    store, _ = runner.run_job(solve, spec, todo, out_path,
                              version=provenance()["balance_version"], jobs=jobs,
                              resume=resume, progress=progress, executor=executor, desc="hopf")
    parts = [store.load(t.key) for t in todo if isinstance(t, RangeTask)]
    res: dict[str, Any] = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    res["f_c"] = res["omega_c"] / (2 * np.pi)
    res["degenerate"] = degenerate_points(spec, res["re_delta"])
    name = spec.sweep.name if spec.sweep else "point"
    coord = np.array(spec.sweep.values) if spec.sweep else np.array([0.0])
    from . import models

    par = models.PARAMETERS["physical"].get(name)
    dims: dict[str, Any] = {name: (coord, {"units": par.units if par else "1",
                           "long_name": par.long_name if par else "parameter point"})}
    variables: dict[str, Any] = {k: ((name,), res[k], {"units": u, "long_name": ln})
                 for k, (u, ln) in VARIABLES.items()}
    variables["status"] = ((name,), res["status"], {
        "units": "1", "long_name": "status of the point",
        "flag_values": np.arange(4, dtype=np.int8), "flag_meanings": hopf.FLAG_MEANINGS})
    J = np.broadcast_to(spec.points()["J"], coord.shape)
    if name == "Ka":
        variables["A"] = ((name,), coord / J, {"units": "1",
                                               "long_name": "acceleration gain A = Ka/J"})
    if spec.branch_tau is not None:
        tgrid = np.linspace(spec.branch_tau[0], spec.branch_tau[1], spec.branch_num)
        dims["tau"] = (tgrid, {"units": "s", "long_name": "feedback delay"})
        res["amplitude"] = branches(spec, res["tau_c"], res["amplitude_coefficient"])
        res["tau"] = tgrid
        variables["amplitude"] = ((name, "tau"), res["amplitude"], {
            "units": "rad", "long_name": "amplitude max|phi| of the bifurcating periodic "
                                         "orbits, normal form (NaN: no orbit)"})
    groups: dict[str, Any] = {"/": (dims, variables)}
    if spec.orbits is not None:
        res["orbits"] = [store.load(t.key) for t in todo if isinstance(t, BranchTask)]
        groups["orbits"] = orbit_group(res["orbits"], name, coord, dims[name][1])
    attrs = {**provenance(), "title": spec.title or "Hopf bifurcation",
             "history": f"{provenance()['created']} {command}",
             "source": f"balance {provenance()['balance_version']} hopf",
             "config": config_text, "spec": spec.to_dict(), "sweep": name,
             "degenerate": res["degenerate"]}
    h5io.write_tables(out_path, groups, attrs)
    store.remove()
    return res


def agreement_limit(r: dict, tol: float) -> tuple[float, float]:
    """(|tau - tau_c| [s], amplitude [rad]) up to which the normal-form amplitude stays
    within ``tol`` (relative) of the continued orbits from the Hopf point on (NaN: not
    even at the first point)."""
    rel = np.abs(r["amplitude_normal_form"] / r["amplitude"] - 1)
    bad = np.nonzero(~(rel <= tol))[0]
    k = bad[0] if bad.size else rel.size
    if k == 0:
        return np.nan, np.nan
    return float(abs(r["tau"][k - 1] - r["tau_c"])), float(r["amplitude"][k - 1])


def orbit_table(results: list[dict], xs, label: str, scale: float) -> list[str]:
    """One line per numerical branch: its extent, stability, folds, end, and how far
    from tau_c the normal form stays within 1 % and 10 % of it."""
    lines = ["numerical branches (Fourier collocation, Floquet multipliers):",
             f"{label:>8}{'points':>8}{'tau range [s]':>20}{'max amp [rad]':>15}"
             f"{'stable':>8}{'folds (tau, amp)':>22}   normal form within 1 % | 10 % up to "
             f"|tau - tau_c| (amplitude)   end"]
    for x, r in zip(xs, results):
        n = r["tau"].size
        st = orbits.STATUS_TEXT[int(r["status"])]
        if not n:
            lines.append(f"{x * scale:8.4g}{0:8d}{'':>20}{'':>15}{'':>8}{'':>22}   {'':>50}{st}")
            continue
        folds = ", ".join(f"({t:.5f}, {a:.4f})" for t, a in zip(r["fold_tau"], r["fold_amplitude"]))
        lim = [agreement_limit(r, tol) for tol in (0.01, 0.1)]
        agree = " | ".join("not at the first point" if np.isnan(d) else
                           f"{d * 1e3:.2g} ms ({a:.3g} rad)" for d, a in lim)
        stable = int(np.sum(r["n_unstable"] == 0))
        span = f"{r['tau'].min():.4f}-{r['tau'].max():.4f}"
        lines.append(f"{x * scale:8.4g}{n:8d}{span:>20}"
                     f"{np.max(r['amplitude']):15.4f}{f'{stable}/{n}':>8}{folds or '-':>22}   "
                     f"{agree:<50}{st}")
    return lines


def table(spec: HopfSpec, res: dict[str, Any]) -> str:
    """A readable table; with published values, each beside ours with the deviation."""
    name = spec.sweep.name if spec.sweep else "point"
    xs = spec.sweep.values if spec.sweep else (0.0,)
    J = spec.system.values.get("J", 1.0)
    label, scale = ("A", 1 / J) if name == "Ka" else (name, 1.0)
    cols = [("tau_c", "tau_c [s]", "{:.5f}"), ("f_c", "f_c [Hz]", "{:.4f}"),
            ("re_gamma_scaled", "Re gamma [1/s]", "{:.4f}"),
            ("re_delta_g", "Re Delta_g", "{:.5f}"), ("re_delta_s", "Re Delta_s", "{:.3f}"),
            ("re_delta", "Re Delta", "{:.3f}")]
    pub = spec.published
    head = [f"{label:>8}"] + [f"{c[1]:>18}" for c in cols] + [f"{'sense':>7}"]
    lines = ["".join(head)]
    for i, x in enumerate(xs):
        row = [f"{x * scale:8.4g}"] + [f"{c[2].format(res[c[0]][i]):>18}" for c in cols]
        row.append(f"{['undef', 'super', 'sub'][int(res['sense'][i])]:>7}")
        lines.append("".join(row))
        if pub:
            prow = [f"{'paper':>8}"]
            for key, _, fmt in cols:
                if key in pub:
                    p = float(pub[key][i])
                    dev = (res[key][i] - p) / abs(p) if p else np.nan
                    prow.append(f"{fmt.format(p) + f' ({100 * dev:+.1f}%)':>18}")
                else:
                    prow.append(f"{'':>18}")
            prow.append(f"{pub['sense'][i] if 'sense' in pub else '':>7}")
            lines.append("".join(prow))
    if pub.get("source"):
        lines.append(f"paper: {pub['source']}; (deviation of balance from the printed value)")
    for d in res["degenerate"]:
        lines.append(f"Re Delta changes sign at {label} = {d * scale:.6g} (degenerate Hopf point)")
    if "orbits" in res:
        lines += orbit_table(res["orbits"], xs, label, scale)
    bad = np.nanmax(res["method_difference"]) if np.isfinite(res["method_difference"]).any() \
        else np.nan
    lines.append(f"closed forms vs numerical methods: largest relative difference {bad:.1e} "
                 f"({'within' if bad <= AGREEMENT_TOL else 'BEYOND'} {AGREEMENT_TOL:g})")
    return "\n".join(lines)
