"""The figures' structure, not their pixels: what a referee checks before reading.

Every legend entry stands for something drawn (a line, marker, patch or shading of the
same style in the axes); every axis label carries its units; 2013 fig. 8 shows a stable
domain in every panel where theory says there is one; a basin map tells its outcomes
apart. The figures are drawn from small runs of the real configs.
"""

from __future__ import annotations

import re
import sys

import matplotlib
import numpy as np
import pytest
from click.testing import CliRunner
from matplotlib.colors import same_color

from balancecli import plotting
from balancecli.cli import main

from ..conftest import CONFIGS

matplotlib.use("Agg")

SMALL = {
    "insperger2013/fig3": ["--set", "chart.x.num=41", "--set", "chart.y.num=31"],
    "insperger2013/fig4": ["--set", "chart.x.num=41", "--set", "chart.y.num=31"],
    "insperger2013/fig8": ["--set", "chart.x.num=41", "--set", "chart.y.num=31"],
    "zhang2018/fig3": ["--set", "chart.x.num=31", "--set", "chart.y.num=21"],
    "zhang2018/fig4": [],
    "zhang2018/table2": [],
    "zhang2018/fig6": ["--set", "hopf.branches.num=41", "--set",
                       "hopf.branches.numerical.points=12", "--set",
                       "hopf.sweep.values=[10.0, 30.0]"],
    "zhang2018/fig7": ["--set", "simulate.t_end=12.0"],
    "insperger2013/fig6": ["--set", "simulate.t_end=4.0", "--set", "plot.zoom=[2.0, 3.0]"],
    "zhang2018/switches": [],
    "stick/chart-l-tau": ["--set", "chart.x.num=25", "--set", "chart.y.num=19"],
    "anklekneehip/push": ["--set", "simulate.t_end=2.0"],
    "zhang2018/basin-tau-A": ["--set", "basin.x.num=5", "--set", "basin.y.num=3", "--set",
                              "basin.perturbation.tol=0.005", "--set", "basin.horizon=30",
                              "--set", "basin.compare_orbits.y=0.4"],
}
COMMAND = {"fig4": "hopf", "table2": "hopf", "fig6": "hopf", "fig7": "simulate",
           "switches": "tau-crit", "basin-tau-A": "basin", "chart-l-tau": "chart",
           "push": "simulate"}


def command_of(name: str) -> str:
    if name == "insperger2013/fig6":
        return "simulate"
    if name.startswith("insperger2013") or name == "zhang2018/fig3":
        return "chart"
    return COMMAND[name.split("/")[1]]


DRAWING = sorted({f.__module__ for f in plotting.DRAWERS.values()})
"""The modules of the drawers (balancecli.plotting.chart, ...): each saves a figure by its
own name for plotting.common._save, which a test replaces to capture the figure."""


@pytest.fixture(scope="module")
def figures(tmp_path_factory):
    """Each small run's figure, captured before it is saved."""
    out = tmp_path_factory.mktemp("figures")
    captured = {}
    real = plotting._save
    for name, extra in SMALL.items():
        def keep(fig, png, name=name):
            captured[name] = fig
            return real(fig, png)
        for module in DRAWING:
            sys.modules[module]._save = keep
        try:
            h5 = out / f"{name.replace('/', '-')}.h5"
            result = CliRunner().invoke(main, [command_of(name), str(CONFIGS / f"{name}.yaml"),
                                               "-o", str(h5), "-q", "-j", "2", *extra],
                                        prog_name="balance")
            assert result.exit_code == 0, (name, result.output)
        finally:
            for module in DRAWING:
                sys.modules[module]._save = real
    yield captured
    import matplotlib.pyplot as plt

    plt.close("all")


