"""Benchmark of `balance simulate` (make bench): one 60 s trajectory at h = 1 ms, a
batch, and JiTCDDE on the same problem in the same run (its C compile timed apart).

Target (issue 4): one trajectory of 60 s at h = 1 ms in under 0.1 s.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from balancecli import dde

ROOT = Path(__file__).resolve().parents[1]
SAT = dict(g=10.0, k=471 / 60, b=0.0, P=20.0, D=200 / 60, A=0.6, tau=0.2, sat=4.0)


def jitcdde_time(t_end: float):
    try:
        import jitcdde
        from symengine import sin, tanh
    except ImportError:
        return None, None, None
    y, dy, t = jitcdde.y, jitcdde.dy, jitcdde.t
    g, k, b, P, D, A, tau, sat = (SAT[x] for x in ("g", "k", "b", "P", "D", "A", "tau", "sat"))
    c = P * y(0, t - tau) + D * y(1, t - tau) + A * dy(1, t - tau)
    f = [y(1), -b * y(1) - k * y(0) + g * sin(y(0)) - tanh(sat * c) / sat]
    here = os.getcwd()
    with tempfile.TemporaryDirectory() as tmp:
        os.chdir(tmp)  # its C build runs setuptools in the working directory
        try:
            t0 = time.perf_counter()
            solver = jitcdde.jitcdde(f, delays=[tau], max_delay=tau, verbose=False)
            solver.constant_past([0.05, 0.0], time=0.0)
            solver.compile_C(simplify=False, do_cse=False, verbose=False)
            t_compile = time.perf_counter() - t0
            solver.set_integration_parameters(atol=1e-10, rtol=1e-10, first_step=1e-6,
                                              max_step=0.01)
            t0 = time.perf_counter()
            end = solver.integrate(t_end)[0]
            return time.perf_counter() - t0, t_compile, end
        finally:
            os.chdir(here)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results-simulate.txt")
    args = ap.parse_args()
    t0 = time.perf_counter()
    one = dde.simulate(**SAT, t_end=60.0, phi0=0.05, steps_per_delay=200)
    t_one = time.perf_counter() - t0
    n = 1000
    t0 = time.perf_counter()
    dde.simulate(**SAT, t_end=60.0, phi0=np.linspace(0.01, 0.05, n), steps_per_delay=200,
                 fall_angle=0.5)
    t_batch = time.perf_counter() - t0
    t_jit, t_compile, end = jitcdde_time(60.0)
    lines = [
        "balance simulate benchmark (saturated model, A = 0.6, tau = 0.2 s, h = 1 ms)",
        f"one trajectory of 60 s, RK4 method of steps: {t_one:7.3f} s (target < 0.1 s)",
        f"batch of {n} trajectories of 60 s:           {t_batch:7.3f} s = "
        f"{t_batch / n / 60 * 1e6:.1f} us per trajectory-second "
        f"({t_one / 60 * 1e6:.0f} for one alone)",
    ]
    if t_jit is not None:
        lines += [f"JiTCDDE, same trajectory, rtol 1e-10:         {t_jit:7.3f} s "
                  f"(+ {t_compile:.1f} s C compile); ours / JiTCDDE = {t_one / t_jit:.0f}x",
                  f"phi(60 s): ours {one.phi[-1]:.12f}, JiTCDDE {end:.12f}"]
    else:
        lines.append("JiTCDDE not installed (pip install -e '.[crosscheck]')")
    print("\n".join(lines))
    args.out.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
