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
    parameters: dict[str, Any]
    costs: dict[str, Any]
    modes: list[Any]
    verification: dict[str, Any]
    responses: list[Any] | dict[str, Any] | None = Field(None, description="frequency responses with model fits, when the result carries them")
    data: dict[str, Any] = Field(description="the point model as the pipeline returned it")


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
    id: int
    campaign_id: int
    job_id: int | None
    point_model_ids: list[int]
    created_at: datetime
    tables: dict[str, Any] | list[Any] | None = None
    validation: dict[str, Any] | None = None
    trends: dict[str, Any] | list[Any] | None = None
