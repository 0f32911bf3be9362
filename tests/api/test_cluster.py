"""The pipeline's per-point tasks away from the job's process: local processes and a Dask
cluster of real ``dask scheduler`` / ``dask worker`` processes on loopback. The results equal the
in-process run's exactly (BLAS on one thread everywhere: :func:`flightid.pipeline.fanout.
one_blas_thread`); a worker killed while it runs a task leaves that task to the other worker and
the results unchanged; and the cluster topology without Docker (PostgreSQL, a Dask scheduler and
two workers, ``flightid serve --executor dask``) runs the quick campaign to the embedded run's
results."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import threading
import time

import httpx
import pytest
from apihelpers import DaskCluster, free_port, start_serve, wait_job, zip_folder

pytestmark = pytest.mark.slow
VOLATILE_RESULTS = ("created_utc", "timings_s", "campaign_file")
TP = "TP3"


def models_of(results: dict, test_point: str) -> list[dict]:
    return [pm for pm in results["point_models"] if pm["test_point"] == test_point]


def test_processes_give_the_point_models_of_the_inline_run(quick_campaign, quick_results, tmp_path):
    from flightid.pipeline import run_verify
    from flightid.pipeline.fanout import Processes

    out = run_verify(quick_campaign, tmp_path, test_points=[TP], executor=Processes(2))
    assert out["failures"] == [] and len(out["point_models"]) == 2
    assert out["point_models"] == models_of(quick_results, TP)


def kill_a_busy_worker(cluster: DaskCluster, client, stop: threading.Event) -> str | None:
    """SIGKILL the first worker seen running a point task; its address (None: none seen)."""
    pids = cluster.workers(client)
    while not stop.is_set():
        busy = [addr for addr, keys in client.processing().items() if any("point-" in str(k) for k in keys)]
        if busy:
            os.kill(pids[busy[0]], signal.SIGKILL)
            return busy[0]
        time.sleep(0.02)
    return None


def test_cluster_topology_without_docker_equals_the_embedded_run(quick_campaign, quick_results, tmp_path, pg_url):
    """PostgreSQL, ``dask scheduler`` + 2 ``dask worker``, ``flightid serve --executor dask
    --scheduler ...`` on them (its own job worker, a shared ``file://`` store). One Dask worker
    is killed while it runs a point task: the task is run again on the other, and the quick
    campaign's pipeline job still gives the results of the offline in-process run, exactly."""
    from distributed import Client

    port = free_port()
    env = {"FLIGHTID_DATABASE_URL": pg_url, "FLIGHTID_STORE_URL": (tmp_path / "store").as_uri(),
           "FLIGHTID_EXECUTOR": "dask"}
    with DaskCluster(2, tmp_path) as cluster, Client(cluster.address) as client:
        env["FLIGHTID_SCHEDULER"] = cluster.address
        workers = set(cluster.workers(client))
        server = start_serve(tmp_path / "data", port, tmp_path / "server.log", workers=1, env=env)
        try:
            # the new database's admin token, printed once by serve
            token = re.search(r"fid_[\w-]+", (tmp_path / "server.log").read_text()).group(0)
            with httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=120,
                              headers={"Authorization": f"Bearer {token}"}) as c:
                up = c.post("/api/campaigns/upload",
                            files={"files": ("quick.zip", zip_folder(quick_campaign.parent), "application/zip")})
                assert up.status_code == 201, up.text
                post = c.post("/api/jobs", json={"kind": "pipeline", "campaign_id": up.json()["id"]})
                assert post.status_code == 202, post.text
                stop, killed = threading.Event(), {}
                killer = threading.Thread(target=lambda: killed.update(addr=kill_a_busy_worker(cluster, client, stop)))
                killer.start()
                try:
                    job, seen = wait_job(c, post.headers["location"], timeout_s=900)
                finally:
                    stop.set()
                    killer.join(30)
                assert job["status"] == "succeeded", c.get(job["log_url"]).text[-3000:]
                served = c.get(job["result_url"]).json()
            assert killed.get("addr") in workers, "no point task was seen running"
            assert set(cluster.workers(client)) == workers - {killed["addr"]}
        finally:
            server.send_signal(signal.SIGTERM)
            try:
                server.wait(30)
            except subprocess.TimeoutExpired:
                server.kill()
    print("progress seen:", [s for _, s in seen])
    assert any("point models identified" in s for _, s in seen)
    strip = lambda r: {k: v for k, v in r.items() if k not in VOLATILE_RESULTS}  # noqa: E731
    assert strip(served) == strip(quick_results)
    assert "Traceback" not in (tmp_path / "server.log").read_text()
