"""/api/jobs"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, Request
from fastapi.responses import FileResponse, JSONResponse, PlainTextResponse

from flightid.api.auth import CurrentUser
from flightid.api.deps import IdempotencyKey, ReadDb, State, WriteDb
from flightid.api.middleware import client_key
from flightid.api.params import IdPath, IdQuery, NameQuery, Offset
from flightid.api.problems import responses
from flightid.api.schemas import JobCreate, JobOut, JobStatus
from flightid.api.services import jobs as svc
from flightid.api.services.idempotency import respond

router = APIRouter(prefix="/api/jobs", tags=["jobs"])


@router.post("", status_code=202, response_model=JobOut,
             responses={200: {"model": JobOut, "description": "the same job already succeeded: its result is reused"},
                        **responses(501)})
def create_job(body: JobCreate, request: Request, user: CurrentUser, state: State, db: WriteDb,
               key: IdempotencyKey = None):
    """Queue a job: 202 + Location + Retry-After; 200 with the earlier job when the same kind,
    parameters and input files already succeeded. Poll the Location until ``status`` is final.
    ``params.only_approved`` (pipeline and stage kinds) is a list of ids of accepted point models
    of the campaign; the job stitches exactly those."""
    return respond(state, db, key, "POST", request.url.path,
                   lambda: svc.create_job(state, db, body, user, key, client_key(request.scope)), content=[body])


@router.get("", response_model=list[JobOut])
def list_jobs(db: ReadDb, campaign_id: IdQuery = None, status: JobStatus | None = None, kind: NameQuery = None,
              limit: Annotated[int, Query(ge=1, le=1000)] = 100, offset: Offset = 0) -> list[JobOut]:
    return svc.list_jobs(db, campaign_id, status, kind, limit, offset)


@router.get("/{job_id}", response_model=JobOut)
def get_job(job_id: IdPath, db: ReadDb) -> JobOut:
    return svc.job_out(svc.get_job(db, job_id))


@router.delete("/{job_id}", response_model=JobOut, responses={202: {"model": JobOut, "description": "cancel requested"},
                                                                         **responses(409)})
def cancel_job(job_id: IdPath, db: WriteDb) -> JSONResponse:
    """Cancel: a queued job at once (200), a running one at its next check (202)."""
    status, out = svc.cancel_job(db, job_id)
    return JSONResponse(out.model_dump(mode="json"), status_code=status)


@router.get("/{job_id}/log", response_class=PlainTextResponse)
def get_log(job_id: IdPath, db: ReadDb) -> str:
    return svc.get_job(db, job_id).log or ""


@router.get("/{job_id}/result", responses=responses(409))
def get_result(job_id: IdPath, db: ReadDb):
    """The full result: the job's results.json when it wrote one, else its stored result."""
    job = svc.get_job(db, job_id)
    path = svc.result_file(job)
    if path is not None:
        return FileResponse(path, media_type="application/json")
    return JSONResponse(job.result or {})
