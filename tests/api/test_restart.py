"""A real ``flightid serve`` (subprocess, one worker process) killed with SIGKILL while a job runs:
after the restart the job is re-queued once and completes, the queued job behind it runs, and no
row or stored file is lost or duplicated."""

from __future__ import annotations

import re
import signal
import subprocess
import time
from pathlib import Path

import httpx
import pytest
from apihelpers import bearer, csv_text, free_port
from apihelpers import start_serve as start


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/status").read_text()
    except FileNotFoundError:
        return False
    return "State:\tZ" not in state


def wait_for(predicate, timeout_s: float, what: str):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.1)
    pytest.fail(f"timed out waiting for {what}")


def test_kill_9_while_a_job_runs_then_restart(tmp_path):
    data_dir, log = tmp_path / "data", tmp_path / "server.log"
    port = free_port()
    server = start(data_dir, port, log)
    base = f"http://127.0.0.1:{port}"
    token = re.search(r"fid_[\w-]+", log.read_text()).group(0)  # the first admin's, printed once by serve
    api = httpx.Client(base_url=base, headers=bearer(token), timeout=5)
    try:
        up = api.post("/api/records", files={"file": ("r.csv", csv_text(300).encode())})
        assert up.status_code == 201, up.text
        slow = api.post("/api/jobs", json={"kind": "sleep", "params": {"seconds": 3.0, "steps": 30}}).json()
        quick = api.post("/api/jobs", json={"kind": "count", "params": {"n": 7}}).json()
        running = wait_for(lambda: (j := api.get(f"/api/jobs/{slow['id']}").json())["status"] == "running"
                           and j["progress"] > 0 and j, 30, "the slow job to run")
        print("before the kill:", running["status"], running["progress"], running["stage"])
        worker_pid = _worker_pid(data_dir, slow["id"])
        server.send_signal(signal.SIGKILL)
        server.wait(10)
        wait_for(lambda: not alive(worker_pid), 10, "the orphaned worker to notice and exit")

        server = start(data_dir, port, log)
        done = wait_for(lambda: (j := api.get(f"/api/jobs/{slow['id']}").json())["status"]
                        in ("succeeded", "failed") and j, 60, "the re-queued job")
        print("after the restart:", done["status"], done["attempts"], done["result"], done["error"])
        job_log = api.get(f"/api/jobs/{slow['id']}/log").text
        print(job_log)
        assert done["status"] == "succeeded" and done["attempts"] == 2 and done["result"] == {"slept_s": 3.0}
        assert "died: re-queued" in job_log and job_log.count("succeeded") == 1
        q = wait_for(lambda: (j := api.get(f"/api/jobs/{quick['id']}").json())["status"] == "succeeded" and j,
                     30, "the queued job")
        assert q["result"] == {"n": 7} and q["attempts"] == 1
        assert len(api.get("/api/jobs").json()) == 2
        records = api.get("/api/records").json()
        assert [r["id"] for r in records] == [up.json()["records"][0]["id"]]
        stored = [p for p in (data_dir / "files").rglob("*") if p.is_file()]
        assert len(stored) == 1 and stored[0].name == up.json()["file"]["sha256"][2:]
        assert not any((data_dir / "tmp").iterdir())
    finally:
        api.close()
        server.send_signal(signal.SIGTERM)
        try:
            server.wait(20)
        except subprocess.TimeoutExpired:
            server.kill()
            pytest.fail("server did not stop on SIGTERM")
    # uvicorn shuts down cleanly on SIGTERM, then re-raises the signal: exit status -15
    assert server.returncode in (0, -signal.SIGTERM), log.read_text()
    assert "Traceback" not in log.read_text(), log.read_text()


def _worker_pid(data_dir: Path, job_id: int) -> int:
    """The worker (``host:pid``) that claimed the job, read from the database."""
    import sqlite3
    with sqlite3.connect(data_dir / "flightid.db") as conn:
        (worker,) = conn.execute("SELECT worker FROM job WHERE id = ?", (job_id,)).fetchone()
    return int(worker.rsplit(":", 1)[1])
