"""The file store behind one interface: the local directory (default) and an fsspec URL (a local
S3-compatible server, moto; and ``file://``). Blobs are shared between data directories (one per
machine), every read checks the sha256, a damaged blob is refused by name, and a job run by
another service (another data directory) finds its campaign's files in the shared store."""

from __future__ import annotations

import pickle
import uuid
from pathlib import Path

import pytest
from apihelpers import EXTRA, MAX_UPLOAD, Service, assert_problem, bearer, csv_text, upload_campaign
from fastapi.testclient import TestClient

from flightid.api.app import create_app
from flightid.api.settings import Settings
from flightid.db.store import BlobStore, sha256_file
from flightid.errors import FlightIdError


@pytest.fixture(params=["s3", "file"])
def store_url(request, tmp_path) -> tuple[str, dict]:
    """A fresh prefix of the moto bucket, or a ``file://`` folder standing for a shared mount."""
    if request.param == "file":
        return (tmp_path / "shared").as_uri(), {}
    return f"s3://flightid/{uuid.uuid4().hex}", request.getfixturevalue("s3_server")


def scratch_file(store: BlobStore, content: bytes) -> Path:
    store.tmp_dir.mkdir(parents=True, exist_ok=True)
    path = store.tmp_dir / uuid.uuid4().hex
    path.write_bytes(content)
    return path


def test_blobs_are_shared_and_checked_on_every_read(tmp_path, store_url):
    url, options = store_url
    here = BlobStore.open(tmp_path / "a", url, options)
    there = BlobStore.open(tmp_path / "b", url, options)  # another machine: its own cache
    content = csv_text(200).encode()
    sha, size, created = here.put(scratch_file(here, content))
    assert created and (sha, size) == sha256_file(here.path(sha)) and size == len(content)
    assert here.remote.exists(sha) and not there.path(sha).exists()
    assert there.read_path(sha).read_bytes() == content  # fetched into its cache
    spawned = pickle.loads(pickle.dumps(here))  # as a worker process gets it
    assert spawned == here and spawned.read_path(sha).read_bytes() == content
    assert here.put(scratch_file(here, content)) == (sha, size, False)  # stored once

    # damage the shared blob: a machine without a cached copy refuses it, by name
    fs, _ = here.remote._fs
    with fs.open(here.remote.key(sha), "wb") as fh:
        fh.write(content[:-3] + b"XYZ")
    third = BlobStore.open(tmp_path / "c", url, options)
    with pytest.raises(FlightIdError) as err:
        third.read_path(sha)
    assert err.value.code == "stored_file_corrupt" and sha in str(err.value) and url in str(err.value)
    assert not third.path(sha).exists() and list(third.tmp_dir.iterdir()) == []

    # a damaged cached copy is refused too (never used, never healed silently)
    there.path(sha).write_bytes(content[:-1])
    with pytest.raises(FlightIdError, match="stored_file_corrupt"):
        there.read_path(sha)

    here.delete(sha)
    assert not here.remote.exists(sha) and not here.path(sha).exists()
    with pytest.raises(FlightIdError) as err:
        BlobStore.open(tmp_path / "d", url, options).read_path(sha)
    assert err.value.code == "stored_file_missing"


def test_local_store_refuses_a_damaged_file_with_a_problem(service):
    r = service.client.post("/api/records", files={"file": ("r.csv", csv_text(300).encode())})
    assert r.status_code == 201, r.text
    rid, sha = r.json()["records"][0]["id"], r.json()["file"]["sha256"]
    assert service.client.get(f"/api/records/{rid}/channels").status_code == 200
    path = service.app.state.flightid.store.path(sha)
    path.write_bytes(path.read_bytes().replace(b"0", b"1", 1))
    body = assert_problem(service.client.get(f"/api/records/{rid}/channels"), 500, "stored_file_corrupt")
    assert sha in body["detail"] and str(service.data_dir) not in body["detail"]


def test_a_job_on_another_machine_reads_the_campaign_from_the_shared_store(tmp_path, s3_server):
    """Service A takes the upload; service B (its own data directory, the same database and S3
    store) runs the validate job: it materializes the campaign from S3."""
    url = f"s3://flightid/{uuid.uuid4().hex}"
    db = f"sqlite:///{tmp_path / 'shared.db'}"
    services = []
    for name in ("a", "b"):
        settings = Settings(data_dir=tmp_path / name, workers=0, extra_executors=EXTRA, max_upload_bytes=MAX_UPLOAD,
                            database_url=db, store_url=url, store_options=s3_server)
        app = create_app(settings)
        # the first start on the shared database made the admin: both services take its token
        token = services[0].app.state.flightid.initial_admin_token if services else \
            app.state.flightid.initial_admin_token
        services.append(Service(app, TestClient(app, headers=bearer(token)).__enter__(), settings.data_dir))
    a, b = services
    try:
        campaign = upload_campaign(a.client)
        assert b.stored_files() == []
        r = a.client.post("/api/jobs", json={"kind": "validate", "campaign_id": campaign["id"]})
        assert r.status_code == 202, r.text
        assert b.drain() == 1
        job = a.client.get(r.headers["location"]).json()
        assert job["status"] == "succeeded", job
        assert sorted(p.name for p in b.stored_files()) == sorted(p.name for p in a.stored_files())
    finally:
        for s in services:
            s.client.__exit__(None, None, None)
            s.app.state.flightid.engine.dispose()
