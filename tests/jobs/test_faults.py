"""Fault injection (docs/reliability.md): kills, a full disk, concurrent runs, damaged state.

Every test ends by comparing the final file with an uninterrupted run of the same config
(bit for bit, timestamps aside) where the fault left something to finish.
"""

from __future__ import annotations

import errno
import os
import random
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

from ..conftest import CONFIGS
from ..helpers import assert_same_h5
from .test_runner import RESUME_CHART, _default_sigint, _start, _wait_for_tasks, balance_process


def cli(*args):
    return CliRunner().invoke(main, [str(a) for a in args], prog_name="balance")


def ok(*args) -> str:
    result = cli(*args)
    assert result.exit_code == 0, result.output
    return result.output


def one_error_line(result, code: int) -> str:
    text = result.output if hasattr(result, "output") else result
    assert "Traceback" not in text, text
    lines = text.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error: "), text
    if hasattr(result, "exit_code"):
        assert result.exit_code == code, text
    return lines[0]


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> tuple[Path, Path]:
    """The config of the fault tests and its uninterrupted result."""
    d = tmp_path_factory.mktemp("reference")
    cfg = d / "resume.yaml"
    cfg.write_text(RESUME_CHART)
    out = d / "reference.h5"
    ok("chart", cfg, "-o", out, "-j", "2", "--no-plot", "-q")
    return cfg, out


def _interrupt_after(monkeypatch, n: int) -> None:
    """Make the chart's solve raise Ctrl-C on its call number ``n + 1``."""
    from balancecli.jobs import chart

    real, calls = chart.solve, []

    def solve(spec, task):
        calls.append(task)
        if len(calls) > n:
            raise KeyboardInterrupt
        return real(spec, task)
    monkeypatch.setattr(chart, "solve", solve)


def _partial_run(tmp_path, monkeypatch, cfg, n: int = 3) -> tuple[Path, Path]:
    out = tmp_path / "out.h5"
    with monkeypatch.context() as m:
        _interrupt_after(m, n)
        result = cli("chart", cfg, "-o", out, "-j", "1", "--no-plot", "-q")
    assert result.exit_code == 130, result.output
    partial = tmp_path / "out.h5.partial"
    assert len(list(partial.glob("task-*.npz"))) == n
    return out, partial


# -- concurrent runs ------------------------------------------------------------------

def test_a_second_run_on_the_same_output_is_refused(tmp_path, reference):
    cfg, ref = reference
    out = tmp_path / "out.h5"
    first = _start(cfg, out)
    _wait_for_tasks(tmp_path / "out.h5.partial", 1, first)
    line = one_error_line(cli("chart", cfg, "-o", out, "--no-plot"), 2)
    assert line == (f"Error: {out} is being written by another balance run (pid {first.pid}); "
                    "wait for it to finish, or choose another output with -o")
    assert first.wait(timeout=300) == 0
    assert_same_h5(ref, out)
    assert not (tmp_path / "out.h5.lock").exists()


def test_the_lock_of_a_dead_run_is_taken_over(tmp_path, reference):
    cfg, ref = reference
    out = tmp_path / "out.h5"
    (tmp_path / "out.h5.lock").write_text("999999\n")  # left by a run killed with -9
    ok("chart", cfg, "-o", out, "-j", "2", "--no-plot", "-q")
    assert_same_h5(ref, out)


# -- damaged state --------------------------------------------------------------------

def test_a_damaged_checkpoint_is_recomputed_with_a_note(tmp_path, monkeypatch, reference):
    cfg, ref = reference
    out, partial = _partial_run(tmp_path, monkeypatch, cfg)
    victim = sorted(partial.glob("task-*.npz"))[1]
    victim.write_bytes(victim.read_bytes()[:100])  # a copy cut short
    text = ok("chart", cfg, "-o", out, "-j", "2", "--no-plot")
    assert f"note: discarded 1 damaged checkpoint file in {partial}; computing it again" in text
    assert "(2 tasks resumed)" in text
    assert_same_h5(ref, out)


def test_a_damaged_fingerprint_starts_afresh(tmp_path, monkeypatch, reference):
    cfg, ref = reference
    out, partial = _partial_run(tmp_path, monkeypatch, cfg)
    (partial / "fingerprint").write_bytes(b"\xff\xfe\x00")
    text = ok("chart", cfg, "-o", out, "-j", "2", "--no-plot")
    assert "resumed" not in text
    assert_same_h5(ref, out)


