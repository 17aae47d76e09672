"""Benchmark of `balance simulate` (make bench), JiTCDDE measured in the same run.

Targets (issue 4): one trajectory of 60 s at h = 1 ms in under 0.1 s; a batch of
10,000 trajectories of 10 s (saturated model, h = tau/200) in under 20 s on 2 cores;
at equal accuracy (phi(5 s) within 1e-9 of a refined reference) faster than JiTCDDE
per trajectory, its compile time excluded, and much faster for batches.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from balancecli import models
from balancecli.numerics.integration import integrate

ROOT = Path(__file__).resolve().parents[1]
SAT = dict(g=10.0, k=471 / 60, b=0.0, P=20.0, D=200 / 60, A=0.6, tau=0.2, sat=4.0)
"""The saturated model at 2018 point M, A = 0.6, per J (the JiTCDDE right-hand side)."""
MODEL = models.get("single-link")
PHYSICAL = dict(J=60.0, mgl=600.0, k_t=471.0, b_t=0.0, Kp=1200.0, Kd=200.0, Ka=36.0,
                tau=0.2, alpha=15.0)
"""The same point in the single-link model's parameters."""


def simulate(**kw):
    return integrate.simulate(MODEL, PHYSICAL, **kw)


def jitcdde_solver():
    """A compiled JiTCDDE integrator of the saturated model (None if not installed)."""
    try:
        import jitcdde
        from symengine import sin, tanh
    except ImportError:
        return None, None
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
            solver.compile_C(simplify=False, do_cse=False, verbose=False)
            return solver, time.perf_counter() - t0
        finally:
            os.chdir(here)


def jitcdde_run(solver, tol, t_end, phi0=0.05):
    solver.purge_past()
    solver.constant_past([phi0, 0.0], time=0.0)
    solver.set_integration_parameters(atol=tol, rtol=tol, first_step=1e-6, max_step=0.01,
                                      min_step=1e-14)
    t0 = time.perf_counter()
    end = solver.integrate(t_end)[0]
    return end, time.perf_counter() - t0


def numpy_path(fn):
    """Run ``fn`` on the numpy path (the kernels switched off), as before issue 14."""
    from balancecli.numerics.engines import kernels

    with kernels.numpy_path():
        return fn()


def plain_numpy_rk4(phi0, t_end, N):
    """The baseline of issue 14: the same stage-aligned RK4, a plain numpy loop
    vectorised over the batch (ring of stage values, no model layer), at point M."""
    g, k, P, D, A, tau, s = 10.0, 471 / 60, 20.0, 200 / 60, 0.6, 0.2, 4.0
    h = tau / N
    B = phi0.size
    ring = np.zeros((N, 4, 3, B))
    phi, dphi = phi0.copy(), np.zeros(B)
    nodes = (0.0, 0.5, 0.5, 1.0)
    for n in range(int(round(t_end / h))):
        slot = n % N
        kv = ka = 0.0
        sv = np.zeros(B)
        sa = np.zeros(B)
        for i, c in enumerate(nodes):
            if n < N:
                pd, dd, ad = phi0, 0.0, 0.0
            else:
                pd, dd, ad = ring[slot, i]
            u = np.tanh(s * (P * pd + D * dd + A * ad)) / s
            sp, sd = (phi, dphi) if i == 0 else (phi + c * h * kv, dphi + c * h * ka)
            kv, ka = sd, g * np.sin(sp) - k * sp - u
            ring[slot, i, 0], ring[slot, i, 1], ring[slot, i, 2] = sp, sd, ka
            w = 1.0 if i in (0, 3) else 2.0
            sv += w * kv
            sa += w * ka
        phi, dphi = phi + h / 6 * sv, dphi + h / 6 * sa
    return phi


