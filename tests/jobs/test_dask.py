"""The runner on Dask distributed: a real scheduler and two workers on 127.0.0.1."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from balancecli.cli import main
from balancecli.runner import LOOPBACK_HTTP

from ..helpers import assert_same_h5
from .test_runner import RESUME_CHART

distributed = pytest.importorskip("distributed")
DASK = Path(sys.executable).with_name("dask")
LOOPBACK = ["--host", "127.0.0.1", "--no-dashboard", "--dashboard-address", "127.0.0.1:0"]
"""Every listening socket on 127.0.0.1 (the HTTP server, dashboard or not, included)."""


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class Cluster:
    """A scheduler and worker processes started by hand, as a user would on a cluster."""

    def __init__(self, n_workers: int = 2):
        port = free_port()
        self.address = f"tcp://127.0.0.1:{port}"
        quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
        self.scheduler = subprocess.Popen([str(DASK), "scheduler", "--port", str(port),
                                           *LOOPBACK], **quiet)
        self.workers = [subprocess.Popen([str(DASK), "worker", self.address, "--nthreads", "1",
                                          "--no-nanny", *LOOPBACK], **quiet)
                        for _ in range(n_workers)]
        client = distributed.Client(self.address, timeout="30s")
        client.wait_for_workers(n_workers, timeout=60)
        client.close()

    def close(self) -> None:
        for p in [*self.workers, self.scheduler]:
            p.terminate()
        for p in [*self.workers, self.scheduler]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


@pytest.fixture(scope="module")
def cluster():
    c = Cluster(2)
    yield c
    c.close()


def invoke(*args):
    result = CliRunner().invoke(main, list(args), prog_name="balance")
    assert result.exit_code == 0, result.output
    return result.output


@pytest.fixture(scope="module")
def nanny_cluster():
    """Two default workers, each under a nanny, as ``dask worker`` and dask-jobqueue start
    them (a LocalCluster with processes; the workers are spawned with the nanny's
    ``distributed.nanny.pre-spawn-environ``)."""
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None,
                                  scheduler_kwargs=LOOPBACK_HTTP) as c:
        yield c


def freed_temporaries_faults(dask_worker) -> tuple[bool, bool, int]:
    """In a worker process: whether its environment fixes glibc's trim threshold, whether
    it ran a task, and the page faults of 50 temporaries of 1 MiB, each
    written and freed (mmap'd at a 128 KiB threshold: 256 faults each; reused heap: next
    to none)."""
    import resource

    import numpy as np

    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(50):
        np.ones(2**17)
    return ("MALLOC_TRIM_THRESHOLD_" in os.environ, dask_worker.state.executed_count > 0,
            resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)


def test_chart_on_nanny_workers_equals_local_and_reuses_memory(nanny_cluster, small_config,
                                                              tmp_path):
    """Default (nanny) workers give the file of -j 2, and once a worker has run a task its
    process reuses freed memory as one without the nanny's MALLOC_TRIM_THRESHOLD_ does
    (with it, every temporary above 128 KiB is mmap'd and unmapped again)."""
    local, remote = tmp_path / "local.h5", tmp_path / "nanny.h5"
    invoke("chart", str(small_config), "-o", str(local), "-j", "2", "--no-plot", "-q")
    invoke("chart", str(small_config), "-o", str(remote), "--scheduler",
           nanny_cluster.scheduler_address, "--no-plot", "-q")
    assert_same_h5(local, remote)
    with distributed.Client(nanny_cluster.scheduler_address) as client:
        found = list(client.run(freed_temporaries_faults).values())
    assert all(fixed for fixed, _, _ in found), "the nanny no longer sets it: test nothing"
    ran = [faults for _, ran_task, faults in found if ran_task]
    assert ran and all(faults < 2000 for faults in ran), found


def test_dask_workers_start_when_the_map_is_made(cluster):
    """As a local pool does: the first window is submitted before the first result is
    asked for, so the workers compute while the caller times its calibration task."""
    from balancecli.runner import DaskExecutor

    executor = DaskExecutor(cluster.address)
    try:
        results = executor.map_unordered(abs, [-1, -2, -3])
        assert len(executor._client.futures) == 3
        assert sorted(results) == [1, 2, 3]
    finally:
        executor.close()


def test_chart_on_dask_equals_local(cluster, small_config, tmp_path):
    local, remote = tmp_path / "local.h5", tmp_path / "dask.h5"
    invoke("chart", str(small_config), "-o", str(local), "-j", "2", "--no-plot", "-q")
    invoke("chart", str(small_config), "-o", str(remote), "--scheduler", cluster.address,
           "--no-plot", "-q")
    assert_same_h5(local, remote)


def test_batch_simulation_on_dask_equals_local(cluster, tmp_path):
    cfg = tmp_path / "s.yaml"
    cfg.write_text("preset: zhang2018\nparameters: {Kp: 1200.0, Kd: 200.0, Ka: 36.0, "
                   "alpha: 15.0, tau: 0.21}\nsimulate: {t_end: 3.0, dt: 0.002, every: 5, "
                   "phi0: [0.01, 0.02, 0.04, 0.06], vary: {name: alpha, values: [10, 20]}}\n")
    local, remote = tmp_path / "local.h5", tmp_path / "dask.h5"
    invoke("simulate", str(cfg), "-o", str(local), "-j", "2", "--no-plot", "-q")
    invoke("simulate", str(cfg), "-o", str(remote), "--scheduler", cluster.address,
           "--no-plot", "-q")
    assert_same_h5(local, remote)


def test_killed_worker_loses_nothing(tmp_path):
    cfg = tmp_path / "r.yaml"
    cfg.write_text(RESUME_CHART)
    reference = tmp_path / "reference.h5"
    invoke("chart", str(cfg), "-o", str(reference), "-j", "2", "--no-plot", "-q")
    c = Cluster(2)
    try:
        out = tmp_path / "dask.h5"
        proc = subprocess.Popen([sys.executable, "-m", "balancecli.cli", "chart", str(cfg),
                                 "-o", str(out), "--scheduler", c.address, "--no-plot", "-q"])
        partial = tmp_path / "dask.h5.partial"
        t0 = time.time()
        while len(list(partial.glob("task-*.npz"))) < 3:
            assert proc.poll() is None and time.time() - t0 < 120
            time.sleep(0.05)
        c.workers[0].send_signal(signal.SIGKILL)
        assert proc.wait(timeout=300) == 0
        assert_same_h5(reference, out)
    finally:
        c.close()


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path, monkeypatch):
    """Runs without -o write their default output under ./outputs: here, not in the
    checkout's outputs/ (a refused run left empty folders there)."""
    monkeypatch.chdir(tmp_path)


