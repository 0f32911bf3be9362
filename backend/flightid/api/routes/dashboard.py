"""Read endpoints shaped for the dashboard's plots (issue 8); the logic lives in
``flightid.api.services.dashboard``. All under ``/api/dashboard``; nothing here writes."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, File, Form, Request, Response, UploadFile

from flightid.api.deps import FORM_JSON_BYTES, ReadDb, State, json_form_field
from flightid.api.params import IdPath, ListQuery, NameQuery
from flightid.api.schemas import PointModelPlots
from flightid.api.services import dashboard as svc
from flightid.api.services.viewcache import cached_view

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
def overview(campaign_id: IdPath, request: Request, db: ReadDb) -> Response:
    """Envelope map (altitude vs Mach by review status, trim shots, validation doublets, the
    airspeed range covered) and per test point records, models, jobs."""
    return cached_view(request, db, campaign_id, "overview", (), lambda: svc.overview(db, campaign_id))


@router.get("/campaigns/{campaign_id}/review-queue")
def review_queue(campaign_id: IdPath, request: Request, db: ReadDb) -> Response:
    """The newest point models in review order (anchor first) with J_ave, worst CR, flags, status."""
    return cached_view(request, db, campaign_id, "review-queue", (), lambda: svc.review_queue(db, campaign_id))


@router.get("/point-models/{pm_id}/plots", responses={200: {"model": PointModelPlots}})
def point_model_plots(pm_id: IdPath, request: Request, db: ReadDb) -> Response:
    """Parameter, cost and mode rows with the guidelines; fitted responses; verification."""
    return cached_view(request, db, None, "point-model-plots", (pm_id,), lambda: svc.point_model_plots(db, pm_id))


@router.get("/campaigns/{campaign_id}/checks")
def checks(campaign_id: IdPath, request: Request, db: ReadDb, test_point: NameQuery = None) -> Response:
    """Kinematic consistency and input cross-correlation of one test point (default: the first),
    with one statement per axis of the method its frequency responses were estimated with."""
    return cached_view(request, db, campaign_id, "checks", (test_point,), lambda: svc.checks(db, campaign_id, test_point))


@router.get("/campaigns/{campaign_id}/frequency-responses")
def frequency_responses(campaign_id: IdPath, request: Request, db: ReadDb, test_point: NameQuery = None,
                        axis: NameQuery = None) -> Response:
    """Windows vs composite, direct vs JIO, and data vs model fits of one test point and axis."""
    return cached_view(request, db, campaign_id, "frequency-responses", (test_point, axis),
                       lambda: svc.frequency_responses(db, campaign_id, test_point, axis))


@router.get("/campaigns/{campaign_id}/trends")
def trends(campaign_id: IdPath, request: Request, db: ReadDb, derivatives: ListQuery = None) -> Response:
    """Derivatives (point models by category: identified, fixed, other loading, rejected),
    eigenvalues by mode and responses over airspeed; Cm_alpha and Cm_u over Mach."""
    names = [d.strip() for d in derivatives.split(",") if d.strip()] if derivatives else None
    return cached_view(request, db, campaign_id, "trends", (tuple(names or ()),), lambda: svc.trends(db, campaign_id, names))


@router.get("/campaigns/{campaign_id}/stitched")
def stitched(campaign_id: IdPath, request: Request, state: State, db: ReadDb) -> Response:
    """Trim tables with the LSS data, LSS windows and gradients, the loading table, heavy vs light,
    the scaled stitched model, loading extrapolation, validation doublets and the export state."""
    return cached_view(request, db, campaign_id, "stitched", (), lambda: svc.stitched_view(state, db, campaign_id))
