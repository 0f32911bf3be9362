"""Latency of the read endpoints under 20 concurrent clients and job throughput, against a live
``flightid serve`` (uvicorn, 127.0.0.1, temporary data directory).

Prints p50/p95 per endpoint (ms) and requests/s, then the throughput of ``validate`` jobs (a
quick built-in kind) for 1 and 2 worker processes. Usage: python bench/bench_api.py [--clients 20]
[--requests 40] [--jobs 60]
"""

from __future__ import annotations

import argparse
import io
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import zipfile
from pathlib import Path

import httpx
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "api"))
from apihelpers import MANIFEST, csv_text  # noqa: E402  (the test suite's record and manifest writers)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def serve(data_dir: Path, workers: int) -> tuple[subprocess.Popen, str]:
    port = free_port()
    proc = subprocess.Popen([sys.executable, "-m", "flightid", "serve", "--port", str(port), "--data-dir",
                             str(data_dir), "--workers", str(workers)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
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
    proc.wait(30)


def campaign_zip(n_records: int, n_samples: int) -> bytes:
    names = [f"tp3_doublet_{i + 1}.csv" for i in range(n_records)]
    manifest = MANIFEST + "".join(f'\n[[record]]\nfile = "{n}"\ntest_point = "TP3"\nmaneuver = "doublet"\n'
                                  f'axis = "pitch"\nexcited_input = "de"\n' for n in names)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        zf.writestr("campaign.toml", manifest)
        for n in names:
            zf.writestr(n, csv_text(n_samples, name=n[:-4]))
    return buf.getvalue()


def seed_point_models(data_dir: Path, campaign_id: int, n: int) -> list[int]:
    """Point models as a pipeline job would store them (through the same service function)."""
    from flightid.db.session import make_engine, make_sessionmaker
    from flightid.db.store import store_point_models
    pm = lambda i, axis: {"test_point": f"TP{i}", "loading": "heavy", "axis": axis, "j_ave": 10.0 + i,  # noqa: E731
                          "parameters": {f"M{k}": {"value": -1.0 * k, "cr_percent": 2.0, "insensitivity_percent": 0.5,
                                                   "status": "free"} for k in range(12)},
                          "costs": {"q/de": 9.0, "az/de": 12.0}, "modes": [{"name": "short period", "damping": 0.5,
                                                                              "frequency_radps": 3.0}],
                          "verification": {"jrms": {"r1": 1.0}},
                          "responses": [{"name": "q/de", "freq_radps": list(np.geomspace(0.5, 50, 200)),
                                         "mag_db": [0.0] * 200, "fit_mag_db": [0.1] * 200}]}
    engine = make_engine(f"sqlite:///{data_dir / 'flightid.db'}")
    with make_sessionmaker(engine)() as session:
        rows = store_point_models(session, campaign_id, None,
                                  {"point_models": [pm(i, a) for i in range(1, n // 2 + 1) for a in ("longitudinal", "lateral")]})
        session.commit()
        ids = [r.id for r in rows]
    engine.dispose()
    return ids


def hammer(base: str, paths: list[str], clients: int, requests: int) -> tuple[list[float], float, int]:
    """``clients`` threads, each with its own connection, ``requests`` GETs each (cycling paths)."""
    latencies: list[float] = []
    errors = [0]
    lock = threading.Lock()
    barrier = threading.Barrier(clients + 1)

    def client(k: int) -> None:
        with httpx.Client(base_url=base, timeout=30) as c:
            c.get(paths[0])  # connect and warm up
            barrier.wait()
            mine = []
            for i in range(requests):
                t0 = time.perf_counter()
                r = c.get(paths[(k + i) % len(paths)])
                mine.append(time.perf_counter() - t0)
                if r.status_code != 200:
                    errors[0] += 1
            with lock:
                latencies.extend(mine)
    threads = [threading.Thread(target=client, args=(k,)) for k in range(clients)]
    for t in threads:
        t.start()
    barrier.wait()
    t0 = time.perf_counter()
    for t in threads:
        t.join()
    return latencies, time.perf_counter() - t0, errors[0]


def pct(values: list[float], q: float) -> float:
    return float(np.percentile(np.array(values) * 1000.0, q))


def job_throughput(workers: int, n_jobs: int) -> tuple[float, float]:
    with tempfile.TemporaryDirectory() as tmp:
        proc, base = serve(Path(tmp) / "data", workers)
        try:
            c = httpx.Client(base_url=base, timeout=30)
            cid = c.post("/api/campaigns/upload", files={"files": ("c.zip", campaign_zip(1, 500))}).json()["id"]
            t0 = time.perf_counter()
            ids = [c.post("/api/jobs", json={"kind": "validate", "campaign_id": cid,
                                             "params": {"nonce": i}}).json()["id"] for i in range(n_jobs)]
            t_post = time.perf_counter() - t0
            while True:
                jobs = c.get("/api/jobs", params={"limit": 1000}).json()
                done = [j for j in jobs if j["id"] in set(ids) and j["status"] in ("succeeded", "failed", "cancelled")]
                if len(done) == n_jobs:
                    break
                time.sleep(0.05)
            elapsed = time.perf_counter() - t0
            assert all(j["status"] == "succeeded" for j in done), [j["error"] for j in done if j["error"]]
            c.close()
        finally:
            stop(proc)
    return n_jobs / elapsed, t_post / n_jobs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clients", type=int, default=20)
    ap.add_argument("--requests", type=int, default=40, help="per client and endpoint")
    ap.add_argument("--jobs", type=int, default=60)
    args = ap.parse_args()
    print(f"flightid API bench: {args.clients} concurrent clients, {args.requests} requests each, "
          f"{os.cpu_count()} CPUs")
    with tempfile.TemporaryDirectory() as tmp:
        data_dir = Path(tmp) / "data"
        proc, base = serve(data_dir, workers=0)
        try:
            up = httpx.post(f"{base}/api/campaigns/upload", files={"files": ("c.zip", campaign_zip(6, 10_000))}, timeout=120)
            assert up.status_code == 201, up.text
            cid = up.json()["id"]
            pm_ids = seed_point_models(data_dir, cid, 10)
            rec_ids = [r["id"] for r in httpx.get(f"{base}/api/records", params={"campaign_id": cid}).json()]
            endpoints = {
                "campaign overview": [f"/api/campaigns/{cid}"],
                "point-model list": [f"/api/point-models?campaign_id={cid}"],
                "point-model get": [f"/api/point-models/{i}" for i in pm_ids],
                "record channels (10k -> 2000 pts, 3 ch)": [f"/api/records/{i}/channels?names=de,q,az&max_points=2000"
                                                            for i in rec_ids],
            }
            print(f"{'endpoint':<42}{'p50 ms':>9}{'p95 ms':>9}{'req/s':>9}{'errors':>8}")
            for name, paths in endpoints.items():
                lat, wall, errors = hammer(base, paths, args.clients, args.requests)
                print(f"{name:<42}{pct(lat, 50):>9.1f}{pct(lat, 95):>9.1f}{len(lat) / wall:>9.0f}{errors:>8}")
        finally:
            stop(proc)
    print(f"\njob throughput, {args.jobs} validate jobs on a 1-record campaign (POST all, poll until done):")
    base_rate = None
    for workers in (1, 2):
        rate, post_s = job_throughput(workers, args.jobs)
        base_rate = base_rate or rate
        print(f"  workers={workers}: {rate:6.1f} jobs/s  (POST {post_s * 1000:.1f} ms/job; ratio to 1 worker "
              f"{rate / base_rate:.2f})")


if __name__ == "__main__":
    main()
