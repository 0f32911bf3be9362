"""Two ``flightid serve`` processes, each with its own pool of two worker processes, on one
PostgreSQL database: 20 jobs posted to both are each claimed exactly once (``FOR UPDATE SKIP
LOCKED``), and the workers of both services take part."""

from __future__ import annotations

import re
import signal
import subprocess
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx
import pytest
from apihelpers import bearer, free_port, start_serve
from sqlalchemy import create_engine, text

N_JOBS = 20


def parent_pid(pid: int) -> int | None:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return None
    return int(stat.rsplit(")", 1)[1].split()[1])


def test_two_services_on_one_postgresql_claim_each_job_once(tmp_path, pg_url):
    env = {"FLIGHTID_DATABASE_URL": pg_url}
    ports = [free_port(), free_port()]
    servers = []
    try:
        # Started together on the empty database: their migrations take turns.
        with ThreadPoolExecutor(2) as pool:
            started = [pool.submit(start_serve, tmp_path / f"data{i}", port, tmp_path / f"server{i}.log",
                                   workers=2, env=env) for i, port in enumerate(ports)]
        servers.extend(f.result() for f in started if f.exception() is None)
        for f in started:
            f.result()  # the first that did not start fails the test (the others are stopped below)
        bases = [f"http://127.0.0.1:{p}" for p in ports]
        # whichever start created the admin printed its token once: both services accept it
        logs = "".join((tmp_path / f"server{i}.log").read_text() for i in range(2))
        auth = {"Authorization": "Bearer " + re.search(r"fid_[\w-]+", logs).group(0)}
        ids = []
        for k in range(N_JOBS):
            body = {"kind": "sleep", "params": {"seconds": 0.4, "steps": 2, "nonce": k}}
            r = httpx.post(f"{bases[k % 2]}/api/jobs", json=body, headers=auth, timeout=30)
            assert r.status_code == 202, r.text
            ids.append(r.json()["id"])
        assert len(set(ids)) == N_JOBS
        deadline = time.monotonic() + 180
        while time.monotonic() < deadline:
            jobs = [httpx.get(f"{bases[0]}/api/jobs/{i}", headers=auth, timeout=30).json() for i in ids]
            if all(j["status"] in ("succeeded", "failed", "cancelled") for j in jobs):
                break
            time.sleep(0.5)
        else:
            pytest.fail(f"jobs not final: {[(j['id'], j['status']) for j in jobs]}")
        engine = create_engine(pg_url)
        with engine.connect() as conn:
            workers = dict(conn.execute(text("SELECT id, worker FROM job")).all())
        engine.dispose()
        by_service = {parent_pid(int(w.rsplit(":", 1)[1])) for w in workers.values()}
        logs = {i: httpx.get(f"{bases[1]}/api/jobs/{i}/log", headers=auth, timeout=30).text for i in ids}
        print({i: (j["status"], j["attempts"], workers[i]) for i, j in zip(ids, jobs)}, by_service)
        assert all(j["status"] == "succeeded" and j["attempts"] == 1 for j in jobs)
        assert all(logs[i].count("started") == 1 and logs[i].count("succeeded") == 1 for i in ids), logs
        assert by_service == {s.pid for s in servers}, "the workers of both services claim jobs"
    finally:
        for s in servers:
            s.send_signal(signal.SIGTERM)
        for s in servers:
            try:
                s.wait(20)
            except subprocess.TimeoutExpired:
                s.kill()
    for i in range(len(servers)):
        assert "Traceback" not in (tmp_path / f"server{i}.log").read_text()


def test_flightid_worker_runs_the_jobs_of_an_api_without_workers(tmp_path, database_url):
    """The compose cluster's split: an API with ``workers = 0`` and a ``flightid worker`` process
    on the same database take and finish its jobs; SIGTERM stops the worker cleanly."""
    import os
    import sys

    from apihelpers import EXTRA, HERE
    from fastapi.testclient import TestClient

    from flightid.api.app import create_app
    from flightid.api.settings import Settings

    settings = Settings(data_dir=tmp_path / "api", workers=0, extra_executors=EXTRA, database_url=database_url)
    env = dict(os.environ, FLIGHTID_EXTRA_EXECUTORS=EXTRA, FLIGHTID_HEARTBEAT_S="0.2",
               FLIGHTID_DATABASE_URL=settings.db_url,
               PYTHONPATH=os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")]))
    app = create_app(settings)
    log = tmp_path / "worker.log"
    with TestClient(app, headers=bearer(app.state.flightid.initial_admin_token)) as client:
        ids = [client.post("/api/jobs", json={"kind": "count", "params": {"n": n}}).json()["id"] for n in range(3)]
        worker = subprocess.Popen([sys.executable, "-m", "flightid", "worker", "--data-dir", str(tmp_path / "w"),
                                   "--workers", "1"], env=env, stdout=log.open("wb"), stderr=subprocess.STDOUT)
        try:
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline:
                jobs = [client.get(f"/api/jobs/{i}").json() for i in ids]
                if all(j["status"] == "succeeded" for j in jobs) or worker.poll() is not None:
                    break
                time.sleep(0.3)
        finally:
            worker.send_signal(signal.SIGTERM)
            worker.wait(30)
    app.state.flightid.engine.dispose()
    assert [j["result"] for j in jobs] == [{"n": n} for n in range(3)], log.read_text()
    assert worker.returncode == 0 and "Traceback" not in log.read_text(), log.read_text()
