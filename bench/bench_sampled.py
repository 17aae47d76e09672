"""Benchmark of sampled-data charts (make bench): issue 25's speed targets.

Targets: a 401 x 401 sampled-data chart with tau = 10 h takes at most 5 s with -j 2 on
one joint (configs/controllers/sampled-pd.yaml at h = 0.02 s, the 2018 body, tau =
0.2 s), and the ankle-hip body at most 5x that per point. Reported beside the baseline
measured in the same run: the continuous chart of the same grid (the same CLI, -j 2).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SAMPLED = ROOT / "configs" / "controllers" / "sampled-pd.yaml"
CONTINUOUS = ROOT / "configs" / "controllers" / "continuous-pd.yaml"
ANKLE_HIP = ROOT / "configs" / "anklehip" / "chart-ankle.yaml"
GRID = ["--set", "chart.x.num=401", "--set", "chart.y.num=401"]
ONE_PANEL = ["--set", "chart.panels={name: period, values: [0.02]}"]


def wall(config: Path, extra: list[str], tmp: str, runs: int = 3) -> float:
    """The best of ``runs`` whole-process runs of balance chart -j 2 (no figure)."""
    best = float("inf")
    for i in range(runs):
        out = Path(tmp) / f"c{i}.h5"
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "balancecli.cli", "chart", str(config), "-o",
                        str(out), "-q", "--no-plot", "-j", "2", *extra], check=True, cwd=tmp)
        best = min(best, time.perf_counter() - t0)
        out.unlink()
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results-sampled.txt")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        sampled = wall(SAMPLED, GRID + ONE_PANEL, tmp)
        continuous = wall(CONTINUOUS, GRID + ["--set", "chart.dcurves=false"], tmp)
        small = ["--set", "chart.x.num=201", "--set", "chart.y.num=201"]
        ah_sampled = wall(ANKLE_HIP, small + ["--set", "controller={kind: sampled, "
                                              "period: 0.01}"], tmp)
        ah_continuous = wall(ANKLE_HIP, small, tmp)
    points, ah_points = 401 * 401, 201 * 201 * 2  # (the ankle-hip chart has two panels)
    per_one, per_ah = sampled / points, ah_sampled / ah_points
    lines = [
        "sampled-data charts (bench/bench_sampled.py), CLI -j 2, best of 3",
        f"one joint, 401 x 401, tau = 10 h: {sampled:.2f} s (target <= 5 s) "
        f"{'met' if sampled <= 5 else 'NOT MET'}",
        f"  baseline, the continuous chart of the same grid: {continuous:.2f} s "
        f"(sampled / continuous = {sampled / continuous:.2f})",
        f"ankle-hip, 201 x 201 x 2 panels, tau = 10 h: {ah_sampled:.2f} s; per point "
        f"{per_ah / per_one:.2f}x one joint's (target <= 5) "
        f"{'met' if per_ah <= 5 * per_one else 'NOT MET'}",
        f"  baseline, the continuous ankle-hip chart of the same grid: {ah_continuous:.2f} s",
    ]
    args.out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
