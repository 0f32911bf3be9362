"""Pydantic models at the REST boundary (requests and responses). Units are in field names."""

from __future__ import annotations

import math
from datetime import datetime
from typing import Annotated, Any, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, field_validator

from flightid.io.records import AXES, MANEUVERS
from flightid.results import (
    Diagnostics,
    FittedResponse,
    Flags,
    ModeEntry,
    Number,
    Parameter,
    PointModel,
    StructureLogRow,
    TrimValues,
    Verification,
)

JobStatus = Literal["queued", "running", "succeeded", "failed", "cancelled"]
MAX_ID = 2**53
"""Largest id the API takes (the largest integer a JSON number carries exactly); anything
above is refused by the schema, so no 2^63 or 2^70 reaches the database."""
MAX_JSON_DEPTH = 16
"""Deepest nesting of a client's free-form JSON (job params, metadata form fields)."""


def _json_integer(value: Any) -> Any:
    """A JSON integer as JSON Schema means it: a number with no fraction (``3`` or ``3.0``);
    ``true`` and ``"3"`` are refused (pydantic's lax int would take both)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError("must be an integer")  # noqa: TRY004 (pydantic reports ValueError, not TypeError)
    if isinstance(value, float) and not value.is_integer():
        raise ValueError("must be an integer, not a fraction")
    return value


Id = Annotated[int, Field(ge=1, le=MAX_ID), BeforeValidator(_json_integer)]
"""An id in a JSON body: an integer 1..2^53 (``true``, ``"1"``, ``1.5`` are refused)."""
Name = Annotated[str, Field(max_length=200)]
"""A name in a query (test point, axis, job kind)."""


class In(BaseModel):
    """A request body: unknown keys are refused (422 naming them), never silently dropped."""

    model_config = ConfigDict(extra="forbid")


class Out(BaseModel):
    model_config = ConfigDict(from_attributes=True)


class ProblemOut(BaseModel):
    """An RFC 9457 problem document (``application/problem+json``): every 4xx and 5xx answer."""

    model_config = ConfigDict(extra="allow")
    type: str
    title: str
    status: int
    detail: str
    code: str = Field(description="what went wrong, e.g. not_found, invalid_request, unsafe_path")
    file: str | None = None
    row: int | None = None
    column: str | None = None
    channel: str | None = None
    field: str | None = None
    problems: list[dict[str, Any]] | None = Field(None, description="every problem when there are several")
    count: int | None = Field(None, description="how many problems the input has (all found in one pass)")


def check_json_value(value: Any, field: str, max_depth: int = MAX_JSON_DEPTH) -> None:
    """Refuse what JSON from a client may carry but the service cannot use: NaN and
    Infinity (Python's parser accepts them) and nesting deeper than ``max_depth``. Raises
    ValueError naming the place (``params.identification.0.band``)."""
    stack = [(value, field, 0)]
    while stack:
        v, where, depth = stack.pop()
        if depth > max_depth:
            raise ValueError(f"{where}: nested deeper than {max_depth} levels")
        if isinstance(v, float) and not math.isfinite(v):
            raise ValueError(f"{where}: {v} is not a finite number")
        if isinstance(v, dict):
            stack.extend((x, f"{where}.{k}", depth + 1) for k, x in v.items())
        elif isinstance(v, list):
            stack.extend((x, f"{where}.{i}", depth + 1) for i, x in enumerate(v))


class CampaignCreate(In):
    name: str = Field(min_length=1, max_length=200)


class RecordAttach(In):
    """A stored record put into a campaign's manifest, so the next pipeline job uses it."""

    record_id: int = Field(ge=1, le=MAX_ID, description="a record uploaded with POST /api/records")
    test_point: str = Field(min_length=1, max_length=100, description="a test point of the manifest")
    maneuver: str = Field(description="the maneuver vocabulary of docs/formats.md",
                          json_schema_extra={"enum": list(MANEUVERS)})
    axis: str = Field(description="the axis vocabulary of docs/formats.md", json_schema_extra={"enum": list(AXES)})
    excited_input: str | None = Field(None, max_length=20, description="the surface or reference excited "
                                      "(sweeps need it): de, da, dr, ...")
    validation: bool = Field(False, description="a validation record of the stitched model (docs/formats.md)")

    @field_validator("maneuver", "axis")
    @classmethod
    def _known(cls, value: str, info: Any) -> str:
        known = MANEUVERS if info.field_name == "maneuver" else AXES
        if value not in known:
            raise ValueError(f"{value!r} is not one of {', '.join(known)}")
        return value


class FileOut(Out):
    sha256: str
    size: int
    original_name: str
    media_type: str


class RecordOut(Out):
    id: int
    campaign_id: int | None
    name: str
    file_sha256: str
    path: str | None
    test_point: str | None
    maneuver: str | None
    axis: str | None
    metadata: dict[str, Any]
    channels: dict[str, str] = Field(description="channel name -> engine unit")
    n_samples: int
    sample_rate_hz: float
    duration_s: float
    created_at: datetime


class RecordUploadOut(BaseModel):
    file: FileOut
    records: list[RecordOut]
    created: bool = Field(description="False when the same file was stored before: the existing records are returned")


class ChannelSeries(BaseModel):
    unit: str
    time_s: list[float]
    values: list[float]


class ChannelsOut(BaseModel):
    record_id: int
    n_samples: int
    method: Literal["minmax", "stride", "none"]
    max_points: int
    channels: dict[str, ChannelSeries]


class JobCreate(In):
    kind: str = Field(min_length=1, max_length=50)
    campaign_id: Id | None = None
    params: dict[str, Any] = Field(default_factory=dict, description="parameters of the job kind (finite numbers "
                                   "only; unknown names are refused)")

    @field_validator("params")
    @classmethod
    def _finite_and_shallow(cls, params: dict[str, Any]) -> dict[str, Any]:
        check_json_value(params, "params")
        return params
    force: bool = Field(False, description="Compute again even when a job with the same kind, parameters and "
                        "inputs already succeeded (a queued or running one is still joined)")


class JobOut(Out):
    id: int
    kind: str
    status: JobStatus
    campaign_id: int | None
    params: dict[str, Any]
    input_hashes: dict[str, str]
    cache_key: str
    software_version: str
    progress: float = Field(description="fraction 0..1")
    stage: str
    result: dict[str, Any] | None
    result_url: str | None
    log_url: str
    error: dict[str, Any] | None
    attempts: int
    cancel_requested: bool
    reused: bool = Field(False, description="True when an earlier job with the same inputs answered")
    created_by: str | None = Field(None, description="the user who started it")
    created_at: datetime
    started_at: datetime | None
    finished_at: datetime | None


class TestPointOverview(BaseModel):
    id: str
    alt_ft: float | None = None
    kias: float | None = None
    loading: str | None = None
    n_records: int = 0
    point_models: dict[str, dict[str, Any]] = Field(
        default_factory=dict, description="axis -> newest version: {id, version, status}")


class PointModelOut(Out):
    id: int
    campaign_id: int
    test_point: str
    loading: str
    axis: str
    version: int
    job_id: int | None
    status: Literal["provisional", "accepted", "rejected"]
    etag: str
    j_ave: float | None = Field(None, description="Average cost per response, dimensionless (guideline <= 100)")
    created_at: datetime


_PM = PointModel.model_fields


class PointModelDetail(PointModelOut):
    """What the reviewer decides on: the stored point model (:class:`flightid.results.PointModel`,
    the results.json ``point_models`` entry) with its database columns; the verification time
    histories and the whole stored point model only on request (``include``), as they are the
    bulk of it. Field types and their units are those of :mod:`flightid.results`."""

    alt_ft: Number = Field(None, description=_PM["alt_ft"].description)
    kias: Number = Field(None, description=_PM["kias"].description)
    mach: Number = Field(None, description=_PM["mach"].description)
    trim: TrimValues = Field(default_factory=TrimValues, description="The trim of the point (units in the names)")
    structure: str | None = Field(None, description=_PM["structure"].description)
    method: str | None = Field(None, description=_PM["method"].description)
    parameters: dict[str, Parameter] = Field(description=_PM["parameters"].description)
    costs: dict[str, Number] = Field(description=_PM["costs"].description)
    bands: dict[str, list[Number]] = Field(default_factory=dict, description=_PM["bands"].description)
    j_total: Number = Field(None, description=_PM["j_total"].description)
    modes: list[ModeEntry] = Field(description="Modes (Table 3)")
    flags: Flags | None = Field(None, description="Guideline checks: j_ave_ok, high_cr, ...")
    structure_log: list[StructureLogRow] = Field(default_factory=list, description="Structure determination steps")
    verification: Verification = Field(description="jrms {record: J} and details; time_histories with include")
    diagnostics: Diagnostics = Field(default_factory=Diagnostics, description="Adequacy diagnostics (transient path)")
    responses: list[FittedResponse] | None = Field(None, description="Frequency responses with their model fits")
    data: PointModel | None = Field(None, description="The stored point model as the pipeline made it (include=data)")


class ParameterRow(Parameter):
    """A parameter-table row of the review view: a :class:`flightid.results.Parameter` with its
    name and the guideline checks it fails."""

    name: str
    flags: list[Literal["cr", "insensitivity"]] = Field(default_factory=list,
                                                        description="Guidelines this parameter exceeds")


class CostRow(BaseModel):
    response: str = Field(description="'output/input'")
    j: Number = Field(description=_PM["costs"].description)


class ModeRow(BaseModel):
    name: str
    damping: Number = Field(description=ModeEntry.model_fields["damping"].description)
    frequency_radps: Number = Field(description=ModeEntry.model_fields["frequency_radps"].description)
    eigenvalue: str | None = Field(description="The eigenvalue as text, 1/s")


class ChannelCurve(BaseModel):
    channel: str
    unit: str | None = None
    measured: list[Number] | None = None
    model: list[Number] | None = None
    values: list[Number] | None = None


class VerificationRow(BaseModel):
    record: str
    jrms: Number = Field(description="J_rms, dimensionless")
    time_s: list[Number] = Field(description="Time, s")
    outputs: list[ChannelCurve] = Field(description="Measured and model outputs, in ``unit``")
    inputs: list[ChannelCurve] = Field(description="Inputs, in ``unit``")


class PredictionRow(BaseModel):
    jrms: Number = Field(None, description="J_rms of the prediction of a record not used in the fit (-)")
    worst_theil: Number = Field(None, description="Largest Theil inequality coefficient over its outputs (0-1)")
    note: str | None = None


class DiagnosticsSummary(BaseModel):
    """What the review shows of the adequacy diagnostics (docs/method.md §T6)."""

    method: str | None = None
    condition_number: Number = Field(None, description="Condition number of the normalized information matrix (-)")
    correlated_pairs: list[list[str | float]] = Field(description="[a, b, r] with |r| > 0.9")
    input_band_radps: dict[str, list[Number] | None] = Field(description="Per input, its excited band [lo, hi], rad/s")
    modes_outside_band: list[str]
    prediction: dict[str, PredictionRow] = Field(description="Per record not used in the fit")


class PointModelPlots(BaseModel):
    """``GET /api/dashboard/point-models/{id}/plots``: Table 1-3 rows, the fitted responses
    (Fig. 16) and the verification time histories (Fig. 17) of one stored point model."""

    id: int
    test_point: str
    loading: str
    axis: str
    guidelines: dict[str, float] = Field(description="cr_percent, insensitivity_percent (%), j_response, j_ave, jrms")
    parameters: list[ParameterRow]
    costs: list[CostRow]
    modes: list[ModeRow]
    fits: list[dict[str, Any]] = Field(description="Per response: label 'output/input', unit, output, input, "
                                       "cost (J), band_radps [lo, hi] rad/s, curves (flight data and model Bode "
                                       "curves: freq_radps, mag_db, phase_deg, coherence)")
    verification: list[VerificationRow]
    flags: Flags | dict[str, Any] = Field(description="Guideline checks of the identification")
    structure: str | None = Field(None, description=_PM["structure"].description)
    inadequate: list[str] = Field(description="The 'data inadequate for ...' flags: accepting needs a note")
    diagnostics: DiagnosticsSummary | None = None


class ReviewIn(In):
    """The reviewer is the signed-in user, never a field of the body (sending one is a 422)."""
    decision: Literal["accept", "reject"]
    note: str = Field("", max_length=10000)


class ReviewOut(Out):
    id: int
    point_model_id: int
    decision: str
    reviewer: str = Field(description="the authenticated user who decided")
    note: str
    created_at: datetime
    etag_before: str


class ReviewResult(BaseModel):
    point_model: PointModelOut
    review: ReviewOut


class CampaignOut(Out):
    id: int
    name: str
    created_at: datetime
    manifest_sha256: str | None
    files: dict[str, str] = Field(description="campaign-relative path -> sha256")
    n_records: int = 0


class CampaignUploadOut(CampaignOut):
    created: bool = Field(description="False when a campaign with the same files (same paths, same content) "
                          "was stored before: that campaign is returned, nothing is stored twice")


class CampaignDetail(CampaignOut):
    aircraft: dict[str, Any] = Field(default_factory=dict)
    loadings: list[Any] = Field(default_factory=list)
    test_points: list[TestPointOverview]
    records: list[RecordOut]
    jobs: list[JobOut]
    review_counts: dict[str, int] = Field(description="point models (newest versions) per status")


class StitchCreate(In):
    campaign_id: Id


class StitchedOut(Out):
    """A stitched model as its stitch job stored it (:meth:`flightid.stitch.campaign.StitchResult.to_dict`,
    units in the keys) with the review provenance from the database and the export links."""

    id: int
    campaign_id: int
    job_id: int | None
    point_model_ids: list[int]
    created_at: datetime
    reference_loading: str | None = None
    ref_alt_ft: float | None = None
    tau_f_s: float | None = None
    anchors: list[Any] | None = None
    tables: dict[str, Any] | list[Any] | None = Field(None, description="derivative and trim tables over airspeed")
    validation: dict[str, Any] | None = Field(None, description="per validation record: JRMS and time histories")
    trends: dict[str, Any] | list[Any] | None = Field(None, description="frequency-response, eigenvalue and "
                                                      "nondimensional trends over airspeed and loading")
    anchor_check: Any = None
    trim_check: Any = None
    trim_fits: Any = None
    inertia_ratio: Any = None
    provenance: dict[str, Any] | None = Field(None, description="as written into the exports by the library")
    approvals: list[dict[str, Any]] = Field(default_factory=list, description="point models used, who accepted "
                                            "them and when (from the review audit trail)")
    exports: dict[str, str] = Field(default_factory=dict, description="format -> download URL")
