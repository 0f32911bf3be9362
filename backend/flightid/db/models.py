"""SQLAlchemy 2 tables of the service: campaigns, stored files, records, jobs, point models,
reviews, stitched models, stored idempotent responses, the dashboard views computed when a job
finished, and the accounts (users, API tokens,
browser sessions).

Portable SQL on SQLite (default) and PostgreSQL: JSON columns are JSONB on PostgreSQL (binary,
with equality and indexes; plain ``json`` has neither), JSON text on SQLite. The dialect
specifics of transactions live in :mod:`flightid.db.session`.
Every change of these tables needs an Alembic revision under ``flightid/db/migrations/versions``.
"""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Any

from sqlalchemy import (
    JSON,
    Boolean,
    DateTime,
    Float,
    ForeignKey,
    Integer,
    LargeBinary,
    String,
    Text,
    UniqueConstraint,
)
from sqlalchemy.dialects.postgresql import JSONB
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column, relationship
from sqlalchemy.types import TypeDecorator

JSONDoc = JSON().with_variant(JSONB(), "postgresql")
"""The type of every JSON column (the migrations use the same)."""


def utcnow() -> datetime:
    return datetime.now(UTC)


class UTCDateTime(TypeDecorator[datetime]):
    """A timestamp stored in UTC and read back timezone-aware (SQLite drops the zone)."""

    impl = DateTime(timezone=True)
    cache_ok = True

    def process_bind_param(self, value: datetime | None, dialect: Any) -> datetime | None:
        return value.astimezone(UTC) if value is not None and value.tzinfo else value

    def process_result_value(self, value: datetime | None, dialect: Any) -> datetime | None:
        return value.replace(tzinfo=UTC) if value is not None and value.tzinfo is None else value


class Base(DeclarativeBase):
    type_annotation_map = {dict[str, Any]: JSONDoc, list[Any]: JSONDoc, datetime: UTCDateTime}


class Campaign(Base):
    """A flight-test campaign: its manifest (a stored file) and the files it names.

    ``files`` maps the path relative to the campaign folder to the sha256 of the stored file;
    ``summary`` keeps aircraft, loadings and test points as parsed from the manifest.
    """

    __tablename__ = "campaign"
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(200))
    created_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)
    manifest_sha256: Mapped[str | None] = mapped_column(ForeignKey("file.sha256"), nullable=True)
    files: Mapped[dict[str, Any]] = mapped_column(JSONDoc, default=dict)
    summary: Mapped[dict[str, Any]] = mapped_column(JSONDoc, default=dict)


class File(Base):
    """A stored upload, content-addressed by sha256 under ``DATA_DIR/files/ab/cdef...``."""

    __tablename__ = "file"
    sha256: Mapped[str] = mapped_column(String(64), primary_key=True)
    size: Mapped[int] = mapped_column(Integer)
    original_name: Mapped[str] = mapped_column(String(500))
    media_type: Mapped[str] = mapped_column(String(100))
    created_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)


class Record(Base):
    """One flight record (one time history) found in a stored file."""

    __tablename__ = "record"
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    campaign_id: Mapped[int | None] = mapped_column(
        ForeignKey("campaign.id", ondelete="CASCADE"), nullable=True, index=True
    )
    file_sha256: Mapped[str] = mapped_column(ForeignKey("file.sha256"), index=True)
    name: Mapped[str] = mapped_column(String(200))
    path: Mapped[str | None] = mapped_column(String(500), nullable=True)
    test_point: Mapped[str | None] = mapped_column(String(100), nullable=True)
    maneuver: Mapped[str | None] = mapped_column(String(50), nullable=True)
    axis: Mapped[str | None] = mapped_column(String(50), nullable=True)
    meta: Mapped[dict[str, Any]] = mapped_column("metadata", JSONDoc, default=dict)
    channels: Mapped[dict[str, Any]] = mapped_column(JSONDoc, default=dict)  # name -> unit
    read_options: Mapped[dict[str, Any]] = mapped_column(JSONDoc, default=dict)  # mapping, units of the upload
    n_samples: Mapped[int] = mapped_column(Integer)
    sample_rate_hz: Mapped[float] = mapped_column(Float)
    duration_s: Mapped[float] = mapped_column(Float)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)


