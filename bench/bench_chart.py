"""Benchmark of `balance chart` (make bench): speed against a dense baseline, memory.

Figures, all measured in this run on this machine:

1. Baseline: a straightforward per-point method of the same accuracy, one dense
   eigenvalue problem per grid point (Chebyshev collocation of the infinitesimal
   generator, balancecli.numerics.spectrum.generator, 20 nodes, then Newton polish), on a random
   sample of the 2018 fig. 3 grid (401 x 401 per panel, six panels); the eigenvalue
   problem alone is timed too (a floor for any such baseline). The chart engine (the
   compiled kernel) is timed on the whole grid, serially, and the numpy engine on a
   sample. Ratio = baseline time per point / engine time per point (issue 14: >= 50).
2. Agreement on the sampled points: identical stability verdicts, spectral abscissae
   within 1e-8 where both converge.
3. The six-panel 401 x 401 chart through the CLI with -j 2 (issue 14: <= 4 s), with the
   compiled code cached, and its first run with an empty cache (the compile time).
4. Peak memory of a 2001 x 2001 single-panel chart through the CLI (target < 2 GB).
5. The two-joint (ankle-hip) chart (issue 15: a 401 x 401 chart with -j 2 in at most 5
   times the single-link chart's time per point): the one-panel 401 x 401 charts of
   configs/anklehip/chart-ankle.yaml and of 2018 fig. 3 (A = 0), both through the CLI
   with -j 2 (best of 3, alternating) and both engines serially task by task; the
   compiled two-joint engine against its numpy path on a sample (speed, verdicts).
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from balancecli.config import load_chart
from balancecli.jobs import chart
from balancecli.numerics.engines import kernels
from balancecli.numerics.spectrum import generator, roots

ROOT = Path(__file__).resolve().parents[1]
FIG3 = ROOT / "configs" / "zhang2018" / "fig3.yaml"
ANKLE = ROOT / "configs" / "anklehip" / "chart-ankle.yaml"


def grid_points(spec):
    """Scaled coefficients of every point of every panel, flattened in task order."""
    parts = [chart.scaled_grid(spec, k) for k in range(len(spec.panels))]
    return [np.concatenate([getattr(p, f).ravel() for p in parts])
            for f in ("alpha", "beta", "p", "d", "ka", "tau")]


def engine(spec):
    """The chart engine as the runner drives it (task by task), serially."""
    results = []
    t0 = time.perf_counter()
    for task in chart.tasks(spec):
        results.append(chart.solve(spec, task))
    elapsed = time.perf_counter() - t0
    tau = float(spec.fixed["tau"])
    abscissa = np.concatenate([r["spectral_abscissa"].ravel() for r in results]) * tau
    n_unstable = np.concatenate([r["n_unstable"].ravel() for r in results])
    status = np.concatenate([r["status"].ravel() for r in results])
    return abscissa, n_unstable, status, elapsed


NODES = 20


def baseline(coeffs, idx):
    """The dense per-point method at the sampled points: abscissae, unstable counts,
    time, and the time of its eigenvalue problems alone."""
    alpha, beta, p, d, ka, _ = coeffs
    out = np.empty(idx.size)
    n_unstable = np.empty(idx.size, dtype=int)
    t0 = time.perf_counter()
    for j, i in enumerate(idx):
        _, out[j], n_unstable[j] = generator.generator_spectrum(alpha[i], beta[i], p[i], d[i],
                                                                ka[i], n=NODES)
    elapsed = time.perf_counter() - t0
    matrices = [generator.generator_matrix(alpha[i], beta[i], p[i], d[i], ka[i], n=NODES)
                for i in idx]
    t0 = time.perf_counter()
    for m in matrices:
        np.linalg.eigvals(m)
    return out, n_unstable, elapsed, time.perf_counter() - t0


def numpy_engine(coeffs, idx):
    """The numpy engine (the reference the kernel is checked against) at the samples."""
    with kernels.numpy_path():
        t0 = time.perf_counter()
        sp = roots.rightmost(*(c[idx] for c in coeffs[:5]))
    return sp, time.perf_counter() - t0


def cli_run(args, tmp: Path, env=None):
    """Run `balance` in a child process: wall time and the child's peak RSS [MB]."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "balancecli.cli", *args, "--no-plot", "-q"],
                   check=True, cwd=tmp, env=env)
    wall = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return wall, max(peak, before) / 1024


