"""The shared runner: worker count does not change results; interrupted runs resume."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from balancecli import runner
from balancecli.cli import main
from balancecli.config import load_chart
from balancecli.jobs import chart

from ..helpers import assert_same_h5

# Many small tasks (2 rows of 8192 points each) so that a kill lands mid-run.
RESUME_CHART = """\
form: zhang2018
preset: zhang2018
parameters: {A: 0.6}
chart:
  x: {name: P, start: 0.0, stop: 40.0, num: 8192}
  y: {name: D, start: 0.0, stop: 10.0, num: 40}
"""


def invoke(*args):
    result = CliRunner().invoke(main, list(args), prog_name="balance")
    assert result.exit_code == 0, result.output
    return result.output


def test_one_and_two_workers_agree(small_config, tmp_path):
    a, b = tmp_path / "j1.h5", tmp_path / "j2.h5"
    invoke("chart", str(small_config), "-o", str(a), "-j", "1", "--no-plot", "-q")
    invoke("chart", str(small_config), "-o", str(b), "-j", "2", "--no-plot", "-q")
    assert_same_h5(a, b)


def test_serial_executor_matches_pool(small_config, tmp_path):
    """The executor is an interface: the same tasks through two executors agree."""
    _, spec = load_chart(small_config)
    results = {}
    for name, ex in (("serial", runner.SerialExecutor()), ("pool", runner.ProcessExecutor(2))):
        store = runner.CheckpointStore(tmp_path / name, "fp")
        runner.run(chart.solve, spec, chart.tasks(spec), store, ex, progress=False)
        results[name] = {k: store.load(k) for k in store.done()}
    assert results["serial"].keys() == results["pool"].keys()
    for key, arrays in results["serial"].items():
        for var, value in arrays.items():
            assert np.array_equal(value, results["pool"][key][var], equal_nan=True), var


def _default_sigint() -> None:
    """Run in a child before it starts: SIGINT back to its default disposition. A
    non-interactive shell starts a background job (``make test &``), and so every child,
    with SIGINT ignored; a Python started so never sees the Ctrl-C a test sends."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def balance_process(*args: str | Path, **popen) -> subprocess.Popen:
    """``balance ARGS`` in a child process that a test may signal (SIGINT at default)."""
    return subprocess.Popen([sys.executable, "-m", "balancecli.cli", *map(str, args)],
                            preexec_fn=_default_sigint, **popen)


