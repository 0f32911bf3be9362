"""Worker processes: claim a job, run its executor outside any transaction, store the outcome.

Workers are started with the ``spawn`` method (never fork with an open connection); each builds
its own engine. While a job runs, a heartbeat thread writes progress, stage and log every
``heartbeat_s`` seconds, reads the cancel flag, and ends the process when the parent service has
died (so that no orphan finishes a job the restarted service has re-queued). With ``workers = 0``
the service runs no worker and tests call :func:`run_one` / :func:`drain` themselves.
"""

from __future__ import annotations

import multiprocessing
import os
import socket
import threading
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sqlalchemy.orm import Session, sessionmaker

from flightid.db import models
from flightid.db.session import make_engine, make_sessionmaker, read_session
from flightid.db.store import BlobStore
from flightid.errors import FlightIdError
from flightid.jobs import queue
from flightid.jobs.executors import Executor, JobCancelled, JobContext, load_registry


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
            job_id: int, attempt: int, *, heartbeat_s: float = 1.0) -> str:
    """Run one claimed job to its end; returns the final status."""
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
            flag = queue.heartbeat(factory, job_id, attempt, progress=live.progress, stage=live.stage, log=live.take_log())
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
                     cancel=lambda: live.cancelled, log=log)
    thread = threading.Thread(target=beat, name=f"heartbeat-{job_id}", daemon=True)
    thread.start()
    executor = registry.get(kind)
    try:
        if executor is None:
            raise FlightIdError("unknown_job_kind", f"no executor for job kind {kind!r} in this worker")
        log(f"attempt {attempt}: {kind} started")
        result = executor.run(ctx)
        if live.cancelled and not live.lost:
            raise JobCancelled()
        stop.set()
        thread.join()
        results_file = work_dir / "out" / "results.json"
        ok = queue.complete(factory, job_id, attempt, result, persist=executor.persist,
                            result_path=str(results_file) if results_file.exists() else None,
                            log=live.take_log() + "succeeded\n")
        return "succeeded" if ok else "lost"
    except JobCancelled:
        stop.set()
        thread.join()
        queue.mark_cancelled(factory, job_id, attempt, log=live.take_log() + "cancelled while running\n")
        return "cancelled"
    except Exception as err:
        stop.set()
        thread.join()
        if live.cancelled and not live.lost:  # the library gave up because we asked it to
            queue.mark_cancelled(factory, job_id, attempt, log=live.take_log() + "cancelled while running\n")
            return "cancelled"
        if not isinstance(err, FlightIdError):  # a bug, not bad input: keep the traceback
            error = {"code": "internal_error", "detail": f"{type(err).__name__}: {err}"}
            queue.fail(factory, job_id, attempt, error, log=live.take_log() + traceback.format_exc())
            return "failed"
        error = {"code": err.code, "detail": str(err), "problems": [p.as_dict() for p in err.problems]}
        queue.fail(factory, job_id, attempt, error, log=live.take_log() + f"failed: {err}\n")
        return "failed"


def run_one(factory: sessionmaker[Session], store: BlobStore, registry: dict[str, Executor],
            job_id: int | None = None, worker: str = "inline") -> str | None:
    """Claim and run one job (``job_id`` or the oldest queued) in this process; None if none."""
    claimed = queue.claim(factory, worker, job_id)
    if claimed is None:
        return None
    return execute(factory, store, registry, *claimed)


def drain(factory: sessionmaker[Session], store: BlobStore, registry: dict[str, Executor]) -> int:
    """Run queued jobs in this process until none is left; returns how many ran."""
    n = 0
    while run_one(factory, store, registry) is not None:
        n += 1
    return n


def worker_main(database_url: str, data_dir: str, extra_executors: str, stop: Any,
                poll_s: float = 0.2, heartbeat_s: float = 1.0, stale_after_s: float = 30.0) -> None:
    """Entry point of a worker process: poll the queue until ``stop`` (an Event) is set."""
    engine = make_engine(database_url)
    factory = make_sessionmaker(engine)
    store = BlobStore(Path(data_dir))
    registry = load_registry(extra_executors)
    name = worker_name()
    parent = multiprocessing.parent_process()
    last_sweep = 0.0
    try:
        while not stop.is_set():
            if parent is not None and not parent.is_alive():
                return
            if time.monotonic() - last_sweep > stale_after_s / 2:
                queue.recover(factory, stale_after_s=stale_after_s)
                last_sweep = time.monotonic()
            claimed = queue.claim(factory, name)
            if claimed is None:
                stop.wait(poll_s)
                continue
            execute(factory, store, registry, *claimed, heartbeat_s=heartbeat_s)
    finally:
        engine.dispose()


def worker_name(pid: int | None = None) -> str:
    return f"{socket.gethostname()}:{pid or os.getpid()}"


class WorkerPool:
    """The worker processes of one service (spawn start method)."""

    def __init__(self, n: int, database_url: str, data_dir: Path, extra_executors: str = "",
                 heartbeat_s: float = 1.0, stale_after_s: float = 30.0) -> None:
        self._ctx = multiprocessing.get_context("spawn")
        self._stop = self._ctx.Event()
        self._args = (database_url, str(data_dir), extra_executors, self._stop)
        self._kwargs = {"heartbeat_s": heartbeat_s, "stale_after_s": stale_after_s}
        self.n = n
        self.processes: list[Any] = []

    def start(self) -> None:
        for i in range(self.n):
            p = self._ctx.Process(target=worker_main, args=self._args, kwargs=self._kwargs,
                                  name=f"flightid-worker-{i}", daemon=True)
            p.start()
            self.processes.append(p)

    def stop(self, factory: sessionmaker[Session], grace_s: float = 5.0) -> None:
        """Ask the workers to stop after their job; terminate those still busy after
        ``grace_s`` and give their jobs back to the queue without counting the attempt."""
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
