"""/api/campaigns"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, File, Form, Request, UploadFile

from flightid.api.deps import IdempotencyKey, ReadDb, State, WriteDb
from flightid.api.params import IdPath
from flightid.api.problems import ApiError, responses
from flightid.api.schemas import (
    CampaignCreate,
    CampaignDetail,
    CampaignOut,
    CampaignUploadOut,
    RecordAttach,
)
from flightid.api.services import campaigns as svc
from flightid.api.services.idempotency import respond

router = APIRouter(prefix="/api/campaigns", tags=["campaigns"])


@router.post("", status_code=201, response_model=CampaignOut)
def create_campaign(body: CampaignCreate, db: WriteDb) -> CampaignOut:
    """An empty campaign (records can be attached with POST /api/records?campaign_id=...)."""
    return svc.create_campaign(db, body.name)


@router.post("/upload", status_code=201, response_model=CampaignUploadOut,
             responses={200: {"model": CampaignUploadOut, "description": "the same files were stored before"}})
def upload_campaign(request: Request, state: State, db: WriteDb, key: IdempotencyKey = None,
                    files: Annotated[list[UploadFile] | None, File(description="campaign.toml and its record files, "
                                     "or one zip of the campaign folder, or one HDF5 with the manifest in its "
                                     "root attribute 'campaign.toml'")] = None,
                    manifest: Annotated[UploadFile | None, File(description="the manifest, if not among files")] = None,
                    name: Annotated[str | None, Form(max_length=200)] = None):
    """Upload a whole campaign; every record is validated before anything is stored. The same
    files uploaded again give the stored campaign (200, ``created`` false)."""
    parts = ([(manifest.filename or "campaign.toml", manifest.file)] if manifest else []) + \
            [(f.filename, f.file) for f in files or []]
    if not parts:
        raise ApiError(422, "missing_files", "send the campaign as multipart field 'files' (and 'manifest')")

    def compute():
        status, out = svc.upload_campaign(state, db, parts, name)
        return status, out, {"Location": f"/api/campaigns/{out.id}"}
    return respond(state, db, key, "POST", request.url.path, compute,
                   content=[name, *(x for part in parts for x in part)])


@router.get("", response_model=list[CampaignOut])
def list_campaigns(db: ReadDb) -> list[CampaignOut]:
    return svc.list_campaigns(db)


@router.get("/{campaign_id:int}", response_model=CampaignDetail)
def get_campaign(campaign_id: IdPath, db: ReadDb) -> CampaignDetail:
    """The overview: test points with records and point-model review status, records, jobs."""
    return svc.campaign_detail(db, campaign_id)


@router.post("/{campaign_id:int}/records", response_model=CampaignDetail, responses=responses(404, 409, 422))
def attach_record(campaign_id: IdPath, body: RecordAttach, state: State, db: WriteDb) -> CampaignDetail:
    """Put a stored record (POST /api/records) into the campaign's manifest as a record of a
    test point; the next pipeline job uses it. Refused (nothing changes) when the test point is
    not the manifest's or the record lacks a channel its maneuver needs."""
    return svc.attach_record(state, db, campaign_id, body)
