"""Pydantic models at the REST boundary (requests and responses). Units are in field names."""

from __future__ import annotations

from datetime import datetime
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

JobStatus = Literal["queued", "running", "succeeded", "failed", "cancelled"]


class Out(BaseModel):
    model_config = ConfigDict(from_attributes=True)


class CampaignCreate(BaseModel):
    name: str = Field(min_length=1, max_length=200)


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


class JobCreate(BaseModel):
    kind: str = Field(min_length=1, max_length=50)
    campaign_id: int | None = None
    params: dict[str, Any] = Field(default_factory=dict)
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
    j_ave: float | None = None
    created_at: datetime


class PointModelDetail(PointModelOut):
    """What the reviewer decides on (results.json ``point_models`` entry, schema in
    :mod:`flightid.pipeline`); the verification time histories and the whole stored dict only
    on request (``include``), as they are the bulk of it."""

    alt_ft: float | None = None
    kias: float | None = None
    mach: float | None = None
    trim: dict[str, Any] = Field(default_factory=dict, description="the trim of the point (units in the keys)")
    structure: Any = None
    parameters: dict[str, Any] = Field(description="name -> {value, status, cr_percent, insensitivity_percent, ...}")
    costs: dict[str, Any] = Field(description='response -> J, e.g. {"q/de": 12.3}')
    bands: dict[str, Any] = Field(default_factory=dict, description="response -> [lo, hi] fit band (rad/s)")
    j_total: float | None = None
    modes: list[Any] = Field(description="[{name, damping, frequency_radps, eigenvalue [re, im], ...}]")
    flags: dict[str, Any] = Field(default_factory=dict, description="guideline checks: j_ave_ok, high_cr, ...")
    structure_log: list[Any] = Field(default_factory=list, description="structure determination steps")
    verification: dict[str, Any] = Field(description="jrms {record: J} and details; time_histories with include")
    responses: list[Any] | dict[str, Any] | None = Field(
        None, description="frequency responses with their model fits (freq_radps, mag_db, phase_deg, coherence, "
        "fit_mag_db, fit_phase_deg, band_radps, cost)")
    data: dict[str, Any] | None = Field(None, description="the stored dict as the pipeline returned it (include=data)")


class ReviewIn(BaseModel):
    decision: Literal["accept", "reject"]
    reviewer: str = Field(min_length=1, max_length=200)
    note: str = Field("", max_length=10000)


class ReviewOut(Out):
    id: int
    point_model_id: int
    decision: str
    reviewer: str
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


class StitchCreate(BaseModel):
    campaign_id: int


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