def serial_engine(spec) -> float:
    """Seconds per point of the chart engine as the runner drives it, serially."""
    npts = spec.x.num * spec.y.num * len(spec.panels)
    t0 = time.perf_counter()
    for task in chart.tasks(spec):
        chart.solve(spec, task)
    return (time.perf_counter() - t0) / npts


def two_joint(quick: bool, tmpd: Path) -> list[str]:
    """Section 5 of the module doc."""
    from balancecli.numerics.spectrum import matrix_roots

    n = 101 if quick else 401
    one = ["--set", "chart.panels=null", "--set", f"chart.x.num={n}",
           "--set", f"chart.y.num={n}"]
    runs = {"single-link": ["chart", str(FIG3), "-o", "s.h5", "-j", "2", *one,
                            "--set", "parameters.A=0.0"],
            "ankle-hip": ["chart", str(ANKLE), "-o", "a.h5", "-j", "2", *one]}
    walls: dict[str, list[float]] = {k: [] for k in runs}
    for _ in range(3):
        for name, cmd in runs.items():
            walls[name].append(cli_run(cmd, tmpd)[0])
            (tmpd / cmd[3]).unlink()
    best = {k: min(w) / (n * n) for k, w in walls.items()}
    over = ["chart.panels=null", f"chart.x.num={n}", f"chart.y.num={n}"]
    single = serial_engine(load_chart(FIG3, [*over, "parameters.A=0.0"])[1])
    _, spec = load_chart(ANKLE, over)
    double = serial_engine(spec)
    sc = chart.scaled_grid(spec, 0)
    mats = [np.reshape(getattr(sc, f), (-1, 2, 2)) for f in ("alpha", "beta", "p", "d", "ka")]
    idx = np.random.default_rng(15).choice(mats[0].shape[0], min(20000, mats[0].shape[0]),
                                           replace=False)
    sample = [m[idx] for m in mats]
    t0 = time.perf_counter()
    compiled = matrix_roots.rightmost(*sample)
    t_kernel = time.perf_counter() - t0
    with kernels.numpy_path():
        t0 = time.perf_counter()
        reference = matrix_roots.rightmost(*sample)
        t_numpy = time.perf_counter() - t0
    same = np.mean((compiled.status == reference.status)
                   & (compiled.n_unstable == reference.n_unstable))
    return [
        f"two-joint chart (ankle-hip, chart-ankle.yaml, one panel {n} x {n}) via CLI, -j 2: "
        f"{min(walls['ankle-hip']):.2f} s = {best['ankle-hip'] * 1e6:.2f} us/point (runs "
        f"{', '.join(f'{w:.2f}' for w in walls['ankle-hip'])})",
        f"single-link chart (2018 fig. 3, A = 0, one panel {n} x {n}) via CLI, -j 2:  "
        f"{min(walls['single-link']):.2f} s = {best['single-link'] * 1e6:.2f} us/point (runs "
        f"{', '.join(f'{w:.2f}' for w in walls['single-link'])})",
        f"  two-joint / single-link per point, CLI -j 2: "
        f"{best['ankle-hip'] / best['single-link']:.2f} x  (issue 15: <= 5)",
        f"  engines alone, serial task by task: two-joint {double * 1e6:.2f} us/point, "
        f"single-link {single * 1e6:.2f} us/point: {double / single:.2f} x",
        f"  two-joint engine compiled vs numpy ({idx.size} sampled points): "
        f"{t_kernel / idx.size * 1e6:.2f} vs {t_numpy / idx.size * 1e6:.2f} us/point, "
        f"{t_numpy / t_kernel:.1f} x; identical verdicts at {100 * same:.3f} %",
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results.txt")
    ap.add_argument("--sample", type=int, default=3000, help="baseline points")
    ap.add_argument("--quick", action="store_true", help="small grids (a smoke run)")
    args = ap.parse_args()

    over = ["chart.x.num=81", "chart.y.num=81"] if args.quick else []
    _, spec = load_chart(FIG3, over)
    lines = ["balance chart benchmark",
             f"machine: {platform.machine()}, {platform.python_implementation()} "
             f"{platform.python_version()}, numpy {np.__version__}"]
    # The CLI runs come first, while this process is small: a child's peak RSS counts
    # the forked image of its parent.
    with tempfile.TemporaryDirectory() as tmp:
        tmpd = Path(tmp)
        cli_over = sum((["--set", o] for o in over), [])
        fig3 = ["chart", str(FIG3), "-o", "f3.h5", "-j", "2", *cli_over]
        cold = cli_run(fig3, tmpd, {**os.environ, "NUMBA_CACHE_DIR": str(tmpd / "cache")})[0]
        (tmpd / "f3.h5").unlink()
        walls = []
        for _ in range(3):
            walls.append(cli_run(fig3, tmpd)[0])
            (tmpd / "f3.h5").unlink()
        lines.append(f"six-panel chart via CLI, -j 2:    {min(walls):8.2f} s   (best of 3: "
                     f"{', '.join(f'{w:.2f}' for w in walls)}; issue 14: <= 4 s)")
        lines.append(f"  its first run, empty kernel cache: {cold:8.2f} s   (compile "
                     f"{cold - min(walls):.1f} s)")
        n_big = 401 if args.quick else 2001
        big = ["chart", str(FIG3), "-o", "big.h5", "-j", "2", "--set", "chart.panels=null",
               "--set", "parameters.A=0.6", "--set", f"chart.x.num={n_big}",
               "--set", f"chart.y.num={n_big}"]
        wall, peak = cli_run(big, tmpd)
        lines.append(f"{n_big} x {n_big} single panel via CLI, -j 2: {wall:8.2f} s; peak RSS "
                     f"of the largest process {peak:7.1f} MB, of all 3 at most "
                     f"{3 * peak:7.1f} MB (target < 2048 MB)")
        lines += two_joint(args.quick, tmpd)
    print("\n".join(lines), flush=True)

    coeffs = grid_points(spec)
    npts = coeffs[0].size
    abscissa, n_unstable, status, t_engine = engine(spec)
    rng = np.random.default_rng(2018)
    idx = np.sort(rng.choice(npts, size=min(args.sample, npts), replace=False))
    with threadpool_limits(limits=1):  # serial, as the engine
        abscissa_b, n_b, t_base, t_eig = baseline(coeffs, idx)
    big = np.sort(rng.choice(npts, size=min(30 * args.sample, npts), replace=False))
    ref, t_numpy = numpy_engine(coeffs, big)

    per_engine = t_engine / npts
    per_base = t_base / idx.size
    per_eig = t_eig / idx.size
    per_numpy = t_numpy / big.size
    same = np.mean((n_unstable[idx] == 0) == (n_b == 0))
    both = (status[idx] == roots.OK) & np.isfinite(abscissa_b)
    diff = np.abs(abscissa[idx] - abscissa_b)[both]
    ref_diff = np.abs(abscissa[big] - ref.spectral_abscissa)  # both in units of 1/tau
    more = [
        f"grid: 2018 fig. 3, {len(spec.panels)} panels x {spec.y.num} x {spec.x.num} "
        f"= {npts} points",
        f"engine, compiled (serial, task by task): {t_engine:8.2f} s  = "
        f"{per_engine * 1e6:8.2f} us/point",
        f"numpy engine ({big.size} sampled points): {t_numpy:8.2f} s  = "
        f"{per_numpy * 1e6:8.2f} us/point  -> compiled {per_numpy / per_engine:.1f} x faster; "
        f"same status at {100 * np.mean(status[big] == ref.status):.3f} %, unstable counts "
        f"{100 * np.mean(n_unstable[big] == ref.n_unstable):.3f} %, abscissa max |diff| "
        f"{np.nanmax(ref_diff):.1e} /tau",
        f"baseline (generator {NODES} nodes + Newton, {idx.size} sampled points): "
        f"{t_base:8.2f} s = {per_base * 1e6:8.1f} us/point; its eigenvalue problems alone "
        f"{per_eig * 1e6:.1f} us/point",
        f"speed-up engine vs baseline:      {per_base / per_engine:8.1f} x   (issue 14: >= 50; "
        f"vs the eigenvalue problems alone {per_eig / per_engine:.1f} x)",
        f"identical stability verdicts:     {100 * same:8.3f} %  (target >= 99.9)",
        f"spectral abscissa, both converged: {both.sum()} points, max |diff| = "
        f"{diff.max() if diff.size else float('nan'):.2e} (units of 1/tau), "
        f"{int((diff > 1e-8).sum())} above 1e-8",
        f"engine status counts (ok, boundary, disagree, |A|=1, |A|>1): "
        f"{np.bincount(status, minlength=5).tolist()}",
    ]
    print("\n".join(more), flush=True)
    lines += more
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n")
    print(f"written to {args.out}")


if __name__ == "__main__":
    main()