def test_a_partial_that_is_a_file_is_replaced(tmp_path, reference):
    cfg, ref = reference
    out = tmp_path / "out.h5"
    (tmp_path / "out.h5.partial").write_text("not a directory")
    text = ok("chart", cfg, "-o", out, "-j", "2", "--no-plot")
    assert f"note: removed {tmp_path / 'out.h5.partial'}, which was not a checkpoint" in text
    assert_same_h5(ref, out)


def test_stale_temporary_files_are_removed(tmp_path, small_config):
    out = tmp_path / "out.h5"
    stale = [tmp_path / ".out.h5.abc123.tmp", tmp_path / ".out.png.tmp.png"]
    for p in stale:
        p.write_bytes(b"half a file")
    keep = tmp_path / ".other.h5.abc123.tmp"  # another output's: not ours to remove
    keep.write_bytes(b"x")
    text = ok("chart", small_config, "-o", out)
    assert "note: removed 2 temporary files of an interrupted write" in text
    assert not any(p.exists() for p in stale) and keep.exists()


def test_a_missing_figure_is_only_redrawn(tmp_path, small_config, monkeypatch):
    import balancecli.jobs

    out = tmp_path / "out.h5"
    ok("chart", small_config, "-o", out)
    png = out.with_suffix(".png")
    png.unlink()  # as a kill while drawing leaves it
    stamp = out.stat().st_mtime_ns

    def refuse(*args, **kwargs):
        raise AssertionError("recomputed a complete result")
    monkeypatch.setattr(balancecli.jobs, "run", refuse)
    text = ok("chart", small_config, "-o", out)
    assert text.strip() == f"{out} is complete; wrote {png} only (--no-resume recomputes)"
    assert png.stat().st_size > 10_000 and out.stat().st_mtime_ns == stamp
    monkeypatch.undo()
    text = ok("chart", small_config, "-o", out, "--set", "chart.x.num=21")  # another spec
    assert "is complete" not in text


def test_plot_of_a_file_with_a_missing_variable(tmp_path, small_config):
    import h5py

    out = tmp_path / "out.h5"
    ok("chart", small_config, "-o", out, "--no-plot")
    with h5py.File(out, "a") as fh:
        del fh["spectral_abscissa"]
    before = out.read_bytes()
    line = one_error_line(cli("plot", out, "-o", tmp_path / "x.png"), 2)
    assert line.startswith(f"Error: RESULT.h5: {out} lacks 'spectral_abscissa', which a chart "
                           f"figure needs")
    assert out.read_bytes() == before and not (tmp_path / "x.png").exists()


# -- a full disk ----------------------------------------------------------------------

def _enospc(*args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


def test_disk_full_while_checkpointing_keeps_the_checkpoints(tmp_path, monkeypatch, reference):
    cfg, ref = reference
    out = tmp_path / "out.h5"
    real, calls = np.savez, []

    def savez(*args, **kwargs):
        calls.append(1)
        if len(calls) > 4:  # the fingerprint is no .npz: four tasks fit
            _enospc()
        return real(*args, **kwargs)
    with monkeypatch.context() as m:
        m.setattr(np, "savez", savez)
        result = cli("chart", cfg, "-o", out, "-j", "1", "--no-plot")
    line = one_error_line(result, 1)
    partial = tmp_path / "out.h5.partial"
    assert line == (f"Error: No space left on device while checkpointing in {partial}; the 4 "
                    f"finished tasks are kept")
    assert not out.exists() and not list(partial.glob("*.tmp"))
    assert "(4 tasks resumed)" in ok("chart", cfg, "-o", out, "-j", "2", "--no-plot")
    assert_same_h5(ref, out)


def test_disk_full_during_the_final_write_keeps_the_checkpoints(tmp_path, monkeypatch,
                                                                reference):
    from balancecli import h5io

    cfg, ref = reference
    out = tmp_path / "out.h5"
    with monkeypatch.context() as m:
        m.setattr(h5io, "write_dimension", _enospc)
        result = cli("chart", cfg, "-o", out, "-j", "2", "--no-plot")
    partial = tmp_path / "out.h5.partial"
    assert one_error_line(result, 1) == (f"Error: No space left on device while writing {out}; "
                                         f"the finished tasks are kept in {partial}")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.h5.partial"]
    assert "(20 tasks resumed)" in ok("chart", cfg, "-o", out, "-j", "2", "--no-plot")
    assert_same_h5(ref, out)


@pytest.fixture
def small_disk(tmp_path):
    """A 1 MiB tmpfs (needs root; skipped elsewhere)."""
    mnt = tmp_path / "disk"
    mnt.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(mnt)],
                          capture_output=True)
    if done.returncode != 0:
        pytest.skip("cannot mount a small tmpfs here (needs root)")
    yield mnt
    subprocess.run(["umount", "-l", str(mnt)], check=False)


