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
from matplotlib import patheffects  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402
from matplotlib.transforms import IdentityTransform  # noqa: E402
from scipy import ndimage  # noqa: E402

from . import models  # noqa: E402
from .h5io import read  # noqa: E402
from .models import forms  # noqa: E402
from .numerics.flags import BasinStatus, SpectrumStatus, Stability  # noqa: E402
from .report import DEVIATION_NOTED, deviation_noted  # noqa: E402

plt.rcParams.update({
    "font.size": 9, "axes.titlesize": 9, "axes.labelsize": 9, "legend.fontsize": 8,
    "xtick.direction": "in", "ytick.direction": "in", "savefig.dpi": 200,
})

NO_VERDICT = (SpectrumStatus.NEUTRAL_DEGENERATE, SpectrumStatus.NEUTRAL_UNSTABLE)
"""The chart's flags without a verdict (|A| = 1, |A| > 1), drawn hatched."""
FLAGGED_STYLE: dict[str, Any] = {"ls": "none", "marker": "x", "color": "red", "ms": 3.0,
                                 "mew": 0.8, "zorder": 4}
"""Points where the root finders disagree: small red crosses over everything else, in the
chart and its key alike."""
UNDEFINED_HATCH = "xxxx"
"""The hatching of points with no verdict (|A| >= 1): fine enough that the key's small
swatch shows the pattern, not a scrap of one cross."""
MIN_LABEL_DEPTH = 6  # grid cells from a domain's edge to its label: skip slivers


def unit_label(units: str) -> str:
    """CF/udunits-style units ('N m s-1') as a mathtext label ('N m s$^{-1}$')."""
    if units in ("", "1"):
        return "1"
    return re.sub(r"([A-Za-z]+)(-?\d+)", lambda m: f"{m.group(1)}$^{{{m.group(2)}}}$", units)


def model_of(attrs) -> models.Model:
    """The model of a result (files from before the registry: the single-link model)."""
    return models.get(attrs.get("model", models.DEFAULT))


def axis_label(model, form: str, name: str) -> str:
    par = forms.parameters(model, form)[name] if name in forms.parameters(model, form) \
        else model.axis_parameter(name)
    return f"{par.latex} [{unit_label(par.units)}]"


def value_text(par, value: float) -> str:
    """'$K_a$ = 54 N m s$^{2}$ rad$^{-1}$': a parameter's value with its units."""
    units = "" if par.units in ("", "1") else f" {unit_label(par.units)}"
    return f"{par.latex} = {value:.4g}{units}"


def _panel_title(model, form: str, names, values) -> str:
    """The panel's parameter values with units; a panel of the acceleration gain says
    whether it is the PD (gain 0) or the PDA controller."""
    par = forms.parameters(model, form)
    ka = forms.gains(model, form)[2]
    pd = ka in names and values[list(names).index(ka)] == 0
    text = ", ".join(value_text(par[n], v) for n, v in zip(names, values) if not (pd and n == ka))
    if ka in names:
        return ("PD" if pd else "PDA") + (f": {text}" if text else "")
    return text


def _label_domains(ax, X, Y, n):
    """Write each domain's unstable-root count at its most interior grid point, away
    from the frame; domains too thin to hold a label are skipped."""
    min_depth = max(MIN_LABEL_DEPTH, 0.04 * min(n.shape))
    for value in np.unique(n[n >= 0]):
        labels, count = ndimage.label(n == value)
        for k in range(1, count + 1):
            region = labels == k
            depth = ndimage.distance_transform_edt(np.pad(region, 1))[1:-1, 1:-1]
            if depth.max() < min_depth:
                continue
            i, j = np.unravel_index(np.argmax(depth), depth.shape)
            ax.text(X[j], Y[i], str(int(value)), ha="center", va="center", fontsize=8,
                    bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.7})


def _omega_marks(ax, omega, x, y, rx, rate_units: str) -> None:
    """Mark where the D-curve of imaginary roots meets the zero-root line (the
    frequencies omega_j of 2013 appendix A.3, the corners of the domains), with omega."""
    if not np.isfinite(rx):
        return
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    side = np.sign(x - rx)
    for i in np.nonzero((side[:-1] * side[1:] < 0) & np.isfinite(x[1:] + x[:-1]))[0]:
        f = (rx - x[i]) / (x[i + 1] - x[i])
        yi, wi = y[i] + f * (y[i + 1] - y[i]), omega[i] + f * (omega[i + 1] - omega[i])
        margin = 0.06 * (y1 - y0)
        if not (x0 <= rx <= x1 and y0 + margin <= yi <= y1 - margin) or wi <= 0:
            continue
        ax.plot(rx, yi, "o", ms=2.5, color="k")
        units = "" if rate_units == "1" else f" {rate_units}"
        label = ax.annotate(rf"$\omega$ = {wi:.3g}{units}", (rx, yi), xytext=(-3, 2),
                            textcoords="offset points", fontsize=6.5, ha="right",
                            va="bottom", path_effects=[patheffects.withStroke(
                                linewidth=2.2, foreground="white")])
        _movable(label, CORNER_OFFSETS, drop=True)


CORNER_OFFSETS = (((-3, 2), "right", "bottom"), ((-3, -2), "right", "top"),
                  ((3, 2), "left", "bottom"), ((3, -2), "left", "top"),
                  ((-3, 0.5), "right", "bottom"), ((-3, -0.5), "right", "top"),
                  ((3, 0.5), "left", "bottom"), ((3, -0.5), "left", "top"),
                  ((-3, 7), "right", "bottom"), ((-3, -7), "right", "top"),
                  ((3, 7), "left", "bottom"), ((3, -7), "left", "top"))
"""Where a label may sit beside its point (offset in points, alignment): the four
corners, then hugging the point's height (where the points are close), then a little
further up or down."""


def _movable(text, candidates, drop: bool = False) -> None:
    """Mark an annotation as free to take any of ``candidates`` ((offset in points, ha,
    va), the first preferred): :func:`_place_labels` picks, once the layout is final,
    the one clear of the other texts and the lines of its axes. With ``drop``, a label
    that finds no place clear of the other texts is left out rather than written over
    them (its point stays marked)."""
    text._balance_candidates = tuple(candidates)  # noqa: SLF001
    text._balance_drop = drop  # noqa: SLF001


def _line_pixels(ax, renderer, step: float = 2.0) -> np.ndarray:
    """The lines of ``ax`` (curves, axis lines; not single markers) as display points at
    most ``step`` pixels apart: what a label should not be written over."""
    del renderer
    chunks = []
    for line in ax.lines:
        if not line.get_visible() or line.get_linestyle() in ("None", "none", ""):
            continue
        xy = line.get_transform().transform(np.column_stack(line.get_data()).astype(float))
        if len(xy) < 2:
            continue
        seg = np.diff(xy, axis=0)
        start = xy[:-1]
        whole = np.isfinite(seg).all(axis=1)  # a NaN breaks the line: no segment there
        seg, start = seg[whole], start[whole]
        n = np.minimum(np.maximum(1, np.ceil(np.hypot(*seg.T) / step)), 2000).astype(int)
        t = np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)  # 0 .. n-1 per segment
        chunks.append(np.repeat(start, n, axis=0)
                      + np.repeat(seg, n, axis=0) * (t / np.repeat(n, n))[:, None])
    return np.concatenate(chunks) if chunks else np.empty((0, 2))


def _gap(box, points) -> np.ndarray:
    """The distance of each display point (n, 2) from a display box (0 inside it)."""
    dx = np.maximum.reduce([box.x0 - points[:, 0], points[:, 0] - box.x1, 0 * points[:, 0]])
    dy = np.maximum.reduce([box.y0 - points[:, 1], points[:, 1] - box.y1, 0 * points[:, 1]])
    return np.hypot(dx, dy)


