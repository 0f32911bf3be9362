"""kill -9 injections against a real ``flightid serve`` (subprocess on 127.0.0.1, temporary data
directory, one worker process): the server, its worker or both are killed during uploads, jobs
and reviews; a killed server is restarted. After each injection, once every job is final again,
the data directory is checked (:func:`flightid.db.check.check_data_dir`: integrity_check, every
stored file against its row, no file without a row or row without a file, no job left running)
and so is everything a client was told was committed (an upload answered 201/200, a review
answered 200, a job answered 202). Used by ``tests/api/test_faults.py`` (a few injections) and
``bench/bench_faults.py`` (the validation report's figures).
"""

from __future__ import annotations

import json
import os
import random
import signal
import sqlite3
import subprocess
import sys
import threading
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import httpx
from apihelpers import EXTRA, HERE, campaign_files, campaign_zip, free_port

from flightid.db.check import DB_NAME, check_data_dir

SCENARIOS = ("worker during job", "server during upload", "server during reviews", "server and worker during job",
             "server during job", "worker during point-model job")
FINAL = ("succeeded", "failed", "cancelled")


def alive(pid: int) -> bool:
    try:
        return "State:\tZ" not in Path(f"/proc/{pid}/status").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return False


def worker_pids(server_pid: int) -> list[int]:
    """The spawned worker processes of a server (its children running ``spawn_main``; not the
    multiprocessing resource tracker)."""
    pids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            cmdline = (stat.parent / "cmdline").read_bytes()
        except (OSError, IndexError):
            continue
        if int(fields[1]) == server_pid and b"spawn_main" in cmdline and alive(int(stat.parent.name)):
            pids.append(int(stat.parent.name))
    return sorted(pids)


@dataclass
class Outcome:
    scenario: str
    detail: str = ""
    lost: list[str] = field(default_factory=list)
    corrupt: list[str] = field(default_factory=list)
    seconds: float = 0.0

    @property
    def survived(self) -> bool:
        return not self.lost and not self.corrupt


