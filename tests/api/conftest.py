"""Fixtures of the API tests: a service on a temporary data directory (workers = 0, the test
drains the queue). The helpers live in ``apihelpers``.

Every test of the ``service`` fixture runs twice: on SQLite (``[sqlite]``) and on PostgreSQL
(``[postgresql]``, a fresh schema per test on the server named by ``FLIGHTID_TEST_DATABASE_URL``,
which ``.ci/run`` starts). Without that variable the PostgreSQL runs are skipped, saying so, and
fail under ``CI=true``.
"""

from __future__ import annotations

import os
import time
import uuid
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

PG_ENV = "FLIGHTID_TEST_DATABASE_URL"


@pytest.fixture(scope="session")
def pg_server():
    """An AUTOCOMMIT engine on the PostgreSQL server of ``FLIGHTID_TEST_DATABASE_URL``."""
    from sqlalchemy import create_engine
    from sqlalchemy.exc import OperationalError

    url = os.environ.get(PG_ENV)
    missing = None if url else f"no PostgreSQL server: {PG_ENV} is not set (.ci/run starts one; see .ci/postgres)"
    engine = None
    if url:
        engine = create_engine(url, isolation_level="AUTOCOMMIT")
        try:
            engine.connect().close()
        except OperationalError as err:
            missing = f"PostgreSQL server of {PG_ENV} not reachable: {err.orig}"
    if missing:
        if os.environ.get("CI") == "true":
            pytest.fail(missing)
        pytest.skip(missing)
    yield engine
    engine.dispose()


@pytest.fixture
def pg_url(pg_server) -> Iterator[str]:
    """The URL of a fresh schema on the test server (its ``search_path``), dropped afterwards."""
    schema = f"t_{uuid.uuid4().hex[:16]}"
    with pg_server.connect() as conn:
        conn.exec_driver_sql(f"CREATE SCHEMA {schema}")
    yield pg_server.url.update_query_dict({"options": f"-csearch_path={schema}"}).render_as_string(hide_password=False)
    with pg_server.connect() as conn:
        conn.exec_driver_sql(f"DROP SCHEMA {schema} CASCADE")


@pytest.fixture(params=["sqlite", "postgresql"])
def database_url(request) -> str | None:
    """None (the SQLite file in the data directory) or a fresh PostgreSQL schema."""
    return request.getfixturevalue("pg_url") if request.param == "postgresql" else None


@pytest.fixture
def service(tmp_path: Path, database_url: str | None) -> Iterator[Service]:
    settings = Settings(data_dir=tmp_path / "data", workers=0, extra_executors=EXTRA, max_upload_bytes=MAX_UPLOAD,
                        database_url=database_url)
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


@pytest.fixture(scope="session")
def s3_server(tmp_path_factory) -> Iterator[dict]:
    """A local S3-compatible server (moto in server mode, a subprocess on 127.0.0.1 and a free
    port) with the bucket ``flightid``; yields the fsspec options that reach it."""
    import subprocess
    import sys

    import httpx
    from apihelpers import free_port

    port = free_port()
    log = tmp_path_factory.mktemp("moto") / "moto.log"
    proc = subprocess.Popen([sys.executable, "-m", "moto.server", "-H", "127.0.0.1", "-p", str(port)],
                            stdout=log.open("wb"), stderr=subprocess.STDOUT)
    endpoint = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                httpx.get(endpoint, timeout=1)
                break
            except httpx.HTTPError:
                if proc.poll() is not None or time.monotonic() > deadline:
                    pytest.fail(f"moto server did not start: {log.read_text()}")
                time.sleep(0.2)
        options = {"endpoint_url": endpoint, "key": "testing", "secret": "testing"}
        import fsspec
        fsspec.filesystem("s3", **options).mkdir("flightid")
        yield options
    finally:
        proc.terminate()
        proc.wait(10)