def _overlap(a, b) -> float:
    """The area two display boxes share (0 if apart)."""
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return max(w, 0.0) * max(h, 0.0)


def _place_labels(fig) -> None:
    """Give each movable label (:func:`_movable`) the position, among its candidates,
    that overlaps the fewest other texts, stays inside its axes and covers the fewest
    line pixels; the first candidate wins ties. Run once the layout is final."""
    movable = [(ax, t) for ax in fig.axes for t in ax.texts
               if getattr(t, "_balance_candidates", None)]
    if not movable:
        return
    fig.draw_without_rendering()
    renderer = fig.canvas.get_renderer()
    lines = {id(ax): _line_pixels(ax, renderer) for ax in {id(a): a for a, _ in movable}.values()
             } if movable else {}
    axes_of = {id(ax): ax for ax, _ in movable}
    dots = {k: np.array([xy for line in ax.lines if line.get_visible()
                         and line.get_linestyle() in ("None", "none", "")
                         for xy in line.get_transform().transform(
                             np.column_stack(line.get_data()).astype(float))]).reshape(-1, 2)
            for k, ax in axes_of.items()}
    placed: dict[int, list] = {k: [t.get_window_extent(renderer) for t in ax.texts
                                   if t.get_visible() and t.get_text()
                                   and not getattr(t, "_balance_candidates", None)]
                               for k, ax in axes_of.items()}
    for ax, text in movable:
        frame = ax.get_window_extent(renderer)
        best, best_score, best_crowd = None, np.inf, 0.0
        pts = lines[id(ax)]
        for rank, (offset, ha, va) in enumerate(text._balance_candidates):  # noqa: SLF001
            text.set_position(offset)
            text.set_ha(ha)
            text.set_va(va)
            box = text.get_window_extent(renderer)
            outside = (box.width * box.height) - _overlap(box, frame)
            crowd = sum(_overlap(box, other) for other in placed[id(ax)])
            own = ax.transData.transform(text.xy)
            near = dots[id(ax)]
            near = near[np.hypot(*(near - own).T) > 1.0] if len(near) else near
            # another point's marker as near to the label as its own makes it ambiguous
            if len(near) and _gap(box, near).min() < _gap(box, own[None])[0] + 0.5:
                crowd += 50.0
            if len(near):  # and markers under it hide them
                crowd += 20.0 * int((_gap(box, near) == 0).sum())
            inside = ((pts[:, 0] > box.x0) & (pts[:, 0] < box.x1) & (pts[:, 1] > box.y0)
                      & (pts[:, 1] < box.y1)).sum() if len(pts) else 0
            if text._balance_drop and inside > 0.25 * box.width * 72 / fig.dpi:  # noqa: SLF001
                crowd += 1.0  # struck through by a line along much of it: better left out
            score = 1e4 * outside + 1e3 * crowd + 10 * inside + rank
            if score < best_score:
                best, best_score, best_crowd = (offset, ha, va), score, crowd
        assert best is not None
        text.set_position(best[0])
        text.set_ha(best[1])
        text.set_va(best[2])
        if best_crowd > 0 and text._balance_drop:  # noqa: SLF001
            text.set_visible(False)
            continue
        placed[id(ax)].append(text.get_window_extent(renderer))


def plot_chart(h5_path: str | os.PathLike, png_path: str | os.PathLike) -> Path:
    """Draw a stability chart PNG from a chart HDF5 file (no recomputation).

    One axes per panel and view (the main grid, then each zoom window; with
    ``plot.views: zoom`` the windows only). D-curves, the Taylor boundary, markers and
    the zoom windows (as rectangles) are drawn on their panels; axis labels are written
    once per row and column; a key says what each kind of line is.
    """
    main, attrs, var_attrs = read(h5_path)
    grids = [main] + [read(h5_path, g)[0] for g in sorted(attrs["groups"], key=_zoom_order)
                      if g.startswith("zoom")]
    spec: dict[str, Any] = json.loads(attrs["spec"])
    model = model_of(attrs)
    form = spec["form"]
    xn, yn = spec["x"]["name"], spec["y"]["name"]
    plot = {"views": "all", **spec["plot"]}
    panel_names = list(spec["panels"][0]) if spec["panels"] and spec["panels"][0] else []
    npanel = main["panel"].size
    covers = [list(np.atleast_1d(g["panel"])) for g in grids]
    shown = range(1, len(grids)) if plot["views"] == "zoom" else range(len(grids))
    every_panel = all(len(c) == npanel for c in covers)
    if every_panel and plot["views"] == "all" and len(grids) > 1:
        views = [(k, v) for k in range(npanel) for v in shown]  # a row per panel
        ncol = len(grids)
    else:
        views = [(k, v) for v in shown for k in covers[v]]
        ncol = min(plot["columns"], len(views))
    nrow = int(np.ceil(len(views) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.3 * ncol + 0.8, 3.0 * nrow + 0.5),
                             squeeze=False, constrained_layout=True)
    rate_units = unit_label(var_attrs["spectral_abscissa"]["units"])
    stable = [(g["n_unstable"] == 0) & (g["status"] == SpectrumStatus.OK) for g in grids]
    decay_max = max((np.nanmax(np.where(s, -g["spectral_abscissa"], np.nan))
                     for g, s in zip(grids, stable) if s.any()), default=1.0)
    levels = MaxNLocator(nbins=10).tick_values(0, decay_max if decay_max > 0 else 1.0)
    mappable = None
    letters = len(views) > 1 and not any(spec.get("panel_labels") or [])
    for n_ax, (ax, (k, v)) in enumerate(zip(axes.flat, views)):
        g = grids[v]
        at = covers[v].index(k)
        X, Y = g[xn], g[yn]
        if plot["style"] == "decay":
            field = np.where(stable[v][at], -g["spectral_abscissa"][at], np.nan)
            mappable = ax.contourf(X, Y, field, levels=levels, cmap="viridis_r")
            ax.contour(X, Y, field, levels=levels[1:-1], colors="k", linewidths=0.25, alpha=0.4)
        elif stable[v][at].any():
            ax.contourf(X, Y, stable[v][at].astype(float), levels=[0.5, 1.5],
                        cmap=ListedColormap(["0.72"]))
        ax.set_xlim(X[0], X[-1])
        ax.set_ylim(Y[0], Y[-1])
        if v > 0:  # a narrow window: fewer ticks, written in full
            ax.xaxis.set_major_locator(MaxNLocator(4))
            ax.ticklabel_format(useOffset=False)
        if f"dcurve_{xn}" in main:
            ax.plot(main[f"dcurve_{xn}"][k], main[f"dcurve_{yn}"][k], "k-", lw=0.7)
            rx, ry = main[f"dcurve_real_{xn}"][k], main[f"dcurve_real_{yn}"][k]
            if np.isfinite(rx):
                ax.axvline(rx, color="k", lw=0.7)
            if np.isfinite(ry):
                ax.axhline(ry, color="k", lw=0.7)
            if plot.get("omega"):
                _omega_marks(ax, main["dcurve_omega"][k], main[f"dcurve_{xn}"][k],
                             main[f"dcurve_{yn}"][k], rx, rate_units)
        if f"taylor_{xn}" in main:
            ax.plot(main[f"taylor_{xn}"][k], main[f"taylor_{yn}"][k], "k--", lw=0.9)
        bad = g["status"][at] == SpectrumStatus.METHODS_DISAGREE
        if bad.any():  # above the shading and the lines, each point visible
            jj, ii = np.nonzero(bad)
            ax.plot(X[ii], Y[jj], **FLAGGED_STYLE)
        if plot["counts"]:
            n_unst = g["n_unstable"][at]
            if f"dcurve_{xn}" not in main and (n_unst >= 0).any():
                # without D-curves the domains' edges are the count's level lines
                # one line per edge, the outline of each count's domains (level lines of
                # the count at every half integer drew two or more lines along an edge
                # where a root pair crosses and the count changes by 2)
                counts = np.unique(n_unst[n_unst >= 0])
                for value in counts if counts.size > 1 else ():
                    ax.contour(X, Y, np.where(n_unst >= 0, n_unst == value, np.nan),
                               levels=[0.5], colors="0.35", linewidths=0.6)
            _label_domains(ax, X, Y, n_unst)
        if plot["style"] == "decay" and not plot["counts"] and not stable[v][at].all():
            _label_unstable(ax, X, Y, ~stable[v][at])
        undefined = np.isin(g["status"][at], NO_VERDICT)
        if undefined.any():
            hatched = ax.contourf(X, Y, undefined.astype(float), levels=[0.5, 1.5],
                                  colors="none", hatches=[UNDEFINED_HATCH])
            hatched.set_edgecolor("0.6")
            hatched.set_linewidth(0)
        if v == 0:
            for w, panels in zip(spec.get("zoom", []), spec.get("zoom_panels") or
                                 [[]] * len(spec.get("zoom", []))):
                if not panels or k in panels:
                    ax.add_patch(plt.Rectangle((w[0], w[2]), w[1] - w[0], w[3] - w[2],
                                               fill=False, ls="--", lw=1.2, ec="tab:blue"))
                    if (w[1] - w[0]) < 0.05 * (X[-1] - X[0]):  # a speck: point at it
                        pointer = ax.annotate("zoom", (w[1], w[3]), xytext=(14, 14),
                                              textcoords="offset points", color="tab:blue",
                                              fontsize=7, arrowprops={
                                                  "arrowstyle": "->", "color": "tab:blue",
                                                  "lw": 0.8}, path_effects=[
                                                  patheffects.withStroke(
                                                      linewidth=2.2, foreground="white")])
                        _movable(pointer, [((dx, dy), "left" if dx > 0 else "right",
                                            "bottom" if dy > 0 else "top")
                                           for dx, dy in ((14, 14), (14, -14), (-14, 14),
                                                          (-14, -14), (24, 4), (24, -4))])
        for m in spec["markers"]:
            ax.plot(m["x"], m["y"], "o", color="crimson", ms=4)
            ax.annotate(safe_text(m["label"]), (m["x"], m["y"]), xytext=(4, 4),
                        textcoords="offset points",
                        color="crimson", fontsize=9, fontweight="bold")
        if n_ax // ncol == nrow - 1 or n_ax + ncol >= len(views):  # bottom of its column
            ax.set_xlabel(axis_label(model, form, xn))
        if n_ax % ncol == 0:
            ax.set_ylabel(axis_label(model, form, yn))
        labels = spec.get("panel_labels") or []
        title = (safe_text(labels[k]) if k < len(labels) and labels[k] else
                 _panel_title(model, form, panel_names, [main[n][k] for n in panel_names]))
        if v > 0 and plot["views"] == "all":
            title = f"{title} (zoom)" if title else "zoom on the stable domain"
        ax.set_title(f"({chr(97 + n_ax)}) {title}" if letters else title)
    for ax in axes.flat[len(views):]:
        ax.set_visible(False)
    flagged = any((grids[v]["status"] == SpectrumStatus.METHODS_DISAGREE).any() for v in shown)
    undefined_any = any(np.isin(grids[v]["status"], NO_VERDICT).any() for v in shown)
    _chart_key(fig, main, xn, plot, spec, flagged, undefined_any)
    if plot["style"] == "decay" and mappable is not None:
        cb = fig.colorbar(mappable, ax=axes, shrink=0.9, ticks=levels)
        cb.set_label(rf"decay rate $-\max\,\mathrm{{Re}}\,\lambda$ [{rate_units}]")
    _suptitle(fig, attrs, 10)
    return _save(fig, png_path)


