"""Benchmark of `balance basin` (make bench): the 101 x 101 (tau, A) fall-risk map.

Targets: configs/zhang2018/basin-tau-A.yaml at 101 x 101 points, tolerance 1e-4 rad,
horizon 60 s, in under 10 minutes on 2 cores (CLI, -j 2; issue 7), then in at most 6 s
(issue 14). Reported against a
baseline measured in the same run: one scalar 60 s trajectory at the same step
(tau/10), as time per simulated trajectory-second.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from balancecli import h5io
from balancecli.config import basin_spec, load
from balancecli.jobs import basin
from balancecli.numerics.integration import integrate

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "zhang2018" / "basin-tau-A.yaml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results-basin.txt")
    args = ap.parse_args()
    _, spec = load(CONFIG, [], basin_spec)
    values = {**spec.system.values, "Ka": 36.0, "tau": 0.21}
    scalar = []
    for _ in range(5):
        t0 = time.perf_counter()
        integrate.simulate(spec.model_object(), values, t_end=spec.horizon, phi0=0.016,
                           steps_per_delay=spec.steps_per_delay, fall_angle=spec.fall_angle)
        scalar.append(time.perf_counter() - t0)
    t_scalar = min(scalar) / spec.horizon
    with tempfile.TemporaryDirectory() as tmp:
        walls = []
        for _ in range(2):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "balancecli.cli", "basin", str(CONFIG), "-o",
                            "b.h5", "-q", "--no-plot", "-j", "2"], check=True, cwd=tmp)
            walls.append(time.perf_counter() - t0)
            data, _, _ = h5io.read(Path(tmp) / "b.h5")
            (Path(tmp) / "b.h5").unlink()
        wall = min(walls)
        # The same map at half the step: how much of the tolerance the step uses.
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "balancecli.cli", "basin", str(CONFIG), "-o",
                        "f.h5", "-q", "--no-plot", "-j", "2", "--set",
                        f"basin.steps_per_delay={2 * spec.steps_per_delay}"], check=True, cwd=tmp)
        wall_fine = time.perf_counter() - t0
        fine, _, _ = h5io.read(Path(tmp) / "f.h5")
    diff = np.abs(fine["critical_size"] - data["critical_size"])
    # Stopping recovered trajectories (basin.SETTLED) against running all to the horizon,
    # serially in this process over the grid's tasks.
    grid = [t for t in basin.tasks(spec) if not isinstance(t, basin.OrbitTask)]
    basin.prepare(spec)
    runs = {}
    for settled in (basin.SETTLED, 0.0):
        basin.SETTLED, t0 = settled, time.perf_counter()
        parts = [basin.solve(spec, t) for t in grid]
        runs[settled] = (time.perf_counter() - t0, parts)
    (t_stop, with_stop), (t_full, full) = runs.values()
    same = all(np.array_equal(a[k], b[k], equal_nan=True)
               for a, b in zip(with_stop, full, strict=True) for k in a)
    traj_seconds = float(data["simulations"].sum()) * spec.horizon  # (settling runs 3x)
    per = wall / traj_seconds
    st = data["status"]
    lines = [
        "balance basin benchmark",
        f"101 x 101 (tau, A) map, tol {spec.tol:g} rad, horizon {spec.horizon:g} s, step "
        f"tau/{spec.steps_per_delay}, CLI -j 2: {wall:7.1f} s (best of "
        f"{', '.join(f'{w:.1f}' for w in walls)}; issue 14: <= 6 s)",
        f"  stopping recovered trajectories: the grid serially in {t_stop:.1f} s against "
        f"{t_full:.1f} s run to the horizon; {'identical' if same else 'DIFFERENT'} "
        f"brackets and statuses",
        f"  {int(np.sum(st == 0))} points bisected, {int(np.sum(st == 1))} linearly unstable "
        f"and falling (one probe each), {int(np.sum(st == 6))} swaying (probe, settling, "
        f"bisection); {int(data['simulations'].sum())} trajectories, "
        f"{traj_seconds:.3g} trajectory-seconds",
        f"  wall time per simulated trajectory-second (2 cores): {per * 1e6:.2f} us",
        f"same map at step tau/{2 * spec.steps_per_delay}: {wall_fine:.1f} s; critical lean "
        f"differs by at most {np.nanmax(diff):.2g} rad ({int(np.sum(diff > spec.tol))} points "
        f"beyond the tolerance)",
        f"baseline, one scalar 60 s trajectory (interval engine): {t_scalar * 1e6:.1f} us per "
        f"trajectory-second; the batched bisection is {t_scalar / per:.0f}x faster per "
        f"trajectory-second",
    ]
    print("\n".join(lines))
    args.out.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
