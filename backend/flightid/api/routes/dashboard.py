"""Read endpoints shaped for the dashboard's plots (issue 8); the logic lives in
``flightid.api.services.dashboard``. All under ``/api/dashboard``; nothing here writes."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, File, Form, UploadFile

from flightid.api.deps import FORM_JSON_BYTES, ReadDb, State, json_form_field
from flightid.api.params import IdPath, ListQuery, NameQuery
from flightid.api.services import dashboard as svc

router = APIRouter(prefix="/api/dashboard", tags=["dashboard"])


def _str_object(name: str, text: str | None) -> dict[str, str] | None:
    """A JSON-object form field with its keys and values as strings (mapping, units)."""
    value = json_form_field(name, text)
    return None if value is None else {str(k): str(v) for k, v in value.items()}


@router.get("/channels")
def channels() -> dict[str, Any]:
    """Canonical channel names with their engine units (the mapping editor's choices)."""
    return svc.channel_catalogue()


@router.post("/records/preview")
def preview(state: State, file: Annotated[UploadFile, File()],
            mapping: Annotated[str | None, Form(max_length=FORM_JSON_BYTES)] = None, units: Annotated[str | None, Form(max_length=FORM_JSON_BYTES)] = None) -> dict[str, Any]:
    """Dry run of a record upload: columns, units, first rows and the reader's problems (with file,
    row and column); stores nothing."""
    return svc.preview_upload(state, file.file, file.filename, _str_object("mapping", mapping),
                              _str_object("units", units))


@router.get("/campaigns/{campaign_id}/overview")
def overview(campaign_id: IdPath, db: ReadDb) -> dict[str, Any]:
    """Envelope map (altitude vs Mach by review status) and per test point records, models, jobs."""
    return svc.overview(db, campaign_id)


@router.get("/point-models/{pm_id}/plots")
def point_model_plots(pm_id: IdPath, db: ReadDb) -> dict[str, Any]:
    """Parameter, cost and mode rows with the guidelines; fitted responses; verification."""
    return svc.point_model_plots(db, pm_id)


@router.get("/campaigns/{campaign_id}/checks")
def checks(campaign_id: IdPath, db: ReadDb, test_point: NameQuery = None) -> dict[str, Any]:
    """Kinematic consistency and input cross-correlation of one test point (default: the first)."""
    return svc.checks(db, campaign_id, test_point)


@router.get("/campaigns/{campaign_id}/frequency-responses")
def frequency_responses(campaign_id: IdPath, db: ReadDb, test_point: NameQuery = None,
                        axis: NameQuery = None) -> dict[str, Any]:
    """Windows vs composite, direct vs JIO, and data vs model fits of one test point and axis."""
    return svc.frequency_responses(db, campaign_id, test_point, axis)


@router.get("/campaigns/{campaign_id}/trends")
def trends(campaign_id: IdPath, db: ReadDb, derivatives: ListQuery = None) -> dict[str, Any]:
    """Derivatives, eigenvalues and responses over airspeed; Cm_alpha and Cm_u over Mach."""
    names = [d.strip() for d in derivatives.split(",") if d.strip()] if derivatives else None
    return svc.trends(db, campaign_id, names)


@router.get("/campaigns/{campaign_id}/stitched")
def stitched(campaign_id: IdPath, db: ReadDb) -> dict[str, Any]:
    """Trim tables, loading extrapolation, validation doublets and the export state."""
    return svc.stitched_view(db, campaign_id)
