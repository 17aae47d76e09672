"""The one job runner: tasks -> executor -> checkpoints, with a progress bar.

The only module that uses process pools (and, later, distributed engines) and tqdm.
An *executor* is anything with ``map_unordered(fn, items)`` yielding ``fn(item)`` in any
order (emcee's "anything with .map" habit); the science never sees which one runs it.
Each finished task is written to a :class:`CheckpointStore` at once (atomically), so a
run killed at any moment loses at most the tasks in flight and resumes from the rest.
"""

from __future__ import annotations

import errno
import fcntl
import glob
import hashlib
import itertools
import json
import logging
import multiprocessing as mp
import os
import shutil
import signal
import sys
import tempfile
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from tqdm import tqdm


class Executor(Protocol):
    """Runs ``fn`` over ``items``, yielding results as they complete."""

    def map_unordered(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> Iterator[Any]: ...

    def close(self) -> None: ...


class SerialExecutor:
    """In-process, in order: the default for ``-j 1`` and for tests."""

    def map_unordered(self, fn, items):
        return map(fn, items)

    def close(self) -> None:
        pass


def _worker_init() -> None:
    """Worker initialiser: one BLAS thread per worker process, and Ctrl-C left to the
    parent (which stops the pool quietly; a worker taking the SIGINT itself prints a
    traceback per process). Each worker is meant to use one core; threaded BLAS in every
    worker oversubscribes the cores (2 workers x 2 threads ran the orbit continuation 3x
    slower than this)."""
    from threadpoolctl import threadpool_limits

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent()
    threadpool_limits(limits=1)


def _die_with_parent() -> None:
    """Linux: a worker gets SIGTERM when the run that started it dies (even by kill -9),
    instead of computing on as an orphan."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes

    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


GLIBC_MMAP_THRESHOLD_MAX = 32 * 2**20
"""The ceiling of glibc's dynamic mmap threshold on 64-bit (DEFAULT_MMAP_THRESHOLD_MAX);
its dynamic trim threshold is twice the mmap threshold."""

_ALLOCATOR_CHECKED = False


def _undo_fixed_malloc_thresholds() -> bool:
    """Once per process: if ``MALLOC_TRIM_THRESHOLD_`` is in the environment (a Dask
    nanny puts it in its worker's, from ``distributed.nanny.pre-spawn-environ``), set
    glibc's mmap and trim thresholds to where its dynamic ones end up (32 and 64 MiB).

    Setting that variable switches glibc's dynamic mmap threshold off, so every
    temporary above 128 KiB is mmap'd and unmapped again (page faults on every touch):
    it made the 2018 fig. 5 hopf run 20 % and a basin map 10 % slower. With these
    thresholds a process keeps up to 64 MiB of freed memory for reuse instead of
    returning it to the system at once; numbers do not change. Returns whether it set
    them (never on other C libraries, or without the variable)."""
    global _ALLOCATOR_CHECKED
    if _ALLOCATOR_CHECKED:
        return False
    _ALLOCATOR_CHECKED = True
    if "MALLOC_TRIM_THRESHOLD_" not in os.environ or not _is_glibc():
        return False
    import ctypes

    m_trim_threshold, m_mmap_threshold = -1, -3  # glibc's <malloc.h>
    libc = ctypes.CDLL(None)
    return (libc.mallopt(m_mmap_threshold, GLIBC_MMAP_THRESHOLD_MAX) == 1
            and libc.mallopt(m_trim_threshold, 2 * GLIBC_MMAP_THRESHOLD_MAX) == 1)


def _is_glibc() -> bool:
    try:
        return os.confstr("CS_GNU_LIBC_VERSION") is not None
    except (ValueError, OSError, AttributeError):  # not a GNU system
        return False


class ProcessExecutor:
    """A local pool of ``jobs`` worker processes, one BLAS thread each.

    The workers are started at the first :meth:`map_unordered`, so that they are forked
    from a parent that has prepared the job (:func:`balancecli.jobs.run`): what it loaded
    (compiled kernels, tables) they inherit instead of loading it again."""

    def __init__(self, jobs: int):
        if jobs < 1:
            raise ValueError(f"jobs must be a positive integer (got {jobs})")
        self.jobs = jobs
        self._pool: Any = None

    def map_unordered(self, fn, items):
        if self._pool is None:
            method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
            self._pool = mp.get_context(method).Pool(self.jobs, initializer=_worker_init)
        return self._pool.imap_unordered(fn, items, chunksize=1)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()


LOOPBACK_HTTP = {"dashboard_address": "127.0.0.1:0"}
"""Scheduler options for a LocalCluster: its HTTP server on a free port of 127.0.0.1."""


class DaskExecutor:
    """Tasks on a Dask distributed cluster (Dask does the scheduling, retries on worker
    loss, and data transfer; this only feeds it a bounded window of futures).

    ``address`` is a scheduler (``tcp://host:8786``) or ``local:N`` for a LocalCluster of
    N single-threaded workers in this process, to try it. Connecting fails after
    ``timeout`` seconds.
    """

    def __init__(self, address: str, timeout: float = 10.0, window: int | None = None):
        from distributed import Client, LocalCluster

        self._cluster = None
        if address.startswith("local:"):
            n = int(address.split(":", 1)[1])
            # Workers in this process (threads, whatever ``processes`` says with this
            # worker class): nothing to start, and they share the kernels it has loaded.
            # The scheduler's HTTP server, which it starts even without a dashboard, on a
            # free port: on 8787 it warns when another Dask holds that port.
            self._cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                         host="127.0.0.1", dashboard_address=None,
                                         scheduler_kwargs=LOOPBACK_HTTP,
                                         worker_class="distributed.Worker")
            address = self._cluster.scheduler_address
        failure = ""
        try:
            self._client = Client(address, timeout=f"{timeout}s", set_as_default=False)
        except (OSError, TimeoutError) as exc:
            failure = f"cannot reach the Dask scheduler at {address} within {timeout:g} s " \
                      f"({type(exc).__name__})"
        except Exception as exc:  # noqa: BLE001  (something answered, but not Dask)
            failure = f"{address} did not answer as a Dask scheduler ({type(exc).__name__})"
        if failure:
            if self._cluster is not None:
                self._cluster.close()
            _collect_quietly()  # the half-made client's __del__ would print a traceback
            raise SchedulerUnreachable(failure)
        self.address = address
        # From here on the runner reports what matters (a lost scheduler, a failed task)
        # in one line; the client's own log of reconnection attempts would only repeat it.
        for name in ["distributed", *logging.root.manager.loggerDict]:
            if name.startswith("distributed"):
                logging.getLogger(name).setLevel(logging.CRITICAL)
        workers = max(1, len(self._client.scheduler_info().get("workers", {})))
        self._window = window or 4 * workers

    def map_unordered(self, fn, items):
        """The first window is submitted now, as a pool starts at once: the workers
        compute while the caller goes on (:func:`run` times a calibration task)."""
        items = iter(items)
        first = [self._client.submit(fn, item, pure=False)
                 for item in itertools.islice(items, self._window)]
        return self._as_completed(fn, items, first)

    def _as_completed(self, fn, items, first):
        from distributed import as_completed

        if not first:
            return
        pending = as_completed(first, loop=self._client.loop)
        while True:
            try:  # a task's own exception passes; a lost connection is SchedulerLost
                future = next(pending)
                result = future.result()
                nxt = next(items, None)
                if nxt is not None:
                    pending.add(self._client.submit(fn, nxt, pure=False))
            except StopIteration:
                return
            except TaskError:
                raise
            except Exception as exc:
                if self._client.status == "running" and not _is_comm_error(exc):
                    raise
                raise SchedulerLost(f"lost the Dask scheduler at {self.address} "
                                    f"({type(exc).__name__})") from None
            yield result

    def close(self) -> None:
        try:
            self._client.close(timeout=2)
        except Exception:  # noqa: BLE001  (closing a client whose scheduler is gone)
            pass
        if self._cluster is not None:
            self._cluster.close()


def _collect_quietly() -> None:
    import gc

    hook = sys.unraisablehook
    sys.unraisablehook = lambda _: None
    try:
        gc.collect()
    finally:
        sys.unraisablehook = hook


def _is_comm_error(exc: BaseException) -> bool:
    from distributed.comm.core import CommClosedError

    return isinstance(exc, CommClosedError | OSError | TimeoutError) or \
        type(exc).__name__ in ("CancelledError", "FutureCancelledError")


class RunError(RuntimeError):
    """A run could not go on (a fault, not a bug): one line for the user, and the
    finished tasks stay in the checkpoint."""


class SchedulerUnreachable(RunError):
    """The distributed scheduler did not answer in time."""


class SchedulerLost(RunError):
    """The connection to the distributed scheduler broke during a run."""


class DiskFull(RunError):
    """No space left (or a quota reached) while writing a checkpoint or the output."""


class OutputBusy(RunError):
    """Another live run holds the output's lock."""


class TooLarge(RunError):
    """The estimate says the run needs more memory or disk than there is."""


def make_executor(jobs: int, scheduler: str | None = None, timeout: float = 10.0) -> Executor:
    """Serial for one job, a process pool otherwise, or a Dask cluster if one is named."""
    if scheduler:
        return DaskExecutor(scheduler, timeout)
    return SerialExecutor() if jobs == 1 else ProcessExecutor(jobs)


@dataclass(frozen=True)
class RangeTask:
    """Items ``start:stop`` of a job's list of points or trajectories."""

    start: int
    stop: int

    @property
    def key(self) -> str:
        return f"{self.start:07d}"


def range_tasks(n: int, per_task: int) -> list[RangeTask]:
    """Split ``n`` items into consecutive tasks of ``per_task``."""
    return [RangeTask(i, min(i + per_task, n)) for i in range(0, n, per_task)]


class TaskError(RuntimeError):
    """A task raised: the message names the task."""


class Interrupted(RunError):
    """The run was interrupted; finished tasks are kept in the checkpoint."""


def fingerprint(payload: Any) -> str:
    """A stable hash of a JSON-serialisable description of the run."""
    text = json.dumps(payload, sort_keys=True, default=_json_default)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _json_default(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not serialisable: {type(obj).__name__}")


class CheckpointStore:
    """A directory of finished task results, one ``.npz`` per task, written atomically.

    The directory records the fingerprint of the run; one with another fingerprint is
    stale (the config changed) and is cleared on open. On open (under the output's lock)
    it also removes the temporary files of writes that a kill interrupted, and with
    :meth:`discard_damaged` the task files that no longer read back whole. ``notes``
    collects what was cleared, for the user.
    """

    def __init__(self, path: str | os.PathLike, fingerprint: str, resume: bool = True):
        self.path = Path(path)
        self.fingerprint = fingerprint
        self.notes: list[str] = []
        stamp = self.path / "fingerprint"
        self.stale = False
        if self.path.is_symlink() or (self.path.exists() and not self.path.is_dir()):
            self.path.unlink()  # not ours to keep: a checkpoint is a directory
            self.notes.append(f"removed {self.path}, which was not a checkpoint directory")
        if self.path.exists():
            try:
                old = stamp.read_text().strip() if stamp.exists() else None
            except (OSError, UnicodeDecodeError):
                old = None
            if not resume or old != fingerprint:
                self.stale = resume and old is not None and old != fingerprint
                shutil.rmtree(self.path)
            else:
                for tmp in self.path.glob("*.tmp"):
                    tmp.unlink(missing_ok=True)
        self.path.mkdir(parents=True, exist_ok=True)
        if not stamp.exists():
            self._guard(lambda: _atomic_write_bytes(stamp, fingerprint.encode()))

    def _file(self, key: str) -> Path:
        return self.path / f"task-{key}.npz"

    def done(self) -> set[str]:
        return {p.name[5:-4] for p in self.path.glob("task-*.npz")}

    def discard_damaged(self) -> int:
        """Remove the task files that do not read back whole (a damaged disk, a copy cut
        short); their tasks are computed again. Returns how many."""
        bad = 0
        for key in sorted(self.done()):
            try:
                self.load(key)
            except Exception:  # noqa: BLE001  (any unreadable file is damaged)
                self._file(key).unlink(missing_ok=True)
                bad += 1
        if bad:
            self.notes.append(f"discarded {bad} damaged checkpoint file{'s' * (bad > 1)} "
                              f"in {self.path}; computing {'them' if bad > 1 else 'it'} again")
        return bad

    def save(self, key: str, result: dict[str, np.ndarray]) -> None:
        result = {**result, DIGEST: np.array(_digest(result))}

        def write():
            fd, tmp = tempfile.mkstemp(dir=self.path, suffix=".tmp")
            try:
                # No fsync: a kill leaves the page cache to the kernel, and a file that a
                # system crash cut short fails its digest and is computed again.
                with os.fdopen(fd, "wb") as fh:
                    np.savez(fh, **result)  # type: ignore[arg-type]
                os.replace(tmp, self._file(key))
            except BaseException:
                Path(tmp).unlink(missing_ok=True)
                raise
        self._guard(write)

    def _guard(self, write: Callable[[], None]) -> None:
        with disk_full(lambda: f"while checkpointing in {self.path}; the "
                               f"{len(self.done())} finished tasks are kept"):
            write()

    def load(self, key: str) -> dict[str, np.ndarray]:
        """A task's arrays, checked against the digest saved with them (a file that reads
        but holds other arrays -- edited, or from another run -- raises ValueError)."""
        with np.load(self._file(key), allow_pickle=False) as data:
            out = {k: data[k] for k in data.files if k != DIGEST}
            digest = str(data[DIGEST]) if DIGEST in data.files else None
        if digest != _digest(out):
            raise ValueError(f"checkpoint {self._file(key)} does not match its digest")
        return out

    def nbytes(self) -> int:
        return sum(p.stat().st_size for p in self.path.glob("task-*.npz"))

    def remove(self) -> None:
        shutil.rmtree(self.path, ignore_errors=True)


DIGEST = "__digest__"


def _digest(arrays: dict[str, np.ndarray]) -> str:
    """A hash of a task's arrays: names, dtypes, shapes and bytes."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _atomic_write_bytes(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    with os.fdopen(fd, "wb") as fh:
        fh.write(data)
    os.replace(tmp, path)


# -- one run per output at a time ----------------------------------------------------

_HELD: dict[Path, int] = {}
"""Locks this process holds (output -> depth): taking one again nests."""


@contextmanager
def output_lock(out_path: str | os.PathLike) -> Iterator[None]:
    """An advisory lock on ``out_path`` (the file ``OUT.lock`` beside it, holding the
    owner's pid) for the whole of a run: its checkpoints, its writes, its figure. A second
    run on the same output fails at once with :class:`OutputBusy` naming the first one's
    pid. The lock is the kernel's (flock), so it dies with its process: the lock file a
    killed run leaves is taken over by the next. Re-entrant within a process."""
    lock = Path(out_path).absolute().with_name(Path(out_path).name + ".lock")
    if lock in _HELD:
        _HELD[lock] += 1
        try:
            yield
        finally:
            _HELD[lock] -= 1
        return
    lock.parent.mkdir(parents=True, exist_ok=True)
    while True:
        if lock.is_symlink():  # the lock's name is ours: never write through a link
            lock.unlink()
        fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            owner = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
            os.close(fd)
            raise OutputBusy(f"{out_path} is being written by another balance run (pid "
                             f"{owner}); wait for it to finish, or choose another output "
                             f"with -o") from None
        try:  # the file we locked may have been removed by a run that just finished
            same = os.fstat(fd).st_ino == os.stat(lock).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        _HELD[lock] = 1
        yield
    finally:
        _HELD.pop(lock, None)
        lock.unlink(missing_ok=True)
        os.close(fd)


def remove_stale_temporaries(out_path: str | os.PathLike) -> int:
    """Remove the temporary files that killed writes of ``out_path`` and its figure left
    (``.OUT.h5.*.tmp``, ``.OUT.png.tmp.png``); only safe under :func:`output_lock`."""
    out = Path(out_path)
    stale = [*out.parent.glob(f".{glob.escape(out.name)}.*.tmp"),
             *out.parent.glob(f".{glob.escape(out.with_suffix('.png').name)}.tmp.png"),
             *out.parent.glob(f".{glob.escape(out.with_suffix('.txt').name)}.tmp")]
    for p in stale:
        p.unlink(missing_ok=True)
    return len(stale)


# -- estimates -------------------------------------------------------------------------

@dataclass(frozen=True)
class Estimate:
    """What a run will take, extrapolated from one task (a short calibration)."""

    tasks: int
    pending: int
    seconds: float  # wall time of the pending tasks on ``workers``
    memory: int  # bytes at the peak (the workers' tasks, then the assembly)
    disk: int  # bytes still to be written (checkpoints and the output)
    workers: int

    def text(self) -> str:
        return (f"estimate: {self.pending} of {self.tasks} tasks to compute, about "
                f"{_duration(self.seconds)} on {self.workers} worker"
                f"{'s' * (self.workers > 1)}; {_size(self.memory)} of memory, "
                f"{_size(self.disk)} of disk")


def _size(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if n < 1024 or unit == "TiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return ""


def _duration(s: float) -> str:
    return (f"{s:.0f} s" if s < 120 else f"{s / 60:.0f} min" if s < 7200
            else f"{s / 3600:.1f} h")


def available_memory() -> int:
    """Bytes of memory available to a new allocation (Linux: MemAvailable)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def _peak_rss() -> int:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # KiB on Linux


ASSEMBLY_COPIES = 3
"""Copies of the whole result an assembly may hold (gathered, gridded, written); a job
that streams its blocks into the file declares fewer (``ASSEMBLY_COPIES`` in its module)."""


def estimate(first: dict[str, np.ndarray], seconds: float, task_memory: int, tasks: int,
             pending: int, workers: int, copies: int = ASSEMBLY_COPIES,
             scale: float = 1.0) -> Estimate:
    """Extrapolate one task's result size, time and memory to the whole run (``scale``:
    a whole task's result is that many times the size of ``first``, a probe's)."""
    per_task = scale * sum(np.asarray(x).nbytes for x in first.values())
    total = per_task * tasks
    memory = max(task_memory, per_task) * workers + copies * total
    return Estimate(tasks, pending, seconds * pending / max(1, min(workers, pending)),
                    int(memory), int(per_task * pending + total), workers)


def check_resources(est: Estimate, out_path: str | os.PathLike) -> None:
    """Refuse a run (:class:`TooLarge`, with the numbers) that would not fit in memory or
    on the output's disk."""
    free_disk = shutil.disk_usage(Path(out_path).absolute().parent).free
    free_memory = available_memory()
    if est.memory > free_memory:
        raise TooLarge(f"this run needs about {_size(est.memory)} of memory and "
                       f"{_size(free_memory)} are available ({est.text()}); use coarser "
                       f"grids or fewer points")
    if est.disk > free_disk:
        raise TooLarge(f"this run needs about {_size(est.disk)} of disk beside "
                       f"{out_path} and {_size(free_disk)} are free ({est.text()}); free "
                       f"space or use coarser grids")


DISK_FULL = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)
"""The errors of a full disk, a quota reached or a file-size limit."""


@contextmanager
def disk_full(where: Callable[[], str]) -> Iterator[None]:
    """A full disk (or quota, or file-size limit) in the block as :class:`DiskFull`, its
    message the system's followed by ``where()``; other errors pass."""
    try:
        yield
    except OSError as exc:
        if exc.errno not in DISK_FULL:
            raise
        raise DiskFull(f"{exc.strerror or 'No space left on device'} {where()}") from None


def check_space(out_path: str | os.PathLike, nbytes: int, kept: str) -> None:
    """Raise :class:`DiskFull` before writing ``nbytes`` (and a margin) beside
    ``out_path`` if the disk has less free: a write that runs out of space part-way is
    slower to fail, and HDF5 does not always fail cleanly."""
    need = int(nbytes * 1.1) + 2**20
    free = shutil.disk_usage(Path(out_path).absolute().parent).free
    if need > free:
        raise DiskFull(f"not enough space to write {out_path}: about {_size(need)} needed, "
                       f"{_size(free)} free; {kept}")


class _Call:
    """Picklable ``task -> (key, solve(spec, task))`` with the task named on failure, run
    with one BLAS thread wherever it runs (a worker, this process, -j 1), so that a
    task's numbers do not depend on where it ran (threaded BLAS sums in another order),
    and, in a process whose environment fixed glibc's malloc thresholds (a Dask nanny's
    worker), with them set back to where glibc's own would be
    (:func:`_undo_fixed_malloc_thresholds`)."""

    def __init__(self, solve: Callable[[Any, Any], dict], spec: Any):
        self.solve = solve
        self.spec = spec

    def __call__(self, task):
        from threadpoolctl import threadpool_limits

        _undo_fixed_malloc_thresholds()
        try:
            with threadpool_limits(limits=1):
                return task.key, self.solve(self.spec, task)
        except Exception as exc:  # a bug: name the task, keep the cause
            raise TaskError(f"task {task} failed: {type(exc).__name__}: {exc}") from exc


CALIBRATE_ABOVE = 4
"""Runs with more pending tasks than this times the workers are calibrated on their first
task (run alone before the rest) for the estimate; smaller runs are bounded by the
config's limits and start at once."""


def run(solve: Callable[[Any, Any], dict], spec: Any, tasks: Sequence[Any],
        store: CheckpointStore, executor: Executor, progress: bool | None = None,
        desc: str = "tasks", workers: int = 1,
        on_estimate: Callable[[Estimate], None] | None = None,
        copies: int = ASSEMBLY_COPIES) -> int:
    """Run the tasks not yet in ``store``; returns how many were computed now.

    ``progress=None`` shows a bar only when stderr is a terminal. With ``on_estimate``, a
    large run computes its first task in this process (timed, its memory measured) while
    the workers start on the rest, and passes the :class:`Estimate` of the whole to it
    (which may raise to refuse the run; the task stays checkpointed, the workers are
    stopped); a run of a few tasks is estimated from the first one the workers finish.
    """
    done = store.done()
    pending = [t for t in tasks if t.key not in done]
    show = sys.stderr.isatty() if progress is None else progress
    computed = 0
    bar = None
    late = on_estimate is not None and 1 < len(pending) <= CALIBRATE_ABOVE * workers
    try:
        if on_estimate is not None and len(pending) > CALIBRATE_ABOVE * workers:
            # The workers start on the rest while this process computes a typical task
            # (not one a job marks ``calibrates = False``), timed by its CPU time: the
            # workers share the cores with it meanwhile.
            pick = next((i for i, t in enumerate(pending) if getattr(t, "calibrates", True)), 0)
            sample, pending = pending[pick], pending[:pick] + pending[pick + 1:]
            results = executor.map_unordered(_Call(solve, spec), pending)
            rss, t0 = _peak_rss(), time.process_time()
            key, first = _Call(solve, spec)(sample)
            seconds = time.process_time() - t0
            store.save(key, first)
            computed += 1
            on_estimate(estimate(first, seconds, max(_peak_rss() - rss, 0), len(tasks),
                                 len(pending), workers, copies))
        else:
            results = executor.map_unordered(_Call(solve, spec), pending)
        bar = tqdm(total=len(tasks), initial=len(tasks) - len(pending), desc=desc,
                   unit="task", disable=not show, file=sys.stderr, dynamic_ncols=True)
        t0 = time.perf_counter()
        for key, result in results:
            store.save(key, result)
            computed += 1
            bar.update()
            if late and on_estimate is not None:  # a small run: estimated from its first task
                late = False
                on_estimate(estimate(result, time.perf_counter() - t0, 0, len(tasks),
                                     len(pending) - 1, workers, copies))
    except KeyboardInterrupt:
        raise Interrupted(f"interrupted: {len(done) + computed} of {len(tasks)} tasks are "
                          f"saved in {store.path}; run the same command again to resume") from None
    except SchedulerLost as exc:
        raise SchedulerLost(f"{exc}: {len(done) + computed} of {len(tasks)} tasks are saved "
                            f"in {store.path}") from None
    finally:
        if bar is not None:
            bar.close()
        executor.close()
    return computed


def run_job(solve: Callable[[Any, Any], dict], spec: Any, tasks: Sequence[Any], out_path,
            *, version: str, jobs: int = 2, resume: bool = True, progress: bool | None = None,
            executor: Executor | None = None, desc: str = "tasks",
            on_estimate: Callable[[Estimate], None] | None = None,
            copies: int = ASSEMBLY_COPIES) -> tuple[CheckpointStore, int]:
    """A job's run: checkpoints in ``OUT.partial/`` beside ``out_path``, keyed by the spec
    and the tool version, and the tasks not yet done. Returns the store (load the results
    from it; ``remove()`` it once the output is written) and how many tasks ran now.
    Call it under :func:`output_lock`."""
    path = Path(out_path)
    store = CheckpointStore(path.with_name(path.name + ".partial"), run_fingerprint(spec, version),
                            resume)
    store.discard_damaged()
    computed = run(solve, spec, tasks, store, executor or make_executor(jobs), progress, desc,
                   workers=jobs, on_estimate=on_estimate, copies=copies)
    return store, computed


def run_fingerprint(spec: Any, version: str) -> str:
    """The fingerprint of a run: its resolved spec and the tool version."""
    return fingerprint({"spec": spec.to_dict(), "version": version})
