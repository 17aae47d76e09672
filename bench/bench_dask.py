"""Benchmark of the Dask backend (make bench): its overhead over local multiprocessing.

Everything through the CLI on this 2-core machine, the clusters on 127.0.0.1 and started
before the timing (as on a cluster), each warmed up by one untimed run (its workers load
the compiled kernels once):

1. A 401 x 401 chart (2018 fig. 3, A = 0.6), -j 2 against a scheduler with two
   ``--no-nanny`` workers, and against --scheduler local:2, whose LocalCluster is
   started by the run and counted in its time. Target: ratio under 1.5.
2. Default workers, each under a nanny (``dask worker ADDR --nworkers 2 --nthreads 1``,
   as a user or dask-jobqueue starts them), against -j 2 on the 301 x 301 chart of 2018
   fig. 3 (six panels) and on the fig. 5 hopf run (the one most sensitive to the
   nanny's allocator setting, see balancecli/runner.py). Paired runs, alternating which
   goes first, the ratio taken pair by pair (the machine is shared: its speed drifts
   between pairs more than within one); min and median. Target (issue 22): at most
   1.15. The HDF5 files of the two must hold identical datasets and attributes.
"""

from __future__ import annotations

import argparse
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from tests.helpers import assert_same_h5  # noqa: E402

CONFIGS = ROOT / "configs" / "zhang2018"
QUIET = ["--no-plot", "-q"]
CHART = ["chart", str(CONFIGS / "fig3.yaml"), "--set", "chart.panels=null", "--set",
         "parameters.A=0.6", "--set", "chart.x.num=401", "--set", "chart.y.num=401", *QUIET]
NANNY_JOBS = {
    "301 x 301 chart, 2018 fig. 3": ["chart", str(CONFIGS / "fig3.yaml"), "--set",
                                     "chart.x.num=301", "--set", "chart.y.num=301", *QUIET],
    "hopf, 2018 fig. 5": ["hopf", str(CONFIGS / "fig5.yaml"), *QUIET],
}
TARGET_NANNY = 1.15


def wall(args, cwd) -> float:
    """Seconds of one CLI run."""
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "balancecli.cli", *args], check=True, cwd=cwd)
    return time.perf_counter() - t0


@contextmanager
def cluster(nanny: bool) -> Iterator[str]:
    """A scheduler and two single-threaded workers on 127.0.0.1, started by hand as a
    user would: one ``dask worker --nworkers 2`` (two nannies, each with its worker
    process) or two ``dask worker --no-nanny``; their HTTP servers too on 127.0.0.1 (by
    default on 0.0.0.0, dashboard or not). Yields the scheduler's address; every process
    is stopped on exit."""
    from distributed import Client

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    dask = Path(sys.executable).with_name("dask")
    address = f"tcp://127.0.0.1:{port}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    loopback = ["--host", "127.0.0.1", "--no-dashboard", "--dashboard-address", "127.0.0.1:0"]
    worker = [str(dask), "worker", address, "--nthreads", "1", *loopback]
    procs = [subprocess.Popen([str(dask), "scheduler", "--port", str(port), *loopback],
                              **quiet)]
    try:
        if nanny:
            procs.append(subprocess.Popen([*worker, "--nworkers", "2"], **quiet))
        else:
            procs += [subprocess.Popen([*worker, "--no-nanny"], **quiet) for _ in range(2)]
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        yield address
    finally:
        for p in reversed(procs):  # workers first: a nanny stops its worker process
            p.terminate()
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def paired(job: list[str], address: str, repeats: int, tmp: str) -> list[float]:
    """Ratios nanny workers / -j 2 of ``repeats`` pairs of runs, the order alternating;
    the files of the last pair are checked to be identical."""
    ratios = []
    for i in range(repeats):
        local = ["-o", "local.h5", "-j", "2"]
        remote = ["-o", "nanny.h5", "--scheduler", address]
        if i % 2:
            t_remote, t_local = wall([*job, *remote], tmp), wall([*job, *local], tmp)
        else:
            t_local, t_remote = wall([*job, *local], tmp), wall([*job, *remote], tmp)
        ratios.append(t_remote / t_local)
    assert_same_h5(Path(tmp, "local.h5"), Path(tmp, "nanny.h5"))
    return ratios


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results-dask.txt")
    ap.add_argument("--repeats", type=int, default=5, help="paired runs per nanny job")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        with cluster(nanny=False) as address:
            wall([*CHART, "-o", "d.h5", "--scheduler", address], tmp)  # warm-up
            local = min(wall([*CHART, "-o", "l.h5", "-j", "2"], tmp) for _ in range(2))
            dask = min(wall([*CHART, "-o", "d.h5", "--scheduler", address], tmp)
                       for _ in range(2))
        fresh = min(wall([*CHART, "-o", "f.h5", "--scheduler", "local:2"], tmp)
                    for _ in range(2))
        nanny = {}
        with cluster(nanny=True) as address:
            for name, job in NANNY_JOBS.items():
                wall([*job, "-o", "w.h5", "--scheduler", address], tmp)  # warm-up
                nanny[name] = paired(job, address, args.repeats, tmp)
    lines = ["balance Dask backend benchmark",
             "401 x 401 chart (2018 fig. 3, A = 0.6), best of 2:",
             f"local -j 2:                                     {local:7.2f} s",
             f"Dask, running scheduler + 2 --no-nanny workers: {dask:7.2f} s",
             f"ratio Dask / local:                             {dask / local:7.2f} "
             f"(target < 1.5)",
             f"Dask --scheduler local:2 (cluster start-up counted): {fresh:7.2f} s, "
             f"ratio {fresh / local:.2f}",
             f"Two default (nanny) workers / -j 2, {args.repeats} paired runs each, "
             f"files identical (target: at most {TARGET_NANNY}):"]
    lines += [f"  {name}: ratio min {min(r):.3f}, median {statistics.median(r):.3f} "
              f"(each: {' '.join(f'{x:.2f}' for x in r)})" for name, r in nanny.items()]
    print("\n".join(lines))
    args.out.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