@pytest.mark.slow
def test_a_real_small_disk(small_disk, tmp_path, reference):
    """A real full disk: the run stops with one line (the estimate or the write says the
    disk is too small), nothing half-written remains; moved to a disk with room, the
    same run completes."""
    cfg, ref = reference
    out = small_disk / "out.h5"
    result = cli("chart", cfg, "-o", out, "-j", "2", "--no-plot")
    line = one_error_line(result, result.exit_code)
    assert result.exit_code in (1, 2)
    assert "disk" in line or "space" in line, line
    assert not out.exists() and not list(small_disk.glob(".out.h5.*"))
    ok("chart", cfg, "-o", tmp_path / "roomy.h5", "-j", "2", "--no-plot", "-q")
    assert_same_h5(ref, tmp_path / "roomy.h5")


# -- estimates and bounds -------------------------------------------------------------

def test_a_run_that_would_not_fit_in_memory_is_refused(tmp_path, monkeypatch, reference):
    cfg, _ = reference
    monkeypatch.setattr(runner, "available_memory", lambda: 1000)
    line = one_error_line(cli("chart", cfg, "-o", tmp_path / "o.h5", "-j", "1", "--no-plot"), 2)
    assert line.startswith("Error: this run needs about ") and "1000 B are available" in line
    assert "estimate: 19 of 20 tasks to compute" in line


def test_the_estimate_extrapolates_one_task():
    first = {"x": np.zeros(1000), "n": np.zeros(1000, dtype=np.int8)}  # 9000 bytes
    est = runner.estimate(first, 0.5, 10_000, tasks=100, pending=99, workers=2, copies=3)
    assert (est.seconds, est.disk, est.memory) == (0.5 * 99 / 2, 9000 * (99 + 100),
                                                   10_000 * 2 + 3 * 9000 * 100)
    assert runner.estimate(first, 0.5, 0, 100, 99, 2, 0).memory == 2 * 9000


def test_the_api_goes_through_the_same_checks():
    import balancecli
    from balancecli.config import ConfigError

    base = dict(J=60.0, mgl=600.0, k_t=0.0, Kp=1200.0, Kd=200.0, Ka=0.0, alpha=15.0, tau=0.2)
    with pytest.raises(ConfigError, match=r"single-link: Ka: needs \|Ka/J\| < 1"):
        balancecli.model(**{**base, "Ka": 72.0}).simulate(phi0=0.01, t_end=1.0)
    with pytest.raises(ConfigError, match="single-link: J: must be positive"):
        balancecli.model(**{**base, "J": np.array([60.0, -1.0])})
    with pytest.raises(ConfigError, match="single-link: tau: must be a finite number"):
        balancecli.model(**{**base, "tau": np.nan})
    with pytest.raises(ConfigError, match="alpha"):
        balancecli.simulate(**{**base, "alpha": 0.0}, phi0=0.01, t_end=1.0)
    # the linear verdicts keep flagging |A| >= 1 rather than refusing it
    assert int(balancecli.status(a=2.15, P=20, D=3, A=1.2, tau=0.2)) == 4


# -- kills ----------------------------------------------------------------------------

def _kill_during_final_write(cfg: Path, out: Path) -> subprocess.Popen:
    """A run that kills itself (-9) once the whole file is written under its temporary
    name, just before the rename: the worst moment of the final write."""
    code = (
        "import os, signal\n"
        "real = os.replace\n"
        "def replace(src, dst):\n"
        "    if str(dst).endswith('.h5'):\n"
        "        os.kill(os.getpid(), signal.SIGKILL)\n"
        "    real(src, dst)\n"
        "os.replace = replace\n"
        "from balancecli.cli import main\n"
        f"main(['chart', {str(cfg)!r}, '-o', {str(out)!r}, '-j', '2', '--no-plot', '-q'])\n")
    return subprocess.Popen([sys.executable, "-c", code], stderr=subprocess.PIPE,
                            preexec_fn=_default_sigint)


