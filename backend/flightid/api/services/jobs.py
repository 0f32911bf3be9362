"""Jobs over REST: create (with result reuse), read, list, cancel, log."""

from __future__ import annotations

from pathlib import Path

from sqlalchemy import func, select
from sqlalchemy.orm import Session, defer

from flightid.api.auth import Principal
from flightid.api.deps import AppState
from flightid.api.problems import ApiError
from flightid.api.schemas import JobCreate, JobOut
from flightid.api.services.point_models import check_accepted
from flightid.db import models
from flightid.jobs import queue
from flightid.jobs.params import check_params


def job_out(job: models.Job, reused: bool = False) -> JobOut:
    has_result = job.status == "succeeded"
    return JobOut(id=job.id, kind=job.kind, status=job.status, campaign_id=job.campaign_id, params=job.params,
                  input_hashes=job.input_hashes, cache_key=job.cache_key, software_version=job.software_version,
                  progress=job.progress, stage=job.stage, result=job.result,
                  result_url=f"/api/jobs/{job.id}/result" if has_result else None, log_url=f"/api/jobs/{job.id}/log",
                  error=job.error, attempts=job.attempts, cancel_requested=job.cancel_requested, reused=reused,
                  created_by=job.creator.name if job.creator else None,
                  created_at=job.created_at, started_at=job.started_at, finished_at=job.finished_at)


def get_job(session: Session, job_id: int) -> models.Job:
    job = session.get(models.Job, job_id)
    if job is None:
        raise ApiError(404, "not_found", f"job {job_id} does not exist")
    return job


def create_job(state: AppState, session: Session, body: JobCreate, user: Principal,
               idempotency_key: str | None = None, client: str | None = None
               ) -> tuple[int, JobOut, dict[str, str]]:
    """Queue a job started by ``user`` for ``client`` (who asks, see
    :func:`flightid.api.middleware.client_key`). 202 Accepted with Location and Retry-After for a
    new (or still running) computation; 200 with the finished job when the same kind, parameters
    and inputs already succeeded (``reused`` true); 429 ``too_many_jobs`` when the client has its
    limit of active jobs. ``force`` computes again. Point models to stitch (the executor's ``approved_param``) must be
    accepted point models of the campaign (422 naming the id)."""
    executor = state.registry.get(body.kind)
    if executor is None:
        raise ApiError(422, "unknown_job_kind", f"unknown job kind {body.kind!r}", field="kind",
                       known=sorted(state.registry))
    unknown = sorted(set(body.params) - executor.params) if executor.params is not None else []
    if unknown:
        raise ApiError(422, "unknown_param", f"a {body.kind} job takes no parameter {unknown[0]!r} "
                       f"(it takes {sorted(executor.params or ()) or 'none'})", field=f"params.{unknown[0]}")
    if executor.params_model is not None:
        check_params(executor.params_model, body.params)  # FlightIdError -> 422 naming the field
    if executor.check_params is not None:
        executor.check_params(body.params)
    inputs: dict[str, str] = {}
    if body.campaign_id is not None:
        campaign = session.get(models.Campaign, body.campaign_id)
        if campaign is None:
            raise ApiError(404, "not_found", f"campaign {body.campaign_id} does not exist", field="campaign_id")
        inputs = dict(campaign.files or {})
    elif executor.needs_campaign:
        raise ApiError(422, "missing_campaign", f"a {body.kind} job needs a campaign_id", field="campaign_id")
    if executor.approved_param is not None and executor.approved_param in body.params:
        check_accepted(session, body.campaign_id, body.params[executor.approved_param],
                       f"params.{executor.approved_param}")
    limit = state.settings.max_active_jobs_per_client
    if client is not None and limit and active_jobs(session, client) >= limit:
        raise ApiError(429, "too_many_jobs", f"{limit} jobs of yours are queued or running: wait for one to end "
                       "(or cancel one)", headers={"Retry-After": str(max(1, state.settings.retry_after_s) * 10)})
    job, reused = queue.enqueue(session, kind=body.kind, params=body.params, campaign_id=body.campaign_id,
                                input_hashes=inputs, force=body.force, idempotency_key=None if reused_key(session, idempotency_key) else idempotency_key)
    if not reused:  # the relationship (not only the id), so nothing is read after the commit
        job.creator = session.get(models.User, user.id) if user.id is not None else None
        if job.client is None:
            job.client = client
    session.commit()
    headers = {"Location": f"/api/jobs/{job.id}"}
    if job.status == "succeeded":
        return 200, job_out(job, reused), headers
    return 202, job_out(job, reused), headers | {"Retry-After": str(state.settings.retry_after_s)}


def active_jobs(session: Session, client: str) -> int:
    return session.scalar(select(func.count()).select_from(models.Job)
                          .where(models.Job.client == client, models.Job.status.in_(("queued", "running")))) or 0


def reused_key(session: Session, key: str | None) -> bool:
    return key is not None and session.scalar(select(models.Job.id).where(models.Job.idempotency_key == key)) is not None


def list_jobs(session: Session, campaign_id: int | None, status: str | None, kind: str | None,
              limit: int, offset: int) -> list[JobOut]:
    q = select(models.Job).options(defer(models.Job.log)).order_by(models.Job.id.desc()).limit(limit).offset(offset)
    if campaign_id is not None:
        q = q.where(models.Job.campaign_id == campaign_id)
    if status is not None:
        q = q.where(models.Job.status == status)
    if kind is not None:
        q = q.where(models.Job.kind == kind)
    return [job_out(j) for j in session.scalars(q)]


def cancel_job(session: Session, job_id: int) -> tuple[int, JobOut]:
    """DELETE: a queued job is cancelled at once (200); a running one gets the cancel flag its
    executor polls (202); a finished job is a 409."""
    job = session.scalar(select(models.Job).where(models.Job.id == job_id).with_for_update())
    if job is None:
        raise ApiError(404, "not_found", f"job {job_id} does not exist")
    if job.status in queue.TERMINAL:
        raise ApiError(409, "job_finished", f"job {job_id} is already {job.status}")
    queue.cancel(session, job)
    session.commit()
    return (200 if job.status == "cancelled" else 202), job_out(job)


def result_file(job: models.Job) -> Path | None:
    if job.status != "succeeded":
        raise ApiError(409, "no_result", f"job {job.id} is {job.status}: no result yet")
    path = Path(job.result_path) if job.result_path else None
    return path if path is not None and path.is_file() else None
