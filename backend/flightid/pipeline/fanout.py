"""Executors of the pipeline's per-point tasks (stages 5-7 of one test point and axis,
:func:`flightid.pipeline.stages.run_point`): in this process, in local worker processes, or on a
Dask distributed cluster. A task's inputs and outputs are plain picklable data (its test point's
records, trim, sensor corrections, LSS result), so the results do not depend on where it ran.

    run_pipeline("campaign.toml", "out/", executor="dask")             # a LocalCluster
    run_pipeline("campaign.toml", "out/", executor=Dask("tcp://10.0.0.5:8786"))

The results come back in task order whatever order the tasks finish in; the caller is told of
each finished task (progress) and may cancel between them (the tasks not started are dropped).
"""

from __future__ import annotations

import multiprocessing
import os
import warnings
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Protocol

from flightid.errors import FlightIdError

Task = Any
Done = Callable[[int, int], None]
"""``done(n_finished, n_tasks)``, called in the caller's process after each task; it may raise
(e.g. :class:`flightid.pipeline.common.Cancelled`) to stop the run."""

KINDS = ("inline", "processes", "dask")


class TaskExecutor(Protocol):
    def run(self, fn: Callable[[Task], Any], tasks: Sequence[Task], done: Done) -> list[Any]:
        """``[fn(t) for t in tasks]``, computed wherever the executor computes."""


@dataclass(frozen=True)
class Inline:
    """Every task in this process, one after the other (tests, debugging, one core)."""

    def run(self, fn: Callable[[Task], Any], tasks: Sequence[Task], done: Done) -> list[Any]:
        out = []
        for task in tasks:
            out.append(fn(task))
            done(len(out), len(tasks))
        return out


@contextmanager
def one_blas_thread() -> Iterator[None]:
    """BLAS (OpenBLAS, MKL) on one thread for a pipeline run and for each task. A multi-threaded
    BLAS sums in an order that depends on its thread count, and the identification carries such
    last-bit differences into the third digit of a poorly determined parameter's insensitivity
    (and from there into structure decisions); on one thread the numbers are the same whichever
    executor, machine or worker count computed them. The matrices are small: one thread is no
    slower (on a loaded machine much faster)."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield


def _gather(futures: dict[Any, int], n: int, done: Done, completed: Callable[[Any], Iterator[Any]],
            cancel: Callable[[], None]) -> list[Any]:
    results: list[Any] = [None] * n
    finished = 0
    try:
        for future in completed(futures):
            results[futures[future]] = future.result()
            finished += 1
            done(finished, n)
    except BaseException:
        cancel()
        raise
    return results


@dataclass(frozen=True)
class Processes:
    """Local worker processes (spawned: no state inherited). ``workers`` default: the CPU count."""

    workers: int | None = None

    def run(self, fn: Callable[[Task], Any], tasks: Sequence[Task], done: Done) -> list[Any]:
        n = min(self.workers or os.cpu_count() or 1, max(1, len(tasks)))
        pool = ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("spawn"))
        try:
            futures = {pool.submit(fn, t): k for k, t in enumerate(tasks)}
            return _gather(futures, len(tasks), done, as_completed,
                           lambda: pool.shutdown(wait=False, cancel_futures=True))
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


@dataclass(frozen=True)
class Dask:
    """A Dask distributed cluster: the scheduler at ``scheduler`` (``tcp://HOST:PORT``), or a
    ``LocalCluster`` of ``workers`` single-threaded worker processes started for the run. A task
    whose worker dies is run again on another (``retries`` more times if it raises)."""

    scheduler: str | None = None
    workers: int | None = None
    retries: int = 1

    def local_cluster(self) -> Any:
        """A ``LocalCluster`` of ``workers`` single-threaded worker processes on 127.0.0.1."""
        try:
            from distributed import LocalCluster
        except ImportError:
            raise FlightIdError("not_available", "the dask executor needs the 'distributed' package "
                                "(pip install 'flightid[dask]')", field="executor") from None
        return LocalCluster(n_workers=self.workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                            dashboard_address=None, host="127.0.0.1")

    @contextmanager
    def client(self) -> Iterator[Any]:
        from distributed import Client

        if self.scheduler:
            with Client(self.scheduler, timeout="30s") as client:
                yield client
            return
        with self.local_cluster() as cluster, Client(cluster) as client:
            yield client

    def run(self, fn: Callable[[Task], Any], tasks: Sequence[Task], done: Done) -> list[Any]:
        from distributed import as_completed as dask_completed

        with self.client() as client, warnings.catch_warnings():
            # a task carries its test point's records (tens of MB): by design, they are its input
            warnings.filterwarnings("ignore", "Sending large graph", UserWarning)
            futures = {client.submit(fn, t, pure=False, retries=self.retries, key=f"point-{k}-{os.urandom(4).hex()}"): k
                       for k, t in enumerate(tasks)}
            return _gather(futures, len(tasks), done, dask_completed, lambda: client.cancel(list(futures)))


def check_serving(executor: TaskExecutor) -> TaskExecutor:
    """``executor`` if a service can use it: ``processes`` is refused (the service's jobs run in
    its daemonic worker processes, which cannot start processes of their own)."""
    if isinstance(executor, Processes):
        raise FlightIdError("not_available", "executor 'processes' is for flightid pipeline and run_pipeline; a "
                            "service fans a job's tasks out with executor 'dask' (a LocalCluster, or --scheduler)",
                            field="executor")
    return executor


@contextmanager
def serving(executor: TaskExecutor) -> Iterator[TaskExecutor]:
    """The executor a service hands its job workers, for as long as it runs: a Dask executor
    without a scheduler gets one ``LocalCluster`` started here for all its jobs."""
    dask = check_serving(executor)
    if not isinstance(dask, Dask) or dask.scheduler:
        yield executor
        return
    with dask.local_cluster() as cluster:
        yield Dask(cluster.scheduler_address, retries=dask.retries)


def make_executor(kind: str | TaskExecutor | None = None, *, workers: int | None = None,
                  scheduler: str | None = None) -> TaskExecutor:
    """The executor named ``kind`` (:data:`KINDS`; None = inline); an executor is returned as is."""
    if kind is None or kind == "inline":
        return Inline()
    if not isinstance(kind, str):
        return kind
    if kind == "processes":
        return Processes(workers)
    if kind == "dask":
        return Dask(scheduler, workers)
    raise FlightIdError("unknown_executor", f"executor {kind!r} is not one of {', '.join(KINDS)}", field="executor")