def _zoom_order(name: str) -> int:
    return int(name[4:]) if name[4:].isdigit() else 0


def _label_unstable(ax, X, Y, unstable) -> None:
    """Name the unstable region once, at its most interior point."""
    labels, count = ndimage.label(unstable)
    if not count:
        return
    sizes = ndimage.sum(unstable, labels, range(1, count + 1))
    region = labels == 1 + int(np.argmax(sizes))
    depth = ndimage.distance_transform_edt(np.pad(region, 1))[1:-1, 1:-1]
    i, j = np.unravel_index(np.argmax(depth), depth.shape)
    ax.text(X[j], Y[i], "unstable", ha="center", va="center", fontsize=8, color="0.35")


def _chart_key(fig, main, xn: str, plot, spec, flagged: bool, undefined_any: bool) -> None:
    """A key for the kinds of line on the chart, each entry a line that is drawn."""
    handles: list[Any] = []
    if f"dcurve_{xn}" in main:
        handles.append(plt.Line2D([], [], color="k", lw=0.7, label="D-curves (exact)"))
    if f"taylor_{xn}" in main and np.isfinite(main[f"taylor_{xn}"]).any():
        handles.append(plt.Line2D([], [], color="k", ls="--", lw=0.9,
                                  label="PD boundary, first-order Taylor approximation"))
    if plot["style"] == "shade":
        handles.append(plt.Rectangle((0, 0), 1, 1, fc="0.72", label="stable"))
    if spec.get("zoom") and plot["views"] == "all":
        handles.append(plt.Rectangle((0, 0), 1, 1, fill=False, ls="--", ec="tab:blue",
                                     label="zoom window"))
    if undefined_any:
        # edged (the hatched region is not) so that the swatch reads as a box, not a
        # clipped scrap of crosses
        handles.append(plt.Rectangle((0, 0), 1, 1, fc="white", hatch=UNDEFINED_HATCH, ec="0.6",
                                     lw=0.6, label=r"$|A| \geq 1$: no stable upright (undefined)"))
    if flagged:
        handles.append(plt.Line2D([], [], **FLAGGED_STYLE,
                                  label="flagged: root finders disagree (status "
                                        f"{int(SpectrumStatus.METHODS_DISAGREE)})"))
    if len(handles) > 1 or (handles and (spec.get("taylor") or undefined_any or flagged)):
        fig.legend(handles=handles, loc="outside lower center", ncol=len(handles),
                   frameon=False)


def _suptitle(fig, attrs, fontsize: float) -> None:
    """The config's title above the figure, in mathtext, broken into lines (between
    words, never inside a formula) where it is wider than the figure."""
    if not attrs.get("title"):
        return
    text = _mathtext(attrs["title"])
    title = fig.suptitle(text, fontsize=fontsize)
    renderer = fig.canvas.get_renderer()
    room = 0.96 * fig.bbox.width
    if title.get_window_extent(renderer).width <= room:
        return
    words = re.findall(r"(?:\$[^$]*\$|[^\s$])+", text)
    lines: list[str] = []
    for word in words:
        trial = f"{lines[-1]} {word}" if lines else word
        title.set_text(trial)
        if lines and title.get_window_extent(renderer).width <= room:
            lines[-1] = trial
        else:
            lines.append(word)
    title.set_text("\n".join(lines))


def _mathtext(text: str) -> str:
    """Titles from configs in mathtext: tau_c, ka, 1/s^2 -> $\tau_c$, $k_a$, s$^{-2}$."""
    for raw, tex in (("tau", "tau"), ("alpha", "alpha"), ("omega", "omega"), ("phi", "varphi"),
                     ("pi", "pi")):
        def symbol(m: re.Match, tex: str = tex) -> str:
            return f"$\\{tex}{m.group(1) or ''}$"
        text = re.sub(rf"(?<![A-Za-z\\$]){raw}(_[A-Za-z0-9]+)?(?![A-Za-z])", symbol, text)
    text = re.sub(r"\b1/s\^2\b", "s$^{-2}$", text)
    text = re.sub(r"\b1/s\b", "s$^{-1}$", text)
    for raw, tex in (("ka", "k_a"), ("kp", "k_p"), ("kd", "k_d")):  # the 2013 gains
        text = re.sub(rf"(?<![\\$])\b{raw}\b", f"${tex}$", text)
    # a one-letter quantity given a value ('A = 0.6', 'l = 0.32 m'), as in the panels
    text = re.sub(r"(?<![\w$\\.{])([AabJlm])(?= = )", r"$\1$", text)
    text = re.sub(r"(?<=versus )A(?![\w$])", "$A$", text)  # 'tau_c versus A'
    return safe_text(text)


