"""``balance tau-crit``: limits of stabilisability and stability switches in the delay.

- Stabilisability (Insperger et al. 2013, eqs. 4.1-4.12) for presets: a, b, a_crit and
  tau_crit for PD and PDA, undamped and damped, in closed form, each confirmed by a
  search over the gains (:func:`balancecli.stabilisability.stabilisable`).
- For fixed gains: every stability switch up to tau_max from the corrected closed forms
  (:func:`balancecli.hopf.stability_switches`) and, independently, from a scan of the
  certified unstable count in tau refined by bisection; the stability intervals.
- Optionally tau_c and omega_c along a sweep of one parameter (closed form and root
  tracking).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import models, roots, stabilisability
from . import normal_form as hopf
from .analysis_config import TauCritSpec

SCAN_POINTS = 4000
"""Delays scanned for the numerical switches (certified counts)."""

TAU_BRACKET = (1e-3, 5.0)
"""Delays [s] searched for the numerical critical delay."""


def _ab(v, tau):
    """2013 dimensionless a, b at delay tau."""
    return (v["mgl"] - v["k_t"]) * tau**2 / v["J"], v["b_t"] * tau / v["J"]


def tau_crit_numeric(v, ka: float, damped: bool, rounds: int = 4, points: int = 17) -> float:
    """The largest delay at which some gains stabilise, by bisection on the gains search."""
    vv = dict(v) if damped else {**v, "b_t": 0.0}
    lo, hi = TAU_BRACKET
    for _ in range(rounds):
        tau = np.linspace(lo, hi, points)
        a, b = _ab(vv, tau)
        ok, _ = stabilisability.stabilisable(a, b, ka)
        lost = np.nonzero(~ok)[0]
        if lost.size == 0 or lost[0] == 0:
            return float("nan")
        lo, hi = tau[lost[0] - 1], tau[lost[0]]
    return 0.5 * (lo + hi)


def stabilisability_rows(spec: TauCritSpec) -> list[dict[str, Any]]:
    """One row per system and controller case: closed forms and numerical checks."""
    rows = []
    for sys in spec.systems:
        v = sys.values
        a, b = _ab(v, v["tau"])
        phys = {"J": v["J"], "mgl": v["mgl"], "k_t": v["k_t"]}
        cases = [("PD, undamped", 0.0, False, "4.1, 4.2"), ("PD, damped", 0.0, True, "4.3, 4.4")]
        cases += [(f"PDA ka={ka:g}, damped", ka, True, "4.11 with ka") for ka in spec.ka]
        for label, ka, damped, eqs in cases:
            bb = b if damped else 0.0
            t_closed = float(stabilisability.tau_crit_of_ka(**phys, b_t=v["b_t"] if damped else 0,
                                                            ka=ka))
            rows.append({
                "system": sys.name, "case": label, "equations": eqs, "a": a, "b": bb,
                "a_crit": float(stabilisability.a_crit(bb, ka)),
                "a_crit_numeric": float(stabilisability.a_crit_numeric(bb, ka))
                if spec.numeric else float("nan"),
                "tau_crit": t_closed,
                "tau_crit_numeric": tau_crit_numeric(v, ka, damped) if spec.numeric
                else float("nan"),
            })
        for label, damped, eqs in (("PDA limit ka->1, undamped", False, "4.7, 4.8"),
                                   ("PDA limit ka->1, damped", True, "4.11, 4.12")):
            bb = b if damped else 0.0
            rows.append({
                "system": sys.name, "case": label, "equations": eqs, "a": a, "b": bb,
                "a_crit": float(stabilisability.a_crit(bb, 1.0)), "a_crit_numeric": np.nan,
                "tau_crit": float(stabilisability.tau_crit(**phys, b_t=v["b_t"] if damped
                                                           else 0.0, controller="PDA")),
                "tau_crit_numeric": np.nan,
            })
    return rows


def switches_numeric(a, b, P, D, A, tau_max: float):
    """Stability switches by scanning the certified unstable count in tau (bisection)."""
    tau = np.linspace(tau_max / SCAN_POINTS, tau_max, SCAN_POINTS)
    n = roots.rightmost(a * tau**2, b * tau, P * tau**2, D * tau, A + 0 * tau).n_unstable
    idx = np.nonzero((n[1:] != n[:-1]) & (n[1:] >= 0) & (n[:-1] >= 0))[0]
    out = []
    for i in idx:
        lo, hi = tau[i], tau[i + 1]
        n_lo = n[i]
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            nm = roots.rightmost(np.array([a * mid**2]), np.array([b * mid]),
                                 np.array([P * mid**2]), np.array([D * mid]),
                                 np.array([A])).n_unstable[0]
            if nm == n_lo:
                lo = mid
            else:
                hi = mid
        out.append((0.5 * (lo + hi), int(n[i + 1]) - int(n_lo)))
    return np.array([t for t, _ in out]), np.array([d for _, d in out], dtype=int)


def intervals(switch_tau, n_after, n0, tau_max):
    """Delay intervals (start, stop) in which the equilibrium is stable."""
    edges = np.concatenate([[0.0], switch_tau, [tau_max]])
    counts = np.concatenate([[n0], n_after])
    return [(edges[i], edges[i + 1]) for i in range(counts.size) if counts[i] == 0]


def compute(spec: TauCritSpec) -> dict[str, Any]:
    """Everything the config asks for, as plain arrays and rows."""
    out: dict[str, Any] = {}
    if spec.systems:
        out["stabilisability"] = stabilisability_rows(spec)
    if spec.switches is not None and spec.sweep is None:
        v = spec.switches.values
        a, b, P, D, A = ((v["mgl"] - v["k_t"]) / v["J"], v["b_t"] / v["J"], v["Kp"] / v["J"],
                         v["Kd"] / v["J"], v["Ka"] / v["J"])
        sw = hopf.stability_switches(a, b, P, D, A, spec.tau_max)
        tn, dn = switches_numeric(a, b, P, D, A, spec.tau_max)
        n0 = hopf.unstable_at_zero_delay(a, b, P, D, A)
        out["switches"] = {"tau": sw.tau, "omega": sw.omega, "direction": sw.direction,
                           "n_unstable": sw.n_unstable, "tau_numeric": tn,
                           "direction_numeric": dn // 2, "n0": n0,
                           "stable_intervals": intervals(sw.tau, sw.n_unstable, n0,
                                                         spec.tau_max)}
    if spec.sweep is not None and spec.switches is not None:
        pts = {k: np.full(len(spec.sweep.values), x) for k, x in spec.switches.values.items()}
        pts[spec.sweep.name] = np.array(spec.sweep.values)
        a, b, P, D, A = ((pts["mgl"] - pts["k_t"]) / pts["J"], pts["b_t"] / pts["J"],
                         pts["Kp"] / pts["J"], pts["Kd"] / pts["J"], pts["Ka"] / pts["J"])
        tc, wc, st = hopf.first_crossing(a, b, P, D, A)
        tn, wn = hopf.critical_delay_numeric(a, b, P, D, A, spec.tau_max)
        out["sweep"] = {"name": spec.sweep.name, "values": np.array(spec.sweep.values),
                        "tau_c": tc, "omega_c": wc, "tau_c_numeric": tn, "omega_c_numeric": wn,
                        "status": st}
    return out


def table(spec: TauCritSpec, res: dict[str, Any]) -> str:
    lines = []
    if "stabilisability" in res:
        lines.append(f"{'system':<11}{'case':<27}{'eqs':<12}{'a':>9}{'b':>9}{'a_crit':>9}"
                     f"{'numeric':>9}{'tau_crit [s]':>14}{'numeric':>10}")
        for r in res["stabilisability"]:
            lines.append(f"{r['system']:<11}{r['case']:<27}{r['equations']:<12}{r['a']:9.5f}"
                         f"{r['b']:9.5f}{r['a_crit']:9.4f}{r['a_crit_numeric']:9.4f}"
                         f"{r['tau_crit']:14.5f}{r['tau_crit_numeric']:10.4f}")
    if "switches" in res:
        s = res["switches"]
        lines.append("")
        lines.append(f"unstable roots as tau -> 0+: {s['n0']}")
        lines.append(f"{'tau [s]':>12}{'omega [rad/s]':>15}{'crossing':>10}{'n_unstable':>12}"
                     f"{'numeric tau [s]':>17}")
        for i, t in enumerate(s["tau"]):
            tn = s["tau_numeric"][i] if i < s["tau_numeric"].size else np.nan
            lines.append(f"{t:12.6f}{s['omega'][i]:15.5f}"
                         f"{'right' if s['direction'][i] > 0 else 'left':>10}"
                         f"{s['n_unstable'][i]:12d}{tn:17.6f}")
        for lo, hi in s["stable_intervals"]:
            lines.append(f"stable for {lo:.6f} s < tau < {hi:.6f} s")
    if "sweep" in res:
        sw = res["sweep"]
        lines.append("")
        lines.append(f"{sw['name']:>10}{'tau_c [s]':>14}{'f_c [Hz]':>12}{'numeric tau_c':>16}")
        for i, x in enumerate(sw["values"]):
            lines.append(f"{x:10.4g}{sw['tau_c'][i]:14.6f}{sw['omega_c'][i] / 2 / np.pi:12.5f}"
                         f"{sw['tau_c_numeric'][i]:16.6f}")
    return "\n".join(lines)


def write(spec: TauCritSpec, res: dict[str, Any], out_path, *, config_text: str,
          command: str) -> None:
    from . import h5io

    groups: dict[str, tuple] = {}
    if "stabilisability" in res:
        rows = res["stabilisability"]
        dims = {"row": (np.arange(len(rows), dtype=np.int32),
                        {"units": "1", "long_name": "system and controller case"})}
        var = {
            "system": (("row",), np.array([r["system"] for r in rows]),
                       {"units": "1", "long_name": "preset"}),
            "case": (("row",), np.array([r["case"] for r in rows]),
                     {"units": "1", "long_name": "controller case"}),
        }
        for key, units, ln in (("a", "1", "dimensionless system parameter (2013 eq. 3.8)"),
                               ("b", "1", "dimensionless damping (2013 eq. 3.8)"),
                               ("a_crit", "1", "critical a, closed form"),
                               ("a_crit_numeric", "1", "critical a, gains search"),
                               ("tau_crit", "s", "critical delay, closed form"),
                               ("tau_crit_numeric", "s", "critical delay, gains search")):
            var[key] = (("row",), np.array([r[key] for r in rows], dtype=float),
                        {"units": units, "long_name": ln})
        groups["stabilisability"] = (dims, var)
    if "switches" in res:
        s = res["switches"]
        dims = {"switch": (np.arange(s["tau"].size, dtype=np.int32),
                           {"units": "1", "long_name": "stability switch index"})}
        var = {"tau": (("switch",), s["tau"], {"units": "s", "long_name": "crossing delay"}),
               "omega": (("switch",), s["omega"], {"units": "rad s-1",
                                                  "long_name": "crossing frequency"}),
               "direction": (("switch",), s["direction"], {
                   "units": "1", "long_name": "+1: roots cross to the right, -1: to the left"}),
               "n_unstable": (("switch",), s["n_unstable"], {
                   "units": "1", "long_name": "unstable roots just after the switch"})}
        groups["switches"] = (dims, var)
    if "sweep" in res:
        sw = res["sweep"]
        name = sw["name"]
        par = models.PARAMETERS["physical"][name]
        dims = {name: (sw["values"], {"units": par.units, "long_name": par.long_name})}
        var = {"tau_c": ((name,), sw["tau_c"], {"units": "s", "long_name": "critical delay"}),
               "f_c": ((name,), sw["omega_c"] / 2 / np.pi, {
                   "units": "Hz", "long_name": "frequency at the critical delay"}),
               "tau_c_numeric": ((name,), sw["tau_c_numeric"], {
                   "units": "s", "long_name": "critical delay by root tracking"})}
        groups["sweep"] = (dims, var)
    prov = h5io.provenance()
    attrs = {**prov, "title": spec.title or "critical delays",
             "history": f"{prov['created']} {command}",
             "source": f"balance {prov['balance_version']} tau-crit", "config": config_text,
             "spec": spec.to_dict()}
    h5io.write_tables(out_path, groups, attrs)
