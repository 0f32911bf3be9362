"""A live flightid service for the browser tests and ``bench/bench_frontend.py``.

uvicorn serves ``create_app`` in a daemon thread on a free port (``uvicorn.Server``,
stopped by ``should_exit``); a second daemon thread drains the job queue in-process (``workers = 0``), so jobs
run as they would with a worker. The quick synthetic campaign is uploaded over REST like a user
would. Its pipeline job goes through the service's real job machinery (queue, progress, the
``persist_pipeline`` step that stores the point models, the kept results file); only the
executor's computation is replaced by a copy of the cached ``run_pipeline`` output on the same
campaign (``tests/conftest.py``: ``quick_pipeline``), so the suite does not recompute it.
"""

from __future__ import annotations

import io
import json
import shutil
import socket
import threading
import time
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx
import uvicorn

from flightid.api.app import create_app, run_queued
from flightid.api.auth.accounts import ensure_user_token
from flightid.api.settings import Settings
from flightid.jobs.executors import REGISTRY, Executor, JobContext, persist_pipeline

PASSWORD = "correct horse battery"
"""The password of every user the browser tests create."""
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def cached_pipeline_executor(results_dir: Path) -> Executor:
    """The ``pipeline`` job kind with the output of an earlier ``run_pipeline`` on the same
    campaign copied in instead of recomputed; persistence is the service's own."""

    def run(ctx: JobContext) -> dict[str, Any]:
        ctx.progress(0.5, "copying the cached pipeline output")
        out = ctx.work_dir / "out"
        shutil.copytree(results_dir, out, dirs_exist_ok=True)
        ctx.log(f"pipeline output copied from {results_dir}")
        return json.loads((out / "results.json").read_text(encoding="utf-8"))

    return Executor(run, persist_pipeline, description="run_pipeline output copied from the test cache")


def campaign_zip(campaign_toml: Path) -> bytes:
    """The campaign folder (manifest and records, not truth.json) as one zip."""
    root = campaign_toml.parent
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for path in sorted(root.rglob("*")):
            if path.is_file() and path.name != "truth.json":
                zf.write(path, path.relative_to(root).as_posix())
    return buf.getvalue()


@dataclass
class LiveService:
    base_url: str
    data_dir: Path
    app: Any
    server: uvicorn.Server
    threads: list[threading.Thread] = field(default_factory=list)
    campaign_id: int | None = None
    pipeline_job_id: int | None = None
    _stop: threading.Event = field(default_factory=threading.Event)

    def client(self, user: str | None = None, role: str = "reviewer") -> httpx.Client:
        """A client acting as the first admin (who uploaded the campaign and started its pipeline
        job), or as ``user`` (created with ``role`` if missing)."""
        token = self.app.state.flightid.initial_admin_token if user is None else \
            ensure_user_token(self.app.state.flightid.factory, user, role)
        return httpx.Client(base_url=self.base_url, timeout=60, headers={"Authorization": f"Bearer {token}"})

    def sign_in(self, context: Any, user: str, role: str = "reviewer") -> None:
        """Sign the playwright browser ``context`` in as ``user`` (created with ``role`` and the
        password ``PASSWORD`` if missing) through POST /api/auth/login: its cookies are the
        context's, as after the login view."""
        ensure_user_token(self.app.state.flightid.factory, user, role, PASSWORD)
        r = context.request.post(f"{self.base_url}/api/auth/login", data={"name": user, "password": PASSWORD})
        assert r.ok, r.text()

    def wait_job(self, job_id: int, timeout_s: float = 300) -> dict[str, Any]:
        with self.client() as c:
            deadline = time.monotonic() + timeout_s
            while time.monotonic() < deadline:
                job = c.get(f"/api/jobs/{job_id}").json()
                if job["status"] in ("succeeded", "failed", "cancelled"):
                    return job
                time.sleep(0.1)
        raise TimeoutError(f"job {job_id} did not finish in {timeout_s} s")

    def stop(self) -> None:
        self._stop.set()
        self.server.should_exit = True
        for t in self.threads:
            t.join(timeout=10)
        self.app.state.flightid.engine.dispose()


def start_service(data_dir: Path, pipeline_results: Path | None = None) -> LiveService:
    """Start the service on a free port; ``pipeline_results`` (a ``run_pipeline`` output folder)
    makes the ``pipeline`` kind copy it instead of computing."""
    app = create_app(Settings(data_dir=data_dir, workers=0))
    if pipeline_results is not None:
        registry = app.state.flightid.registry
        assert registry["pipeline"] is REGISTRY["pipeline"]
        registry["pipeline"] = cached_pipeline_executor(pipeline_results)
    port = free_port()
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning", access_log=False))
    live = LiveService(f"http://127.0.0.1:{port}", data_dir, app, server)

    def drain() -> None:
        while not live._stop.is_set():
            if not run_queued(app):
                live._stop.wait(0.1)

    live.threads = [threading.Thread(target=server.run, name="uvicorn", daemon=True),
                    threading.Thread(target=drain, name="job-drain", daemon=True)]
    for t in live.threads:
        t.start()
    deadline = time.monotonic() + 30
    while not server.started:
        if time.monotonic() > deadline:
            raise RuntimeError("uvicorn did not start in 30 s")
        time.sleep(0.02)
    return live


def load_processed_campaign(live: LiveService, campaign_toml: Path) -> None:
    """Upload the campaign over REST and run its pipeline job to completion."""
    with live.client() as c:
        r = c.post("/api/campaigns/upload", files={"files": ("quick.zip", campaign_zip(campaign_toml), "application/zip")},
                   data={"name": "Quick synthetic campaign"})
        r.raise_for_status()
        live.campaign_id = r.json()["id"]
        r = c.post("/api/jobs", json={"kind": "pipeline", "campaign_id": live.campaign_id})
        r.raise_for_status()
        live.pipeline_job_id = r.json()["id"]
    job = live.wait_job(live.pipeline_job_id)
    if job["status"] != "succeeded":
        raise RuntimeError(f"pipeline job failed: {job['error']}")


def find_chromium() -> str | None:
    import os
    return os.environ.get("CHROMIUM_PATH") or shutil.which("chromium") or shutil.which("chromium-browser")


def cached_quick_pipeline() -> Path:
    """The ``quick_pipeline`` fixture's folder outside pytest (bench scripts): the same cache
    key and builder as ``tests/conftest.py``, so a run of either fills the cache for both."""
    import conftest  # tests/conftest.py, on sys.path before tests/browser
    from flightid import pipeline

    campaign = conftest.campaign_dir()
    engine = [p for p in conftest.PACKAGE.rglob("*.py")
              if p.relative_to(conftest.PACKAGE).parts[0] not in conftest.ENGINE_EXCLUDED]
    key = conftest._hash_sources(engine, campaign.name)
    return conftest._cached(f"quick-pipeline-{key}",
                            lambda d: pipeline.run_pipeline(campaign / "campaign.toml", d))