def safe_text(text: str) -> str:
    """``text`` if matplotlib can typeset it, else with its dollar signs escaped (a label
    from a config with broken mathtext is shown as written, not an error)."""
    from matplotlib.mathtext import MathTextParser

    try:
        MathTextParser("path").parse(text)
    except Exception:  # noqa: BLE001  (pyparsing's errors, ValueError)
        return text.replace("$", r"\$")
    return text


def _save(fig, png_path) -> Path:
    """Write the figure atomically (a temporary file renamed into place)."""
    out = Path(png_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp.png")
    _place_labels(fig)
    fig.savefig(tmp)
    plt.close(fig)
    os.replace(tmp, out)
    return out


def _gain_ratio(text: str) -> str:
    """'Ka/J' -> '$K_{a}/J$': a model's ratio of parameters in mathtext."""
    return "$" + re.sub(r"([A-Za-z])([a-z]+)", r"\1_{\2}", text) + "$"


def _sweep_axis(data, attrs):
    """The swept values for plotting: A for a sweep of the acceleration gain."""
    name = attrs["sweep"]
    model = model_of(attrs)
    if name == model.gains[2] and "A" in data:
        return data["A"], (f"acceleration gain $A$ = "
                           f"{safe_text(_gain_ratio(model.acceleration_gain_text()))} [1]"), "A"
    if name == "point":
        return data[name], "", ""
    par = model.parameters[name]
    return data[name], f"{par.latex} [{unit_label(par.units)}]", name


STABLE_STYLE = {"color": "k", "ls": "-"}
UNSTABLE_STYLE = {"color": "crimson", "ls": "-"}
"""2018 figs 5, 6: continuous lines, black for stable orbits, red for unstable ones (their
captions)."""
MARKERS = "osD^vpP*"
"""One marker per swept value, so that each series of circles is tied to its value."""


def _label(ax, xy, text, color, **kw) -> None:
    """A curve's value at its end: beside the end, on the side clear of other labels and
    markers (placed once the layout is final)."""
    label = ax.annotate(text, xy, fontsize=7, color=color, textcoords="offset points",
                        bbox={"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none",
                              "alpha": 0.85}, **kw)
    _movable(label, [((-2, 2), "right", "bottom"), ((2, 2), "left", "bottom"),
                     ((-3, -1), "right", "top"), ((3, -1), "left", "top")])


def _normal_form_to(tau, amp, tc, far, t_nf, a_nf, top):
    """The normal-form samples ``t_nf, a_nf`` with the point at distance ``far`` from
    ``tc`` added, on the side where the branch goes: its squared amplitude (linear in
    tau for the law sqrt(kappa (tau - tau_c))) interpolated between the stored samples."""
    ok = np.isfinite(amp) & (amp > 0)
    if not ok.any() or far <= 0:
        return t_nf, a_nf
    side = np.sign(np.mean(tau[ok] - tc))
    dist = np.r_[0.0, np.abs(tau[ok] - tc)]
    sq = np.r_[0.0, amp[ok] ** 2]
    order = np.argsort(dist)
    if far > dist[order][-1] or np.any(np.isclose(np.abs(t_nf - tc), far)):
        return t_nf, a_nf
    end = np.sqrt(np.interp(far, dist[order], sq[order]))
    if end > top:
        return t_nf, a_nf
    return np.r_[t_nf, tc + side * far], np.r_[a_nf, end]


def _amplitude_diagram(ax, data, attrs, x, short, h5_path) -> None:
    """2018 figs 5, 6: for each swept value the normal-form amplitude from (tau_c, 0) --
    solid black for stable orbits (supercritical), dashed red for unstable ones -- and
    the numerically continued orbits as markers of that value (filled black: stable;
    open red: unstable), each labelled with its value. The normal-form curve stops
    where the continued branch stops (its fold), beyond which it means nothing."""
    pars = model_of(attrs).parameters
    symbol = "$A$" if short == "A" else pars.get(short, pars["tau"]).latex if short else ""
    top = json.loads(attrs["spec"]).get("amplitude_max") or np.nanmax(data["amplitude"])
    orb = read(h5_path, "orbits")[0] if "orbits" in attrs["groups"] else None
    drawn = set()
    values: list = []
    for i, xi in enumerate(x):
        tc, y = data["tau_c"][i], data["amplitude"][i]
        style = STABLE_STYLE if data["sense"][i] == 1 else UNSTABLE_STYLE
        keep = np.isfinite(y) & (y <= top)
        t_nf, a_nf = data["tau"][keep], y[keep]
        marker = MARKERS[i % len(MARKERS)]
        text = (value_text(pars[short], xi) if short in pars else f"{symbol} = {xi:g}"
                if short else "")
        if orb is not None and orb["n_points"][i] > 1:
            n = orb["n_points"][i]
            tau, amp, stable = orb["tau"][i, :n], orb["amplitude"][i, :n], orb["stable"][i, :n]
            inside = amp <= top
            reach = tau[inside]
            if reach.size:  # the normal form only as far (in tau) as the orbits go
                far = np.max(np.abs(reach - tc))
                t_nf, a_nf = t_nf[np.abs(t_nf - tc) <= far], a_nf[np.abs(t_nf - tc) <= far]
                # and up to there exactly, between its samples: a short branch (closer to
                # tau_c than one step of the tau grid) drew no curve and no label at all
                t_nf, a_nf = _normal_form_to(data["tau"], y, tc, far, t_nf, a_nf, top)
            for k, st in ((Stability.STABLE, STABLE_STYLE), (Stability.UNSTABLE, UNSTABLE_STYLE)):
                m = inside & (stable == k)
                if m.any():
                    ax.plot(tau[m], amp[m], marker, ms=3.2, mew=0.7, ls="none", mec=st["color"],
                            mfc=st["color"] if k == Stability.STABLE else "none")
                    drawn.add(f"orbits_{k.name.lower()}")
            if text:
                values.append(plt.Line2D([], [], ls="none", marker=marker, mec="0.3",
                                         mfc="none", ms=4, label=text))
            if np.isfinite(orb["fold_tau"][i]).any():
                ax.plot(orb["fold_tau"][i], orb["fold_amplitude"][i], "x", color="tab:blue",
                        ms=7, mew=1.5, zorder=5)
                drawn.add("fold")
        order = np.argsort(np.abs(t_nf - tc))
        ax.plot(np.r_[tc, t_nf[order]], np.r_[0.0, a_nf[order]], lw=1.2, **style)
        drawn.add("super" if data["sense"][i] == 1 else "sub")
        if text and a_nf.size:  # the value alone where a key names the parameter
            _label(ax, (t_nf[order][-1], a_nf[order][-1]),
                   f"{xi:g}" if values or (orb is None and len(x) > 1) else text,
                   style["color"], xytext=(-2, 2), ha="right")
    if orb is None and len(x) > 1 and short in pars:
        par = pars[short]
        ax.text(0.02, 0.97, f"curves labelled by {par.latex} [{unit_label(par.units)}]",
                transform=ax.transAxes, va="top", fontsize=7)
    key: dict[str, tuple[dict[str, Any], str]] = {
           "super": ({**STABLE_STYLE}, "normal form: stable orbits (supercritical)"),
           "sub": ({**UNSTABLE_STYLE}, "normal form: unstable orbits (subcritical)"),
           "orbits_stable": ({"ls": "none", "marker": "o", "color": "k", "ms": 3.2},
                             "continued orbits: stable"),
           "orbits_unstable": ({"ls": "none", "marker": "o", "mec": "crimson", "mfc": "none",
                                "ms": 3.2}, "continued orbits: unstable"),
           "fold": ({"ls": "none", "marker": "x", "color": "tab:blue", "ms": 7, "mew": 1.5},
                    "fold of cycles")}
    fig = ax.figure
    fig.legend(handles=[plt.Line2D([], [], label=label, **kw)
                        for name, (kw, label) in key.items() if name in drawn],
               loc="outside lower center", ncol=2, frameon=False, fontsize=7)
    if values:  # which markers are which value, beside the axes
        fig.legend(handles=values, loc="outside right center", frameon=False, fontsize=7,
                   title="continued orbits", title_fontsize=7)
    ax.set_xlabel(r"feedback delay $\tau$ [s]")
    ax.set_ylabel(r"amplitude $\max|\varphi|$ [rad]" if "mode_abs" not in data else
                  r"ankle amplitude $\max|\theta_1|$ [rad]")
    ax.set_xlim(data["tau"][0], data["tau"][-1])
    ax.set_ylim(0, top)


def plot_hopf(h5_path, png_path) -> Path:
    """2018 figs 4-6 from a hopf result: amplitude branches, or tau_c and f_c versus A."""
    data, attrs, _ = read(h5_path)
    x, xlabel, short = _sweep_axis(data, attrs)
    if "amplitude" in data:
        fig, ax = plt.subplots(figsize=(6.4, 4.6), constrained_layout=True)
        _amplitude_diagram(ax, data, attrs, x, short, h5_path)
    elif "published" in attrs["groups"]:
        fig = _published_table(data, attrs, x, short, read(h5_path, "published")[0])
    else:
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(5.0, 5.2), sharex=True,
                                     constrained_layout=True)
        for sense, colour, label in ((1, "k", "supercritical"), (-1, "crimson", "subcritical")):
            m = data["sense"] == sense
            a1.plot(np.where(m, x, np.nan), np.where(m, data["tau_c"], np.nan), color=colour,
                    lw=2, label=label)
        a1.set_ylabel(r"critical delay $\tau_c$ [s]")
        a1.fill_between(x, 0, data["tau_c"], color="0.9", label="stable upright")
        a1.set_ylim(bottom=0)
        to_x = x[-1] / data[attrs["sweep"]][-1] if short == "A" else 1.0  # Ka -> A = Ka/J
        for i, d in enumerate(np.atleast_1d(attrs.get("degenerate", []))):
            name = "$A$" if short == "A" else safe_text(short or "x")
            a1.axvline(d * to_x, color="0.5", ls=":", lw=1,
                       label=f"sense switches ({name} = {d * to_x:.4g})" if i == 0
                       else None)
        # above the axes: inside, the rising tau_c line and the switch ran through it
        a1.legend(frameon=False, loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=2,
                  borderaxespad=0.2, fontsize=7)
        a2.plot(x, data["f_c"], "k-")
        a2.set_ylabel(r"$\omega_c/2\pi$ [Hz]")
        a2.set_xlabel(xlabel)
    _suptitle(fig, attrs, 9)
    return _save(fig, png_path)


