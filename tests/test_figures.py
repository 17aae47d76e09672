"""The figures' structure, not their pixels: what a referee checks before reading.

Every legend entry stands for something drawn (a line, marker, patch or shading of the
same style in the axes); every axis label carries its units; 2013 fig. 8 shows a stable
domain in every panel where theory says there is one; a basin map tells its outcomes
apart. The figures are drawn from small runs of the real configs.
"""

from __future__ import annotations

import re

import matplotlib
import numpy as np
import pytest
from click.testing import CliRunner
from matplotlib.colors import same_color

from balancecli import plotting
from balancecli.cli import main

from .conftest import CONFIGS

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
    "zhang2018/basin-tau-A": ["--set", "basin.x.num=5", "--set", "basin.y.num=3", "--set",
                              "basin.perturbation.tol=0.005", "--set", "basin.horizon=30",
                              "--set", "basin.compare_orbits.y=0.4"],
}
COMMAND = {"fig4": "hopf", "table2": "hopf", "fig6": "hopf", "fig7": "simulate",
           "switches": "tau-crit", "basin-tau-A": "basin"}


def command_of(name: str) -> str:
    if name == "insperger2013/fig6":
        return "simulate"
    if name.startswith("insperger2013") or name == "zhang2018/fig3":
        return "chart"
    return COMMAND[name.split("/")[1]]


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
        plotting._save = keep
        try:
            h5 = out / f"{name.replace('/', '-')}.h5"
            result = CliRunner().invoke(main, [command_of(name), str(CONFIGS / f"{name}.yaml"),
                                               "-o", str(h5), "-q", "-j", "2", *extra],
                                        prog_name="balance")
            assert result.exit_code == 0, (name, result.output)
        finally:
            plotting._save = real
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
