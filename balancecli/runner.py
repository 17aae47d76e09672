"""The one job runner: tasks -> executor -> checkpoints, with a progress bar.

The only module that uses process pools (and, later, distributed engines) and tqdm.
An *executor* is anything with ``map_unordered(fn, items)`` yielding ``fn(item)`` in any
order (emcee's "anything with .map" habit); the science never sees which one runs it.
Each finished task is written to a :class:`CheckpointStore` at once (atomically), so a
run killed at any moment loses at most the tasks in flight and resumes from the rest.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import multiprocessing as mp
import os
import shutil
import sys
import tempfile
from collections.abc import Callable, Iterable, Iterator, Sequence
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


def _one_blas_thread() -> None:
    """Worker initialiser: one BLAS thread per worker process. Each worker is meant to use
    one core; threaded BLAS in every worker oversubscribes the cores (2 workers x 2
    threads ran the orbit continuation 3x slower than this)."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)


def _single_threaded(fn, item):
    """``fn(item)`` with one BLAS thread (for tasks on Dask workers)."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        return fn(item)


class ProcessExecutor:
    """A local pool of ``jobs`` worker processes, one BLAS thread each."""

    def __init__(self, jobs: int):
        if jobs < 1:
            raise ValueError(f"jobs must be a positive integer (got {jobs})")
        method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
        self._pool = mp.get_context(method).Pool(jobs, initializer=_one_blas_thread)

    def map_unordered(self, fn, items):
        return self._pool.imap_unordered(fn, items, chunksize=1)

    def close(self) -> None:
        self._pool.terminate()
        self._pool.join()


class DaskExecutor:
    """Tasks on a Dask distributed cluster (Dask does the scheduling, retries on worker
    loss, and data transfer; this only feeds it a bounded window of futures).

    ``address`` is a scheduler (``tcp://host:8786``) or ``local:N`` for a LocalCluster of
    N single-threaded worker processes. Connecting fails after ``timeout`` seconds.
    """

    def __init__(self, address: str, timeout: float = 10.0, window: int | None = None):
        from distributed import Client, LocalCluster

        self._cluster = None
        if address.startswith("local:"):
            n = int(address.split(":", 1)[1])
            # No nannies: nanny-managed workers ran these tasks about 2x slower here.
            self._cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                         dashboard_address=None, worker_class="distributed.Worker")
            address = self._cluster.scheduler_address
        try:
            self._client = Client(address, timeout=f"{timeout}s", set_as_default=False)
        except (OSError, TimeoutError) as exc:
            if self._cluster is not None:
                self._cluster.close()
            raise SchedulerUnreachable(f"cannot reach the Dask scheduler at {address} within "
                                       f"{timeout:g} s ({type(exc).__name__})") from None
        workers = max(1, len(self._client.scheduler_info().get("workers", {})))
        self._window = window or 4 * workers

    def map_unordered(self, fn, items):
        from distributed import as_completed

        items = iter(items)
        first = [self._client.submit(_single_threaded, fn, item, pure=False)
                 for item in itertools.islice(items, self._window)]
        if not first:
            return
        pending = as_completed(first, loop=self._client.loop)
        for future in pending:
            result = future.result()
            nxt = next(items, None)
            if nxt is not None:
                pending.add(self._client.submit(_single_threaded, fn, nxt, pure=False))
            yield result

    def close(self) -> None:
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


class SchedulerUnreachable(RuntimeError):
    """The distributed scheduler did not answer in time."""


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


class Interrupted(RuntimeError):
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
    stale (the config changed) and is cleared on open.
    """

    def __init__(self, path: str | os.PathLike, fingerprint: str, resume: bool = True):
        self.path = Path(path)
        self.fingerprint = fingerprint
        stamp = self.path / "fingerprint"
        self.stale = False
        if self.path.exists():
            old = stamp.read_text().strip() if stamp.exists() else None
            if not resume or old != fingerprint:
                self.stale = resume and old != fingerprint
                shutil.rmtree(self.path)
        self.path.mkdir(parents=True, exist_ok=True)
        if not stamp.exists():
            _atomic_write_bytes(stamp, fingerprint.encode())

    def _file(self, key: str) -> Path:
        return self.path / f"task-{key}.npz"

    def done(self) -> set[str]:
        return {p.name[5:-4] for p in self.path.glob("task-*.npz")}

    def save(self, key: str, result: dict[str, np.ndarray]) -> None:
        fd, tmp = tempfile.mkstemp(dir=self.path, suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as fh:
                np.savez(fh, **result)  # type: ignore[arg-type]
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, self._file(key))
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise

    def load(self, key: str) -> dict[str, np.ndarray]:
        with np.load(self._file(key)) as data:
            return {k: data[k] for k in data.files}

    def remove(self) -> None:
        shutil.rmtree(self.path, ignore_errors=True)


def _atomic_write_bytes(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    with os.fdopen(fd, "wb") as fh:
        fh.write(data)
    os.replace(tmp, path)


class _Call:
    """Picklable ``task -> (key, solve(spec, task))`` with the task named on failure."""

    def __init__(self, solve: Callable[[Any, Any], dict], spec: Any):
        self.solve = solve
        self.spec = spec

    def __call__(self, task):
        try:
            return task.key, self.solve(self.spec, task)
        except Exception as exc:  # a bug: name the task, keep the cause
            raise TaskError(f"task {task} failed: {type(exc).__name__}: {exc}") from exc


def run(solve: Callable[[Any, Any], dict], spec: Any, tasks: Sequence[Any],
        store: CheckpointStore, executor: Executor, progress: bool | None = None,
        desc: str = "tasks") -> int:
    """Run the tasks not yet in ``store``; returns how many were computed now.

    ``progress=None`` shows a bar only when stderr is a terminal.
    """
    done = store.done()
    pending = [t for t in tasks if t.key not in done]
    show = sys.stderr.isatty() if progress is None else progress
    bar = tqdm(total=len(tasks), initial=len(tasks) - len(pending), desc=desc,
               unit="task", disable=not show, file=sys.stderr, dynamic_ncols=True)
    computed = 0
    try:
        for key, result in executor.map_unordered(_Call(solve, spec), pending):
            store.save(key, result)
            computed += 1
            bar.update()
    except KeyboardInterrupt:
        raise Interrupted(f"interrupted: {len(done) + computed} of {len(tasks)} tasks are "
                          f"saved in {store.path}; run the same command again to resume") from None
    finally:
        bar.close()
        executor.close()
    return computed


def run_job(solve: Callable[[Any, Any], dict], spec: Any, tasks: Sequence[Any], out_path,
            *, version: str, jobs: int = 2, resume: bool = True, progress: bool | None = None,
            executor: Executor | None = None, desc: str = "tasks") -> tuple[CheckpointStore, int]:
    """A job's run: checkpoints in ``OUT.partial/`` beside ``out_path``, keyed by the spec
    and the tool version, and the tasks not yet done. Returns the store (load the results
    from it; ``remove()`` it once the output is written) and how many tasks ran now."""
    path = Path(out_path)
    fp = fingerprint({"spec": spec.to_dict(), "version": version})
    store = CheckpointStore(path.with_name(path.name + ".partial"), fp, resume)
    computed = run(solve, spec, tasks, store, executor or make_executor(jobs), progress, desc)
    return store, computed
