"""/api/point-models"""

from __future__ import annotations

from typing import Annotated, Literal

from fastapi import APIRouter, Header, Query, Response

from flightid.api.auth import Reviewer
from flightid.api.deps import ReadDb, State, WriteDb
from flightid.api.params import IdPath, IdQuery, NameQuery
from flightid.api.problems import responses
from flightid.api.schemas import (
    PointModelDetail,
    PointModelOut,
    ReviewIn,
    ReviewOut,
    ReviewResult,
)
from flightid.api.services import point_models as svc

router = APIRouter(prefix="/api/point-models", tags=["point models"])


@router.get("", response_model=list[PointModelOut])
def list_point_models(db: ReadDb, campaign_id: IdQuery = None, test_point: NameQuery = None, axis: NameQuery = None,
                      status: Literal["provisional", "accepted", "rejected"] | None = None,
                      latest: bool = False) -> list[PointModelOut]:
    """All versions, or with ``latest=true`` the newest version of each (test point, loading, axis)."""
    return svc.list_point_models(db, campaign_id, test_point, axis, status, latest)


@router.get("/{pm_id}", response_model=PointModelDetail, response_model_exclude_unset=True)
def get_point_model(pm_id: IdPath, db: ReadDb, response: Response,
                    include: Annotated[list[Literal["time_histories", "data"]], Query(
                        description="also the verification time histories and/or the whole stored dict")] = []) -> PointModelDetail:  # noqa: B006
    """Parameter table, costs, modes, flags, verification (JRMS), the frequency responses with
    their model fits; the ``ETag`` header to send back with a review decision. Fields the stored
    point model does not have are left out (their types: :mod:`flightid.results`)."""
    pm = svc.get_point_model(db, pm_id)
    response.headers["ETag"] = pm.etag
    return svc.point_model_detail(pm, set(include))


@router.post("/{pm_id}/review", response_model=ReviewResult, responses=responses(409, 412, 422, 428))
def review_point_model(pm_id: IdPath, body: ReviewIn, user: Reviewer, state: State, db: WriteDb, response: Response,
                       if_match: Annotated[str | None, Header(alias="If-Match", max_length=200)] = None) -> ReviewResult:
    """Accept or reject, as the signed-in reviewer (the audit trail names them). Needs
    ``If-Match: <ETag>``: 428 without it, 412 when stale; 403 for a model of a job the reviewer
    started (unless the setting ``allow_self_approval``); 422 ``note_required`` (field ``note``)
    for an accept without a note of a model whose diagnostics say its data is inadequate."""
    out = svc.review(db, pm_id, if_match, body, user, allow_self_approval=state.settings.allow_self_approval)
    response.headers["ETag"] = out.point_model.etag
    return out


@router.get("/{pm_id}/reviews", response_model=list[ReviewOut])
def list_reviews(pm_id: IdPath, db: ReadDb) -> list[ReviewOut]:
    """The audit trail: every decision, oldest first."""
    return svc.list_reviews(db, pm_id)
