"""/api/stitched-models"""

from __future__ import annotations

from typing import Annotated, Literal

from fastapi import APIRouter, Query, Request, Response

from flightid.api.auth import CurrentUser
from flightid.api.deps import IdempotencyKey, ReadDb, State, WriteDb
from flightid.api.middleware import client_key
from flightid.api.params import IdPath, IdQuery
from flightid.api.problems import responses
from flightid.api.schemas import JobOut, StitchCreate, StitchedOut
from flightid.api.services import stitched as svc
from flightid.api.services.idempotency import respond

router = APIRouter(prefix="/api/stitched-models", tags=["stitched models"])


@router.post("", status_code=202, response_model=JobOut, responses=responses(409))
def build_stitched(body: StitchCreate, request: Request, user: CurrentUser, state: State, db: WriteDb,
                   key: IdempotencyKey = None):
    """Queue a ``stitch`` job over the newest accepted point model of each test point and axis;
    409 when none is accepted. The job's result names the new stitched model."""
    return respond(state, db, key, "POST", request.url.path,
                   lambda: svc.build(state, db, body.campaign_id, user, client_key(request.scope)), content=[body])


@router.get("", response_model=list[StitchedOut])
def list_stitched(db: ReadDb, campaign_id: IdQuery = None) -> list[StitchedOut]:
    """The stitched models (without their bulky parts: GET one for those)."""
    return svc.list_stitched(db, campaign_id)


@router.get("/{sm_id}", response_model=StitchedOut)
def get_stitched(sm_id: IdPath, db: ReadDb,
                 include: Annotated[list[Literal[svc.STITCHED_PARTS]] | None, Query(  # type: ignore[valid-type]
                     description="only these bulky parts (default: all)")] = None) -> StitchedOut:
    """Tables, validation (JRMS per validation record), trends, checks, provenance, who accepted
    the point models it is built from, export links."""
    return svc.stitched_out(db, svc.get_stitched(db, sm_id), set(include) if include is not None else None)


@router.get("/{sm_id}/export", responses={200: {"description": "the model file", "content": {
    media: {} for media in svc.EXPORT_MEDIA.values()}}})
def export_stitched(sm_id: IdPath, state: State, db: ReadDb, format: Literal["csv", "json", "hdf5"] = "json") -> Response:
    """The model file with its provenance as the stitch job's pipeline wrote it (csv = a zip of
    ``derivatives.csv`` and ``trim.csv``)."""
    content, media_type, name = svc.export(state, db, sm_id, format)
    return Response(content, media_type=media_type, headers={"Content-Disposition": f'attachment; filename="{name}"'})
