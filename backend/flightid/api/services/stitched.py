"""Stitched models: built by a ``stitch`` job from accepted point models only; read; export.

The stitch job runs the one pipeline (``run_pipeline(only_approved=...)``), which writes the
exports itself (``flightid.stitch.export``: JSON, HDF5, a CSV folder); an export request sends
that file as it is (the CSV folder zipped), so the service's export is the offline pipeline's
export for the same inputs. Its provenance names the accepted point models, their reviewers and
approval times (handed to the pipeline as ``source``), the software version and the input file
hashes. :func:`provenance` gives the same facts from the database for the API."""

from __future__ import annotations

import io
import zipfile
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session, defer

from flightid import __version__
from flightid.api.auth import Principal
from flightid.api.deps import AppState
from flightid.api.problems import ApiError
from flightid.api.schemas import JobCreate, JobOut, StitchedOut
from flightid.api.services.jobs import create_job
from flightid.db import models
from flightid.stitch.tables import coverage_refusal

EXPORT_MEDIA = {"json": "application/json", "csv": "application/zip", "hdf5": "application/x-hdf5"}


def accepted_point_models(session: Session, campaign_id: int) -> list[models.PointModel]:
    """For each (test point, loading, axis) the newest accepted version."""
    q = (select(models.PointModel).options(defer(models.PointModel.data))
         .where(models.PointModel.campaign_id == campaign_id, models.PointModel.status == "accepted")
         .order_by(models.PointModel.version))
    newest = {(p.test_point, p.loading, p.axis): p for p in session.scalars(q)}
    return sorted(newest.values(), key=lambda p: p.id)


def refusal(session: Session, campaign_id: int, accepted: list[models.PointModel]) -> str | None:
    """Why no stitched model can be built from the accepted point models (an axis without
    any), naming the point models that are not accepted; None when a build may go ahead
    (the job then checks that the anchors trim before it reads any record)."""
    q = select(models.PointModel.test_point, models.PointModel.loading).where(
        models.PointModel.campaign_id == campaign_id).distinct()
    points = sorted(f"{tp}/{ld}" for tp, ld in session.execute(q))
    return coverage_refusal([f"{p.test_point}/{p.loading}/{p.axis}" for p in accepted], points)


def build(state: AppState, session: Session, campaign_id: int, user: Principal,
          client: str | None = None) -> tuple[int, JobOut, dict[str, str]]:
    if session.get(models.Campaign, campaign_id) is None:
        raise ApiError(404, "not_found", f"campaign {campaign_id} does not exist")
    pms = accepted_point_models(session, campaign_id)
    if not pms:
        raise ApiError(409, "no_accepted_point_models",
                       f"campaign {campaign_id} has no accepted point model: review the point models first")
    why = refusal(session, campaign_id, pms)
    if why:
        raise ApiError(409, "stitch_refused", why, field="point_models")
    params = {"point_model_ids": [p.id for p in pms], "etags": [p.etag for p in pms]}
    return create_job(state, session, JobCreate(kind="stitch", campaign_id=campaign_id, params=params), user,
                      client=client)


STITCHED_PARTS = ("tables", "validation", "trends", "anchor_check", "trim_check", "trim_fits", "inertia_ratio",
                  "provenance")


def stitched_out(session: Session, row: models.StitchedModel, parts: set[str] | None = None) -> StitchedOut:
    """The stored stitched model; ``parts`` limits the bulky fields (all of them when None)."""
    d = row.data or {}
    job = session.get(models.Job, row.job_id) if row.job_id else None
    formats = ((job.result or {}).get("exports") or {}) if job else {}
    return StitchedOut(id=row.id, campaign_id=row.campaign_id, job_id=row.job_id, point_model_ids=row.point_model_ids,
                       created_at=row.created_at, reference_loading=d.get("reference_loading"),
                       ref_alt_ft=d.get("ref_alt_ft"), tau_f_s=d.get("tau_f_s"), anchors=d.get("anchors"),
                       **{k: d.get(k) for k in STITCHED_PARTS if parts is None or k in parts},
                       approvals=provenance(session, row)["point_models"],
                       exports={f: f"/api/stitched-models/{row.id}/export?format={f}" for f in formats})


def get_stitched(session: Session, sm_id: int, *, with_data: bool = True) -> models.StitchedModel:
    q = select(models.StitchedModel).where(models.StitchedModel.id == sm_id)
    row = session.scalar(q if with_data else q.options(defer(models.StitchedModel.data)))
    if row is None:
        raise ApiError(404, "not_found", f"stitched model {sm_id} does not exist")
    return row


def list_stitched(session: Session, campaign_id: int | None) -> list[StitchedOut]:
    q = select(models.StitchedModel).order_by(models.StitchedModel.id)
    if campaign_id is not None:
        q = q.where(models.StitchedModel.campaign_id == campaign_id)
    return [stitched_out(session, r, set()) for r in session.scalars(q)]


def provenance(session: Session, row: models.StitchedModel) -> dict[str, Any]:
    """Which point models, who accepted them and when, software version, input file hashes."""
    pms = session.scalars(select(models.PointModel).options(defer(models.PointModel.data))
                          .where(models.PointModel.id.in_(row.point_model_ids))).all()
    items = []
    for pm in sorted(pms, key=lambda p: p.id):
        accept = session.scalar(select(models.Review).where(models.Review.point_model_id == pm.id,
                                                            models.Review.decision == "accept")
                                .order_by(models.Review.id.desc()).limit(1))
        items.append({"id": pm.id, "test_point": pm.test_point, "loading": pm.loading, "axis": pm.axis,
                      "version": pm.version, "job_id": pm.job_id,
                      "accepted_by": accept.reviewer if accept else None,
                      "accepted_at": accept.created_at.isoformat() if accept else None})
    job = session.get(models.Job, row.job_id) if row.job_id else None
    campaign = session.get(models.Campaign, row.campaign_id)
    return {"stitched_model_id": row.id, "campaign_id": row.campaign_id, "point_models": items,
            "software_version": job.software_version if job else __version__, "stitch_job_id": row.job_id,
            "input_files": dict(campaign.files or {}) if campaign else {}}


def export(state: AppState, session: Session, sm_id: int, fmt: str) -> tuple[bytes, str, str]:
    """The stitch job's export in ``fmt``: (content, media type, file name)."""
    row = get_stitched(session, sm_id, with_data=False)  # the file is all it needs
    job = session.get(models.Job, row.job_id) if row.job_id else None
    rel = ((job.result or {}).get("exports") or {}).get(fmt) if job else None
    path = state.store.job_dir(job.id) / rel if rel and job is not None else None
    if path is None or not path.exists():
        raise ApiError(404, "no_export", f"stitched model {sm_id} has no {fmt} export (not built by a stitch job, "
                       "or its files were removed)")
    name = f"stitched_{row.id}." + {"csv": "zip", "json": "json", "hdf5": "h5"}[fmt]
    if fmt != "csv":
        return path.read_bytes(), EXPORT_MEDIA[fmt], name
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for file in sorted(path.iterdir()):
            zf.write(file, file.name)
    return buf.getvalue(), EXPORT_MEDIA[fmt], name
