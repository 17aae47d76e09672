"""``balance chart``: linear stability charts over two parameters (spec -> tasks -> solve).

At every grid point: the rightmost characteristic root, the spectral abscissa (never
better than the neutral chain allows), the number of unstable roots and a status flag,
from :func:`balancecli.roots.rightmost`; in the plane of the P and D gains also the
D-subdivision curves (:mod:`balancecli.dcurves`). No I/O here: the runner executes
:func:`solve` for each :class:`Task` and ``h5io`` stores what :func:`layout` describes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from . import dcurves, models, roots
from .config import ChartSpec

POINTS_PER_TASK = 4096
"""Grid rows are grouped into tasks of about this many points (one checkpoint each)."""

DCURVE_SAMPLES = 6000


@dataclass(frozen=True)
class Task:
    """Rows ``row_start:row_stop`` of the y axis in one panel of one view (0: main grid,
    k > 0: zoom window k)."""

    view: int
    panel: int
    row_start: int
    row_stop: int

    @property
    def key(self) -> str:
        return f"{self.view:02d}-{self.panel:04d}-{self.row_start:06d}"


def tasks(spec: ChartSpec) -> list[Task]:
    """Split every view of the chart into row blocks, panel by panel."""
    rows = max(1, POINTS_PER_TASK // spec.x.num)
    return [Task(v, k, j, min(j + rows, spec.y.num)) for v in range(len(spec.views()))
            for k in range(len(spec.panels)) for j in range(0, spec.y.num, rows)]


def scaled_grid(spec: ChartSpec, panel: int, rows: slice | None = None,
                view: int = 0) -> models.Scaled:
    """Scaled coefficients at the grid points (y rows ``rows``) of one panel and view."""
    x, y = spec.views()[view]
    yv = y.values()[rows if rows is not None else slice(None)]
    X, Y = np.meshgrid(x.values(), yv)
    values: dict[str, Any] = spec.point_values(panel)
    values = {**values, x.name: X, y.name: Y}
    return models.to_scaled(spec.form, values)


def solve(spec: ChartSpec, task: Task) -> dict[str, np.ndarray]:
    """Spectrum at the points of one task: arrays of shape (rows, nx), chart units."""
    sc = scaled_grid(spec, task.panel, slice(task.row_start, task.row_stop), task.view)
    sp = roots.rightmost(sc.alpha, sc.beta, sc.p, sc.d, sc.ka)
    shape = sc.alpha.shape
    tau = sc.tau.ravel()
    root = sp.root / tau
    return {
        "spectral_abscissa": (sp.spectral_abscissa / tau).reshape(shape),
        "root_real": root.real.reshape(shape),
        "root_imag": root.imag.reshape(shape),
        "n_unstable": sp.n_unstable.astype(np.int32).reshape(shape),
        "status": sp.status.reshape(shape),
    }


def dcurve_lines(spec: ChartSpec, panel: int) -> dict[str, np.ndarray]:
    """D-curves of one panel in axis units.

    Returns ``omega`` [rate units], the pair curve (``x``, ``y`` along omega) and
    ``real_x``/``real_y``: the position of the omega = 0 line on whichever axis carries
    the proportional gain (NaN on the other).
    """
    values = spec.point_values(panel)
    sc = models.to_scaled(spec.form, {**values, **{n: 0.0 for n in (spec.x.name, spec.y.name)}})
    alpha, beta, ka, tau = (float(v) for v in (sc.alpha, sc.beta, sc.ka, sc.tau))
    P_name = models.GAINS[spec.form][0]
    # Draw the spiral as far as it can reach the chart. With |p| <= p_m, |d| <= d_m a
    # point needs |w sin w| <~ d_m + |beta| and |w^2 (cos w + ka)| <~ p_m + |alpha|:
    # either w <~ sqrt((p_m + |alpha|)/(1 - |ka|)) or cos w ~ -ka, |sin w| ~ sqrt(1 - ka^2).
    corners = [models.to_scaled(spec.form, {**values, spec.x.name: xv, spec.y.name: yv})
               for xv in (spec.x.start, spec.x.stop) for yv in (spec.y.start, spec.y.stop)]
    p_m = max(abs(float(c.p)) for c in corners)
    d_m = max(abs(float(c.d)) for c in corners)
    w_max = 1.2 * max(np.sqrt((p_m + abs(alpha)) / max(1 - abs(ka), 1e-3)),
                      (d_m + abs(beta) + 1) / np.sqrt(max(1 - ka * ka, 1e-6))) + 2 * np.pi
    w = dcurves.crossing_frequencies(w_max, DCURVE_SAMPLES)
    p, d = dcurves.dcurve_pair(w, alpha, beta, ka)
    P, D = models.gains_from_scaled(spec.form, p, d, values)
    P0, _ = models.gains_from_scaled(spec.form, np.array(dcurves.dcurve_real(alpha)),
                                     np.array(0.0), values)
    x, y = (P, D) if spec.x.name == P_name else (D, P)
    real = (float(P0), np.nan) if spec.x.name == P_name else (np.nan, float(P0))
    out = {"omega": w / tau, "x": x, "y": y, "real_x": np.array(real[0]),
           "real_y": np.array(real[1])}
    if spec.taylor:
        # The approximation is of the PD controller: drawn only in panels without ka.
        tp, td = dcurves.taylor_pd_boundary(alpha, beta) if ka == 0 else (np.array([]),) * 2
        tP, tD = models.gains_from_scaled(spec.form, tp, td, values)
        tx, ty = (tP, tD) if spec.x.name == P_name else (tD, tP)
        pad = 4 - tx.size
        out["taylor_x"] = np.pad(tx, (0, pad), constant_values=np.nan)
        out["taylor_y"] = np.pad(ty, (0, pad), constant_values=np.nan)
    return out


def units(spec: ChartSpec, name: str) -> str:
    return models.PARAMETERS[spec.form][name].units


def layout(spec: ChartSpec, view: int = 0) -> dict[str, Any]:
    """Dimensions, coordinates and variables of one view's grid (netCDF-4 shape)."""
    P = models.PARAMETERS[spec.form]
    rate = models.RATE_UNITS[spec.form]
    npanel = len(spec.panels)
    x, y = spec.views()[view]
    dims = {"panel": np.arange(npanel, dtype=np.int32), y.name: y.values(), x.name: x.values()}
    coord_attrs = {
        "panel": {"long_name": "panel index", "units": "1"},
        x.name: {"long_name": P[x.name].long_name, "units": P[x.name].units},
        y.name: {"long_name": P[y.name].long_name, "units": P[y.name].units},
    }
    grid = ("panel", y.name, x.name)
    variables = {
        "spectral_abscissa": (grid, "f8", {
            "long_name": "spectral abscissa: max(Re of the rightmost root, neutral bound)",
            "units": rate}),
        "root_real": (grid, "f8", {"long_name": "real part of the rightmost root right of "
                                                "the neutral chain", "units": rate}),
        "root_imag": (grid, "f8", {"long_name": "imaginary part (>= 0) of that root",
                                   "units": rate}),
        "n_unstable": (grid, "i4", {"long_name": "number of characteristic roots with "
                                                 "positive real part", "units": "1",
                                    "_FillValue": np.int32(-1)}),
        "status": (grid, "i1", {"long_name": "status of the point", "units": "1",
                                "flag_values": np.arange(5, dtype=np.int8),
                                "flag_meanings": roots.FLAG_MEANINGS}),
    }
    panel_vars = {}
    for name in spec.panel_names():
        panel_vars[name] = (("panel",), "f8", {"long_name": P[name].long_name,
                                                "units": P[name].units},
                            np.array([p[name] for p in spec.panels]))
    return {"dims": dims, "coord_attrs": coord_attrs, "variables": variables,
            "panel_variables": panel_vars, "rate_units": rate}


