"""All settings of the service in one place; each can be set by an environment variable
``FLIGHTID_<NAME>`` (e.g. ``FLIGHTID_DATA_DIR``, ``FLIGHTID_WORKERS``) or on the command line."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict

import flightid
from flightid.io.records import Hdf5Limits

REPO_FRONTEND = Path(flightid.__file__).resolve().parents[2] / "frontend"
"""The dashboard folder of a source checkout (``frontend/`` next to ``backend/``)."""


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="FLIGHTID_", extra="ignore")

    data_dir: Path = Field(Path("flightid-data"), description="uploads, job outputs and the SQLite database")
    database_url: str | None = Field(None, description="SQLAlchemy URL; default sqlite:///DATA_DIR/flightid.db "
                                     "(or postgresql+psycopg://USER@HOST:PORT/DB, shared by several services)")
    store_url: str | None = Field(None, description="the file store: default DATA_DIR/files; an fsspec URL "
                                  "(s3://bucket/prefix, file:///shared/store) shared by the services and workers of "
                                  "several machines, DATA_DIR/files then being each one's cache")
    store_options: dict[str, Any] = Field(default_factory=dict, description="options of store_url's file system "
                                          "as JSON, e.g. {\"endpoint_url\": \"http://minio:9000\"}; credentials from "
                                          "its own environment (AWS_ACCESS_KEY_ID, ...)")
    workers: int = Field(1, ge=0, description="worker processes; 0 = none (tests drain the queue themselves)")
    max_upload_bytes: int = Field(200 * 1024 * 1024, gt=0, description="largest accepted file (bytes): a record "
                                  "upload, or one file of a campaign")
    max_campaign_bytes: int = Field(4 * 1024**3, gt=0, description="largest whole-campaign upload (bytes, all its "
                                    "files unpacked)")
    max_zip_members: int = Field(10_000, gt=0, description="most entries (files and folders) in an uploaded zip")
    max_zip_ratio: float = Field(100.0, gt=1, description="largest unpacked/packed size ratio of a zip member "
                                 "and of the whole zip (beyond 1 MiB unpacked): a zip bomb is refused unopened")
    max_hdf5_values: int = Field(Hdf5Limits.values, gt=0, description="most numbers all datasets of an uploaded "
                                 "HDF5 file may declare together (checked before reading)")
    max_hdf5_attr_bytes: int = Field(Hdf5Limits.attr_bytes, gt=0, description="largest attribute of an uploaded "
                                     "HDF5 file (bytes)")
    max_hdf5_objects: int = Field(Hdf5Limits.objects, gt=0, description="most links, groups, datasets and "
                                  "attributes in an uploaded HDF5 file")
    max_hdf5_records: int = Field(Hdf5Limits.records, gt=0, description="most /records members of one HDF5 file")
    host: str = "127.0.0.1"
    port: int = 8000
    executor: str = Field("inline", description="where a pipeline job's per-point tasks run: inline (in the job's "
                          "worker), processes (local processes), dask (the scheduler at 'scheduler', or a LocalCluster)")
    scheduler: str | None = Field(None, description="Dask scheduler address (tcp://HOST:PORT) of executor dask")
    executor_workers: int | None = Field(None, ge=1, description="processes of executor processes, or of dask's "
                                         "LocalCluster (default: the CPU count)")
    extra_executors: str = Field("", description="more job kinds: module:attribute[,module:attribute]")
    heartbeat_s: float = Field(1.0, gt=0, description="how often a running job reports (s)")
    stale_after_s: float = Field(30.0, gt=0, description="a running job silent this long is re-queued (s)")
    frontend_dir: Path = Field(REPO_FRONTEND, description="the dashboard's static files, served at /")
    retry_after_s: int = Field(1, ge=0, description="Retry-After sent with 202 Accepted (s)")
    db_busy_timeout_s: float = Field(5.0, gt=0, description="how long a write waits for the database lock held "
                                     "by another writer before it is answered 503 database_busy (s)")
    busy_retry_after_s: int = Field(2, ge=0, description="Retry-After sent with 503 database_busy (s)")

    no_auth: bool = Field(False, description="no accounts: every request acts as the local admin; allowed on a "
                          "loopback host only, and only loopback clients are answered")
    allow_self_approval: bool = Field(False, description="let a reviewer accept or reject a point model of a job "
                                      "they started (default: another reviewer must decide)")
    session_ttl_s: float = Field(12 * 3600.0, gt=0, description="how long a browser login lasts (s)")
    cookie_secure: bool = Field(False, description="always mark the session cookies Secure (they are whenever the "
                                "request came over https, e.g. behind a TLS proxy sending X-Forwarded-Proto)")
    trusted_origins: str = Field("", description="more origins (scheme://host:port, comma separated) a signed-in "
                                 "browser may send changing requests from, e.g. the public URL behind a proxy")

    max_json_bytes: int = Field(1024 * 1024, gt=0, description="largest request body that is not a multipart "
                                "upload (bytes): JSON bodies; 413 body_too_large beyond")
    receive_timeout_s: float = Field(30.0, gt=0, description="longest wait for the next part of a request body (s): "
                                     "a slow or lying client (Content-Length longer than what it sends) gets 408")
    keep_alive_s: float = Field(5.0, gt=0, description="idle keep-alive connections are closed after this (s)")
    rate_limit_per_s: float = Field(20.0, ge=0, description="sustained requests per second per client (user, "
                                    "else IP address); 0 = no limit; 429 with Retry-After beyond")
    rate_limit_burst: int = Field(200, ge=1, description="requests a client may send at once before the rate "
                                  "limit applies")
    max_active_jobs_per_client: int = Field(20, ge=0, description="queued or running jobs one client may have; "
                                            "0 = no limit; 429 too_many_jobs beyond")

    @property
    def hdf5_limits(self) -> Hdf5Limits:
        return Hdf5Limits(values=self.max_hdf5_values, attr_bytes=self.max_hdf5_attr_bytes,
                          objects=self.max_hdf5_objects, records=self.max_hdf5_records)

    def fanout(self) -> Any:
        """The executor of a pipeline job's per-point tasks."""
        from flightid.pipeline.fanout import make_executor
        return make_executor(self.executor, workers=self.executor_workers, scheduler=self.scheduler)

    @property
    def db_url(self) -> str:
        return self.database_url or f"sqlite:///{(self.data_dir / 'flightid.db').resolve()}"