def _drawn_like(handle, axes) -> bool:
    """Whether an artist in ``axes`` has the style of a legend ``handle``."""
    from matplotlib.collections import Collection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    for ax in axes:
        if isinstance(handle, Line2D) and "arrow" in str(handle.get_marker()):
            arrows = [t for t in ax.texts if getattr(t, "arrow_patch", None) is not None]
            if any(same_color(t.arrow_patch.get_edgecolor(), handle.get_color())
                   for t in arrows):
                return True  # a key for arrows drawn as annotations
        for art in [*ax.lines, *ax.collections, *ax.patches, *ax.images]:
            if isinstance(handle, Line2D) and isinstance(art, Line2D):
                if handle.get_linestyle() == "None" and handle.get_marker() not in (
                        "None", "none", "") and art.get_linestyle() == "None" and \
                        art.get_marker() == handle.get_marker():
                    return True  # a key of marker shapes (each value its own)
                if (same_color(art.get_color(), handle.get_color())
                        and art.get_linestyle() == handle.get_linestyle()
                        and art.get_marker() == handle.get_marker()
                        and (handle.get_marker() in ("None", "none", "")
                             or same_color(art.get_markerfacecolor(),
                                           handle.get_markerfacecolor()))):
                    return True
            if isinstance(handle, Patch):
                if isinstance(art, Patch) and art.get_fill() == handle.get_fill() and (
                        same_color(art.get_facecolor(), handle.get_facecolor())
                        if handle.get_fill() else
                        same_color(art.get_edgecolor(), handle.get_edgecolor())):
                    return True
                if isinstance(art, Collection):
                    faces = art.get_facecolor()
                    hatch = handle.get_hatch()
                    if hatch and hatch in (getattr(art, "hatches", None) or
                                           [getattr(art, "get_hatch", lambda: None)()]):
                        return True
                    if not hatch and len(faces) and handle.get_fill() and any(
                            same_color(f, handle.get_facecolor()) for f in faces):
                        return True
                    cmap = getattr(art, "cmap", None)
                    if not hatch and cmap is not None and cmap.N == 1 and same_color(
                            cmap(0), handle.get_facecolor()):
                        return True
    return False


def _legends(fig):
    yield from fig.legends
    for ax in fig.axes:
        for child in ax.get_children():
            if isinstance(child, matplotlib.legend.Legend):
                yield child


@pytest.mark.parametrize("name", list(SMALL))
def test_every_legend_entry_is_drawn(figures, name):
    fig = figures[name]
    entries = 0
    for leg in _legends(fig):
        for handle, text in zip(leg.legend_handles, leg.get_texts()):
            entries += 1
            assert _drawn_like(handle, fig.axes), (name, text.get_text())
    if name not in ("zhang2018/table2", "zhang2018/switches", "zhang2018/fig3"):
        assert entries, f"{name}: no key"


@pytest.mark.parametrize("name", list(SMALL))
def test_axis_labels_carry_units(figures, name):
    fig = figures[name]
    labelled = 0
    for ax in fig.axes:
        if not ax.get_visible() or ax.get_label() == "<colorbar>":
            continue
        for label in (ax.get_xlabel(), ax.get_ylabel()):
            if label:
                labelled += 1
                assert "[" in label and label.rstrip().endswith("]"), (name, label)
    assert labelled or name == "zhang2018/table2", name


def test_titles_are_mathtext(figures):
    for name, fig in figures.items():
        texts = [ax.get_title() for ax in fig.axes] + [fig._suptitle.get_text()
                                                       if fig._suptitle else ""]
        for t in texts:
            for raw in ("tau_c", "1/s^2", " ka ", "omega", "alpha", "2pi"):
                assert not re.search(rf"(?<!\\){re.escape(raw)}", f" {t} "), (name, t)


def test_every_fig8_panel_below_a_crit_shows_its_stable_domain(tmp_path):
    """2013 appendix A.3: a stable domain exists exactly when a < a_crit = 2 + 2 ka (b = 0);
    each panel's own window must show it (or show its absence), even on a coarse grid."""
    import h5py

    h5 = tmp_path / "fig8.h5"
    result = CliRunner().invoke(main, ["chart", str(CONFIGS / "insperger2013/fig8.yaml"), "-o",
                                       str(h5), "--no-plot", "-q", "--set", "chart.x.num=61",
                                       "--set", "chart.y.num=41"], prog_name="balance")
    assert result.exit_code == 0, result.output
    with h5py.File(h5) as fh:
        zooms = [fh[g] for g in fh if g.startswith("zoom")]
        assert len(zooms) == fh["panel"].size == 9
        for g in zooms:
            (k,) = g["panel"][()]
            a, ka = fh["a"][k], fh["ka"][k]
            stable = int(((g["n_unstable"][0] == 0) & (g["status"][0] == 0)).sum())
            if a < 2 + 2 * ka:
                assert stable >= 20, (a, ka, stable)
            else:
                assert stable == 0, (a, ka, stable)