def dcurve_variables(spec: ChartSpec) -> dict[str, tuple]:
    """The D-curve (and Taylor boundary) variables, all panels, ready for ``h5io``."""
    if not spec.dcurves and not spec.taylor:
        return {}
    lines = [dcurve_lines(spec, k) for k in range(len(spec.panels))]
    rate = models.RATE_UNITS[spec.form]
    xu, yu = units(spec, spec.x.name), units(spec, spec.y.name)
    xn, yn = spec.x.name, spec.y.name
    out: dict[str, tuple] = {}
    if spec.dcurves:
        stack = lambda key: np.stack([ln[key] for ln in lines])  # noqa: E731
        dims = ("panel", "dcurve_point")
        out.update({
            "dcurve_omega": (dims, stack("omega"), {
                "long_name": "crossing frequency along the D-curve", "units": f"rad {rate}"
                if rate != "1" else "1"}),
            f"dcurve_{xn}": (dims, stack("x"), {"long_name": f"{xn} on the D-curve of "
                                                             "imaginary roots", "units": xu}),
            f"dcurve_{yn}": (dims, stack("y"), {"long_name": f"{yn} on the D-curve of "
                                                             "imaginary roots", "units": yu}),
            f"dcurve_real_{xn}": (("panel",), stack("real_x"), {
                "long_name": f"{xn} of the D-curve of the zero root (NaN: not on this axis)",
                "units": xu}),
            f"dcurve_real_{yn}": (("panel",), stack("real_y"), {
                "long_name": f"{yn} of the D-curve of the zero root (NaN: not on this axis)",
                "units": yu}),
        })
    if spec.taylor:
        dims = ("panel", "taylor_vertex")
        out[f"taylor_{xn}"] = (dims, np.stack([ln["taylor_x"] for ln in lines]), {
            "long_name": f"{xn} at the vertices of the stable domain of the first-order "
                         "Taylor approximation (PD)", "units": xu})
        out[f"taylor_{yn}"] = (dims, np.stack([ln["taylor_y"] for ln in lines]), {
            "long_name": f"{yn} at the vertices of the stable domain of the first-order "
                         "Taylor approximation (PD)", "units": yu})
    return out