def test_a_kill_during_the_final_write(tmp_path, reference):
    cfg, ref = reference
    out = tmp_path / "out.h5"
    proc = _kill_during_final_write(cfg, out)
    assert proc.wait(timeout=300) == -signal.SIGKILL
    assert not out.exists()
    assert len(list(tmp_path.glob(".out.h5.*.tmp"))) == 1  # the whole file, never renamed
    text = ok("chart", cfg, "-o", out, "-j", "2", "--no-plot")
    assert "note: removed 1 temporary file of an interrupted write" in text
    assert "(20 tasks resumed)" in text
    assert not list(tmp_path.glob(".out.h5.*"))
    assert_same_h5(ref, out)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(8))
def test_kill_at_a_random_time(tmp_path, reference, seed):
    cfg, ref = reference
    out = tmp_path / "out.h5"
    proc = _start(cfg, out)
    time.sleep(random.Random(seed).uniform(0.3, 6.0))
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    if not out.exists():
        ok("chart", cfg, "-o", out, "-j", "2", "--no-plot", "-q")
    assert_same_h5(ref, out)
    assert not list(tmp_path.glob(".out.h5.*")) and not (tmp_path / "out.h5.partial").exists()


def test_ctrl_c_with_two_workers_is_quiet(tmp_path, reference):
    """Ctrl-C at a terminal reaches every process of the group, workers included."""
    cfg, _ = reference
    out = tmp_path / "out.h5"
    proc = balance_process("chart", cfg, "-o", out, "-j", "2", "--no-plot", "-q",
                           stderr=subprocess.PIPE, text=True, start_new_session=True)
    _wait_for_tasks(tmp_path / "out.h5.partial", 2, proc)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    line = one_error_line(err, 130)
    assert line.startswith("Error: interrupted: ") and "ForkPoolWorker" not in err


def test_workers_die_with_a_killed_run(tmp_path):
    """kill -9 of a run leaves no orphaned worker computing on (Linux): each basin task
    here takes tens of seconds, so a worker that outlived its run would be seen."""
    if not Path("/proc/self/task").exists():
        pytest.skip("needs /proc")
    cfg = CONFIGS / "zhang2018" / "basin-tau-A.yaml"
    proc = balance_process("basin", cfg, "-o", tmp_path / "out.h5", "-j", "2", "--no-plot",
                           "-q", "--set", "basin.horizon=1200", "--set", "basin.x.num=40",
                           "--set", "basin.y.num=40")  # four long tasks: no calibration, both busy
    children: list[str] = []
    t0 = time.time()
    while len(children) < 2:
        assert proc.poll() is None and time.time() - t0 < 60
        time.sleep(0.2)
        children = Path(f"/proc/{proc.pid}/task/{proc.pid}/children").read_text().split()
    time.sleep(2.0)  # both workers inside their first task
    proc.send_signal(signal.SIGKILL)
    proc.wait()

    def alive(pid):
        try:
            return "zombie" not in Path(f"/proc/{pid}/status").read_text().lower()
        except FileNotFoundError:
            return False
    t0 = time.time()
    while any(alive(c) for c in children):
        assert time.time() - t0 < 5, "workers outlived the run"
        time.sleep(0.1)


def test_a_run_of_few_tasks_is_estimated_from_its_first(tmp_path, monkeypatch):
    """Six branch tasks on two workers: no calibration, but the first finished task gives
    the estimate, which refuses a run that would not fit."""
    monkeypatch.setattr(runner, "available_memory", lambda: 1000)
    cfg = CONFIGS / "zhang2018" / "fig5.yaml"
    result = cli("hopf", cfg, "-o", tmp_path / "o.h5", "-j", "2", "--no-plot", "--set",
                 "hopf.branches.numerical.points=8", "--set", "hopf.branches.num=21")
    line = one_error_line(result, 2)
    assert line.startswith("Error: this run needs about ") and "of 6 tasks" in line
    assert len(list((tmp_path / "o.h5.partial").glob("task-*.npz"))) >= 1