class Job(Base):
    """A unit of work run by a worker process. ``attempts`` doubles as the fencing token: a
    worker may only write results for the attempt it claimed."""

    __tablename__ = "job"
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    kind: Mapped[str] = mapped_column(String(50))
    status: Mapped[str] = mapped_column(String(20), default="queued", index=True)
    campaign_id: Mapped[int | None] = mapped_column(
        ForeignKey("campaign.id", ondelete="SET NULL"), nullable=True, index=True
    )
    params: Mapped[dict[str, Any]] = mapped_column(JSONDoc, default=dict)
    input_hashes: Mapped[dict[str, Any]] = mapped_column(JSONDoc, default=dict)
    cache_key: Mapped[str] = mapped_column(String(64), index=True)
    software_version: Mapped[str] = mapped_column(String(50))
    progress: Mapped[float] = mapped_column(Float, default=0.0)
    stage: Mapped[str] = mapped_column(Text, default="")
    log: Mapped[str] = mapped_column(Text, default="")
    result: Mapped[dict[str, Any] | None] = mapped_column(JSONDoc, nullable=True)
    result_path: Mapped[str | None] = mapped_column(String(500), nullable=True)
    error: Mapped[dict[str, Any] | None] = mapped_column(JSONDoc, nullable=True)
    attempts: Mapped[int] = mapped_column(Integer, default=0)
    cancel_requested: Mapped[bool] = mapped_column(Boolean, default=False)
    worker: Mapped[str | None] = mapped_column(String(100), nullable=True)
    heartbeat_at: Mapped[datetime | None] = mapped_column(UTCDateTime, nullable=True)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)
    started_at: Mapped[datetime | None] = mapped_column(UTCDateTime, nullable=True)
    finished_at: Mapped[datetime | None] = mapped_column(UTCDateTime, nullable=True)
    idempotency_key: Mapped[str | None] = mapped_column(String(200), unique=True, nullable=True)
    created_by: Mapped[int | None] = mapped_column(ForeignKey("user_account.id", ondelete="SET NULL"), nullable=True)
    creator: Mapped[User | None] = relationship(lazy="selectin")  # who started it (the self-approval rule)
    client: Mapped[str | None] = mapped_column(String(200), nullable=True, index=True)
    """Who queued it (``user:...`` or ``ip:...``), for the per-client limit on active jobs."""


class PointModel(Base):
    """One identified point model; a new identification of the same key is version n+1."""

    __tablename__ = "point_model"
    __table_args__ = (UniqueConstraint("campaign_id", "test_point", "loading", "axis", "version"),)
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    campaign_id: Mapped[int] = mapped_column(ForeignKey("campaign.id", ondelete="CASCADE"), index=True)
    test_point: Mapped[str] = mapped_column(String(100))
    loading: Mapped[str] = mapped_column(String(100))
    axis: Mapped[str] = mapped_column(String(50))
    version: Mapped[int] = mapped_column(Integer)
    job_id: Mapped[int | None] = mapped_column(ForeignKey("job.id", ondelete="SET NULL"), nullable=True)
    data: Mapped[dict[str, Any]] = mapped_column(JSONDoc)
    j_ave: Mapped[float | None] = mapped_column(Float, nullable=True)  # copy of data["j_ave"] for lists
    status: Mapped[str] = mapped_column(String(20), default="provisional")
    etag: Mapped[str] = mapped_column(String(64), default="")
    created_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)


