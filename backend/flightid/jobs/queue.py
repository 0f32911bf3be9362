"""The job queue on the service database: enqueue, claim, heartbeat, complete, fail, cancel,
recover. Short write transactions only (``BEGIN IMMEDIATE`` on SQLite, row locks on PostgreSQL); nothing here computes.

``Job.attempts`` is the fencing token: :func:`claim` increments it, and every later write of the
worker (:func:`heartbeat`, :func:`complete`, :func:`fail`) names the attempt it claimed, so a worker
that was presumed dead can never overwrite the outcome of the attempt that replaced it.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from datetime import UTC, datetime, timedelta
from typing import Any

from sqlalchemy import select, update
from sqlalchemy.orm import Session, sessionmaker

from flightid import __version__
from flightid.db.models import Job

TERMINAL = ("succeeded", "failed", "cancelled")
MAX_ATTEMPTS = 2  # a job whose worker died twice is failed, not re-queued again
Persist = Callable[[Session, Job, dict[str, Any]], dict[str, Any] | None]


def _now() -> datetime:
    return datetime.now(UTC)


def cache_key(kind: str, params: dict[str, Any], input_hashes: dict[str, str], campaign_id: int | None = None,
              software_version: str = __version__) -> str:
    """sha256 of the job kind, the sorted parameters, the input files (campaign path -> sha256),
    the campaign and the software version: two jobs with the same key compute the same result.
    The campaign is part of it because a job stores its point models in its campaign."""
    doc = {"kind": kind, "params": params, "inputs": sorted(input_hashes.items()), "campaign": campaign_id,
           "version": software_version}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def enqueue(session: Session, *, kind: str, params: dict[str, Any], campaign_id: int | None,
            input_hashes: dict[str, str], idempotency_key: str | None = None,
            force: bool = False) -> tuple[Job, bool]:
    """Queue a job, or return the job that already has (or is computing) the same result.

    Returns ``(job, reused)``; ``reused`` is True when a succeeded, queued or running job with the
    same :func:`cache_key` exists (the newest one is returned). ``force`` reuses only a queued or
    running one: the result is computed again (a user who doubts the stored one).
    """
    key = cache_key(kind, params, input_hashes, campaign_id)
    statuses = ("queued", "running") if force else ("succeeded", "queued", "running")
    existing = session.scalar(
        select(Job).where(Job.cache_key == key, Job.status.in_(statuses))
        .order_by(Job.id.desc()).limit(1)
    )
    if existing is not None:
        return existing, True
    job = Job(kind=kind, params=params, campaign_id=campaign_id, input_hashes=input_hashes, cache_key=key,
              software_version=__version__, status="queued", progress=0.0, stage="queued", log="",
              attempts=0, cancel_requested=False, idempotency_key=idempotency_key)
    session.add(job)
    session.flush()
    return job, False


def claim(factory: sessionmaker[Session], worker: str, job_id: int | None = None) -> tuple[int, int] | None:
    """Atomically move the oldest queued job (or ``job_id``) to ``running``.

    Returns ``(job_id, attempt)`` or None when nothing is queued. One ``UPDATE ... WHERE id =
    (SELECT ... LIMIT 1) AND status = 'queued' RETURNING``: two workers never get the same job.
    On SQLite the write transaction (``BEGIN IMMEDIATE``) serialises the claims. On PostgreSQL the
    subquery takes the row lock ``FOR UPDATE SKIP LOCKED``: a concurrent claim skips the job this
    one is taking and gets the next, instead of waiting for it and then finding it running.
    """
    pick = select(Job.id).where(Job.status == "queued")
    if job_id is not None:
        pick = pick.where(Job.id == job_id)
    if factory.kw["bind"].dialect.name == "postgresql":
        pick = pick.with_for_update(skip_locked=True)
    now = _now()
    stmt = (update(Job).where(Job.id == pick.order_by(Job.id).limit(1).scalar_subquery(), Job.status == "queued")
            .values(status="running", attempts=Job.attempts + 1, started_at=now, heartbeat_at=now,
                    worker=worker, stage="started")
            .returning(Job.id, Job.attempts)
            .execution_options(synchronize_session=False))
    with factory.begin() as session:
        row = session.execute(stmt).first()
    return (row[0], row[1]) if row else None


def _owned(job_id: int, attempt: int) -> Any:
    return (Job.id == job_id) & (Job.attempts == attempt) & (Job.status == "running")


def heartbeat(factory: sessionmaker[Session], job_id: int, attempt: int, *, progress: float | None = None,
              stage: str | None = None, log: str = "") -> bool | None:
    """Record liveness, progress and new log text. Returns the cancel flag, or None when this
    attempt no longer owns the job."""
    with factory.begin() as session:
        job = session.scalar(select(Job).where(_owned(job_id, attempt)))
        if job is None:
            return None
        job.heartbeat_at = _now()
        if progress is not None:
            job.progress = float(progress)
        if stage is not None:
            job.stage = stage
        if log:
            job.log = (job.log or "") + log
        return job.cancel_requested


def _finish(factory: sessionmaker[Session], job_id: int, attempt: int, status: str, log: str,
            apply: Callable[[Session, Job], None]) -> bool:
    with factory.begin() as session:
        job = session.scalar(select(Job).where(_owned(job_id, attempt)))
        if job is None:
            return False
        apply(session, job)
        job.status = status
        job.finished_at = _now()
        job.log = (job.log or "") + log
        return True


def complete(factory: sessionmaker[Session], job_id: int, attempt: int, result: dict[str, Any], *,
             result_path: str | None = None, persist: Persist | None = None, log: str = "") -> bool:
    """Mark the job succeeded; ``persist`` stores derived rows (point models...) in the same
    transaction and may replace the stored result. False if this attempt lost the job."""
    def apply(session: Session, job: Job) -> None:
        stored = persist(session, job, result) if persist is not None else None
        job.result = stored if stored is not None else result
        job.result_path = result_path
        job.progress, job.stage = 1.0, "done"
    return _finish(factory, job_id, attempt, "succeeded", log, apply)


def fail(factory: sessionmaker[Session], job_id: int, attempt: int, error: dict[str, Any], *, log: str = "") -> bool:
    """Mark the job failed with ``error`` ({code, detail, problems?})."""
    def apply(_session: Session, job: Job) -> None:
        job.error, job.stage = error, "failed"
    return _finish(factory, job_id, attempt, "failed", log, apply)


def mark_cancelled(factory: sessionmaker[Session], job_id: int, attempt: int, *, log: str = "") -> bool:
    def apply(_session: Session, job: Job) -> None:
        job.stage = "cancelled"
    return _finish(factory, job_id, attempt, "cancelled", log, apply)


def cancel(session: Session, job: Job) -> Job:
    """Cancel: a queued job at once, a running one by setting the flag its executor polls.
    A finished job is left as it is."""
    if job.status == "queued":
        job.status, job.stage, job.finished_at = "cancelled", "cancelled", _now()
        job.log = (job.log or "") + "cancelled before it started\n"
    elif job.status == "running":
        job.cancel_requested = True
    return job


def recover(factory: sessionmaker[Session], *, stale_after_s: float | None = None,
            workers: list[str] | None = None, penalty: bool = True) -> list[int]:
    """Re-queue running jobs whose worker is gone: all of them (start-up, ``stale_after_s`` None),
    those with a heartbeat older than ``stale_after_s``, or those of ``workers``.

    With ``penalty`` a job gets one more attempt and then fails with "worker died twice";
    without (clean shutdown) the attempt is given back.
    """
    q = select(Job).where(Job.status == "running")
    if stale_after_s is not None:
        q = q.where(Job.heartbeat_at < _now() - timedelta(seconds=stale_after_s))
    if workers is not None:
        q = q.where(Job.worker.in_(workers))
    touched = []
    with factory.begin() as session:
        for job in session.scalars(q):
            touched.append(job.id)
            job.heartbeat_at = None
            if not penalty:
                job.status, job.stage, job.attempts = "queued", "queued", job.attempts - 1
                job.log = (job.log or "") + "re-queued at shutdown\n"
            elif job.attempts >= MAX_ATTEMPTS:
                job.status, job.stage, job.finished_at = "failed", "failed", _now()
                job.error = {"code": "worker_died", "detail": "worker died twice while running this job"}
                job.log = (job.log or "") + "worker died twice: failed\n"
            else:
                job.status, job.stage = "queued", "queued"
                job.log = (job.log or "") + f"worker {job.worker} died: re-queued\n"
    return touched