class Harness:
    """One data directory, one server at a time, the ledger of what clients saw committed."""

    def __init__(self, data_dir: Path, *, seed: int = 0, settle_s: float = 60.0) -> None:
        self.data_dir, self.log = data_dir, data_dir.parent / "server.log"
        self.rng = random.Random(seed)
        self.settle_s = settle_s
        self.port = free_port()
        self.base = f"http://127.0.0.1:{self.port}"
        self.proc: subprocess.Popen | None = None
        self.uploads: dict[int, dict[str, str]] = {}  # campaign id -> files, answered 201/200
        self.reviews: dict[int, tuple[int, str]] = {}  # review id -> (point model, decision), answered 200
        self.jobs: set[int] = set()  # answered 202/200
        self.restarts = 0
        self.swept_files = 0
        self.n = 0

    # --- the server ---------------------------------------------------------------------------
    def start(self) -> None:
        # the faults are the subject here, not the accounts: the loopback server runs without them
        # (every request is the local admin, who may then decide on the jobs it started)
        env = dict(os.environ, FLIGHTID_EXTRA_EXECUTORS=EXTRA, FLIGHTID_HEARTBEAT_S="0.2",
                   FLIGHTID_ALLOW_SELF_APPROVAL="true",
                   PYTHONPATH=os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")]))
        with self.log.open("ab") as log:
            self.proc = subprocess.Popen([sys.executable, "-m", "flightid", "serve", "--port", str(self.port),
                                          "--data-dir", str(self.data_dir), "--workers", "1", "--no-auth"],
                                         env=env, stdout=log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"server exited: {self.log.read_text()[-3000:]}")
            try:
                if httpx.get(f"{self.base}/api/health", timeout=1).json()["workers"] == 1:
                    return
            except (httpx.HTTPError, ValueError, KeyError):
                pass
            time.sleep(0.1)
        raise RuntimeError(f"server did not start: {self.log.read_text()[-3000:]}")

    def kill_server(self) -> None:
        assert self.proc is not None
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait(10)
        self.proc = None

    def restart(self) -> None:
        self.start()
        self.restarts += 1

    def stop(self) -> None:
        if self.proc is not None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(10)
            self.proc = None

    def workers(self) -> list[int]:
        return worker_pids(self.proc.pid) if self.proc is not None else []

    # --- client actions (recorded in the ledger when the server said they were committed) -------
    def client(self) -> httpx.Client:
        return httpx.Client(base_url=self.base, timeout=30)

    def upload(self, n_samples: int) -> int | None:
        body = campaign_zip(campaign_files(3, n_samples))
        try:
            with self.client() as c:
                r = c.post("/api/campaigns/upload", files={"files": ("c.zip", body, "application/zip")})
        except httpx.HTTPError:
            return None
        if r.status_code in (200, 201):
            self.uploads[r.json()["id"]] = r.json()["files"]
            return r.json()["id"]
        return None

    def post_job(self, c: httpx.Client, kind: str, **body) -> int:
        r = c.post("/api/jobs", json={"kind": kind, **body})
        assert r.status_code in (200, 202), r.text
        self.jobs.add(r.json()["id"])
        return r.json()["id"]

    def wait_running(self, job_id: int, timeout_s: float = 30.0) -> int:
        """Wait for the job to run; returns the pid of its worker."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            conn = sqlite3.connect(f"file:{self.data_dir / DB_NAME}?mode=ro", uri=True)
            try:
                row = conn.execute("SELECT status, worker, progress FROM job WHERE id = ?", (job_id,)).fetchone()
            finally:
                conn.close()
            if row and row[0] == "running" and row[2] > 0:
                return int(row[1].rsplit(":", 1)[1])
            time.sleep(0.05)
        raise RuntimeError(f"job {job_id} did not start running")

    def review_loop(self, stop: threading.Event, pm_ids: list[int]) -> None:
        """Alternate accept and reject on the point models until ``stop`` or a failed request."""
        i = 0
        try:
            with self.client() as c:
                while not stop.is_set():
                    pm = pm_ids[i % len(pm_ids)]
                    etag = c.get(f"/api/point-models/{pm}").headers["etag"]
                    decision = "accept" if (i // len(pm_ids)) % 2 == 0 else "reject"
                    r = c.post(f"/api/point-models/{pm}/review", headers={"If-Match": etag},
                               json={"decision": decision, "note": f"round {i}"})
                    if r.status_code == 200:
                        self.reviews[r.json()["review"]["id"]] = (pm, decision)
                    i += 1
        except (httpx.HTTPError, KeyError):
            return

    # --- one injection ---------------------------------------------------------------------------
    def inject(self, scenario: str) -> Outcome:
        t0 = time.monotonic()
        self.n += 1
        out = Outcome(scenario)
        delay = self.rng.uniform(0.05, 0.6)
        with self.client() as c:
            if scenario in ("worker during job", "server during job", "server and worker during job",
                            "worker during point-model job"):
                kind = "point_models" if "point-model" in scenario else "sleep"
                body = {"params": {"seconds": 1.0, "steps": 20, "nonce": self.n}}
                if kind == "point_models":
                    body["campaign_id"] = self._campaign(c)
                job = self.post_job(c, kind, **body)
                pid = self.wait_running(job)
                time.sleep(delay)
                if scenario.startswith("worker") or "and worker" in scenario:
                    os.kill(pid, signal.SIGKILL)
                if scenario.startswith("server"):
                    self.kill_server()
                out.detail = f"job {job}, {delay:.2f} s into its run"
            elif scenario == "server during upload":
                answered: list[int | None] = []
                thread = threading.Thread(target=lambda: answered.append(self.upload(20000 + self.n)))
                thread.start()
                time.sleep(delay)
                self.kill_server()
                thread.join(60)
                out.detail = f"{delay:.2f} s into an upload ({'answered' if answered and answered[0] else 'cut off'})"
            elif scenario == "server during reviews":
                pms = self._point_models(c)
                stop = threading.Event()
                thread = threading.Thread(target=self.review_loop, args=(stop, pms))
                thread.start()
                time.sleep(delay * 2)
                self.kill_server()
                stop.set()
                thread.join(30)
                out.detail = f"{2 * delay:.2f} s into a stream of reviews"
            else:
                raise ValueError(scenario)
        if self.proc is None:
            self.restart()
        self._settle(out)
        self._verify(out)
        out.seconds = time.monotonic() - t0
        return out

    def _campaign(self, c: httpx.Client) -> int:
        if not self.uploads:
            cid = self.upload(300)
            assert cid is not None, "the first upload failed"
        return min(self.uploads)

    def _point_models(self, c: httpx.Client) -> list[int]:
        cid = self._campaign(c)
        pms = [p["id"] for p in c.get("/api/point-models", params={"campaign_id": cid}).json()]
        if not pms:
            job = self.post_job(c, "point_models", campaign_id=cid, params={"seconds": 0.1, "steps": 1})
            deadline = time.monotonic() + self.settle_s
            while c.get(f"/api/jobs/{job}").json()["status"] not in FINAL and time.monotonic() < deadline:
                time.sleep(0.1)
            pms = [p["id"] for p in c.get("/api/point-models", params={"campaign_id": cid}).json()]
        return pms

    def _settle(self, out: Outcome) -> None:
        """Wait until no job is queued or running (a job left running is a fault) and a worker is
        alive again."""
        deadline = time.monotonic() + self.settle_s
        with self.client() as c:
            while time.monotonic() < deadline:
                health = c.get("/api/health").json()
                jobs = c.get("/api/jobs", params={"limit": 1000}).json()
                if health["workers"] == 1 and all(j["status"] in FINAL for j in jobs):
                    return
                time.sleep(0.2)
        out.corrupt.append(f"jobs not final or worker not replaced after {self.settle_s:.0f} s: "
                           f"{[(j['id'], j['status']) for j in jobs if j['status'] not in FINAL]}, health {health}")

    def _verify(self, out: Outcome) -> None:
        report = check_data_dir(self.data_dir)
        out.corrupt += report.problems()
        conn = sqlite3.connect(f"file:{self.data_dir / DB_NAME}?mode=ro", uri=True)
        try:
            campaigns = {i: json.loads(f) for i, f in conn.execute("SELECT id, files FROM campaign")}
            reviews = {i: (pm, d) for i, pm, d in conn.execute("SELECT id, point_model_id, decision FROM review")}
            jobs = {i for (i,) in conn.execute("SELECT id FROM job")}
            last = dict(conn.execute("SELECT point_model_id, decision FROM review r WHERE id = "
                                     "(SELECT max(id) FROM review WHERE point_model_id = r.point_model_id)").fetchall())
            status = dict(conn.execute("SELECT id, status FROM point_model").fetchall())
        finally:
            conn.close()
        out.lost += [f"campaign {i} (answered {files})" for i, files in self.uploads.items() if campaigns.get(i) != files]
        out.lost += [f"review {i} {rv}" for i, rv in self.reviews.items() if reviews.get(i) != rv]
        out.lost += [f"job {i}" for i in sorted(self.jobs - jobs)]
        decided = {"accept": "accepted", "reject": "rejected"}
        out.corrupt += [f"point model {pm} is {status.get(pm)} but its last decision is {d}"
                        for pm, d in last.items() if status.get(pm) != decided[d]]
        self.swept_files = self.log.read_text(errors="replace").count("stored file without its row")


def run(data_dir: Path, n: int, *, seed: int = 0, scenarios: tuple[str, ...] = SCENARIOS,
        say=print) -> tuple[list[Outcome], Harness]:
    """``n`` injections cycling through ``scenarios``; the server is stopped at the end."""
    data_dir.mkdir(parents=True, exist_ok=True)
    h = Harness(data_dir, seed=seed)
    h.start()
    outcomes = []
    try:
        for i in range(n):
            o = h.inject(scenarios[i % len(scenarios)])
            outcomes.append(o)
            say(f"{i + 1:3d} {o.scenario:32s} {o.detail:38s} {'survived' if o.survived else 'FAILED'}"
                f" ({o.seconds:.1f} s){'' if o.survived else ' ' + '; '.join(o.lost + o.corrupt)[:400]}")
    finally:
        h.stop()
    final = check_data_dir(data_dir).problems()
    if final:
        say(f"after the clean stop: {final[:5]}")
    say(f"ledger: {len(h.uploads)} uploads, {len(h.reviews)} reviews, {len(h.jobs)} jobs; {h.restarts} restarts; "
        f"{dict(Counter(o.scenario for o in outcomes))}")
    return outcomes, h
