"""Faults: a database held busy by another process (the API answers 503 database_busy with
Retry-After after a bounded wait, never 500; the worker survives and keeps claiming); a worker
killed with SIGKILL (replaced by the service within seconds, its job re-queued, /api/health
counting the live workers); and a few kill -9 injections of a real ``flightid serve``
(``faultharness``; ``bench/bench_faults.py`` runs more)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import faultharness
import pytest
from apihelpers import EXTRA, assert_problem, bearer, campaign_files, campaign_zip
from fastapi.testclient import TestClient

from flightid.api.app import create_app
from flightid.api.settings import Settings

HOLDER = """
import sqlite3, sys, time
conn = sqlite3.connect(sys.argv[1], isolation_level=None)
conn.execute("BEGIN IMMEDIATE")
print("locked", flush=True)
time.sleep(float(sys.argv[2]))
conn.execute("ROLLBACK")
"""


@contextmanager
def write_lock(db: Path, seconds: float) -> Iterator[subprocess.Popen]:
    """Another process holding the SQLite write lock (``BEGIN IMMEDIATE``) for ``seconds``."""
    proc = subprocess.Popen([sys.executable, "-c", HOLDER, str(db), str(seconds)], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "locked"
        yield proc
    finally:
        proc.kill()
        proc.wait(10)


def wait_for(predicate, timeout_s: float, what: str):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if value := predicate():
            return value
        time.sleep(0.05)
    pytest.fail(f"timed out after {timeout_s} s waiting for {what}")


@pytest.fixture
def app_factory(tmp_path):
    apps = []

    def make(**kw):
        settings = Settings(data_dir=tmp_path / "data", extra_executors=EXTRA, heartbeat_s=0.2, **kw)
        apps.append(create_app(settings))
        return apps[-1]

    make.client = lambda app: TestClient(app, headers=bearer(app.state.flightid.initial_admin_token))
    yield make
    for app in apps:
        app.state.flightid.engine.dispose()


def test_busy_database_waits_up_to_the_bound_then_answers_503(app_factory, tmp_path):
    app = app_factory(workers=0, db_busy_timeout_s=1.5, busy_retry_after_s=3)
    db = tmp_path / "data" / "flightid.db"
    with app_factory.client(app) as client:
        with write_lock(db, 0.5):  # shorter than the bound: the write waits and succeeds
            t0 = time.monotonic()
            r = client.post("/api/campaigns", json={"name": "waited"})
            waited_s = time.monotonic() - t0
        assert r.status_code == 201, r.text
        with write_lock(db, 8.0):  # longer than the bound: 503, never 500
            t0 = time.monotonic()
            r = client.post("/api/campaigns", json={"name": "refused"})
            refused_s = time.monotonic() - t0
            body = assert_problem(r, 503, "database_busy")
            assert r.headers["retry-after"] == "3" and "/" not in body["detail"]
            up = client.post("/api/campaigns/upload", files={"files": ("c.zip", campaign_zip(campaign_files(2, 300)),
                                                                       "application/zip")})
            assert_problem(up, 503, "database_busy")
            assert client.get("/api/campaigns").status_code == 200  # readers do not wait for the writer
        print(f"waited {waited_s:.2f} s for a 0.5 s lock; refused after {refused_s:.2f} s (bound 1.5 s)")
        assert 0.3 < waited_s < 1.5 and 1.4 < refused_s < 4.0
        assert client.post("/api/campaigns", json={"name": "after"}).status_code == 201
        names = [c["name"] for c in client.get("/api/campaigns").json()]
        assert names == ["waited", "after"]
    data = tmp_path / "data"
    assert not [p for p in (data / "files").rglob("*") if p.is_file()] and not any((data / "tmp").iterdir())


def test_worker_survives_failed_transactions_and_keeps_claiming(app_factory, tmp_path):
    app = app_factory(workers=1, db_busy_timeout_s=0.3)
    db = tmp_path / "data" / "flightid.db"
    with app_factory.client(app) as client:
        pool = app.state.flightid.pool
        pid = pool.processes[0].pid
        with write_lock(db, 2.0):  # the idle worker's claims fail for 2 s
            time.sleep(2.0)
        job = client.post("/api/jobs", json={"kind": "sleep", "params": {"seconds": 0.6, "steps": 6}}).json()
        wait_for(lambda: client.get(f"/api/jobs/{job['id']}").json()["status"] == "running", 30, "the job to run")
        with write_lock(db, 2.0):  # its heartbeats and then its completion fail: retried
            time.sleep(2.0)
        done = wait_for(lambda: (j := client.get(f"/api/jobs/{job['id']}").json())["status"] != "running" and j,
                        30, "the job to finish")
        print(done["status"], done["attempts"], client.get("/api/health").json())
        assert done["status"] == "succeeded" and done["attempts"] == 1 and done["result"] == {"slept_s": 0.6}
        assert "step 6" in client.get(f"/api/jobs/{job['id']}/log").text
        assert pool.processes[0].pid == pid and pool.processes[0].is_alive() and pool.replaced == 0
        assert client.get("/api/health").json()["workers"] == 1
        quick = client.post("/api/jobs", json={"kind": "count", "params": {"n": 3}}).json()
        assert wait_for(lambda: (j := client.get(f"/api/jobs/{quick['id']}").json())["status"] == "succeeded" and j,
                        30, "the next job")["result"] == {"n": 3}


def test_dead_worker_is_replaced_and_its_job_not_left_running(app_factory):
    app = app_factory(workers=1, stale_after_s=120)  # only the supervisor can notice in time
    with app_factory.client(app) as client:
        pool = app.state.flightid.pool
        job = client.post("/api/jobs", json={"kind": "sleep", "params": {"seconds": 1.0, "steps": 10}}).json()
        url = f"/api/jobs/{job['id']}"
        for death in (1, 2):
            wait_for(lambda: (j := client.get(url).json())["status"] == "running" and j["progress"] > 0, 60,
                     f"attempt {death} to run")
            victim = pool.processes[0].pid
            os.kill(victim, signal.SIGKILL)
            t0 = time.monotonic()
            wait_for(lambda v=victim: not faultharness.alive(v), 5, "the worker to die")
            health = wait_for(lambda v=victim: (h := client.get("/api/health").json())["workers"] == 1
                              and pool.processes[0].pid != v and h, 10, "a new worker")
            replaced_s = time.monotonic() - t0
            print(f"death {death}: replaced in {replaced_s:.2f} s, health {health}")
            assert replaced_s < 8 and health["status"] == "ok" and pool.replaced == death
        final = wait_for(lambda: (j := client.get(url).json())["status"] != "running" and j, 10, "the job")
        log = client.get(f"{url}/log").text
        print(final["status"], final["error"], log)
        # re-queued after the first death, failed with the reason after the second (never left running)
        assert "died: re-queued" in log and final["status"] == "failed" and final["error"]["code"] == "worker_died"
        nxt = client.post("/api/jobs", json={"kind": "count", "params": {"n": 1}}).json()
        assert wait_for(lambda: client.get(f"/api/jobs/{nxt['id']}").json()["status"] == "succeeded", 60,
                        "the new worker to run a job")


def test_kill_9_injections_lose_and_corrupt_nothing(tmp_path):
    scenarios = ("server during upload", "server and worker during job", "server during reviews")
    outcomes, harness = faultharness.run(tmp_path / "data", len(scenarios), scenarios=scenarios)
    assert [o.scenario for o in outcomes if o.survived] == list(scenarios), [(o.lost, o.corrupt) for o in outcomes]
    assert harness.restarts == 3 and harness.reviews and harness.jobs


def test_start_up_removes_stored_files_without_a_row_only(app_factory, tmp_path):
    data = tmp_path / "data"
    with app_factory.client(app_factory(workers=0)) as client:
        r = client.post("/api/records", files={"file": ("r.csv", campaign_files(1, 200)["records/tp3_doublet_1.csv"])})
        assert r.status_code == 201, r.text
    kept = data / "files" / r.json()["file"]["sha256"][:2] / r.json()["file"]["sha256"][2:]
    orphan = data / "files" / "ab" / ("c" * 62)  # as a crash between moving an upload in and its commit leaves it
    foreign = data / "files" / "ab" / "notes.txt"  # not a name the store gives: never touched
    orphan.parent.mkdir(parents=True, exist_ok=True)
    orphan.write_bytes(b"half an upload")
    foreign.write_text("mine")
    app_factory(workers=0)
    assert kept.is_file() and not orphan.exists() and foreign.read_text() == "mine"
