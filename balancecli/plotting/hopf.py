"""The Hopf results (``balance hopf``): amplitude branches of the normal form and the
continued orbits (2018 figs 5, 6), tau_c and f_c along a sweep (fig. 4), or the table
beside the paper's printed values (table 2)."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from ..h5io import read
from ..numerics.flags import Stability
from ..reporting.page import DEVIATION_NOTED, deviation_noted
from .common import _movable, _save, _suptitle, model_of, safe_text, unit_label, value_text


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