TABLE_COLUMNS = (("tau_c", r"$\tau_c$ [s]", "{:.4f}"), ("f_c", r"$f_c$ [Hz]", "{:.4f}"),
                 ("re_gamma_scaled", r"Re $\gamma$ [s$^{-1}$]", "{:.4f}"),
                 ("re_delta_g", r"Re $\Delta_g$", "{:.5f}"),
                 ("re_delta_s", r"Re $\Delta_s$", "{:.3f}"), ("re_delta", r"Re $\Delta$", "{:.3f}"))
"""2018 table 2's columns (and its number formats, one more digit)."""


def _published_table(data, attrs, x, short, pub):
    """A table as in the paper: for every swept value our row and, under it, the printed
    one (as printed) with the relative deviation; in red where it is over 1 % and beyond
    the printed rounding."""
    cols = [c for c in TABLE_COLUMNS if c[0] in pub]
    header = [("$A$" if short == "A" else short), ""] + [c[1] for c in cols] + ["sense"]
    cells, colours = [], []
    senses = {1: "super", -1: "sub", 0: "-"}
    for i, xi in enumerate(x):
        cells.append([f"{xi:g}", "balance"] + [fmt.format(data[k][i]) for k, _, fmt in cols]
                     + [senses[int(data["sense"][i])]])
        colours.append(["white"] * len(header))
        row, colour = ["", "paper"], ["0.95", "0.95"]
        for k, _, _ in cols:
            p = float(pub[k][i])
            dev = (data[k][i] - p) / abs(p) if p else np.nan
            row.append(f"{p:g} ({100 * dev:+.1f}%)")
            colour.append("#f4c7c3" if deviation_noted(data[k][i], p) else "0.95")
        shown = senses.get(int(pub["sense"][i]), "-") if "sense" in pub else ""
        row.append(shown)
        colour.append("#f4c7c3" if "sense" in pub and int(pub["sense"][i]) !=
                      int(data["sense"][i]) else "0.95")
        cells.append(row)
        colours.append(colour)
    fig, ax = plt.subplots(figsize=(9.6, 0.27 * len(cells) + 0.8), constrained_layout=True)
    ax.axis("off")
    table = ax.table(cellText=cells, cellColours=colours, colLabels=header, loc="upper center",
                     cellLoc="center")
    table.auto_set_font_size(False)
    table.set_fontsize(8)
    table.scale(1, 1.3)
    source = attrs.get("published_source", "the paper")
    ax.set_title(f"balance and, below each row, {source} as printed, with the deviation of "
                 f"balance from it (red: over {DEVIATION_NOTED:.0%} and beyond the printed "
                 f"rounding; causes in docs/deviations.md)", fontsize=7, wrap=True)
    return fig


def _case_text(text: str) -> str:
    """'PDA, ka=0.9' -> 'PDA, $k_a$ = 0.9'; '->' as an arrow."""
    text = re.sub(r"\bka\s*=\s*", "$k_a$ = ", text)
    text = re.sub(r"\bka\b", "$k_a$", text).replace("->", r"$\to$")
    return safe_text(_mathtext(text))


