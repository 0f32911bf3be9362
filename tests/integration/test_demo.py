"""`flightid demo --quick --no-serve`: campaign -> service store -> pipeline job -> summary, and a
second run that reuses all of it.

The campaign folder is the session's cached quick campaign (hard-linked into DIR/campaign-quick,
where the demo looks first), so the generator is not run a second time here; the demo's pipeline
job does run, in-process, on the service's data directory DIR/data.
"""

from __future__ import annotations

import json
import os
import shutil
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow


def demo(dir_: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "flightid", "demo", "--quick", "--no-serve", "--dir", str(dir_)],
                          capture_output=True, text=True, timeout=1200)


def test_demo_quick_no_serve_runs_then_reuses(quick_campaign, tmp_path):
    shutil.copytree(quick_campaign.parent, tmp_path / "campaign-quick", copy_function=os.link)
    first = demo(tmp_path)
    print(first.stdout, first.stderr)
    assert first.returncode == 0, first.stderr
    assert "using the campaign in" in first.stdout and "(stored now)" in first.stdout
    assert "running pipeline job 1" in first.stdout and "[" in first.stdout  # progress lines
    db = tmp_path / "data" / "flightid.db"
    with sqlite3.connect(db) as conn:
        jobs = conn.execute("SELECT id, kind, status, result_path FROM job").fetchall()
        n_models = conn.execute("SELECT count(*) FROM point_model").fetchone()[0]
        n_campaigns = conn.execute("SELECT count(*) FROM campaign").fetchone()[0]
    assert [(j[1], j[2]) for j in jobs] == [("pipeline", "succeeded")] and n_campaigns == 1
    results = json.loads(Path(jobs[0][3]).read_text())
    n_pm = len(results["point_models"])
    assert n_pm == n_models >= 6  # TP1, TP3, TP3L x longitudinal, lateral (fewer only with failures)
    assert f"{n_pm} point models" in first.stdout  # the summary of flightid.pipeline.summary
    for pm in results["point_models"]:
        assert f"{pm['id']}: J_ave {pm['j_ave']:.1f}" in first.stdout

    second = demo(tmp_path)
    print(second.stdout, second.stderr)
    assert second.returncode == 0, second.stderr
    assert "(stored before: same files)" in second.stdout and "reusing its result" in second.stdout
    with sqlite3.connect(db) as conn:
        assert conn.execute("SELECT count(*) FROM job").fetchone()[0] == 1
        assert conn.execute("SELECT count(*) FROM point_model").fetchone()[0] == n_pm
        assert conn.execute("SELECT count(*) FROM campaign").fetchone()[0] == 1

    # a third run serves: the dashboard and the API on the data the first run made
    import re
    import signal
    import socket
    import time

    import httpx
    made = subprocess.run([sys.executable, "-m", "flightid", "users", "--data-dir", str(tmp_path / "data"),
                           "token", "admin"], capture_output=True, text=True)
    assert made.returncode == 0, made.stderr
    auth = {"Authorization": "Bearer " + re.search(r"fid_[\w-]+", made.stdout + made.stderr).group(0)}
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    log = tmp_path / "serve.log"
    with open(log, "wb") as out:
        proc = subprocess.Popen([sys.executable, "-m", "flightid", "demo", "--quick", "--dir", str(tmp_path),
                                 "--port", str(port)], stdout=out, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 120
        while f"dashboard at http://127.0.0.1:{port}/" not in log.read_text():
            assert proc.poll() is None and time.monotonic() < deadline, log.read_text()
            time.sleep(0.2)
        while True:
            try:
                health = httpx.get(f"http://127.0.0.1:{port}/api/health", timeout=2)
                break
            except httpx.HTTPError:
                assert time.monotonic() < deadline, log.read_text()
                time.sleep(0.2)
        assert health.json()["workers"] == 1
        page = httpx.get(f"http://127.0.0.1:{port}/", timeout=10)
        assert page.status_code == 200 and "<html" in page.text.lower()
        models = httpx.get(f"http://127.0.0.1:{port}/api/point-models", timeout=10, headers=auth).json()
        assert len(models) == n_pm
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(30)
    print(log.read_text())
    assert "Traceback" not in log.read_text()
