"""Fixtures of the API tests: a service on a temporary data directory (workers = 0, the test
drains the queue). The helpers live in ``apihelpers``."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from apihelpers import (
    EXTRA,
    MAX_UPLOAD,
    LiveServer,
    Service,
    bearer,
    engine_fingerprint,
    wait_job,
    zip_folder,
)
from fastapi.testclient import TestClient

from flightid.api.app import create_app
from flightid.api.settings import Settings


@pytest.fixture
def service(tmp_path: Path) -> Iterator[Service]:
    settings = Settings(data_dir=tmp_path / "data", workers=0, extra_executors=EXTRA, max_upload_bytes=MAX_UPLOAD)
    app = create_app(settings)
    with TestClient(app, headers=bearer(app.state.flightid.initial_admin_token)) as client:
        yield Service(app, client, settings.data_dir)
    app.state.flightid.engine.dispose()


@pytest.fixture(scope="session")
def live(tmp_path_factory) -> Iterator[LiveServer]:
    """One real service for the session's end-to-end tests: uvicorn on a free port in a thread,
    one worker process (spawned), a temporary data directory."""
    settings = Settings(data_dir=tmp_path_factory.mktemp("live") / "data", workers=1, heartbeat_s=0.2)
    with LiveServer(settings) as server:
        server.engine_at_start = engine_fingerprint()
        yield server


@pytest.fixture(scope="session")
def quick_flow(live: LiveServer, quick_campaign: Path) -> dict:
    """The quick synthetic campaign uploaded to ``live`` (zip of its folder without truth.json,
    with and without Idempotency-Key) and its pipeline job run by the worker process, polled to
    the end. Every response on the way is kept for the tests to check; the pipeline runs once."""
    rec: dict = {}
    body = zip_folder(quick_campaign.parent)
    with live.client(timeout=120) as c:
        files = {"files": ("quick.zip", body, "application/zip")}
        rec["upload"] = c.post("/api/campaigns/upload", files=files, headers={"Idempotency-Key": "quick-upload"})
        rec["upload_replay"] = c.post("/api/campaigns/upload", files=files, headers={"Idempotency-Key": "quick-upload"})
        rec["upload_again"] = c.post("/api/campaigns/upload", files=files)
        assert rec["upload"].status_code == 201, rec["upload"].text
        cid = rec["upload"].json()["id"]
        job_body = {"kind": "pipeline", "campaign_id": cid}
        rec["job_post"] = c.post("/api/jobs", json=job_body, headers={"Idempotency-Key": "quick-pipeline"})
        rec["job_replay"] = c.post("/api/jobs", json=job_body, headers={"Idempotency-Key": "quick-pipeline"})
        assert rec["job_post"].status_code == 202, rec["job_post"].text
        t0 = time.perf_counter()
        rec["job"], rec["progress_seen"] = wait_job(c, rec["job_post"].headers["location"], timeout_s=900)
        rec["pipeline_s"] = time.perf_counter() - t0
        rec["job_log"] = c.get(rec["job"]["log_url"]).text
        rec["job_again"] = c.post("/api/jobs", json=job_body)
    rec["campaign_id"] = cid
    return rec


@pytest.fixture(scope="session")
def quick_stitched(live: LiveServer, quick_flow: dict) -> dict:
    """On ``quick_flow``'s point models: the ETag rules on the first one (428 without If-Match,
    412 stale, reject, 412 with the ETag read before the rejection, accept), accept the others (as
    the reviewer ``t.reviewer``: the admin started the pipeline job), build the stitched model
    (stitch job), download its exports. The only_approved list the stitch job handed to the
    pipeline is rebuilt from the database the same way (for the offline run)."""
    from flightid.db import models
    from flightid.db.session import read_session
    from flightid.jobs.executors import _approved

    cid = quick_flow["campaign_id"]
    rec: dict = {"review": {}, "accept_rest": []}
    with live.client("t.reviewer", timeout=120) as c:
        pms = c.get("/api/point-models", params={"campaign_id": cid, "latest": True}).json()
        url = f"/api/point-models/{pms[0]['id']}"
        etag0 = c.get(url).headers["etag"]
        reject = {"decision": "reject", "note": "first look: Mq band too narrow"}
        accept = {"decision": "accept", "note": "re-checked: fine"}
        rv = rec["review"]
        rv["no_if_match"] = c.post(f"{url}/review", json=reject)
        rv["stale"] = c.post(f"{url}/review", json=reject, headers={"If-Match": '"00000000000000000000"'})
        rv["reject"] = c.post(f"{url}/review", json=reject, headers={"If-Match": etag0})
        rv["old_etag"] = c.post(f"{url}/review", json=accept, headers={"If-Match": etag0})
        rv["accept"] = c.post(f"{url}/review", json=accept, headers={"If-Match": rv["reject"].headers.get("etag", "")})
        rv["trail"] = c.get(f"{url}/reviews").json()
        for pm in pms[1:]:
            etag = c.get(f"/api/point-models/{pm['id']}").headers["etag"]
            rec["accept_rest"].append(c.post(f"/api/point-models/{pm['id']}/review", json=accept,
                                             headers={"If-Match": etag}))
        post = c.post("/api/stitched-models", json={"campaign_id": cid}, headers={"Idempotency-Key": "quick-stitch"})
        assert post.status_code == 202, post.text
        rec["stitch_job"], rec["stitch_progress"] = wait_job(c, post.headers["location"], timeout_s=600)
        rec["stitch_log"] = c.get(rec["stitch_job"]["log_url"]).text
        rec["stitch_again"] = c.post("/api/stitched-models", json={"campaign_id": cid})
        ids = rec["stitch_job"]["params"]["point_model_ids"]
        with read_session(live.app.state.flightid.factory) as session:
            rows = session.query(models.PointModel).filter(models.PointModel.id.in_(ids)).order_by(models.PointModel.id)
            rec["approved"] = [_approved(session, pm) for pm in rows]
        rec["campaign_files"] = c.get(f"/api/campaigns/{cid}").json()["files"]
        if rec["stitch_job"]["status"] == "succeeded":
            sm_id = rec["stitch_job"]["result"]["stitched_model_id"]
            rec["stitched"] = c.get(f"/api/stitched-models/{sm_id}").json()
            rec["exports"] = {fmt: c.get(f"/api/stitched-models/{sm_id}/export", params={"format": fmt}).content
                              for fmt in ("json", "csv", "hdf5")}
    return rec
