"""What the drawers of several jobs share: the rc styles, units and labels of parameters,
the placement of movable labels clear of other texts and lines, the figure's title, and
the atomic save. Its underscored names are private to :mod:`balancecli.plotting`."""

from __future__ import annotations

import os
import re
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from .. import models
from ..models import forms

plt.rcParams.update({
    "font.size": 9, "axes.titlesize": 9, "axes.labelsize": 9, "legend.fontsize": 8,
    "xtick.direction": "in", "ytick.direction": "in", "savefig.dpi": 200,
})


def unit_label(units: str) -> str:
    """CF/udunits-style units ('N m s-1') as a mathtext label ('N m s$^{-1}$')."""
    if units in ("", "1"):
        return "1"
    return re.sub(r"([A-Za-z]+)(-?\d+)", lambda m: f"{m.group(1)}$^{{{m.group(2)}}}$", units)


def model_of(attrs) -> models.Model:
    """The model of a result (files from before the registry: the single-link model),
    driven by the controller its spec names (none: the default)."""
    import json

    spec = json.loads(attrs["spec"]) if "spec" in attrs else {}
    model = models.get(attrs.get("model", models.DEFAULT))
    return models.driven(model, spec["controller"]) if "controller" in spec else model


def axis_label(model, form: str, name: str) -> str:
    par = forms.parameters(model, form)[name] if name in forms.parameters(model, form) \
        else model.axis_parameter(name)
    return f"{par.latex} [{unit_label(par.units)}]"


def value_text(par, value: float) -> str:
    """'$K_a$ = 54 N m s$^{2}$ rad$^{-1}$': a parameter's value with its units."""
    units = "" if par.units in ("", "1") else f" {unit_label(par.units)}"
    return f"{par.latex} = {value:.4g}{units}"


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