def compute(spec: ChartSpec, out_path, *, config_text: str, command: str, jobs: int = 2,
            resume: bool = True, progress: bool | None = None, executor=None) -> dict[str, Any]:
    """Run a chart through the shared runner and write its HDF5 file atomically.

    Finished tasks are checkpointed beside the output (``<out>.partial/``), so an
    interrupted run started again with the same spec resumes; the checkpoint is removed
    once the file is complete. Returns a summary (counts of statuses, tasks computed).
    """
    from pathlib import Path

    from . import __version__, h5io, runner

    out_path = Path(out_path)
    spec_dict = spec.to_dict()
    todo = tasks(spec)
    store, computed = runner.run_job(solve, spec, todo, out_path, version=__version__,
                                     jobs=jobs, resume=resume, progress=progress,
                                     executor=executor, desc="chart")
    statuses = np.zeros(5, dtype=np.int64)

    def blocks(view: int):
        for t in todo:
            if t.view == view:
                arrays = store.load(t.key)
                statuses[:] += np.bincount(arrays["status"].ravel(), minlength=5)[:5]
                yield t.panel, t.row_start, t.row_stop, arrays

    prov = h5io.provenance()
    attrs = {
        **prov,
        "title": spec.title or "stability chart",
        "history": f"{prov['created']} {command}",
        "source": f"balance {__version__} chart",
        "config": config_text,
        "spec": spec_dict,
        "form": spec.form,
        "rate_units": models.RATE_UNITS[spec.form],
    }
    groups = [("/", layout(spec), dcurve_variables(spec), blocks(0))]
    groups += [(f"zoom{v}", layout(spec, v), {}, blocks(v)) for v in range(1, len(spec.views()))]
    h5io.write_chart(out_path, groups, attrs)
    store.remove()
    return {"points": int(statuses.sum()), "statuses": statuses.tolist(),
            "computed": computed, "tasks": len(todo), "stale_checkpoint": store.stale}