def compile_times() -> tuple[float, float]:
    """Seconds of a first simulation in a fresh process with an empty kernel cache, and
    with the cache filled (the kernel loaded, not compiled)."""
    code = ("import time; t0 = time.perf_counter(); from balancecli import models; "
            "from balancecli.numerics import integrate; integrate.simulate("
            "models.get('single-link'), dict(J=60.0, mgl=600.0, k_t=471.0, Kp=1200.0, "
            "Kd=200.0, Ka=36.0, tau=0.2, alpha=15.0), t_end=0.5, phi0=0.01); "
            "print(time.perf_counter() - t0)")
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        run = [sys.executable, "-c", code]
        cold = float(subprocess.run(run, env=env, capture_output=True, text=True,
                                    check=True).stdout)
        warm = float(subprocess.run(run, env=env, capture_output=True, text=True,
                                    check=True).stdout)
    return cold, warm


def best_time(fn, repeat=3):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return out, min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results-simulate.txt")
    ap.add_argument("--batch", type=int, default=10000)
    args = ap.parse_args()
    lines = ["balance simulate benchmark (saturated model, A = 0.6, tau = 0.2 s)"]
    one, t_one = best_time(lambda: simulate(t_end=60.0, phi0=0.05,
                                                steps_per_delay=200))
    lines.append(f"one trajectory of 60 s at h = 1 ms: {t_one:7.3f} s (target < 0.1 s)")

    # Equal accuracy at phi(5 s): reference from a refined run of ours (checked against
    # DOP853 and JiTCDDE in the tests).
    ref = simulate(t_end=5.0, phi0=0.05, steps_per_delay=800).phi[-1]
    for n in (10, 12, 14, 16, 18, 20, 25, 40, 50, 100, 200):
        ours = simulate(t_end=5.0, phi0=0.05, steps_per_delay=n)
        if abs(ours.phi[-1] - ref) < 1e-9:
            break
    _, t_ours5 = best_time(lambda: simulate(t_end=5.0, phi0=0.05,
                                                steps_per_delay=n))
    lines.append(f"phi(5 s) within 1e-9: ours with h = tau/{n}: {t_ours5 * 1e3:7.2f} ms "
                 f"(error {abs(ours.phi[-1] - ref):.1e})")
    solver, t_compile = jitcdde_solver()
    if solver is not None:
        for tol in (1e-8, 1e-9, 1e-10, 1e-11, 1e-12):
            end, t_j = jitcdde_run(solver, tol, 5.0)
            if abs(end - ref) < 1e-9:
                break
        t_j = min(jitcdde_run(solver, tol, 5.0)[1] for _ in range(3))
        lines.append(f"phi(5 s) within 1e-9: JiTCDDE at tol {tol:g}: {t_j * 1e3:7.2f} ms "
                     f"(error {abs(end - ref):.1e}; C compile {t_compile:.1f} s excluded); "
                     f"JiTCDDE / ours = {t_j / t_ours5:.2f}")
        _, t_j60 = jitcdde_run(solver, 1e-10, 60.0)
        lines.append(f"JiTCDDE, 60 s at tol 1e-10: {t_j60:.3f} s; ours (h = 1 ms) / JiTCDDE = "
                     f"{t_one / t_j60:.1f}")
    else:
        lines.append("JiTCDDE not installed (pip install -e '.[crosscheck]')")

    with tempfile.TemporaryDirectory() as tmp:
        cfg = Path(tmp) / "batch.yaml"
        phi0 = ", ".join(f"{x:.6f}" for x in np.linspace(0.001, 0.05, args.batch))
        cfg.write_text("preset: zhang2018\nparameters: {Kp: 1200.0, Kd: 200.0, Ka: 36.0, "
                       "alpha: 15.0, tau: 0.2}\nsimulate: {t_end: 10.0, steps_per_delay: 200, "
                       f"every: 100, phi0: [{phi0}]}}\n")
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "balancecli.cli", "simulate", str(cfg), "-o",
                        str(Path(tmp) / "b.h5"), "-j", "2", "--no-plot", "-q"], check=True)
        t_batch = time.perf_counter() - t0
    per = t_batch / args.batch
    lines.append(f"batch of {args.batch} trajectories of 10 s, h = tau/200, CLI -j 2: "
                 f"{t_batch:6.1f} s (target < 20 s) = {per * 1e3:.2f} ms per trajectory")
    if solver is not None:
        _, t_j10 = jitcdde_run(solver, 1e-10, 10.0)
        lines.append(f"JiTCDDE, one 10 s trajectory at tol 1e-10: {t_j10 * 1e3:.1f} ms; "
                     f"JiTCDDE / ours per trajectory in the batch = {t_j10 / per:.1f}")
    lines += kernel_section(solver)
    print("\n".join(lines))
    args.out.write_text("\n".join(lines) + "\n")


