"""Benchmark of `balance hopf` (make bench): table 2 and a 1000-point sweep of A.

Targets (issue 3): 2018 table 2 (five Hopf points, both methods: closed forms and
root tracking + numerical normal form) in under 1 s; a sweep of 1,000 values of A in
under 5 s on 2 cores (through the CLI, -j 2). The baseline for the ratio is the same
sweep with the closed forms alone, measured in this run.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from balancecli import bifurcation
from balancecli import normal_form as nf
from balancecli.analysis_config import hopf_spec, load

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results-hopf.txt")
    args = ap.parse_args()
    _, spec = load(ROOT / "configs" / "zhang2018" / "table2.yaml", [], hopf_spec)
    bifurcation.solve(spec, bifurcation.tasks(spec)[0])  # warm up imports and caches
    t0 = time.perf_counter()
    for task in bifurcation.tasks(spec):
        bifurcation.solve(spec, task)
    t_table = time.perf_counter() - t0
    A = np.linspace(0, 0.95, 1000)
    t0 = time.perf_counter()
    nf.hopf_point(J=60.0, mgl=600.0, k_t=471.0, Kp=1200.0, Kd=200.0, Ka=60 * A, alpha=15.0)
    t_closed = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "balancecli.cli", "hopf",
                        str(ROOT / "configs" / "zhang2018" / "fig4.yaml"), "-o", "s.h5",
                        "--set", "hopf.sweep.num=1000", "--no-plot", "-q", "-j", "2"],
                       check=True, cwd=tmp)
        t_sweep = time.perf_counter() - t0
    lines = [
        "balance hopf benchmark",
        f"table 2, five Hopf points, both methods (serial): {t_table:7.3f} s (target < 1 s)",
        f"sweep of 1000 values of A, both methods, CLI -j 2:  {t_sweep:7.3f} s (target < 5 s)",
        f"same sweep, closed forms only (in process):        {t_closed:7.4f} s; "
        f"ratio {t_sweep / t_closed:.0f}x for the second method, process start and I/O",
    ]
    print("\n".join(lines))
    args.out.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