def test_unreachable_scheduler_is_one_line_and_bounded(small_config):
    port = free_port()  # nothing listens there
    t0 = time.time()
    result = CliRunner().invoke(main, ["chart", str(small_config), "--scheduler",
                                       f"tcp://127.0.0.1:{port}", "--scheduler-timeout", "2",
                                       "-q"], prog_name="balance")
    assert time.time() - t0 < 60  # bounded by the 2 s timeout, not by a TCP retry
    assert result.exit_code == 2
    assert result.output.strip() == (f"Error: --scheduler: cannot reach the Dask scheduler at "
                                     f"tcp://127.0.0.1:{port} within 2 s (OSError)")


def test_runner_section_of_the_config(small_config):
    port = free_port()
    text = (small_config.read_text()
            + f"runner: {{scheduler: 'tcp://127.0.0.1:{port}', timeout: 1}}\n")
    small_config.write_text(text)
    result = CliRunner().invoke(main, ["chart", str(small_config), "-q"], prog_name="balance")
    assert (result.exit_code, result.output.strip()) == (
        2, f"Error: --scheduler: cannot reach the Dask scheduler at tcp://127.0.0.1:{port} "
           "within 1 s (OSError)")
    small_config.write_text(text.replace("timeout: 1", "timout: 1"))
    result = CliRunner().invoke(main, ["chart", str(small_config), "-q"], prog_name="balance")
    assert (result.exit_code, result.output.strip()) == (
        2, "Error: runner.timout: unknown key (valid: scheduler, timeout, jobs); did you mean "
           "'timeout'?")


def test_task_error_names_the_task(cluster, tmp_path):
    """A task that raises on a worker: the error names the task (workers import only
    balancecli, so the failing solve is one of its own, given no spec)."""
    from balancecli import runner
    from balancecli.jobs import hopf
    from balancecli.runner import RangeTask, TaskError

    store = runner.CheckpointStore(tmp_path / "s", "fp")
    with pytest.raises(TaskError, match=r"task RangeTask\(start=3, stop=4\) failed: "
                                        r"AttributeError"):
        runner.run(hopf.solve, None, [RangeTask(3, 4)], store,
                   runner.DaskExecutor(cluster.address), progress=False)


