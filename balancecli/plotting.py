"""Publication-style figures, drawn only from stored results: the only matplotlib user.

The Agg backend is set here, once, so plotting works without a display.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
from scipy import ndimage  # noqa: E402

from . import models  # noqa: E402
from .h5io import read  # noqa: E402

plt.rcParams.update({
    "font.size": 9, "axes.titlesize": 9, "axes.labelsize": 9, "legend.fontsize": 8,
    "xtick.direction": "in", "ytick.direction": "in", "savefig.dpi": 200,
})

STATUS_DISAGREE = 2
MIN_LABEL_DEPTH = 6  # grid cells from a domain's edge to its label: skip slivers


def unit_label(units: str) -> str:
    """CF/udunits-style units ('N m s-1') as a mathtext label ('N m s$^{-1}$')."""
    if units in ("", "1"):
        return "1"
    return re.sub(r"([A-Za-z]+)(-?\d+)", lambda m: f"{m.group(1)}$^{{{m.group(2)}}}$", units)


def axis_label(form: str, name: str) -> str:
    par = models.PARAMETERS[form][name]
    return f"{par.latex} [{unit_label(par.units)}]"


def _panel_title(form: str, names, values) -> str:
    return ", ".join(f"{models.PARAMETERS[form][n].latex} = {v:g}" for n, v in zip(names, values))


def _label_domains(ax, X, Y, n):
    """Write each domain's unstable-root count at its most interior grid point."""
    for value in np.unique(n[n >= 0]):
        labels, count = ndimage.label(n == value)
        for k in range(1, count + 1):
            region = labels == k
            depth = ndimage.distance_transform_edt(np.pad(region, 1))[1:-1, 1:-1]
            if depth.max() < MIN_LABEL_DEPTH:
                continue
            i, j = np.unravel_index(np.argmax(depth), depth.shape)
            ax.text(X[j], Y[i], str(int(value)), ha="center", va="center", fontsize=8,
                    bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.7})


def plot_chart(h5_path: str | os.PathLike, png_path: str | os.PathLike) -> Path:
    """Draw a stability chart PNG from a chart HDF5 file (no recomputation).

    One axes per panel and view (the main grid, then each zoom window); D-curves,
    Taylor boundary and markers come from the root group.
    """
    main, attrs, var_attrs = read(h5_path)
    grids = [main] + [read(h5_path, g)[0] for g in sorted(attrs["groups"]) if g.startswith("zoom")]
    spec: dict[str, Any] = json.loads(attrs["spec"])
    form = spec["form"]
    xn, yn = spec["x"]["name"], spec["y"]["name"]
    plot = spec["plot"]
    panel_names = list(spec["panels"][0]) if spec["panels"] and spec["panels"][0] else []
    npanel = main["panel"].size
    views = [(k, v) for k in range(npanel) for v in range(len(grids))]
    ncol = len(grids) if len(grids) > 1 else min(plot["columns"], npanel)
    nrow = int(np.ceil(len(views) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.3 * ncol + 0.8, 3.0 * nrow + 0.5),
                             squeeze=False, constrained_layout=True)
    rate_units = unit_label(var_attrs["spectral_abscissa"]["units"])
    stable = [(g["n_unstable"] == 0) & (g["status"] == 0) for g in grids]
    decay_max = max((np.nanmax(np.where(s, -g["spectral_abscissa"], np.nan))
                     for g, s in zip(grids, stable) if s.any()), default=1.0)
    levels = np.linspace(0, decay_max if decay_max > 0 else 1.0, 11)
    mappable = None
    for ax, (k, v) in zip(axes.flat, views):
        g = grids[v]
        X, Y = g[xn], g[yn]
        if plot["style"] == "decay":
            field = np.where(stable[v][k], -g["spectral_abscissa"][k], np.nan)
            mappable = ax.contourf(X, Y, field, levels=levels, cmap="viridis_r")
            ax.contour(X, Y, field, levels=levels[1:-1], colors="k", linewidths=0.25, alpha=0.4)
        elif stable[v][k].any():
            ax.contourf(X, Y, stable[v][k].astype(float), levels=[0.5, 1.5],
                        cmap=ListedColormap(["0.72"]))
        if f"dcurve_{xn}" in main:
            ax.plot(main[f"dcurve_{xn}"][k], main[f"dcurve_{yn}"][k], "k-", lw=0.7)
            rx, ry = main[f"dcurve_real_{xn}"][k], main[f"dcurve_real_{yn}"][k]
            if np.isfinite(rx):
                ax.axvline(rx, color="k", lw=0.7)
            if np.isfinite(ry):
                ax.axhline(ry, color="k", lw=0.7)
        if f"taylor_{xn}" in main:
            ax.plot(main[f"taylor_{xn}"][k], main[f"taylor_{yn}"][k], "k--", lw=0.9)
        bad = g["status"][k] == STATUS_DISAGREE
        if bad.any():
            jj, ii = np.nonzero(bad)
            ax.plot(X[ii], Y[jj], "r.", ms=2)
        if plot["counts"]:
            _label_domains(ax, X, Y, g["n_unstable"][k])
        for m in spec["markers"]:
            ax.plot(m["x"], m["y"], "o", color="crimson", ms=4)
            ax.annotate(m["label"], (m["x"], m["y"]), xytext=(4, 4), textcoords="offset points",
                        color="crimson", fontsize=9, fontweight="bold")
        ax.set_xlim(X[0], X[-1])
        ax.set_ylim(Y[0], Y[-1])
        ax.set_xlabel(axis_label(form, xn))
        ax.set_ylabel(axis_label(form, yn))
        labels = spec.get("panel_labels") or []
        title = (labels[k] if k < len(labels) and labels[k] else
                 _panel_title(form, panel_names, [main[n][k] for n in panel_names]))
        if v > 0:
            title = f"{title} (zoom)" if title else "zoom on the stable domain"
        ax.set_title(title)
    for ax in axes.flat[len(views):]:
        ax.set_visible(False)
    if plot["style"] == "decay" and mappable is not None:
        cb = fig.colorbar(mappable, ax=axes, shrink=0.9)
        cb.set_label(rf"decay rate $-\max\,\mathrm{{Re}}\,\lambda$ [{rate_units}]")
    if attrs.get("title"):
        fig.suptitle(attrs["title"], fontsize=10)
    out = Path(png_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp.png")
    fig.savefig(tmp)
    plt.close(fig)
    os.replace(tmp, out)
    return out
