"""Point models: list, read (with ETag), review decisions guarded by If-Match, audit trail."""

from __future__ import annotations

from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session, defer

from flightid.api.auth import Principal
from flightid.api.problems import ApiError
from flightid.api.schemas import (
    PointModelDetail,
    PointModelOut,
    ReviewIn,
    ReviewOut,
    ReviewResult,
)
from flightid.db import models
from flightid.db.store import etag_of
from flightid.jobs.params import point_model_ids
from flightid.results import Verification, point_model

STATUS_OF_DECISION = {"accept": "accepted", "reject": "rejected"}


def summaries() -> Any:
    """``SELECT point_model`` without its ``data`` (a few hundred kB each: responses and
    verification time histories); lists need only the columns (``j_ave`` is one)."""
    return select(models.PointModel).options(defer(models.PointModel.data))


def point_model_out(pm: models.PointModel) -> PointModelOut:
    """The list view (columns only)."""
    j_ave = pm.j_ave
    return PointModelOut(id=pm.id, campaign_id=pm.campaign_id, test_point=pm.test_point, loading=pm.loading,
                         axis=pm.axis, version=pm.version, job_id=pm.job_id, status=pm.status, etag=pm.etag,
                         j_ave=float(j_ave) if isinstance(j_ave, (int, float)) else None, created_at=pm.created_at)


def point_model_detail(pm: models.PointModel, include: set[str] | frozenset[str] = frozenset()) -> PointModelDetail:
    """The review view of a stored point model (its ``data``, a :class:`flightid.results.PointModel`);
    ``include`` may add ``time_histories`` (the verification's measured and model time
    histories) and ``data`` (the whole stored point model)."""
    d = point_model({"id": f"{pm.test_point}/{pm.loading}/{pm.axis}", "test_point": pm.test_point,
                     "loading": pm.loading, "axis": pm.axis, **(pm.data or {})}, where=f"point_model {pm.id}")
    verification = d.verification
    if "time_histories" not in include:
        # left unset, so the answer (exclude_unset) has no time_histories key at all
        verification = Verification(**{k: getattr(verification, k) for k in verification.model_fields_set
                                       if k != "time_histories"})
    return PointModelDetail(**point_model_out(pm).model_dump(), alt_ft=d.alt_ft, kias=d.kias, mach=d.mach,
                            trim=d.trim, structure=d.structure, method=d.method, parameters=d.parameters,
                            costs=d.costs, bands=d.bands, j_total=d.j_total, modes=d.modes, flags=d.flags,
                            structure_log=d.structure_log, verification=verification,
                            diagnostics=d.diagnostics, responses=d.responses,
                            data=d if "data" in include else None)


def get_point_model(session: Session, pm_id: int, *, for_update: bool = False,
                    with_data: bool = True) -> models.PointModel:
    q = select(models.PointModel).where(models.PointModel.id == pm_id)
    if not with_data:
        q = q.options(defer(models.PointModel.data))
    pm = session.scalar(q.with_for_update() if for_update else q)
    if pm is None:
        raise ApiError(404, "not_found", f"point model {pm_id} does not exist")
    return pm


def list_point_models(session: Session, campaign_id: int | None, test_point: str | None, axis: str | None,
                      status: str | None, latest: bool) -> list[PointModelOut]:
    q = summaries().order_by(models.PointModel.campaign_id, models.PointModel.test_point,
                             models.PointModel.loading, models.PointModel.axis, models.PointModel.version)
    for column, value in ((models.PointModel.campaign_id, campaign_id), (models.PointModel.test_point, test_point),
                          (models.PointModel.axis, axis), (models.PointModel.status, status)):
        if value is not None:
            q = q.where(column == value)
    rows = list(session.scalars(q))
    if latest:
        newest = {(r.campaign_id, r.test_point, r.loading, r.axis): r for r in rows}
        rows = list(newest.values())
    return [point_model_out(pm) for pm in rows]