def plot_tau_crit(h5_path, png_path) -> Path:
    """Critical delays of a tau-crit result: per-system bars, switches, or a sweep."""
    _, attrs, _ = read(h5_path)
    groups = attrs["groups"]
    fig, axes = plt.subplots(len(groups), 1, figsize=(6.0, 3.0 * len(groups)), squeeze=False,
                             constrained_layout=True)
    for ax, g in zip(axes[:, 0], groups):
        data = read(h5_path, g)[0]
        if g == "stabilisability":
            labels = [_case_text(f"{s.decode() if isinstance(s, bytes) else s}: "
                                 f"{c.decode() if isinstance(c, bytes) else c}")
                      for s, c in zip(data["system"], data["case"])]
            y = np.arange(len(labels))
            ax.barh(y, data["tau_crit"], color="0.6", label="closed form")
            if np.isfinite(data["tau_crit_numeric"]).any():  # a key only for what is drawn
                ax.plot(data["tau_crit_numeric"], y, "k|", ms=10, label="gains search")
            ax.set_yticks(y, labels, fontsize=6)
            ax.invert_yaxis()
            ax.set_xlabel(r"critical delay $\tau_\mathrm{crit}$ [s]")
            # above the bars (the longest may reach the right edge), not over them
            ax.legend(frameon=False, fontsize=7, loc="lower right", bbox_to_anchor=(1.0, 1.0),
                      ncol=2, borderaxespad=0.2)
        elif g == "switches":
            t = np.concatenate([[0.0], data["tau"]])
            n = np.concatenate([[data["n_unstable"][0] - 2 * data["direction"][0]]
                                if data["tau"].size else [0], data["n_unstable"]])
            tau_max = json.loads(attrs["spec"])["tau_max"]
            ax.step(np.r_[t, tau_max], np.r_[n, n[-1]], where="post", color="k")
            ax.set_xlim(0, tau_max)
            ax.yaxis.set_major_locator(MaxNLocator(integer=True))
            ax.set_ylim(bottom=-0.2)
            for i, k in enumerate(np.nonzero(n == 0)[0]):  # the stable intervals
                ax.axvspan(t[k], t[k + 1] if k + 1 < t.size else tau_max, color="0.88", lw=0,
                           label="stable (no unstable roots)" if i == 0 else None)
            if (n == 0).any():  # above the axes: the step may reach any corner
                ax.legend(frameon=False, fontsize=7, loc="lower right",
                          bbox_to_anchor=(1.0, 1.0), borderaxespad=0.2)
            ax.set_xlabel(r"feedback delay $\tau$ [s]")
            ax.set_ylabel("unstable roots [1]")
        else:
            name = [k for k in data if k not in ("tau_c", "f_c", "tau_c_numeric")][0]
            scalar = model_of(attrs).joints == 1
            ax.plot(data[name], data["tau_c"], "k-", label="closed form" if scalar else
                    r"crossings of det $\Delta(i\omega)$")
            ax.plot(data[name], data["tau_c_numeric"], "r:", label="root tracking" if scalar
                    else "certified count")
            ax.set_xlabel(axis_label(model_of(attrs), "physical", name))
            ax.set_ylabel(r"critical delay $\tau_c$ [s]")
            ax.legend(frameon=False)
    _suptitle(fig, attrs, 9)
    return _save(fig, png_path)


COLOURS = ("k", "crimson", "tab:blue", "tab:green", "tab:orange", "tab:purple", "0.5", "tab:brown")
"""Trajectories in order: black, red (2018 fig. 7's caption), then the usual cycle."""
ARROWS = 3
"""The largest jumps of phi'' in the zoom window are pointed at (2013 fig. 6's arrows)."""


SEGMENT_STYLES: tuple[Any, ...] = (":", "--", (0, (6, 1.5, 1, 1.5, 1, 1.5)), (0, (9, 2.5)),
                                   (0, (1, 3)), (0, (4, 1.5, 4, 1.5, 1, 1.5)))
"""The body segments' line styles from the feet up, the top one (the trunk) solid; '-.' is
left to the fall angle."""


def segment_styles(k: int) -> list[Any]:
    """A distinct line style for each of ``k`` segments: the top one solid, the others
    from :data:`SEGMENT_STYLES`, then dashes of growing length."""
    below = [*SEGMENT_STYLES, *((0, (2.0 + j, 2.0, 1.0, 2.0 + 0.5 * j)) for j in range(k))]
    return [*below[:k - 1], "-"] if k else []


def plot_joint_simulate(h5_path, png_path) -> Path:
    """Time histories of a model of several joints: per joint its angle, then its
    torque, with the actuator limits; black, then red, ...; falls marked."""
    data, attrs, _ = read(h5_path)
    spec = json.loads(attrs["spec"])
    model = model_of(attrs)
    t, m = data["time"], data["theta"].shape[-1]
    values = spec["system"]["values"]
    names = model.joint_names.split(": ")[1].split(", ")
    extra = 1 if model.segments else 0  # the segments from the vertical, with the fall angle
    fig, axes = plt.subplots(2, m + extra, figsize=(4.0 * (m + extra), 4.6), sharex=True,
                             squeeze=False, constrained_layout=True)
    n = min(data["theta"].shape[1], len(COLOURS))
    for k in range(m):
        name = names[k].split(" ")[-1]
        limit = float(values.get(model.limits[k], np.inf))
        for j in range(n):
            label = (rf"$\theta_0$ = ({', '.join(f'{x:g}' for x in data['theta0'][j])}) rad, "
                     rf"$\dot\theta_0$ = ({', '.join(f'{x:g}' for x in data['dtheta0'][j])})"
                     r" rad s$^{-1}$")
            axes[0, k].plot(t, data["theta"][:, j, k], lw=0.9, color=COLOURS[j], label=label)
            axes[1, k].plot(t, data["torque"][:, j, k], lw=0.9, color=COLOURS[j])
            if np.isfinite(data["fall_time"][j]):
                for ax in axes[:, k]:
                    ax.axvline(data["fall_time"][j], color=COLOURS[j], ls=":", lw=0.8)
        if np.isfinite(limit):
            for sign in (-1, 1):
                axes[1, k].axhline(sign * limit, color="0.45", lw=0.8, ls="--")
        axes[0, k].set_title(f"{name} (joint {k + 1})", fontsize=9)
        axes[0, k].set_ylabel(rf"$\theta_{k + 1}$ [rad]")
        axes[1, k].set_ylabel(rf"$T_{k + 1}$ [N m]")
        axes[1, k].set_xlabel("time $t$ [s]")
        axes[1, k].set_xlim(t[0], t[-1])
        for ax in axes[:, k]:
            ax.axhline(0, color="0.7", lw=0.4)
    if extra:
        seg = model.segment_angles(data["theta"][:, :n])
        ax = axes[0, m]
        styles = segment_styles(seg.shape[-1])
        for j in range(n):
            for i, style in enumerate(styles):
                ax.plot(t, seg[:, j, i], ls=style, lw=0.9, color=COLOURS[j])
        for sign in (-1, 1):
            ax.axhline(sign * attrs["fall_angle"], color="0.45", lw=0.8, ls="-.")
        ax.axhline(0, color="0.7", lw=0.4)
        ax.set_title("segment angles from the vertical", fontsize=8)
        # each segment its own line style, said by a key (in the first trajectory's
        # colour) in the empty panel below, where it covers no curve
        segment_key = axes[1, m].legend(
            handles=[plt.Line2D([], [], ls=style, lw=0.9, color=COLOURS[0], label=name)
                     for name, style in zip(model.segments, styles)],
            loc="upper center", ncol=len(styles), fontsize=7, frameon=False,
            handlelength=3.0, title="segment angles", title_fontsize=7)
        axes[1, m].add_artist(segment_key)
        ax.set_ylabel("segment angle [rad]")
        ax.set_xlabel("time $t$ [s]")
        ax.tick_params(labelbottom=True)
        axes[1, m].axis("off")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    if extra:
        handles.append(plt.Line2D([], [], color="0.45", lw=0.8, ls="-."))
        labels.append(rf"fall angle, $\pm${attrs['fall_angle']:g} rad")
    if any(np.isfinite(float(values.get(s, np.inf))) for s in model.limits):
        handles.append(plt.Line2D([], [], color="0.45", lw=0.8, ls="--"))
        labels.append("actuator limits")
    fallen = np.nonzero(np.isfinite(data["fall_time"][:n]))[0]
    if fallen.size:  # keyed in the colour of the first that falls (each in its own)
        handles.append(plt.Line2D([], [], color=COLOURS[int(fallen[0])], lw=0.8, ls=":"))
        labels.append("falls (dotted vertical lines, each its trajectory's colour)")
    if extra:  # in the empty panel under the segments' rather than below the figure
        axes[1, m].legend(handles, labels, loc="lower center", ncol=1, frameon=False,
                          fontsize=7)
    else:
        fig.legend(handles, labels, loc="outside lower center", ncol=1, frameon=False,
                   fontsize=7)
    _suptitle(fig, attrs, 9)
    return _save(fig, png_path)


