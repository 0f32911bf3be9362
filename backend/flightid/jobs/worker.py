"""Worker processes: claim a job, run its executor outside any transaction, store the outcome.

Workers are started with the ``spawn`` method (never fork with an open connection); each builds
its own engine. While a job runs, a heartbeat thread writes progress, stage and log every
``heartbeat_s`` seconds, reads the cancel flag, and ends the process when the parent service has
died (so that no orphan finishes a job the restarted service has re-queued). With ``workers = 0``
the service runs no worker and tests call :func:`run_one` / :func:`drain` themselves.

Faults: a worker never dies of a failed transaction (a database busy past its timeout, a disk
error); it logs, backs off and claims again, and retries storing a finished job's outcome. A worker
that dies anyway (killed, crashed) is noticed by the pool's supervisor thread in the service
process within ``SUPERVISE_S``: its running job is re-queued (or failed on its second death,
:func:`flightid.jobs.queue.recover`) and a new worker process takes its place.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import random
import socket
import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from sqlalchemy.exc import SQLAlchemyError
from sqlalchemy.orm import Session, sessionmaker

from flightid.db import models
from flightid.db.session import make_engine, make_sessionmaker, read_session
from flightid.db.store import BlobStore
from flightid.errors import FlightIdError
from flightid.jobs import queue
from flightid.jobs.executors import Executor, JobCancelled, JobContext, load_registry

SUPERVISE_S = 0.5
"""How often the pool's supervisor looks for dead worker processes (s)."""
BACKOFF_FIRST_S, BACKOFF_MAX_S = 0.2, 5.0
log_ = logging.getLogger("flightid.worker")


def backoff_s(failures: int) -> float:
    """Wait after ``failures`` failed tries in a row: doubling from ``BACKOFF_FIRST_S`` up to
    ``BACKOFF_MAX_S``, with jitter so that workers do not retry in step."""
    return min(BACKOFF_MAX_S, BACKOFF_FIRST_S * 2 ** min(failures, 16)) * random.uniform(0.5, 1.0)


def retrying(write: Callable[[], bool], what: str, give_up_s: float) -> bool:
    """Run a queue write until the database takes it, backing off; False after ``give_up_s``
    (the job is then left to the stale-heartbeat recovery, which re-queues it)."""
    deadline = time.monotonic() + give_up_s
    failures = 0
    while True:
        try:
            return write()
        except SQLAlchemyError as err:
            failures += 1
            if time.monotonic() >= deadline:
                log_.error("%s: gave up after %d failed transactions (%s)", what, failures, err)
                return False
            log_.warning("%s failed (%s): retrying", what, type(err).__name__)
            time.sleep(backoff_s(failures))


@dataclass
class _Live:
    """Progress and log of the running job, shared by the executor and the heartbeat thread."""

    progress: float = 0.0
    stage: str = "started"
    log: list[str] = field(default_factory=list)
    cancelled: bool = False
    lost: bool = False
    lock: threading.Lock = field(default_factory=threading.Lock)

    def take_log(self) -> str:
        with self.lock:
            text, self.log = "".join(self.log), []
        return text


