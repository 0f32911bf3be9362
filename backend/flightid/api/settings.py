"""All settings of the service in one place; each can be set by an environment variable
``FLIGHTID_<NAME>`` (e.g. ``FLIGHTID_DATA_DIR``, ``FLIGHTID_WORKERS``) or on the command line."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import Field

import flightid

REPO_FRONTEND = Path(flightid.__file__).resolve().parents[2] / "frontend"
"""The dashboard folder of a source checkout (``frontend/`` next to ``backend/``)."""
from pydantic_settings import BaseSettings, SettingsConfigDict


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

    def fanout(self) -> Any:
        """The executor of a pipeline job's per-point tasks."""
        from flightid.pipeline.fanout import make_executor
        return make_executor(self.executor, workers=self.executor_workers, scheduler=self.scheduler)

    @property
    def db_url(self) -> str:
        return self.database_url or f"sqlite:///{(self.data_dir / 'flightid.db').resolve()}"