class Review(Base):
    """Audit trail: every accept/reject decision on a point model, never edited."""

    __tablename__ = "review"
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    point_model_id: Mapped[int] = mapped_column(
        ForeignKey("point_model.id", ondelete="CASCADE"), index=True
    )
    decision: Mapped[str] = mapped_column(String(20))
    reviewer: Mapped[str] = mapped_column(String(200))  # the authenticated user's name at the time
    reviewer_id: Mapped[int | None] = mapped_column(ForeignKey("user_account.id", ondelete="SET NULL"), nullable=True)
    note: Mapped[str] = mapped_column(Text, default="")
    created_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)
    etag_before: Mapped[str] = mapped_column(String(64))


class StitchedModel(Base):
    """A stitched full-envelope model built by a ``stitch`` job from accepted point models."""

    __tablename__ = "stitched_model"
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    campaign_id: Mapped[int] = mapped_column(ForeignKey("campaign.id", ondelete="CASCADE"), index=True)
    job_id: Mapped[int | None] = mapped_column(ForeignKey("job.id", ondelete="SET NULL"), nullable=True)
    data: Mapped[dict[str, Any]] = mapped_column(JSONDoc)
    point_model_ids: Mapped[list[Any]] = mapped_column(JSONDoc)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)


class DashboardView(Base):
    """A dashboard view (JSON bytes, as :mod:`flightid.api.services.viewcache` encodes it) computed
    by the worker when a job of the campaign finished, for the data version it saw: the first
    request after a job is served from here instead of building the view. ``key`` is
    the digest of (view, campaign, arguments, data version); rows of older versions are dropped
    when newer ones are stored."""

    __tablename__ = "dashboard_view"
    key: Mapped[str] = mapped_column(String(64), primary_key=True)
    campaign_id: Mapped[int] = mapped_column(ForeignKey("campaign.id", ondelete="CASCADE"), index=True)
    name: Mapped[str] = mapped_column(String(50))
    body: Mapped[bytes] = mapped_column(LargeBinary)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)


class Idempotency(Base):
    """The stored response of a request sent with an ``Idempotency-Key`` header."""

    __tablename__ = "idempotency"
    key: Mapped[str] = mapped_column(String(200), primary_key=True)
    method: Mapped[str] = mapped_column(String(10))
    path: Mapped[str] = mapped_column(String(500))
    fingerprint: Mapped[str | None] = mapped_column(String(64), nullable=True)
    """sha256 of the request's content (None for rows stored before 0003: not checked)."""
    status_code: Mapped[int] = mapped_column(Integer)
    response: Mapped[dict[str, Any]] = mapped_column(JSONDoc)
    headers: Mapped[dict[str, Any]] = mapped_column(JSONDoc, default=dict)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)


class User(Base):
    """An account. ``role`` is one of ``viewer`` < ``engineer`` < ``reviewer`` < ``admin``
    (each may do what the ones before may); ``password_hash`` is None for a token-only account;
    a revoked account (``active`` false) keeps its row, so the audit trail still names it."""

    __tablename__ = "user_account"
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(100), unique=True)
    role: Mapped[str] = mapped_column(String(20))
    password_hash: Mapped[str | None] = mapped_column(String(500), nullable=True)
    active: Mapped[bool] = mapped_column(Boolean, default=True)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)


class ApiToken(Base):
    """A bearer token for scripts: only its sha256 is stored (the token is shown once)."""

    __tablename__ = "api_token"
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    user_id: Mapped[int] = mapped_column(ForeignKey("user_account.id", ondelete="CASCADE"), index=True)
    token_sha256: Mapped[str] = mapped_column(String(64), unique=True)
    label: Mapped[str] = mapped_column(String(200), default="")
    created_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)
    revoked_at: Mapped[datetime | None] = mapped_column(UTCDateTime, nullable=True)


class AuthSession(Base):
    """A browser login: the cookie's sha256 and the session's CSRF token."""

    __tablename__ = "auth_session"
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    user_id: Mapped[int] = mapped_column(ForeignKey("user_account.id", ondelete="CASCADE"), index=True)
    token_sha256: Mapped[str] = mapped_column(String(64), unique=True)
    csrf_token: Mapped[str] = mapped_column(String(100))
    created_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)
    expires_at: Mapped[datetime] = mapped_column(UTCDateTime)