def execute(factory: sessionmaker[Session], store: BlobStore, registry: dict[str, Executor],
            job_id: int, attempt: int, *, heartbeat_s: float = 1.0, give_up_s: float = 30.0,
            fanout: Any = None) -> str:
    """Run one claimed job to its end; returns the final status (``lost`` when another attempt
    owns the job, or its outcome could not be stored within ``give_up_s``)."""
    with read_session(factory) as session:
        job = session.get(models.Job, job_id)
        assert job is not None
        kind, params, campaign_id, inputs = job.kind, dict(job.params), job.campaign_id, dict(job.input_hashes)
    live = _Live()
    stop = threading.Event()
    parent = multiprocessing.parent_process()

    def beat() -> None:
        while not stop.wait(heartbeat_s):
            if parent is not None and not parent.is_alive():
                os._exit(3)  # the service died: leave the job to its recovery
            text = live.take_log()
            try:
                flag = queue.heartbeat(factory, job_id, attempt, progress=live.progress, stage=live.stage, log=text)
            except SQLAlchemyError as err:  # a busy database: skip this beat, keep the log for the next
                with live.lock:
                    live.log.insert(0, text)
                log_.warning("heartbeat of job %d failed (%s)", job_id, type(err).__name__)
                continue
            live.lost, live.cancelled = flag is None, bool(flag) or flag is None

    def progress(fraction: float, stage: str) -> None:
        live.progress, live.stage = max(0.0, min(1.0, float(fraction))), str(stage)

    def log(text: str) -> None:
        with live.lock:
            live.log.append(text if text.endswith("\n") else text + "\n")

    work_dir = store.job_dir(job_id)
    work_dir.mkdir(parents=True, exist_ok=True)
    ctx = JobContext(job_id=job_id, kind=kind, params=params, campaign_id=campaign_id, input_files=inputs,
                     work_dir=work_dir, store=store, factory=factory, progress=progress,
                     cancel=lambda: live.cancelled, log=log, fanout=fanout)
    thread = threading.Thread(target=beat, name=f"heartbeat-{job_id}", daemon=True)
    thread.start()
    executor = registry.get(kind)

    def finish(write: Callable[[str], bool], status: str, tail: str) -> str:
        stop.set()
        thread.join()
        text = live.take_log() + tail
        return status if retrying(lambda: write(text), f"storing job {job_id} {status}", give_up_s) else "lost"

    try:
        if executor is None:
            raise FlightIdError("unknown_job_kind", f"no executor for job kind {kind!r} in this worker")
        log(f"attempt {attempt}: {kind} started")
        result = executor.run(ctx)
        if live.cancelled and not live.lost:
            raise JobCancelled()
        results_file = work_dir / "out" / "results.json"
        status = finish(lambda text: queue.complete(factory, job_id, attempt, result, persist=executor.persist,
                                                    result_path=str(results_file) if results_file.exists() else None,
                                                    log=text), "succeeded", "succeeded\n")
        if status == "succeeded" and campaign_id is not None:
            warm_views(factory, store, campaign_id, job_id)
        return status
    except JobCancelled:
        return finish(lambda text: queue.mark_cancelled(factory, job_id, attempt, log=text), "cancelled",
                      "cancelled while running\n")
    except Exception as err:
        if live.cancelled and not live.lost:  # the library gave up because we asked it to
            return finish(lambda text: queue.mark_cancelled(factory, job_id, attempt, log=text), "cancelled",
                          "cancelled while running\n")
        if not isinstance(err, FlightIdError):  # a bug, not bad input: keep the traceback
            error: dict[str, Any] = {"code": "internal_error", "detail": f"{type(err).__name__}: {err}"}
            tail = traceback.format_exc()
        else:
            error = {"code": err.code, "detail": str(err), "problems": [p.as_dict() for p in err.problems]}
            tail = f"failed: {err}\n"
        return finish(lambda text: queue.fail(factory, job_id, attempt, error, log=text), "failed", tail)


def warm_views(factory: sessionmaker[Session], store: BlobStore, campaign_id: int, job_id: int) -> None:
    """The dashboard views of the campaign at the data version this job made, computed now and
    stored (:func:`flightid.api.services.viewcache.warm_views`), so the first request after the job
    is a cache hit. A failure here never touches the job: the views are then built on request."""
    from flightid.api.services.viewcache import warm_views as warm  # the service's read models

    t0 = time.perf_counter()
    try:
        done = warm(factory, store, campaign_id)
    except Exception as err:  # noqa: BLE001 - a cache must not fail a finished job
        log_.warning("job %d: dashboard views not precomputed (%s: %s)", job_id, type(err).__name__, err)
        return
    log_.info("job %d: dashboard views of campaign %d in %.2f s: %s", job_id, campaign_id,
              time.perf_counter() - t0, done)


def run_one(factory: sessionmaker[Session], store: BlobStore, registry: dict[str, Executor],
            job_id: int | None = None, worker: str = "inline", fanout: Any = None) -> str | None:
    """Claim and run one job (``job_id`` or the oldest queued) in this process; None if none."""
    claimed = queue.claim(factory, worker, job_id)
    if claimed is None:
        return None
    return execute(factory, store, registry, *claimed, fanout=fanout)


def drain(factory: sessionmaker[Session], store: BlobStore, registry: dict[str, Executor], fanout: Any = None) -> int:
    """Run queued jobs in this process until none is left; returns how many ran."""
    n = 0
    while run_one(factory, store, registry, fanout=fanout) is not None:
        n += 1
    return n


def worker_main(database_url: str, store: BlobStore, extra_executors: str, stop: Any,
                poll_s: float = 0.2, heartbeat_s: float = 1.0, stale_after_s: float = 30.0,
                busy_timeout_s: float = 5.0, fanout: Any = None) -> None:
    """Entry point of a worker process: poll the queue until ``stop`` (an Event) is set. A failed
    transaction (or any other error outside a job) is logged and retried after a back-off."""
    engine = make_engine(database_url, busy_timeout_s)
    factory = make_sessionmaker(engine)
    registry = load_registry(extra_executors)
    name = worker_name()
    parent = multiprocessing.parent_process()
    last_sweep, failures = 0.0, 0
    try:
        while not stop.is_set():
            if parent is not None and not parent.is_alive():
                return
            try:
                if time.monotonic() - last_sweep > stale_after_s / 2:
                    queue.recover(factory, stale_after_s=stale_after_s)
                    last_sweep = time.monotonic()
                claimed = queue.claim(factory, name)
                if claimed is not None:
                    execute(factory, store, registry, *claimed, heartbeat_s=heartbeat_s, give_up_s=stale_after_s,
                            fanout=fanout)
                failures = 0
            except Exception as err:  # noqa: BLE001 - never die of it: the pool would have to replace us
                failures += 1
                log_.warning("worker %s: %s: %s (retrying)", name, type(err).__name__, err,
                             exc_info=not isinstance(err, SQLAlchemyError))
                stop.wait(backoff_s(failures))
                continue
            if claimed is None:
                stop.wait(poll_s)
    finally:
        engine.dispose()


