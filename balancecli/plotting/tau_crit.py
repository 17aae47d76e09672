"""The critical delays (``balance tau-crit``): the stabilisability bars, the stability
switches in the delay, or tau_c along a sweep."""

from __future__ import annotations

import json
import re
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import MaxNLocator

from ..h5io import read
from .common import _mathtext, _save, _suptitle, axis_label, model_of, safe_text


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
        data, _, var_attrs = read(h5_path, g)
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
            # the methods as the file names them: tau_c by root tracking beside the
            # closed form, or by the certified count beside the crossings of det Delta
            tracked = var_attrs["tau_c_numeric"]["long_name"].endswith("by root tracking")
            ax.plot(data[name], data["tau_c"], "k-", label="closed form" if tracked else
                    r"crossings of det $\Delta(i\omega)$")
            ax.plot(data[name], data["tau_c_numeric"], "r:", label="root tracking" if tracked
                    else "certified count")
            ax.set_xlabel(axis_label(model_of(attrs), "physical", name))
            ax.set_ylabel(r"critical delay $\tau_c$ [s]")
            ax.legend(frameon=False)
    _suptitle(fig, attrs, 9)
    return _save(fig, png_path)
