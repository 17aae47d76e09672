"""Benchmark of the Dask backend (make bench): its overhead over local multiprocessing.

A 401 x 401 chart (2018 fig. 3, A = 0.6) through the CLI, -j 2 against a running
scheduler with two single-threaded workers on 127.0.0.1 (as on a cluster, started
before the timing), on this 2-core machine; and against --scheduler local:2, whose
LocalCluster is started by the run and counted in its time. Target: ratio under 1.5.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FIG3 = ROOT / "configs" / "zhang2018" / "fig3.yaml"
CHART = ["--set", "chart.panels=null", "--set", "parameters.A=0.6", "--set", "chart.x.num=401",
         "--set", "chart.y.num=401", "--no-plot", "-q"]


def wall(args, cwd) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "balancecli.cli", "chart", str(FIG3), *args],
                   check=True, cwd=cwd)
    return time.perf_counter() - t0


def start_cluster():
    """A scheduler and two workers started by hand, as a user would."""
    import socket

    from distributed import Client

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    dask = Path(sys.executable).with_name("dask")
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    procs = [subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1", "--port",
                               str(port), "--no-dashboard"], **quiet)]
    address = f"tcp://127.0.0.1:{port}"
    procs += [subprocess.Popen([str(dask), "worker", address, "--nthreads", "1", "--no-nanny",
                                "--host", "127.0.0.1", "--no-dashboard"], **quiet)
              for _ in range(2)]
    client = Client(address, timeout="30s")
    client.wait_for_workers(2, timeout=60)
    client.close()
    return address, procs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results-dask.txt")
    args = ap.parse_args()
    address, procs = start_cluster()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            local = min(wall(["-o", "l.h5", "-j", "2", *CHART], tmp) for _ in range(2))
            dask = min(wall(["-o", "d.h5", "--scheduler", address, *CHART], tmp)
                       for _ in range(2))
            fresh = min(wall(["-o", "f.h5", "--scheduler", "local:2", *CHART], tmp)
                        for _ in range(2))
    finally:
        for p in procs:
            p.terminate()
    lines = ["balance Dask backend benchmark (401 x 401 chart)",
             f"local -j 2:                                  {local:7.2f} s",
             f"Dask, running scheduler + 2 workers:         {dask:7.2f} s",
             f"ratio Dask / local:                          {dask / local:7.2f} (target < 1.5)",
             f"Dask --scheduler local:2 (cluster start-up counted): {fresh:7.2f} s, "
             f"ratio {fresh / local:.2f}"]
    print("\n".join(lines))
    args.out.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