def worker_name(pid: int | None = None) -> str:
    return f"{socket.gethostname()}:{pid or os.getpid()}"


class WorkerPool:
    """The worker processes of one service (spawn start method) and the supervisor thread that
    replaces a worker that died: its job is recovered first (re-queued, or failed on the job's
    second death), then a new process is started. A worker dying again within ``QUICK_DEATH_S``
    of its start is replaced after a doubling delay, so a worker that cannot start does not spin."""

    QUICK_DEATH_S = 10.0

    def __init__(self, n: int, database_url: str, store: BlobStore, extra_executors: str = "",
                 heartbeat_s: float = 1.0, stale_after_s: float = 30.0, busy_timeout_s: float = 5.0,
                 supervise_s: float = SUPERVISE_S, fanout: Any = None) -> None:
        self._ctx = multiprocessing.get_context("spawn")
        self._stop = self._ctx.Event()
        self._halt = threading.Event()
        self._args = (database_url, store, extra_executors, self._stop)
        self._kwargs = {"heartbeat_s": heartbeat_s, "stale_after_s": stale_after_s, "busy_timeout_s": busy_timeout_s,
                        "fanout": fanout}
        self.n, self.supervise_s = n, supervise_s
        self.processes: list[Any] = []
        self.replaced = 0
        self._started: list[float] = []
        self._quick_deaths: list[int] = []
        self._due: list[float | None] = []
        self._factory: sessionmaker[Session] | None = None
        self._supervisor: threading.Thread | None = None

    def _spawn(self, i: int) -> Any:
        p = self._ctx.Process(target=worker_main, args=self._args, kwargs=self._kwargs,
                              name=f"flightid-worker-{i}", daemon=True)
        p.start()
        return p

    def start(self, factory: sessionmaker[Session] | None = None) -> None:
        """Start the workers; with ``factory`` (the service's sessions) also the supervisor."""
        self.processes = [self._spawn(i) for i in range(self.n)]
        self._started = [time.monotonic()] * self.n
        self._quick_deaths = [0] * self.n
        self._due = [None] * self.n
        self._factory = factory
        if factory is not None and self.n:
            self._supervisor = threading.Thread(target=self._supervise, name="flightid-worker-supervisor", daemon=True)
            self._supervisor.start()

    def alive(self) -> int:
        """How many worker processes are running now."""
        return sum(p.is_alive() for p in self.processes)

    def _supervise(self) -> None:
        while not self._halt.wait(self.supervise_s):
            try:
                self.replace_dead()
            except Exception:  # keep supervising whatever one round met
                log_.exception("worker supervisor")

    def replace_dead(self) -> int:
        """Recover the job of each dead worker and start its successor; returns how many started."""
        assert self._factory is not None
        n = 0
        for i, p in enumerate(self.processes):
            if p.is_alive() or self._halt.is_set():
                continue
            now = time.monotonic()
            if self._due[i] is None:  # newly found dead
                name = worker_name(p.pid)
                try:
                    jobs = queue.recover(self._factory, workers=[name])
                except SQLAlchemyError as err:  # busy: the next round tries again (nobody else owns the job)
                    log_.warning("recovering the jobs of dead worker %s failed (%s)", name, type(err).__name__)
                    continue
                lived_s = now - self._started[i]
                self._quick_deaths[i] = self._quick_deaths[i] + 1 if lived_s < self.QUICK_DEATH_S else 0
                delay_s = min(60.0, 2.0 ** (self._quick_deaths[i] - 1)) if self._quick_deaths[i] > 1 else 0.0
                self._due[i] = now + delay_s
                log_.warning("worker %s exited (code %s) after %.1f s; jobs recovered: %s; replaced in %.0f s",
                             name, p.exitcode, lived_s, jobs or "none", delay_s)
            due = self._due[i]
            if due is not None and now >= due:
                self.processes[i] = self._spawn(i)
                self._started[i], self._due[i] = now, None
                self.replaced += 1
                n += 1
        return n

    def stop(self, factory: sessionmaker[Session], grace_s: float = 5.0) -> None:
        """Ask the workers to stop after their job; terminate those still busy after
        ``grace_s`` and give their jobs back to the queue without counting the attempt."""
        self._halt.set()
        if self._supervisor is not None:
            self._supervisor.join()
        self._stop.set()
        deadline = time.monotonic() + grace_s
        for p in self.processes:
            p.join(max(0.0, deadline - time.monotonic()))
        busy = [p for p in self.processes if p.is_alive()]
        for p in busy:
            p.terminate()
            p.join(5)
        if busy:
            queue.recover(factory, workers=[worker_name(p.pid) for p in busy], penalty=False)
        self.processes = []