def test_a_basin_map_tells_its_three_outcomes_apart(tmp_path):
    """Over tau across tau_c at A = 0 (supercritical): stable upright (0), upright lost to a
    bounded sway (6) just past tau_c, and falling from any lean (1) further on."""
    import h5py

    cfg = tmp_path / "b.yaml"
    cfg.write_text("preset: zhang2018\nparameters: {Kp: 1200.0, Kd: 200.0, alpha: 15.0, "
                   "Ka: 0.0}\nbasin:\n  x: {name: tau, start: 0.13, stop: 0.25, num: 9}\n"
                   "  y: {name: alpha, start: 14, stop: 15, num: 2}\n"
                   "  perturbation: {shape: lean, range: [0.0, 0.15], tol: 0.005}\n"
                   "  horizon: 30.0\n")
    result = CliRunner().invoke(main, ["basin", str(cfg), "-o", str(tmp_path / "b.h5"),
                                       "--no-plot", "-q"], prog_name="balance")
    assert result.exit_code == 0, result.output
    with h5py.File(tmp_path / "b.h5") as fh:
        st = fh["status"][()]
        assert {0, 1, 6} <= set(np.unique(st)), st
        sway = fh["sway_amplitude"][()]
        assert np.isfinite(sway[st == 6]).all() and np.isnan(sway[st != 6]).all()
        assert (fh["critical_size"][()][st == 1] == 0).all()
        assert (fh["critical_size"][()][st == 6] > 0.02).all()
        assert "bounded_sway" in fh["status"].attrs["flag_meanings"].split()