def test_hopf_on_dask_equals_local(cluster, tmp_path):
    cfg = Path(__file__).resolve().parents[2] / "configs" / "zhang2018" / "table2.yaml"
    local, remote = tmp_path / "local.h5", tmp_path / "dask.h5"
    invoke("hopf", str(cfg), "-o", str(local), "-j", "2", "--no-plot", "-q")
    invoke("hopf", str(cfg), "-o", str(remote), "--scheduler", cluster.address, "--no-plot",
           "-q")
    assert_same_h5(local, remote)


def test_basin_on_dask_equals_local(cluster, tmp_path):
    from .test_basin import BASIN

    cfg = tmp_path / "b.yaml"
    cfg.write_text(BASIN)
    local, remote = tmp_path / "local.h5", tmp_path / "dask.h5"
    invoke("basin", str(cfg), "-o", str(local), "-j", "2", "--no-plot", "-q")
    invoke("basin", str(cfg), "-o", str(remote), "--scheduler", cluster.address,
           "--no-plot", "-q")
    assert_same_h5(local, remote)


def test_lost_scheduler_is_one_line_and_resumes(tmp_path):
    """The scheduler killed mid-run: one Error line with the command that resumes, the
    checkpoints kept, and the resumed run (here on the local pool) equal to a whole one."""
    cfg = tmp_path / "r.yaml"
    cfg.write_text(RESUME_CHART)
    reference = tmp_path / "reference.h5"
    invoke("chart", str(cfg), "-o", str(reference), "-j", "2", "--no-plot", "-q")
    c = Cluster(2)
    out = tmp_path / "dask.h5"
    partial = tmp_path / "dask.h5.partial"
    try:
        proc = subprocess.Popen([sys.executable, "-m", "balancecli.cli", "chart", str(cfg),
                                 "-o", str(out), "--scheduler", c.address, "--no-plot", "-q"],
                                stderr=subprocess.PIPE, text=True)
        t0 = time.time()
        while len(list(partial.glob("task-*.npz"))) < 3:
            assert proc.poll() is None and time.time() - t0 < 120
            time.sleep(0.05)
        c.scheduler.send_signal(signal.SIGKILL)
        _, err = proc.communicate(timeout=120)
    finally:
        c.close()
    assert proc.returncode == 1, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert err.startswith(f"Error: lost the Dask scheduler at {c.address}")
    assert f"resume with: balance chart {cfg} -o {out} --scheduler {c.address}" in err
    assert partial.is_dir() and not out.exists()
    invoke("chart", str(cfg), "-o", str(out), "-j", "2", "--no-plot", "-q")
    assert_same_h5(reference, out)


@pytest.mark.parametrize("address, line", [
    ("foo", "Error: --scheduler: must be an address PROTOCOL://HOST:PORT"),
    ("tcp://host", "Error: --scheduler: must be an address PROTOCOL://HOST:PORT"),
    ("local:0", "Error: --scheduler: local:N needs a number of workers from 1 to"),
])
def test_malformed_scheduler_address_fails_at_once(small_config, address, line, monkeypatch):
    """Refused before any connection is tried (no timing: a Client would fail the test)."""
    import distributed

    def no_client(*args, **kwargs):
        raise AssertionError("a malformed address reached the Dask client")
    monkeypatch.setattr(distributed, "Client", no_client)
    result = CliRunner().invoke(main, ["chart", str(small_config), "--scheduler", address,
                                       "-q"], prog_name="balance")
    assert result.exit_code == 2 and result.output.startswith(line)
    assert len(result.output.strip().splitlines()) == 1


def test_a_server_that_is_not_dask_is_one_line(small_config):
    """Something listens and answers, but not as a Dask scheduler."""
    import threading

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()
    port = server.getsockname()[1]

    def answer_garbage():
        conn, _ = server.accept()
        conn.sendall(b"HTTP/1.1 400 Bad Request\r\n\r\n" * 8)
        time.sleep(3)
        conn.close()
    threading.Thread(target=answer_garbage, daemon=True).start()
    t0 = time.time()
    result = CliRunner().invoke(main, ["chart", str(small_config), "--scheduler",
                                       f"tcp://127.0.0.1:{port}", "--scheduler-timeout", "2",
                                       "-q"], prog_name="balance")
    server.close()
    assert time.time() - t0 < 60  # bounded by the 2 s timeout, not by a TCP retry
    assert result.exit_code == 2, result.output
    assert result.output.startswith(f"Error: --scheduler: tcp://127.0.0.1:{port} did not "
                                    f"answer as a Dask scheduler") or \
        result.output.startswith("Error: --scheduler: cannot reach"), result.output
    assert len(result.output.strip().splitlines()) == 1