def check_accepted(session: Session, campaign_id: int | None, ids: Any, field: str) -> list[int]:
    """``ids`` as a job parameter naming point models to stitch: a non-empty list of distinct ids
    of accepted point models of ``campaign_id``, else 422 naming the field and the first bad id."""
    point_model_ids(ids, field)
    if campaign_id is None:
        raise ApiError(422, "missing_campaign", f"{field} needs the campaign_id of its point models", field="campaign_id")
    found = {pm.id: pm for pm in session.scalars(summaries().where(models.PointModel.id.in_(ids)))}
    for i in ids:
        pm = found.get(i)
        if pm is None or pm.campaign_id != campaign_id:
            raise ApiError(422, "unknown_point_model", f"{field}: point model {i} does not exist in campaign "
                           f"{campaign_id}", field=field, point_model_id=i)
        if pm.status != "accepted":
            raise ApiError(422, "not_accepted", f"{field}: point model {i} is {pm.status}, not accepted",
                           field=field, point_model_id=i)
    return ids


def inadequate_flags(data: Any) -> list[str]:
    """The "data inadequate for ..." flags of a stored point model's ``diagnostics`` (either
    identification path; docs/method.md §T6), empty when it has none or no diagnostics."""
    diag = (data or {}).get("diagnostics") if isinstance(data, dict) else None
    flags = diag.get("inadequate") if isinstance(diag, dict) else None
    return [str(f) for f in flags] if isinstance(flags, list) else []


def _strip(tag: str) -> str:
    tag = tag.strip()
    return tag[2:] if tag.startswith("W/") else tag


def review(session: Session, pm_id: int, if_match: str | None, body: ReviewIn, user: Principal, *,
           allow_self_approval: bool = False) -> ReviewResult:
    """Record ``user``'s accept/reject decision. ``If-Match`` must carry the model's current ETag:
    missing -> 428, stale -> 412. Accepting a model with data-adequacy flags
    (:func:`inadequate_flags`) needs a non-empty note (422 ``note_required``, field ``note``). A reviewer who started the job that identified the model may
    not decide on it (403 ``self_approval``) unless ``allow_self_approval``. Each decision is a
    new audit row; the ETag changes."""
    pm = get_point_model(session, pm_id, for_update=True, with_data=False)
    if not allow_self_approval and user.id is not None and pm.job_id is not None:
        started_by = session.scalar(select(models.Job.created_by).where(models.Job.id == pm.job_id))
        if started_by == user.id:
            raise ApiError(403, "self_approval", f"{user.name} started job {pm.job_id}, which identified this "
                           "point model: another reviewer must decide on it")
    if not if_match:
        raise ApiError(428, "precondition_required", "send If-Match with the point model's ETag (GET it first)")
    if pm.etag not in {_strip(t) for t in if_match.split(",")}:
        raise ApiError(412, "etag_mismatch", "the point model changed since you read it: GET it again and re-decide")
    if body.decision == "accept" and not body.note.strip():
        flags = inadequate_flags(session.scalar(select(models.PointModel.data).where(models.PointModel.id == pm.id)))
        if flags:
            raise ApiError(422, "note_required", f"this point model has {len(flags)} data-adequacy flag(s) "
                           f"({flags[0]}{'; ...' if len(flags) > 1 else ''}): accepting it needs a note saying why "
                           "the data supports it", field="note")
    row = models.Review(point_model_id=pm.id, decision=body.decision, reviewer=user.name, reviewer_id=user.id,
                        note=body.note, etag_before=pm.etag)
    session.add(row)
    session.flush()
    pm.status = STATUS_OF_DECISION[body.decision]
    pm.etag = etag_of(pm, row.id)
    session.commit()
    return ReviewResult(point_model=point_model_out(pm), review=ReviewOut.model_validate(row))


def list_reviews(session: Session, pm_id: int) -> list[ReviewOut]:
    get_point_model(session, pm_id, with_data=False)
    q = select(models.Review).where(models.Review.point_model_id == pm_id).order_by(models.Review.id)
    return [ReviewOut.model_validate(r) for r in session.scalars(q)]
