"""/api/records"""

from __future__ import annotations

from typing import Annotated, Literal

from fastapi import APIRouter, File, Form, Query, Request, Response, UploadFile

from flightid.api.deps import (
    FORM_JSON_BYTES,
    IdempotencyKey,
    ReadDb,
    State,
    WriteDb,
    json_form_field,
)
from flightid.api.params import IdPath, IdQuery, Offset
from flightid.api.problems import responses
from flightid.api.schemas import MAX_ID, ChannelsOut, RecordOut, RecordUploadOut
from flightid.api.services import records as svc
from flightid.api.services.idempotency import respond

router = APIRouter(prefix="/api/records", tags=["records"])


@router.post("", status_code=201, response_model=RecordUploadOut,
             responses={200: {"model": RecordUploadOut, "description": "the same file was stored before"}})
def upload_record(request: Request, state: State, db: WriteDb,
                  file: Annotated[UploadFile, File(description="a CSV or HDF5 record file (docs/formats.md)")],
                  mapping: Annotated[str | None, Form(max_length=FORM_JSON_BYTES, description='JSON {"file column": "canonical name"}')] = None,
                  units: Annotated[str | None, Form(max_length=FORM_JSON_BYTES, description='JSON {"channel": "unit"} for columns without one')] = None,
                  metadata: Annotated[str | None, Form(max_length=FORM_JSON_BYTES, description="JSON metadata, wins over the file's header")] = None,
                  campaign_id: Annotated[int | None, Form(ge=1, le=MAX_ID)] = None, key: IdempotencyKey = None):
    """Upload one record file (an HDF5 file may hold several records); nothing is stored unless
    every record in it is valid."""
    m, u, meta = json_form_field("mapping", mapping), json_form_field("units", units), json_form_field("metadata", metadata)

    def compute():
        status, out = svc.upload_record(state, db, file.file, file.filename, mapping=m, units=u, metadata=meta,
                                        campaign_id=campaign_id)
        return status, out, {"Location": f"/api/records/{out.records[0].id}"} if out.records else {}
    return respond(state, db, key, "POST", request.url.path, compute,
                   content=[file.filename, file.file, m, u, meta, campaign_id])


@router.get("", response_model=list[RecordOut])
def list_records(db: ReadDb, campaign_id: IdQuery = None, limit: Annotated[int, Query(ge=1, le=1000)] = 200,
                 offset: Offset = 0) -> list[RecordOut]:
    return svc.list_records(db, campaign_id, limit, offset)


@router.get("/{record_id}", response_model=RecordOut)
def get_record(record_id: IdPath, db: ReadDb) -> RecordOut:
    return svc.record_out(svc.get_record(db, record_id))


@router.get("/{record_id}/channels", response_model=ChannelsOut)
def get_channels(record_id: IdPath, state: State, db: ReadDb,
                 names: Annotated[str | None, Query(max_length=4000, description="comma-separated channel names; all when absent")] = None,
                 max_points: Annotated[int, Query(ge=2, le=200_000)] = 2000,
                 method: Annotated[Literal["minmax", "stride"], Query(description="minmax: per bucket the smallest and "
                                   "largest sample (peaks kept); stride: every k-th sample")] = "minmax") -> ChannelsOut:
    """Channel time histories for plotting, at most ``max_points`` samples per channel."""
    wanted = [n.strip() for n in names.split(",") if n.strip()] if names else None
    return svc.channels(state, db, record_id, wanted, max_points, method)


@router.delete("/{record_id}", status_code=204, responses=responses(409))
def delete_record(record_id: IdPath, state: State, db: WriteDb) -> Response:
    """Delete a record no campaign and no job uses (409 otherwise)."""
    svc.delete_record(state, db, record_id)
    return Response(status_code=204)