def _renderer(fig):
    """The figure laid out as saved, and its renderer (a closed figure gets a canvas)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    if not hasattr(fig.canvas, "get_renderer"):
        FigureCanvasAgg(fig)
    fig.draw_without_rendering()
    return fig.canvas.get_renderer()


def _texts(ax):
    """The visible, non-empty texts written in ``ax`` (labels, annotations, counts)."""
    return [t for t in ax.texts if t.get_visible() and t.get_text().strip()]


def _overlap(a, b) -> float:
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return max(w, 0.0) * max(h, 0.0)


@pytest.mark.parametrize("name", list(SMALL))
def test_no_text_is_written_over_another(figures, name):
    """2013 fig. 3's omega labels (and the domain counts beside them), the fall times, the
    zoom pointer: no two texts of an axes share pixels, none leaves its axes or the
    figure, none lies under an inset."""
    fig = figures[name]
    renderer = _renderer(fig)
    page = fig.bbox
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        frame = ax.get_window_extent(renderer)
        boxes = [(t.get_text(), t.get_window_extent(renderer)) for t in _texts(ax)]
        for i, (text, box) in enumerate(boxes):
            assert page.x0 - 1 <= box.x0 and box.x1 <= page.x1 + 1, (name, text)
            assert page.y0 - 1 <= box.y0 and box.y1 <= page.y1 + 1, (name, text)
            assert _overlap(box, frame) >= 0.99 * box.width * box.height, (name, text)
            for other, obox in boxes[i + 1:]:
                assert _overlap(box, obox) < 1.0, (name, text, other)
            for inset in ax.child_axes:
                assert _overlap(box, inset.get_tightbbox(renderer)) < 1.0, (name, text)


@pytest.mark.parametrize("name", ["zhang2018/fig7", "stick/chart-l-tau"])
def test_inset_titles_and_legends_inside(figures, name):
    """An inset's title lies inside its parent's frame (it was struck through by it); the
    legends lie inside the figure, and a hatched key swatch is a box with its edge (the
    hatch alone read as a clipped scrap)."""
    fig = figures[name]
    renderer = _renderer(fig)
    for ax in fig.axes:
        for inset in ax.child_axes:
            title = inset.title.get_window_extent(renderer)
            frame = ax.get_window_extent(renderer)
            assert frame.y0 <= title.y0 and title.y1 <= frame.y1 - 1, (name, title, frame)
            assert frame.x0 <= title.x0 and title.x1 <= frame.x1, (name, title, frame)
    legends = list(_legends(fig))
    assert legends, name
    for leg in legends:
        box = leg.get_window_extent(renderer)
        assert fig.bbox.x0 <= box.x0 and box.x1 <= fig.bbox.x1, name
        assert fig.bbox.y0 <= box.y0 and box.y1 <= fig.bbox.y1, name
        for handle in leg.legend_handles:
            if getattr(handle, "get_hatch", lambda: None)():
                assert handle.get_linewidth() > 0 and len(handle.get_hatch()) >= 3, name


def test_each_body_segment_has_its_own_line_style(figures):
    """A body of three segments: shanks, thighs and trunk each drawn in a style of its own
    (two of them shared 'solid' before), and a key names them."""
    from balancecli.plotting import segment_styles

    fig = figures["anklekneehip/push"]
    (ax,) = [a for a in fig.axes if a.get_title().startswith("segment angles")]
    black = [ln for ln in ax.lines if same_color(ln.get_color(), "k")
             and len(ln.get_xdata()) > 2]
    patterns = {(ln.get_linestyle(), tuple(ln._dash_pattern[1] or ())) for ln in black}
    assert len(black) == 3 and len(patterns) == 3, patterns
    (key,) = [leg for leg in _legends(fig) if leg.get_title().get_text() == "segment angles"]
    assert [t.get_text() for t in key.get_texts()] == ["shanks", "thighs", "trunk"]
    for k in range(1, 12):
        styles = [str(x) for x in segment_styles(k)]
        assert len(set(styles)) == k and styles[-1] == "-" and "-." not in styles


def test_flagged_points_are_seen_and_keyed(figures):
    """2013 fig. 8: points where the root finders disagree (near the corner kp = kd = a,
    where lambda = 0 is a double root) are drawn over the shading and lines, as large
    as their key says, and the key names them."""
    fig = figures["insperger2013/fig8"]
    marks = [ln for ax in fig.axes for ln in ax.lines if ln.get_marker() == "x"
             and same_color(ln.get_color(), "red")]
    assert marks, "no flagged points at 41 x 31 (expected at the corner of panel (i))"
    top = max(a.get_zorder() for ax in fig.axes for a in [*ax.collections, *ax.lines]
              if a not in marks)
    assert all(m.get_zorder() > top and m.get_markersize() >= 2.5 for m in marks)
    texts = [t.get_text() for leg in _legends(fig) for t in leg.get_texts()]
    assert any("status 2" in t for t in texts), texts


def test_count_lines_are_single(figures):
    """Without D-curves a chart outlines the domains of each unstable count once: a count
    jumping by 2 (a root pair) drew two level lines along one edge before."""
    from matplotlib.contour import ContourSet

    fig = figures["stick/chart-l-tau"]
    lines = [c for ax in fig.axes for c in ax.collections
             if isinstance(c, ContourSet) and not c.filled
             and same_color(c.get_edgecolor()[0], "0.35")]
    assert lines and all(list(c.levels) == [0.5] for c in lines)


def test_a_long_title_is_broken_to_fit_the_figure():
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(3.0, 2.0))
    plotting._suptitle(fig, {"title": "Ankle-knee-hip model: stability over the delay and "
                                      "the ankle's $K_{p,11}$, tau = 0.04 s"}, 10)
    box = fig._suptitle.get_window_extent(_renderer(fig))
    assert box.width <= fig.bbox.width and "\n" in fig._suptitle.get_text()
    assert "$K_{p,11}$" in fig._suptitle.get_text()  # never broken inside a formula
    plt.close(fig)


def test_omega_labels_stay_apart_beside_their_own_points(tmp_path, monkeypatch):
    """2013 fig. 3 over a taller window (the crossings of the kp = a line, 5.4 apart in kd,
    closer on the page): the omega labels shown do not overlap one another nor the
    counts, each is nearer its own point than any other, and none is struck through by a
    D-curve; labels with no such place are left out, their points stay marked."""
    captured = {}
    real = plotting._save

    def keep(fig, png):
        captured["fig"] = fig
        return real(fig, png)
    monkeypatch.setattr(plotting.chart, "_save", keep)
    result = CliRunner().invoke(main, ["chart", str(CONFIGS / "insperger2013/fig3.yaml"), "-o",
                                       str(tmp_path / "f3.h5"), "-q", "-j", "1",
                                       "--set", "chart.x.num=9", "--set", "chart.y.num=7",
                                       "--set", "chart.y.start=-45", "--set",
                                       "chart.y.stop=45"], prog_name="balance")
    assert result.exit_code == 0, result.output
    fig = captured["fig"]
    renderer = _renderer(fig)
    ax = fig.axes[0]
    omega = [t for t in _texts(ax) if "omega" in t.get_text()]
    dots = np.array([ax.transData.transform(np.column_stack(ln.get_data())[0])
                     for ln in ax.lines if ln.get_marker() == "o"])
    assert len(omega) >= 4 and len(dots) >= len(omega)  # any crowded ones left out
    boxes = [t.get_window_extent(renderer) for t in omega]
    others = [t.get_window_extent(renderer) for t in _texts(ax) if t not in omega]
    curve = plotting._line_pixels(ax, renderer)
    for t, box in zip(omega, boxes):
        assert all(_overlap(box, b) < 1.0 for b in boxes if b is not box), t.get_text()
        assert all(_overlap(box, b) < 1.0 for b in others), t.get_text()
        def gap(p, box=box):  # from the label's box to a point
            return np.hypot(max(box.x0 - p[0], 0, p[0] - box.x1),
                            max(box.y0 - p[1], 0, p[1] - box.y1))
        own = gap(ax.transData.transform(t.xy))
        assert all(gap(p) >= own for p in dots), t.get_text()
        struck = ((curve[:, 0] > box.x0) & (curve[:, 0] < box.x1) & (curve[:, 1] > box.y0)
                  & (curve[:, 1] < box.y1)).sum()
        assert struck <= 3, (t.get_text(), struck)


@pytest.mark.parametrize("name", list(SMALL))
def test_no_key_is_drawn_over_a_curve(figures, name):
    """A key inside an axes sits where no line runs (2018 fig. 4's key covered its tau_c
    line and the switch's marker line)."""
    fig = figures[name]
    renderer = _renderer(fig)
    for ax in fig.axes:
        for leg in [c for c in ax.get_children() if isinstance(c, matplotlib.legend.Legend)]:
            box = leg.get_window_extent(renderer)
            pts = plotting._line_pixels(ax, renderer)
            under = ((pts[:, 0] > box.x0) & (pts[:, 0] < box.x1) & (pts[:, 1] > box.y0)
                     & (pts[:, 1] < box.y1)).sum() if len(pts) else 0
            assert under <= 5, (name, [t.get_text() for t in leg.get_texts()], under)


@pytest.mark.parametrize("config, sweep, methods", [
    ("zhang2018/switches", "{name: Ka, values: [0, 36]}", ["closed form", "root tracking"]),
    ("anklehip/critical-delay", '{name: "Kp[1,1]", values: [900, 1200]}',
     [r"crossings of det $\Delta(i\omega)$", "certified count"])])
def test_a_sweep_of_tau_crit_names_the_methods_the_file_names(config, sweep, methods, tmp_path,
                                                              monkeypatch):
    """tau_c along a sweep: the key names the two methods as the file does (the long name
    of tau_c_numeric), root tracking beside the closed form for one joint, the certified
    count beside the crossings of det Delta for several."""
    captured = {}
    real = plotting._save

    def keep(fig, png):
        captured["fig"] = fig
        return real(fig, png)
    monkeypatch.setattr(plotting.tau_crit, "_save", keep)
    result = CliRunner().invoke(main, ["tau-crit", str(CONFIGS / f"{config}.yaml"), "-o",
                                       str(tmp_path / "t.h5"), "-j", "1",
                                       "--set", f"switches.sweep={sweep}"], prog_name="balance")
    assert result.exit_code == 0, result.output
    (key,) = list(_legends(captured["fig"]))
    assert [t.get_text() for t in key.get_texts()] == methods
