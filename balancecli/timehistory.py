"""``balance simulate``: time histories for a batch of initial leans (spec -> tasks ->
solve -> assemble), through the shared runner. Numerics in :mod:`balancecli.dde`."""

from __future__ import annotations

from typing import Any

import numpy as np

from . import dde
from .analysis_config import SimulateSpec
from .runner import RangeTask, range_tasks

TRAJECTORIES_PER_TASK = 2048
"""Trajectories integrated together in one task: large, since a step costs numpy about
the same for one trajectory as for thousands."""


def tasks(spec: SimulateSpec) -> list[RangeTask]:
    """Consecutive blocks of TRAJECTORIES_PER_TASK items."""
    return range_tasks(spec.trajectories()["phi0"].size, TRAJECTORIES_PER_TASK)


def model_arguments(v) -> dict[str, Any]:
    """Physical parameters -> the coefficients of :func:`balancecli.dde.simulate`."""
    J = v["J"]
    return {"g": v["mgl"] / J, "k": v["k_t"] / J, "b": v.get("b_t", 0.0) / J,
            "P": v["Kp"] / J, "D": v["Kd"] / J, "A": v.get("Ka", 0.0) / J, "tau": v["tau"],
            "sat": J / v.get("alpha", np.inf)}


def solve(spec: SimulateSpec, task: RangeTask) -> dict[str, np.ndarray]:
    traj = {k: v[task.start:task.stop] for k, v in spec.trajectories().items()}
    values = {**spec.system.values, **{k: v for k, v in traj.items() if k != "phi0"}}
    s = dde.simulate(**model_arguments(values), t_end=spec.t_end, phi0=traj["phi0"],
                     dphi0=spec.dphi0, geometric=spec.geometric, deadzone=spec.deadzone,
                     fall_angle=spec.fall_angle, steps_per_delay=spec.steps_per_delay,
                     every=spec.every, method=spec.method)
    n = int(np.ceil(spec.t_end / spec.dt)) // spec.every + 1
    pad = lambda x: np.pad(x, ((0, n - x.shape[0]), (0, 0)),  # noqa: E731
                           constant_values=np.nan)
    return {"phi": pad(s.phi), "dphi": pad(s.dphi), "ddphi": pad(s.ddphi),
            "torque": pad(s.torque) * values["J"], "fall_time": s.fall_time,
            "status": s.status}


def compute(spec: SimulateSpec, out_path, *, config_text: str, command: str, jobs: int = 2,
            resume: bool = True, progress: bool | None = None, executor=None) -> dict[str, Any]:
    from pathlib import Path

    from . import h5io, runner

    out_path = Path(out_path)
    prov = h5io.provenance()
    todo = tasks(spec)
    store, _ = runner.run_job(solve, spec, todo, out_path, version=prov["balance_version"],
                              jobs=jobs, resume=resume, progress=progress, executor=executor,
                              desc="simulate")
    parts = [store.load(t.key) for t in todo]
    res = {k: np.concatenate([p[k] for p in parts], axis=-1) for k in parts[0]}
    n = res["phi"].shape[0]
    time = np.arange(n) * spec.dt * spec.every
    traj = spec.trajectories()
    dims = {"time": (time, {"units": "s", "long_name": "time"}),
            "trajectory": (np.arange(traj["phi0"].size, dtype=np.int32),
                           {"units": "1", "long_name": "trajectory index"})}
    td = ("time", "trajectory")
    variables: dict[str, Any] = {
        "phi0": (("trajectory",), traj["phi0"], {
            "units": "rad", "long_name": "initial lean: constant history phi on [-tau, 0]"}),
        "phi": (td, res["phi"], {"units": "rad", "long_name": "body angle from upright"}),
        "dphi": (td, res["dphi"], {"units": "rad s-1", "long_name": "angular velocity"}),
        "ddphi": (td, res["ddphi"], {"units": "rad s-2", "long_name": "angular acceleration "
                                                                     "(limit from the right)"}),
        "torque": (td, res["torque"], {"units": "N m", "long_name": "active control torque Q"}),
        "fall_time": (("trajectory",), res["fall_time"], {
            "units": "s", "long_name": "time |phi| first exceeded the fall angle (NaN: never)"}),
        "status": (("trajectory",), res["status"], {
            "units": "1", "long_name": "status of the trajectory",
            "flag_values": np.arange(3, dtype=np.int8), "flag_meanings": dde.FLAG_MEANINGS}),
    }
    if spec.vary is not None:
        from . import models

        par = models.PARAMETERS["physical"][spec.vary.name]
        variables[spec.vary.name] = (("trajectory",), traj[spec.vary.name],
                                     {"units": par.units, "long_name": par.long_name})
    attrs = {**prov, "title": spec.title or "time histories",
             "history": f"{prov['created']} {command}",
             "source": f"balance {prov['balance_version']} simulate",
             "config": config_text, "spec": spec.to_dict(), "dt": spec.dt,
             "fall_angle": spec.fall_angle}
    h5io.write_tables(out_path, {"/": (dims, variables)}, attrs)
    store.remove()
    res["time"] = time
    return res


def summary(spec: SimulateSpec, res: dict[str, Any]) -> str:
    lines = []
    traj = spec.trajectories()
    if spec.dt_requested is not None and abs(spec.dt_requested - spec.dt) > 1e-15:
        lines.append(f"note: dt adjusted from {spec.dt_requested:g} s to {spec.dt:.6g} s so "
                     f"that it divides tau = {spec.system.values['tau']:g} s")
    for i, p in enumerate(traj["phi0"]):
        ft = res["fall_time"][i]
        what = (f"falls at t = {ft:.3f} s" if res["status"][i] == dde.FELL else
                f"stops (no longer finite) at t = {ft:.3f} s" if res["status"][i] == dde.NONFINITE
                else f"stays up; |phi| at the end {np.abs(res['phi'][-1, i]):.3g} rad")
        extra = f", {spec.vary.name} = {traj[spec.vary.name][i]:g}" if spec.vary else ""
        lines.append(f"phi0 = {p:g} rad{extra}: {what}")
    return "\n".join(lines)
