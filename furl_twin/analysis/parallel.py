"""Where the independent pieces of a study run: in this process, in local processes, or on Dask.

A study cuts its work into tasks (picklable callables returning a result). `InProcess` runs them
here, one after the other (each task is itself a batch on the physics core, spread over the cores
by numba). `LocalProcesses` runs them in a pool of spawned worker processes (SIGINT ignored there:
Ctrl-C reaches the parent, which stops waiting, ends its own pool and keeps finished results).
`DaskCluster` submits them to a Dask distributed scheduler (`--scheduler tcp://HOST:PORT`).
Every executor returns the same results: a task's output depends only on its inputs.
"""
from __future__ import annotations

import os
import signal
import time
from typing import Any, Callable, Sequence

from furl_twin.analysis.cases import AnalysisError
from furl_twin.analysis.progress import NEVER, StopFlag

Task = Callable[[], Any]


def cpu_count() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


class InProcess:
    """Run tasks here, in order."""

    name = "in-process"
    workers = 1
    in_process = True

    def run(self, tasks: Sequence[Task], on_done: Callable[[int, Any], None], stop: StopFlag = NEVER) -> None:
        for i, t in enumerate(tasks):
            if stop.is_set:
                return
            on_done(i, t())

    def close(self) -> None:
        """Nothing to release."""


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _call(task: Task) -> Any:
    return task()


class LocalProcesses:
    """A pool of spawned local worker processes (created on first use, ended by close())."""

    name = "local processes"
    in_process = False

    def __init__(self, workers: int | None = None):
        self.workers = int(workers) if workers else cpu_count()
        if self.workers < 1:
            raise AnalysisError(f"--workers: {workers} must be >= 1")
        self._pool = None

    def _get(self):
        if self._pool is None:
            import multiprocessing as mp

            self._pool = mp.get_context("spawn").Pool(self.workers, initializer=_ignore_sigint)
        return self._pool

    def run(self, tasks: Sequence[Task], on_done: Callable[[int, Any], None], stop: StopFlag = NEVER) -> None:
        pool = self._get()
        pending = {i: pool.apply_async(_call, (t,)) for i, t in enumerate(tasks)}
        while pending:
            if stop.is_set:
                self.terminate()
                return
            finished = [i for i, r in pending.items() if r.ready()]
            for i in finished:
                r = pending.pop(i)
                on_done(i, r.get())
            if not finished:
                time.sleep(0.02)

    def terminate(self) -> None:
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None

    def close(self) -> None:
        if self._pool is not None:
            self._pool.close()
            self._pool.join()
            self._pool = None


class DaskCluster:
    """Tasks on a Dask distributed scheduler at `address` (tcp://HOST:PORT)."""

    name = "dask"
    in_process = False

    def __init__(self, address: str, timeout_s: float = 10.0):
        if not isinstance(address, str) or "://" not in address:
            raise AnalysisError(f"--scheduler: {address!r} must be an address like tcp://127.0.0.1:8786")
        try:
            from distributed import Client
        except ImportError:
            raise AnalysisError("--scheduler: dask.distributed is not installed") from None
        try:
            self._client = Client(address, timeout=timeout_s, set_as_default=False)
        except (OSError, TimeoutError) as e:
            raise AnalysisError(f"--scheduler {address}: cannot connect ({e})") from None
        info = self._client.scheduler_info()
        self.workers = max(1, sum(w.get("nthreads", 1) for w in info.get("workers", {}).values()))

    def run(self, tasks: Sequence[Task], on_done: Callable[[int, Any], None], stop: StopFlag = NEVER) -> None:
        futures = {self._client.submit(_call, t, pure=False): i for i, t in enumerate(tasks)}
        pending = set(futures)
        try:
            while pending:
                if stop.is_set:
                    self._client.cancel(list(pending))
                    return
                done = [f for f in pending if f.done()]
                for f in done:
                    pending.discard(f)
                    on_done(futures[f], f.result())
                if not done:
                    time.sleep(0.02)
        finally:
            if pending:
                self._client.cancel(list(pending))

    def close(self) -> None:
        self._client.close()


# steady states (wind speeds x cases x 2) above which a transient study starts local worker processes
# by default: below it the in-process batch finishes before a pool of spawned workers is ready
# (bench/bench_analysis.py: ~0.2 ms per steady state in-process, ~1.5 s to start two workers)
PROCESS_MIN_STATES = 50_000


def make_executor(workers: int | None = None, scheduler: str | None = None, work: int = 0):
    """The executor of `--workers N` / `--scheduler ADDRESS`.

    Without either: local processes (one per core) when the study has at least PROCESS_MIN_STATES
    steady states to find by time integration (`work`), else the in-process batch.
    """
    if scheduler:
        return DaskCluster(scheduler)
    if workers is not None and workers < 1:
        raise AnalysisError(f"--workers: {workers} must be >= 1")
    if workers == 1 or (workers is None and (work < PROCESS_MIN_STATES or cpu_count() == 1)):
        return InProcess()
    return LocalProcesses(workers)


def split(items: Sequence[Any], costs: Sequence[float], parts: int) -> list[list[int]]:
    """Indices of items in `parts` groups of about equal total cost (largest first, greedy)."""
    parts = max(1, min(parts, len(items)))
    groups: list[list[int]] = [[] for _ in range(parts)]
    load = [0.0] * parts
    for i in sorted(range(len(items)), key=lambda k: -costs[k]):
        g = min(range(parts), key=lambda k: load[k])
        groups[g].append(i)
        load[g] += costs[i]
    return [sorted(g) for g in groups if g]