def plot_simulate(h5_path, png_path) -> Path:
    """Time histories (phi, phi', phi'', control) of a simulate result: black, then red,
    ...; the dead zones shaded and edged; the actuator's limits +-alpha on the control;
    falls marked. The angle axis is scaled by the trajectories that stay up (a fall
    leaves through the top). With ``plot.zoom`` a second column shows that time window,
    arrows at the largest jumps of phi'' and the control (neutral equations keep their
    discontinuities, 2013 section 5)."""
    data, attrs, _ = read(h5_path)
    if "theta" in data:
        return plot_joint_simulate(h5_path, png_path)
    spec = json.loads(attrs["spec"])
    model = model_of(attrs)
    t = data["time"]
    control_name, control = model.control
    rows = (("phi", r"$\varphi$ [rad]", 0), ("dphi", r"$\dot\varphi$ [rad s$^{-1}$]", 1),
            ("ddphi", r"$\ddot\varphi$ [rad s$^{-2}$]", 2),
            (control_name, f"{control.latex} [{unit_label(control.units)}]", None))
    zoom = spec.get("zoom")
    fig, axes = plt.subplots(4, 2 if zoom else 1, figsize=(9.0 if zoom else 6.0, 6.8),
                             sharex="col", squeeze=False, constrained_layout=True,
                             gridspec_kw={"width_ratios": [1.4, 1]} if zoom else None)
    dz = spec.get("deadzone")
    limit = float(spec["system"]["values"].get(model.saturation_name, np.inf))
    n = min(data["phi"].shape[1], len(COLOURS))
    fell = np.isfinite(data["fall_time"][:n])
    for col in range(axes.shape[1]):
        window = (t >= zoom[0]) & (t <= zoom[1]) if col else np.ones(t.size, bool)
        for ax, (name, label, k) in zip(axes[:, col], rows):
            if dz and k is not None and dz[k] > 0:
                ax.axhspan(-dz[k], dz[k], color="0.85", lw=0)
                for sign in (-1, 1):
                    ax.axhline(sign * dz[k], color="0.55", lw=0.5, ls=":")
            if name == control_name and np.isfinite(limit):
                for sign in (-1, 1):
                    ax.axhline(sign * limit, color="tab:blue", lw=0.8, ls="--")
            for j in range(n):
                ax.plot(t[window], data[name][window, j], lw=0.8 if col == 0 else 1.0,
                        color=COLOURS[j], label=rf"$\varphi_0$ = {data['phi0'][j]:g} rad")
            if col == 0:
                ax.set_ylabel(label)
            if col and name in ("ddphi", control_name):
                _point_at_jumps(ax, t[window], data[name][window, :n])
        if fell.any() and not fell.all():  # scale the angle by the ones that stay up,
            up = max(1.4 * np.nanmax(np.abs(data["phi"][window][:, :n][:, ~fell])),
                     1.15 * np.max(np.abs(data["phi0"][:n])))
            axes[0, col].set_ylim(-up, up)
            if col == 0:  # and show the falls whole in an inset
                inset = _inset_below_its_title(axes[0, 0], [0.72, 0.52, 0.24, 0.44])
                for j in range(n):
                    inset.plot(t, data["phi"][:, j], lw=0.7, color=COLOURS[j])
                inset.axhline(0, color="0.6", lw=0.4)
                inset.set_xlim(t[0], t[-1])
                inset.tick_params(labelsize=5, length=2)
                inset.set_title(r"$\varphi$ [rad], whole", fontsize=5.5, pad=2)
        for jf in np.nonzero(fell)[0]:
            j = int(jf)
            ft = data["fall_time"][j]
            if window[np.argmin(np.abs(t - ft))] or col == 0:
                for ax in axes[:, col]:
                    ax.axvline(ft, color=COLOURS[j], ls=":", lw=0.8)
                x0, x1 = axes[-1, col].get_xlim() if col else (t[0], t[-1])
                left = ft < x0 + 0.5 * (x1 - x0)  # the text on the side with room
                # at the top of the angle panel, or at its foot where the inset (upper
                # right) would hide it
                foot = col == 0 and bool(axes[0, 0].child_axes)
                axes[0, col].annotate(f"falls, t = {ft:.2f} s", (ft, 0.0 if foot else 1.0),
                                      xytext=(3 if left else -3, 3 if foot else -3),
                                      xycoords=("data", "axes fraction"),
                                      textcoords="offset points", ha="left" if left else "right",
                                      va="bottom" if foot else "top", fontsize=7,
                                      color=COLOURS[j], path_effects=[patheffects.withStroke(
                                          linewidth=2.2, foreground="white")])
        axes[-1, col].set_xlabel("time $t$ [s]")
        axes[-1, col].set_xlim(*(zoom if col else (t[0], t[-1])))
    handles, labels = axes[0, 0].get_legend_handles_labels()
    if np.isfinite(limit):
        handles.append(axes[-1, 0].lines[0])
        labels.append(rf"actuator limit $\pm${_limit_text(model, limit)}")
    if dz:
        handles.append(plt.Rectangle((0, 0), 1, 1, fc="0.85"))
        labels.append("sensory dead zone")
    if zoom:
        handles.append(plt.Rectangle((0, 0), 1, 1, fc="tab:blue", alpha=0.08))
        labels.append("zoom window")
        if any(getattr(t, "arrow_patch", None) is not None for ax in axes[:, 1]
               for t in ax.texts):
            handles.append(plt.Line2D([], [], color="tab:blue", marker=r"$\downarrow$",
                                      ls="none", ms=8))
            labels.append("jumps (discontinuities)")
    fig.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), 4),
               frameon=False, fontsize=8)
    if zoom:
        axes[0, 1].set_title(f"zoom: {zoom[0]:g} to {zoom[1]:g} s", fontsize=8)
        for ax in axes[:, 0]:
            ax.axvspan(*zoom, color="tab:blue", alpha=0.08, lw=0)
    _suptitle(fig, attrs, 9)
    return _save(fig, png_path)


INSET_TITLE_ROOM = 11.0
"""Points between the top of the parent axes and an inset's frame: its title (5.5 pt,
padded 2 pt) is written there, inside the parent's frame, not across it."""


def _inset_below_its_title(ax, bounds):
    """An inset of ``ax`` at ``bounds`` (axes fraction: x0, y0, width, height) whose top
    is lowered, whatever the size the layout gives ``ax``, so that its title stays
    inside ``ax``."""
    inset = ax.inset_axes(bounds)
    x0, y0, w, h = bounds

    def locate(_inset, renderer):
        from matplotlib.transforms import Bbox

        box = ax.get_position(original=False)
        room = INSET_TITLE_ROOM / 72 / ax.figure.get_figheight()  # figure fraction
        top = min(box.y0 + (y0 + h) * box.height, box.y1 - room)
        bottom = box.y0 + y0 * box.height
        return Bbox.from_bounds(box.x0 + x0 * box.width, bottom, w * box.width,
                                max(top - bottom, 0.2 * h * box.height))
    inset.set_axes_locator(locate)
    ax.add_artist(_Backdrop(inset))
    return inset


class _Backdrop(Rectangle):
    """A white card behind an inset with its title and tick labels, so that the
    parent's curves and lines do not run through them."""

    def __init__(self, inset) -> None:
        super().__init__((0, 0), 1, 1, fc="white", ec="none", zorder=inset.get_zorder() - 0.1,
                         transform=IdentityTransform())
        self._inset = inset
        self.set_in_layout(False)

    def draw(self, renderer) -> None:
        box = self._inset.get_tightbbox(renderer)
        if box is not None:
            pad = 1.5 * self.figure.dpi / 72
            self.set_bounds(box.x0 - pad, box.y0 - pad, box.width + 2 * pad,
                            box.height + 2 * pad)
            super().draw(renderer)


