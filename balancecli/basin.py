"""``balance basin``: the smallest perturbation that makes the body fall, over a plane.

Zhang, Stepan & Insperger (2018) show with two trajectories (fig. 7) that a linearly
stable upright posture can be lost to a modest lean, because an unstable periodic orbit
bounds its basin of attraction. Here, at every point of a grid over two parameters, the
critical size of a perturbation -- a constant lean phi0 on [-tau, 0], a push (upright
history, initial angular velocity v0) or an external torque pulse of given duration --
is found by bisection on the size, with the full saturated PDA model (eq. 2.6 of the
2018 paper; :mod:`balancecli.dde`) integrated to a horizon: a trajectory "falls" when
|phi| passes the fall angle (or stops being finite) before the horizon.

Vectorised: a ladder of sizes is simulated for all points of a task as one batch (it
brackets the smallest falling size and flags points where falling is not monotone in
the size), then every point halves its own bracket, each step one batch simulation of
all points still open, until the bracket is narrower than the tolerance. Points whose
upright position is linearly unstable (a characteristic root with Re > 0, by the chart
engine) have critical size 0 and are not simulated. Spec -> tasks -> solve -> assemble,
through the shared runner.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import api, dde
from .analysis_config import PERTURBATIONS, BasinSpec
from .runner import RangeTask, range_tasks
from .timehistory import model_arguments

OK = 0
UNSTABLE = 1  # the upright position is linearly unstable: critical size 0
NO_FALL = 2  # no fall up to the largest size tried: not a number
BELOW_RANGE = 3  # falls already at the smallest size tried (> 0)
NON_MONOTONE = 4  # falls at a ladder size but not at a larger one: bisected below it
UNDEFINED = 5  # |A| >= 1 or a root on the imaginary axis
FLAG_MEANINGS = "ok linearly_unstable no_fall_in_range falls_below_range non_monotone undefined"
POINTS_PER_TASK = 512


def falls(values: dict[str, np.ndarray], shape: str, size, *, horizon: float,
          fall_angle: float, steps_per_delay: int, duration: float = 0.0) -> np.ndarray:
    """Whether each trajectory falls (or blows up) before ``horizon`` [s].

    ``values``: physical parameters per trajectory; ``size``: phi0 [rad] (lean), v0
    [rad/s] (push) or the pulse torque [N m] (pulse, over ``duration`` s from t = 0).
    """
    args = model_arguments(values)
    size = np.asarray(size, dtype=float)
    zero = np.zeros_like(size)
    kw: dict[str, Any] = {"phi0": zero, "dphi0": zero}
    if shape == "lean":
        kw["phi0"] = size
    elif shape == "push":
        kw["dphi0"] = size
        kw["history"] = lambda t: (zero, zero, zero)
    else:
        kw["pulse"] = (size / values["J"], duration)
    s = dde.simulate(**args, **kw, t_end=horizon, fall_angle=fall_angle,
                     steps_per_delay=steps_per_delay, every=10**9, method="rk4-steps")
    # A batch runs as many steps as its smallest delay needs: count only what happened
    # within the horizon, so that each trajectory's verdict is its own.
    with np.errstate(invalid="ignore"):
        return (s.status != dde.OK) & (s.fall_time <= horizon)


def linear_status(values: dict[str, np.ndarray]) -> np.ndarray:
    """Number of unstable characteristic roots of the upright position (-1: undefined)."""
    J = values["J"]
    return api.count_unstable(a=(values["mgl"] - values["k_t"]) / J, b=values["b_t"] / J,
                              P=values["Kp"] / J, D=values["Kd"] / J, A=values["Ka"] / J,
                              tau=values["tau"])


def critical_sizes(values: dict[str, np.ndarray], shape: str, size_range, tol: float, *,
                   ladder: int = 4, **sim) -> dict[str, np.ndarray]:
    """Critical perturbation per point by vectorised bisection (see the module doc).

    Returns ``critical`` (midpoint of the final bracket; 0 where linearly unstable, NaN
    where not found), ``lower``/``upper`` (the bracket: no fall at lower, a fall at
    upper), ``status`` and ``simulations`` (trajectories run per point).
    """
    n_unst = linear_status(values)
    n = n_unst.size
    lo, hi = (float(x) for x in size_range)
    status = np.where(n_unst > 0, UNSTABLE, np.where(n_unst < 0, UNDEFINED, OK)).astype(np.int8)
    lower, upper = np.full(n, lo), np.full(n, hi)
    sims = np.zeros(n, dtype=np.int32)
    todo = np.nonzero(status == OK)[0]

    def run(idx, sizes):
        """Simulate points ``idx`` (repeated along sizes' last axis) at ``sizes``."""
        reps = sizes.shape[1] if sizes.ndim == 2 else 1
        v = {k: np.repeat(x[idx], reps) for k, x in values.items()}
        sims[idx] += reps
        return falls(v, shape, sizes.ravel(), **sim).reshape(sizes.shape)

    if todo.size:
        rungs = lo + (hi - lo) * np.arange(1, ladder + 1) / ladder
        if lo > 0:
            rungs = np.concatenate([[lo], rungs])
        fell = run(todo, np.broadcast_to(rungs, (todo.size, rungs.size)).copy())
        first = np.argmax(fell, axis=1)
        any_fall = fell.any(axis=1)
        after = np.arange(rungs.size)[None, :] > first[:, None]
        non_mono = any_fall & (after & ~fell).any(axis=1)
        below = any_fall & (first == 0) & (lo > 0)
        status[todo[~any_fall]] = NO_FALL
        status[todo[below]] = BELOW_RANGE
        status[todo[non_mono & ~below]] = NON_MONOTONE
        upper[todo] = np.where(any_fall, rungs[first], np.inf)
        lower[todo] = np.where(first > 0, rungs[np.maximum(first - 1, 0)], lo)
        lower[todo[~any_fall]] = hi
        upper[todo[below]] = lo
        lower[todo[below]] = 0.0
        todo = todo[any_fall & ~below]
    while todo.size:
        open_ = todo[upper[todo] - lower[todo] > tol]
        if not open_.size:
            break
        mid = 0.5 * (lower[open_] + upper[open_])
        fell = run(open_, mid)
        upper[open_] = np.where(fell, mid, upper[open_])
        lower[open_] = np.where(fell, lower[open_], mid)
        todo = open_
    critical = np.where(np.isin(status, (OK, NON_MONOTONE)), 0.5 * (lower + upper), np.nan)
    critical = np.where(status == UNSTABLE, 0.0, critical)
    return {"critical": critical, "lower": np.where(status == UNSTABLE, 0.0, lower),
            "upper": np.where(status == UNSTABLE, 0.0, upper), "status": status,
            "n_unstable": n_unst.astype(np.int32), "simulations": sims}


def tasks(spec: BasinSpec) -> list[RangeTask]:
    return range_tasks(spec.x.num * spec.y.num, POINTS_PER_TASK)


def solve(spec: BasinSpec, task: RangeTask) -> dict[str, np.ndarray]:
    pts = spec.points()
    values = {k: v[task.start:task.stop] for k, v in pts.items() if k not in ("iy", "ix")}
    return critical_sizes(values, spec.shape, spec.size_range, spec.tol, ladder=spec.ladder,
                          horizon=spec.horizon, fall_angle=spec.fall_angle,
                          steps_per_delay=spec.steps_per_delay, duration=spec.duration)


def stability_boundary(spec: BasinSpec) -> np.ndarray | None:
    """tau_c along the y axis when x is the delay (closed form, 2018 eqs. 3.8-3.16)."""
    from . import normal_form

    if spec.x.name != "tau":
        return None
    pts = spec.points()
    first = np.nonzero(pts["ix"] == 0)[0]
    order = np.argsort(pts["iy"][first])
    phys = {k: pts[k][first][order] for k in ("J", "mgl", "k_t", "b_t", "Kp", "Kd", "Ka",
                                               "alpha")}
    hp = normal_form.hopf_point(**phys)
    return np.where(hp.status == normal_form.OK, hp.tau_c, np.nan)


def orbit_row(spec: BasinSpec):
    """The unstable orbits along tau at y = spec.orbit_row (balancecli.orbits), as
    (tau, amplitude) of the branch up to its first fold, or None."""
    from . import orbits

    if spec.orbit_row is None:
        return None
    br = orbits.hopf_branch(spec.row(spec.orbit_row), parameter="tau",
                            p_range=(spec.x.start, spec.x.stop),
                            amplitude_max=spec.size_range[1])
    keep = br.n_unstable > 0
    if br.folds.size:
        keep &= np.arange(br.p.size) < np.argmin(np.abs(br.amplitude - br.folds[0, 1]))
    return br.p[keep], br.amplitude[keep]


def compute(spec: BasinSpec, out_path, *, config_text: str, command: str, jobs: int = 2,
            resume: bool = True, progress: bool | None = None, executor=None) -> dict[str, Any]:
    from pathlib import Path

    from . import h5io, models, runner

    out_path = Path(out_path)
    prov = h5io.provenance()
    todo = tasks(spec)
    store, _ = runner.run_job(solve, spec, todo, out_path, version=prov["balance_version"],
                              jobs=jobs, resume=resume, progress=progress, executor=executor,
                              desc="basin")
    parts = [store.load(t.key) for t in todo]
    flat = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    pts = spec.points()
    shape = (spec.y.num, spec.x.num)
    res: dict[str, Any] = {}
    for k, v in flat.items():
        grid = np.empty(shape, dtype=v.dtype)
        grid[pts["iy"], pts["ix"]] = v
        res[k] = grid
    units = PERTURBATIONS[spec.shape]
    what = {"lean": "constant initial lean phi0 on [-tau, 0]",
            "push": "initial angular velocity v0 (upright history)",
            "pulse": f"external torque pulse of {spec.duration:g} s"}[spec.shape]

    def axis_attrs(name):
        if name == "A":
            return {"units": "1", "long_name": "acceleration gain A = Ka/J"}
        par = models.PARAMETERS["physical"][name]
        return {"units": par.units, "long_name": par.long_name}

    dims: dict[str, Any] = {spec.y.name: (spec.y.values(), axis_attrs(spec.y.name)),
                            spec.x.name: (spec.x.values(), axis_attrs(spec.x.name))}
    d2 = (spec.y.name, spec.x.name)
    variables: dict[str, Any] = {
        "critical_size": (d2, res["critical"], {
            "units": units, "long_name": f"smallest {what} that makes the body fall within "
                                         f"the horizon (0: linearly unstable; NaN: none found)"}),
        "lower": (d2, res["lower"], {"units": units, "long_name": "largest size tried that "
                                                                   "did not fall"}),
        "upper": (d2, res["upper"], {"units": units, "long_name": "smallest size tried that "
                                                                   "fell (inf: none)"}),
        "status": (d2, res["status"], {"units": "1", "long_name": "status of the point",
                                       "flag_values": np.arange(6, dtype=np.int8),
                                       "flag_meanings": FLAG_MEANINGS}),
        "n_unstable": (d2, res["n_unstable"], {"units": "1", "long_name": "unstable "
                                               "characteristic roots of the upright position"}),
        "simulations": (d2, res["simulations"], {"units": "1", "long_name": "trajectories "
                                                                            "simulated"}),
    }
    tau_c = stability_boundary(spec)
    if tau_c is not None:
        variables["tau_c"] = ((spec.y.name,), tau_c, {"units": "s", "long_name": "critical "
                                                      "delay of the linear stability boundary"})
        res["tau_c"] = tau_c
    groups: dict[str, Any] = {"/": (dims, variables)}
    row = orbit_row(spec)
    if row is not None:
        tau, amp = row
        groups["orbits"] = ({"point": (np.arange(tau.size, dtype=np.int32),
                                       {"units": "1", "long_name": "index along the branch"})},
                            {"tau": (("point",), tau, {"units": "s", "long_name": "delay"}),
                             "amplitude": (("point",), amp, {
                                 "units": "rad", "long_name": "amplitude max|phi| of the "
                                 f"unstable periodic orbit at {spec.y.name} = "
                                 f"{spec.orbit_row:g}"})})
        res["orbit_tau"], res["orbit_amplitude"] = tau, amp
    attrs = {**prov, "title": spec.title or "critical perturbation",
             "history": f"{prov['created']} {command}",
             "source": f"balance {prov['balance_version']} basin",
             "config": config_text, "spec": spec.to_dict(), "tolerance": spec.tol,
             "horizon": spec.horizon, "fall_angle": spec.fall_angle,
             "perturbation": spec.shape}
    if spec.orbit_row is not None:
        attrs["orbit_row"] = spec.orbit_row
    h5io.write_tables(out_path, groups, attrs)
    store.remove()
    return res


def summary(spec: BasinSpec, res: dict[str, Any]) -> str:
    st = res["status"]
    units = PERTURBATIONS[spec.shape]
    crit = res["critical"][st == OK]
    counts = [int(np.sum(st == k)) for k in range(6)]
    lines = [f"{st.size} points: {counts[OK]} found to {spec.tol:g} {units}, {counts[UNSTABLE]} "
             f"linearly unstable (size 0), {counts[NO_FALL]} no fall up to "
             f"{spec.size_range[1]:g} {units}, {counts[BELOW_RANGE]} falling below "
             f"{spec.size_range[0]:g}, {counts[NON_MONOTONE]} non-monotone, "
             f"{counts[UNDEFINED]} undefined"]
    if crit.size:
        lines.append(f"critical size {crit.min():.4g} to {crit.max():.4g} {units}"
                     + (f" ({np.degrees(crit.min()):.3g} to {np.degrees(crit.max()):.3g} deg)"
                        if units == "rad" else ""))
    if spec.marker is not None:
        x, y, label = spec.marker
        X, Y = np.meshgrid(spec.x.values(), spec.y.values())
        k = np.unravel_index(np.argmin((X - x) ** 2 + (Y - y) ** 2), X.shape)
        lines.append(f"{label or 'marker'}: nearest point {spec.x.name} = {X[k]:g}, "
                     f"{spec.y.name} = {Y[k]:g}: critical size {res['critical'][k]:.5g} {units} "
                     f"(bracket {res['lower'][k]:.5g}-{res['upper'][k]:.5g})")
    return "\n".join(lines)