def _start(cfg: Path, out: Path) -> subprocess.Popen:
    return balance_process("chart", cfg, "-o", out, "-j", "1", "--no-plot", "-q",
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_tasks(partial: Path, n: int, proc: subprocess.Popen, timeout: float = 120) -> None:
    t0 = time.time()
    while len(list(partial.glob("task-*.npz"))) < n:
        assert proc.poll() is None, "finished before it could be interrupted"
        assert time.time() - t0 < timeout
        time.sleep(0.05)


def _interrupted(tmp_path: Path, name: str, n_tasks: int, sig) -> tuple:
    """Start a run of RESUME_CHART, send ``sig`` once ``n_tasks`` are checkpointed."""
    cfg = tmp_path / "resume.yaml"
    cfg.write_text(RESUME_CHART)
    out = tmp_path / f"{name}.h5"
    partial = tmp_path / f"{name}.h5.partial"
    proc = _start(cfg, out)
    _wait_for_tasks(partial, n_tasks, proc)
    proc.send_signal(sig)
    return cfg, out, partial, proc


def test_killed_run_resumes_to_identical_file(tmp_path):
    cfg, out, partial, proc = _interrupted(tmp_path, "killed", 3, signal.SIGKILL)
    proc.wait()
    reference = tmp_path / "reference.h5"
    invoke("chart", str(cfg), "-o", str(reference), "-j", "2", "--no-plot", "-q")
    assert not out.exists(), "a half-written output must never appear"
    saved = len(list(partial.glob("task-*.npz")))
    assert 3 <= saved < 20

    text = invoke("chart", str(cfg), "-o", str(out), "-j", "2", "--no-plot")
    assert f"({saved} tasks resumed)" in text
    assert not partial.exists()
    assert_same_h5(reference, out)


def test_ctrl_c_keeps_checkpoint(tmp_path):
    _, out, partial, proc = _interrupted(tmp_path, "int", 2, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert "run the same command again to resume" in err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert len(list(partial.glob("task-*.npz"))) >= 2
    assert not out.exists()


def test_changed_config_discards_checkpoint(tmp_path):
    cfg, out, _, proc = _interrupted(tmp_path, "c", 2, signal.SIGKILL)
    proc.wait()
    result = CliRunner().invoke(main, ["chart", str(cfg), "-o", str(out), "--no-plot",
                                       "--set", "chart.y.num=6"], prog_name="balance")
    assert result.exit_code == 0
    assert "note: the config changed since the interrupted run; started afresh" in result.output
    assert "resumed" not in result.output


def test_checkpoint_store_is_atomic(tmp_path):
    store = runner.CheckpointStore(tmp_path / "s", "fp")
    store.save("a", {"x": np.arange(3)})
    assert store.done() == {"a"}
    assert not list((tmp_path / "s").glob("*.tmp"))
    assert (store.load("a")["x"] == np.arange(3)).all()


def test_the_estimate_is_made_on_a_typical_task(tmp_path):
    """A task that a job marks ``calibrates = False`` (the basin's orbit continuation) is
    not the one timed for the estimate, even first in the queue (a resumed run)."""
    from dataclasses import dataclass

    @dataclass(frozen=True)
    class T:
        key: str
        calibrates: bool = True

    order, seen = [], []

    def solve(spec, task):
        order.append(task.key)
        return {"x": np.zeros(3)}

    tasks = [T("odd", calibrates=False)] + [T(f"t{i}") for i in range(12)]
    store = runner.CheckpointStore(tmp_path / "s", "fp")
    runner.run(solve, None, tasks, store, runner.SerialExecutor(), progress=False,
               on_estimate=seen.append)
    assert order[0] == "t0" and sorted(order) == sorted(t.key for t in tasks)
    assert seen[0].pending == 12


HOPF_BRANCHES = """\
preset: zhang2018
parameters: {Kp: 1200.0, Kd: 200.0, alpha: 15.0}
hopf:
  sweep: {name: Ka, values: [0.0, 36.0]}
  branches: {tau: [0.1, 0.3], amplitude_max: 0.12, numerical: {points: 10}}
"""


@pytest.mark.parametrize("command, module, solve, text, small", [
    ("basin", "basin", "solve", None, 3),
    ("hopf", "hopf", "solve_branch", HOPF_BRANCHES, None),
])
def test_interrupted_job_resumes_without_recomputing(tmp_path, monkeypatch, command, module,
                                                     solve, text, small):
    """Ctrl-C after the first task of a basin map / numerical branches: the rerun computes
    only the rest and writes the same file as an uninterrupted run."""
    import importlib

    from .test_basin import BASIN

    mod = importlib.import_module(f"balancecli.jobs.{module}")
    if small:
        monkeypatch.setattr(mod, "POINTS_PER_TASK", small)
    cfg = tmp_path / "c.yaml"
    cfg.write_text(text or BASIN)
    whole, resumed = tmp_path / "whole.h5", tmp_path / "resumed.h5"
    invoke(command, str(cfg), "-o", str(whole), "-j", "1", "--no-plot", "-q")
    real = getattr(mod, solve)
    calls = []

    def once_then_interrupt(spec, task):
        calls.append(task.key)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(spec, task)

    monkeypatch.setattr(mod, solve, once_then_interrupt)
    first = CliRunner().invoke(main, [command, str(cfg), "-o", str(resumed), "-j", "1",
                                      "--no-plot", "-q"], prog_name="balance")
    assert first.exit_code != 0 and not resumed.exists()
    assert "run the same command again to resume" in first.output
    saved = calls[0]
    calls.clear()
    monkeypatch.setattr(mod, solve, lambda spec, task: (calls.append(task.key),
                                                        real(spec, task))[1])
    invoke(command, str(cfg), "-o", str(resumed), "-j", "1", "--no-plot", "-q")
    assert_same_h5(whole, resumed)
    assert calls and saved not in calls