def kernel_section(solver) -> list[str]:
    """Issue 14's simulation targets, as ratios measured here: the compiled kernel
    against today's numpy path and the plain numpy loop, and against JiTCDDE."""
    out = ["-- compiled kernels (issue 14) --"]
    B, N, t_end = 2000, 200, 10.0
    phi0 = np.linspace(0.001, 0.05, B)
    steps = B * t_end / (0.2 / N)
    simulate(t_end=0.5, phi0=phi0[:4], steps_per_delay=N)  # compile (or load) first
    run = lambda: simulate(t_end=t_end, phi0=phi0, steps_per_delay=N, every=100)  # noqa: E731
    a, t_kernel = best_time(run, 2)
    b, t_numpy = best_time(lambda: numpy_path(run), 1)
    c, t_plain = best_time(lambda: plain_numpy_rk4(phi0, t_end, N), 1)
    diff = np.nanmax(np.abs(a.phi[-1] - b.phi[-1]))
    out.append(f"batch {B} x {t_end:g} s, h = tau/{N}, one process: kernel {t_kernel:6.2f} s "
               f"({t_kernel / steps * 1e9:.0f} ns per trajectory-step); today's simulate "
               f"(numpy path) {t_numpy:6.2f} s: {t_numpy / t_kernel:.1f}x (target >= 5); "
               f"plain numpy loop {t_plain:6.2f} s: {t_plain / t_kernel:.1f}x (target >= 8)")
    out.append(f"  kernel vs numpy path, phi at 10 s: max |diff| {diff:.1e} rad; plain loop vs "
               f"kernel: {np.nanmax(np.abs(c - a.phi[-1])):.1e} rad")
    ref = simulate(t_end=10.0, phi0=0.05, steps_per_delay=800).phi[-1]
    for n in (10, 12, 14, 16, 20, 25, 40, 50, 100, 200):
        one = simulate(t_end=10.0, phi0=0.05, steps_per_delay=n)
        if abs(one.phi[-1] - ref) < 1e-9:
            break
    _, t_one = best_time(lambda: simulate(t_end=10.0, phi0=0.05, steps_per_delay=n), 5)
    line = (f"one 10 s trajectory within 1e-9 of a refined run: kernel h = tau/{n} "
            f"{t_one * 1e3:.2f} ms")
    if solver is not None:
        for tol in (1e-9, 1e-10, 1e-11, 1e-12):
            end, _ = jitcdde_run(solver, tol, 10.0)
            if abs(end - ref) < 1e-9:
                break
        t_j = min(jitcdde_run(solver, tol, 10.0)[1] for _ in range(5))
        line += (f"; JiTCDDE (tol {tol:g}) {t_j * 1e3:.2f} ms: JiTCDDE / kernel = "
                 f"{t_j / t_one:.1f} (target >= 3; compile excluded for both)")
    out.append(line)
    cold, warm = compile_times()
    out.append(f"first simulation in a fresh process: {cold:.2f} s with an empty kernel "
               f"cache (compile), {warm:.2f} s cached")
    return out


if __name__ == "__main__":
    main()
