"""Latency of the dashboard's read endpoints under 20 concurrent clients, and job throughput,
against a live ``flightid serve`` (uvicorn, 127.0.0.1, temporary data directory, 2 workers;
``--no-auth``: a loopback benchmark, so no credential lookup in the figures).

1. upload the quick synthetic campaign (the test suite's cached copy; built when missing) and run
   ``--pipeline-jobs`` pipeline jobs at once (different parameters, so none is reused): seconds
   per job and jobs per hour;
2. accept every point model and build the stitched model (one stitch job);
3. every read endpoint the dashboard calls, on those real results: ``--clients`` threads with a
   connection each, ``--requests`` GETs each: p50 / p95 latency (ms), requests/s, response size;
4. queue overhead: ``--jobs`` ``validate`` jobs of a two-record campaign, 1 and 2 workers (jobs/s).

Usage: python bench/bench_api.py [--clients 20] [--requests 20] [--pipeline-jobs 2] [--jobs 40]

``--dashboard-only`` measures just the dashboard endpoints (step 3) on the browser tests' live
service in a child process (``tests/browser/liveserver.py``: the quick campaign with its cached
pipeline output, every point model accepted, the stitched model built): the first request after
the jobs, then the clients. ``--before DIR`` first measures the flightid package of another
checkout's ``backend`` folder DIR the same way ("before"); the fragment names both.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import threading
import time
from datetime import datetime
from pathlib import Path

import httpx
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from conftest import campaign_dir  # noqa: E402  (tests/conftest.py: the cached quick campaign)

sys.path.insert(0, str(ROOT / "tests" / "api"))
from apihelpers import campaign_files, campaign_zip, free_port, zip_folder  # noqa: E402  (the API tests' helpers)


def serve(data_dir: Path, workers: int) -> tuple[subprocess.Popen, str]:
    port = free_port()
    proc = subprocess.Popen([sys.executable, "-m", "flightid", "serve", "--port", str(port), "--data-dir",
                             str(data_dir), "--workers", str(workers), "--no-auth"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    base = f"http://127.0.0.1:{port}"
    for _ in range(600):
        try:
            if httpx.get(f"{base}/api/health", timeout=1).status_code == 200:
                return proc, base
        except httpx.HTTPError:
            time.sleep(0.1)
    proc.kill()
    raise SystemExit(f"server did not start: {proc.stderr.read().decode()}")


def stop(proc: subprocess.Popen) -> None:
    proc.terminate()
    proc.wait(60)


def wait_all(c: httpx.Client, ids: list[int], timeout_s: float = 3600) -> list[dict]:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        jobs = [c.get(f"/api/jobs/{i}").json() for i in ids]
        if all(j["status"] in ("succeeded", "failed", "cancelled") for j in jobs):
            return jobs
        time.sleep(0.5)
    raise SystemExit(f"jobs {ids} not done after {timeout_s} s")


def seconds(job: dict) -> float:
    return (datetime.fromisoformat(job["finished_at"]) - datetime.fromisoformat(job["started_at"])).total_seconds()


def hammer(base: str, paths: list[str], clients: int, requests: int) -> tuple[list[float], float, int, int]:
    """``clients`` threads, each with its own connection, ``requests`` GETs each (cycling paths):
    latencies (s), wall time (s), errors, mean response size (bytes)."""
    latencies: list[float] = []
    sizes: list[int] = []
    errors = [0]
    lock = threading.Lock()
    barrier = threading.Barrier(clients + 1)

    def client(k: int) -> None:
        with httpx.Client(base_url=base, timeout=120) as c:
            c.get("/api/health")  # connect
            barrier.wait()
            mine, size = [], []
            for i in range(requests):
                t0 = time.perf_counter()
                r = c.get(paths[(k + i) % len(paths)])
                mine.append(time.perf_counter() - t0)
                size.append(len(r.content))
                if r.status_code != 200:
                    errors[0] += 1
            with lock:
                latencies.extend(mine)
                sizes.extend(size)
    threads = [threading.Thread(target=client, args=(k,)) for k in range(clients)]
    for t in threads:
        t.start()
    barrier.wait()
    t0 = time.perf_counter()
    for t in threads:
        t.join()
    return latencies, time.perf_counter() - t0, errors[0], int(np.mean(sizes))


def pct(values: list[float], q: float) -> float:
    return float(np.percentile(np.array(values) * 1000.0, q))


def prepare(c: httpx.Client, campaign_dir: Path, n_pipeline: int) -> dict:
    """Upload, pipeline jobs, review, stitch; returns the ids the endpoints need."""
    up = c.post("/api/campaigns/upload", files={"files": ("quick.zip", zip_folder(campaign_dir), "application/zip")})
    assert up.status_code == 201, up.text
    cid = up.json()["id"]
    t0 = time.perf_counter()
    ids = [c.post("/api/jobs", json={"kind": "pipeline", "campaign_id": cid, "params": {"bench_run": i}}).json()["id"]
           for i in range(n_pipeline)]
    jobs = wait_all(c, ids)
    wall = time.perf_counter() - t0
    assert all(j["status"] == "succeeded" for j in jobs), [j["error"] for j in jobs]
    per_job = [seconds(j) for j in jobs]
    print(f"pipeline jobs (quick campaign, {n_pipeline} at once, 2 workers, {os.cpu_count()} CPUs): "
          f"{', '.join(f'{s:.1f}' for s in per_job)} s each (running side by side), {wall:.1f} s wall -> "
          f"{3600 * n_pipeline / wall:.0f} jobs/h")
    pm_ids = jobs[0]["result"]["point_model_ids"]
    for i in c.get("/api/point-models", params={"campaign_id": cid, "latest": True}).json():
        etag = c.get(f"/api/point-models/{i['id']}").headers["etag"]
        c.post(f"/api/point-models/{i['id']}/review", json={"decision": "accept"},
               headers={"If-Match": etag})
    st = c.post("/api/stitched-models", json={"campaign_id": cid})
    (sj,) = wait_all(c, [st.json()["id"]])
    print(f"stitch job: {sj['status']} in {seconds(sj):.1f} s" + (f" ({sj['error']['detail']})" if sj["error"] else ""))
    sm_id = sj["result"]["stitched_model_id"] if sj["status"] == "succeeded" else None
    rec_ids = [r["id"] for r in c.get("/api/records", params={"campaign_id": cid}).json()]
    latest = [p["id"] for p in c.get("/api/point-models", params={"campaign_id": cid, "latest": True}).json()]
    return {"cid": cid, "pm_ids": latest or pm_ids, "sm_id": sm_id, "rec_ids": rec_ids}


def endpoints(ids: dict) -> dict[str, list[str]]:
    cid, pms = ids["cid"], ids["pm_ids"]
    out = {
        "campaign detail": [f"/api/campaigns/{cid}"],
        "point-model list (latest)": [f"/api/point-models?campaign_id={cid}&latest=true"],
        "point-model detail (review)": [f"/api/point-models/{i}" for i in pms],
        "point-model audit trail": [f"/api/point-models/{i}/reviews" for i in pms],
        "job list": [f"/api/jobs?campaign_id={cid}"],
        "record channels (2000 pts)": [f"/api/records/{i}/channels?max_points=2000" for i in ids["rec_ids"][:12]],
        "dashboard overview": [f"/api/dashboard/campaigns/{cid}/overview"],
        "dashboard point-model plots": [f"/api/dashboard/point-models/{i}/plots" for i in pms],
        "dashboard frequency responses": [f"/api/dashboard/campaigns/{cid}/frequency-responses"],
        "dashboard checks": [f"/api/dashboard/campaigns/{cid}/checks"],
        "dashboard trends": [f"/api/dashboard/campaigns/{cid}/trends"],
        "dashboard stitched": [f"/api/dashboard/campaigns/{cid}/stitched"],
    }
    if ids["sm_id"] is not None:
        out["stitched model"] = [f"/api/stitched-models/{ids['sm_id']}"]
        out["stitched export json"] = [f"/api/stitched-models/{ids['sm_id']}/export?format=json"]
    return out


def queue_throughput(workers: int, n_jobs: int) -> float:
    """Quick ``validate`` jobs on a two-record campaign: jobs/s of the queue itself."""
    with tempfile.TemporaryDirectory() as tmp:
        proc, base = serve(Path(tmp) / "data", workers)
        try:
            with httpx.Client(base_url=base, timeout=120) as c:
                cid = c.post("/api/campaigns/upload", files={"files": ("q.zip", campaign_zip(campaign_files()))}).json()["id"]
                t0 = time.perf_counter()
                ids = [c.post("/api/jobs", json={"kind": "validate", "campaign_id": cid, "params": {"nonce": i}}).json()["id"]
                       for i in range(n_jobs)]
                jobs = wait_all(c, ids)
                elapsed = time.perf_counter() - t0
                assert all(j["status"] == "succeeded" for j in jobs), [j["error"] for j in jobs if j["error"]]
        finally:
            stop(proc)
    return n_jobs / elapsed


DASHBOARD_VIEWS = ("overview", "trends", "stitched", "checks", "frequency-responses")


def serve_live() -> None:
    """Child process of ``--dashboard-only``: the browser tests' live service (cached pipeline
    output, uvicorn in this process), every point model accepted and the stitched model built;
    prints ``READY <base url> <campaign id> <flightid folder>`` and serves until stdin closes."""
    sys.path.insert(0, str(ROOT / "tests" / "browser"))
    from liveserver import cached_quick_pipeline, load_processed_campaign, start_service

    import flightid

    with tempfile.TemporaryDirectory() as tmp:
        live = start_service(Path(tmp) / "data", cached_quick_pipeline())
        try:
            load_processed_campaign(live, campaign_dir() / "campaign.toml")
            cid = live.campaign_id
            with live.client("bench.reviewer") as c:  # not the admin, who started the pipeline job
                for i in c.get("/api/point-models", params={"campaign_id": cid, "latest": True}).json():
                    etag = c.get(f"/api/point-models/{i['id']}").headers["etag"]
                    c.post(f"/api/point-models/{i['id']}/review", json={"decision": "accept"},
                           headers={"If-Match": etag}).raise_for_status()
                job = live.wait_job(c.post("/api/stitched-models", json={"campaign_id": cid}).json()["id"])
                assert job["status"] == "succeeded", job["error"]
            code = Path(flightid.__file__).resolve().parents[1]
            print(f"READY {live.base_url} {cid} {code.parent.name}/{code.name}", flush=True)
            sys.stdin.read()
        finally:
            live.stop()


def dashboard_only(clients: int, requests: int, label: str, backend: Path | None) -> None:
    """Step 3 for the dashboard endpoints, the service in a child process (``serve_live``) with
    ``backend`` (a checkout's backend folder) first on its path, the clients here."""
    env = {**os.environ, "PYTHONPATH": str(backend.resolve())} if backend else dict(os.environ)
    child = subprocess.Popen([sys.executable, __file__, "--serve-live"], env=env, stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        line = ""
        while not line.startswith("READY"):
            line = child.stdout.readline()
            if not line:
                raise SystemExit("the live service did not start")
        _, base, cid, code = line.split()
        cold = {}
        with httpx.Client(base_url=base, timeout=120) as c:
            for view in DASHBOARD_VIEWS:
                t0 = time.perf_counter()
                c.get(f"/api/dashboard/campaigns/{cid}/{view}").raise_for_status()
                cold[view] = (time.perf_counter() - t0) * 1000
        print(f"\ndashboard endpoints [{label}] (flightid from {code}), {clients} concurrent clients x {requests} "
              "requests, service in its own process:")
        print(f"{'endpoint':<34}{'first ms':>9}{'p50 ms':>9}{'p95 ms':>9}{'req/s':>8}{'errors':>8}{'kB':>9}")
        for view in DASHBOARD_VIEWS:
            lat, wall, errors, size = hammer(base, [f"/api/dashboard/campaigns/{cid}/{view}"], clients, requests)
            print(f"{'dashboard ' + view:<34}{cold[view]:>9.1f}{pct(lat, 50):>9.1f}{pct(lat, 95):>9.1f}"
                  f"{len(lat) / wall:>8.0f}{errors:>8}{size / 1000:>9.1f}")
    finally:
        child.stdin.close()
        child.wait(60)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clients", type=int, default=20)
    ap.add_argument("--requests", type=int, default=20, help="per client and endpoint")
    ap.add_argument("--pipeline-jobs", type=int, default=2)
    ap.add_argument("--jobs", type=int, default=40, help="validate jobs for the queue figure")
    ap.add_argument("--dashboard-only", action="store_true", help="only the dashboard endpoints, on the test service")
    ap.add_argument("--label", default="after", help="names the code measured (--dashboard-only)")
    ap.add_argument("--before", type=Path, help="with --dashboard-only: first measure the flightid package of "
                    "this backend folder (another checkout) in a child process, labelled 'before'")
    ap.add_argument("--serve-live", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.serve_live:
        serve_live()
        return
    if args.dashboard_only:
        if args.before:
            dashboard_only(args.clients, args.requests, "before", args.before)
        dashboard_only(args.clients, args.requests, args.label, None)
        return
    campaign_root = campaign_dir()
    print(f"flightid API bench: quick campaign {campaign_root.name}, {os.cpu_count()} CPUs")
    with tempfile.TemporaryDirectory() as tmp:
        proc, base = serve(Path(tmp) / "data", workers=2)
        try:
            with httpx.Client(base_url=base, timeout=120) as c:
                ids = prepare(c, campaign_root, args.pipeline_jobs)
                eps = endpoints(ids)
                for name, paths in list(eps.items()):
                    status = c.get(paths[0]).status_code
                    if status != 200:
                        print(f"  (skipped {name}: {paths[0]} -> {status})")
                        del eps[name]
            print(f"\nread endpoints, {args.clients} concurrent clients x {args.requests} requests:")
            print(f"{'endpoint':<34}{'p50 ms':>9}{'p95 ms':>9}{'req/s':>8}{'errors':>8}{'kB':>9}")
            for name, paths in eps.items():
                lat, wall, errors, size = hammer(base, paths, args.clients, args.requests)
                print(f"{name:<34}{pct(lat, 50):>9.1f}{pct(lat, 95):>9.1f}{len(lat) / wall:>8.0f}{errors:>8}"
                      f"{size / 1000:>9.1f}")
        finally:
            stop(proc)
    print(f"\nqueue overhead: {args.jobs} validate jobs on a two-record campaign (POST all, poll until done):")
    base_rate = None
    for workers in (1, 2):
        rate = queue_throughput(workers, args.jobs)
        base_rate = base_rate or rate
        print(f"  workers={workers}: {rate:6.1f} jobs/s (ratio to 1 worker {rate / base_rate:.2f})")


if __name__ == "__main__":
    from _report import printed_fragment

    if "--serve-live" in sys.argv:
        main()
        sys.exit(0)
    if "--dashboard-only" in sys.argv:
        with printed_fragment("bench_api_dashboard", "Dashboard endpoints before and after the per-job view cache",
                              "The overview, trends, stitched, checks and frequency-responses endpoints on the "
                              "quick campaign (all point models accepted, stitched model built): the first "
                              "request after the jobs, then p50 / p95 under concurrent clients."):
            main()
        sys.exit(0)
    with printed_fragment("bench_api", "REST service: read latency and job throughput",
                          "A live `flightid serve` (2 workers) on the quick campaign's real results: "
                          "pipeline and stitch jobs, read endpoints under concurrent clients "
                          "(p50 / p95 ms), queue overhead."):
        main()