def _limit_text(model, limit: float) -> str:
    par = model.parameters[model.saturation_name]
    return f"{par.latex} = {limit:g} {unit_label(par.units)}"


def _point_at_jumps(ax, t, y) -> None:
    """Arrows at the largest jumps between samples (the discontinuities of phi'' and the
    control that a neutral equation propagates), one per jump, at most ARROWS."""
    step = np.abs(np.diff(y, axis=0))
    step = np.where(np.isfinite(step), step, 0.0).max(axis=1)
    if step.size < 3 or step.max() <= 0:
        return
    # A jump is a step much larger than both its neighbours (fast smooth growth is not).
    around = np.maximum(np.r_[step[1], step[:-1]], np.r_[step[1:], step[-2]])
    jump = step / np.maximum(around, 1e-300)
    typical = np.median(step[step > 0])
    picked: list[int] = []
    # the largest of the jumps (not the most isolated: a small step between two tiny ones
    # is isolated too, and was pointed at before the large jumps a reader sees)
    is_jump = (jump >= 4) & (step >= max(2 * typical, 0.1 * step.max()))
    for k in np.argsort(np.where(is_jump, step, -1.0))[::-1]:
        if not is_jump[k] or len(picked) == ARROWS:
            break
        if all(abs(t[k] - t[p]) > 0.03 * (t[-1] - t[0]) for p in picked):
            picked.append(int(k))
    for k in picked:
        ax.annotate("", (t[k], np.nanmax(y[k:k + 2])), xytext=(0, 16),
                    textcoords="offset points",
                    arrowprops={"arrowstyle": "->", "color": "tab:blue", "lw": 0.9})


def plot_basin(h5_path, png_path) -> Path:
    """A fall-risk map: the critical perturbation over two parameters, the three outcomes
    told apart (stable upright: colour; upright lost to a bounded sway: colour, hatched;
    falls from any perturbation: grey), the linear stability boundary, a marked point,
    and (if stored) the unstable orbit beside the critical lean along one row."""
    data, attrs, var_attrs = read(h5_path)
    spec = json.loads(attrs["spec"])
    xn, yn = spec["x"]["name"], spec["y"]["name"]
    x, y = data[xn], data[yn]
    units = var_attrs["critical_size"]["units"]
    angle = units in ("rad", "rad s-1")
    scale = 180 / np.pi if angle else 1.0
    unit = {"rad": "deg", "rad s-1": r"deg s$^{-1}$"}.get(units, unit_label(units))
    model = model_of(attrs)
    what = {"lean": r"critical lean $\varphi_0$", "push": r"critical push $v_0$",
            "pulse": f"critical {model.pulse.long_name}"}[attrs["perturbation"]]
    with_orbits = "orbits" in attrs["groups"]
    fig, axes = plt.subplots(1, 2 if with_orbits else 1, figsize=(10.0 if with_orbits else 5.6,
                             4.4), constrained_layout=True, squeeze=False)
    ax = axes[0, 0]
    crit = data["critical_size"] * scale
    st = data["status"]
    sway = st == BasinStatus.BOUNDED_SWAY
    field = np.where((st == BasinStatus.OK) | sway, crit, np.nan)
    top = np.nanmax(field) if np.isfinite(field).any() else 1.0
    levels = MaxNLocator(nbins=8).tick_values(0, top)
    cmap = plt.get_cmap("magma_r").with_extremes(bad="none")
    mesh = ax.pcolormesh(x, y, field, cmap=cmap, vmin=0, vmax=levels[-1], shading="nearest",
                         rasterized=True)
    cs = ax.contour(x, y, field, levels=levels[1:-1], colors="k", linewidths=0.4)
    light = [lv for lv in cs.levels if lv < 0.55 * levels[-1]]  # readable on light colours
    for text in ax.clabel(cs, light, fontsize=6, fmt="%.3g"):
        text.set_bbox({"boxstyle": "round,pad=0.05", "fc": "white", "ec": "none", "alpha": 0.7})
    fig.colorbar(mesh, ax=ax, label=f"{what} [{unit}]", ticks=levels)
    handles = []
    grey = ListedColormap(["0.82"]).with_extremes(bad="none")
    if (st == BasinStatus.LINEARLY_UNSTABLE).any():
        ax.pcolormesh(x, y, np.where(st == BasinStatus.LINEARLY_UNSTABLE, 1.0, np.nan), cmap=grey,
                      shading="nearest", rasterized=True)
        noun = {"lean": "lean", "push": "push", "pulse": "pulse"}[attrs["perturbation"]]
        handles.append(plt.Rectangle((0, 0), 1, 1, fc="0.82",
                                     label=f"falls from any {noun} (upright unstable)"))
    if sway.any():
        hatched = ax.contourf(x, y, sway.astype(float), levels=[0.5, 1.5], colors="none",
                              hatches=["////"])
        hatched.set_edgecolor("tab:green")  # seen on the dark colours and the light ones
        hatched.set_linewidth(0)
        handles.append(plt.Rectangle((0, 0), 1, 1, fc="white", hatch="////", ec="tab:green",
                                     lw=0, label="upright lost to a bounded sway"))
    if (st == BasinStatus.NO_FALL_IN_RANGE).any():
        ax.pcolormesh(x, y, np.where(st == BasinStatus.NO_FALL_IN_RANGE, 1.0, np.nan),
                      cmap=ListedColormap(["tab:cyan"]), shading="nearest", rasterized=True)
        handles.append(plt.Rectangle((0, 0), 1, 1, fc="tab:cyan",
                                     label="no fall in the range tried"))
    if "tau_c" in data:
        handles += ax.plot(data["tau_c"], y, "-", color="tab:blue", lw=1.5,
                           label=r"linear stability boundary $\tau_c$")
    if spec.get("marker"):
        mx, my, label = spec["marker"]
        handles += ax.plot(mx, my, "*", color="tab:green", ms=10, mec="k", mew=0.5,
                           ls="none", label=safe_text(label) if label else "marked point")
    ax.set_xlabel(axis_label(model, "physical", xn))
    ax.set_ylabel(axis_label(model, "physical", yn))
    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(y[0], y[-1])
    if handles:
        fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 2),
                   frameon=False, fontsize=7)
    if with_orbits:
        orb = read(h5_path, "orbits")[0]
        row = attrs["orbit_row"]
        k = int(np.argmin(np.abs(y - row)))
        a2 = axes[0, 1]
        mask = (st[k] == BasinStatus.OK) | (st[k] == BasinStatus.BOUNDED_SWAY)
        par = model.axis_parameter(yn) if yn in model.axis_names() else None
        at = value_text(par, y[k]) if par else f"{yn} = {y[k]:g}"
        a2.plot(x[mask], crit[k][mask], "k.-", ms=3, lw=0.8,
                label=f"critical initial lean ({at})")
        a2.plot(orb["tau"], orb["amplitude"] * scale, "--", color="crimson", lw=1.2,
                label=r"unstable periodic orbit, $\max|\varphi|$")
        a2.set_xlabel(axis_label(model, "physical", xn))
        a2.set_ylabel(f"lean, amplitude [{unit}]")
        shown_x = np.r_[x[mask], orb["tau"]]
        a2.set_xlim(x[0], min(x[-1], shown_x.max() + 0.05 * (x[-1] - x[0])) if shown_x.size
                    else x[-1])
        a2.set_ylim(bottom=0)
        a2.legend(frameon=False, fontsize=7)
    _suptitle(fig, attrs, 9)
    return _save(fig, png_path)


DRAWERS = {"chart": plot_chart, "hopf": plot_hopf, "tau-crit": plot_tau_crit,
           "simulate": plot_simulate, "basin": plot_basin}
"""The drawer for each job's result (its ``job`` attribute)."""
