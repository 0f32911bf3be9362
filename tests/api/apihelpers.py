"""Helpers of the API tests: the service handle, record and campaign files written in the record
format, problem-document checks. A module of its own (not ``conftest``): several test folders
have a ``conftest.py`` and ``from conftest import ...`` would find whichever pytest loaded last."""

from __future__ import annotations

import io
import sys
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from fastapi import FastAPI
from fastapi.testclient import TestClient

from flightid.api.app import run_queued
from flightid.api.auth.accounts import ensure_user_token
from manifests import MANIFEST as MANIFEST  # re-exported: the API tests import it from here
from manifests import manifest, record_table

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
EXTRA = "jobkinds_for_tests:EXECUTORS"
MAX_UPLOAD = 2_000_000


def bearer(token: str) -> dict[str, str]:
    return {"Authorization": f"Bearer {token}"}


@dataclass
class Service:
    """``client`` acts as the first admin (the token ``create_app`` made on the new data directory);
    :meth:`as_user` as anybody else."""

    app: FastAPI
    client: TestClient
    data_dir: Path

    def as_user(self, name: str, role: str = "reviewer") -> TestClient:
        """A client acting as user ``name`` (created with ``role`` if missing)."""
        return TestClient(self.app, headers=bearer(ensure_user_token(self.app.state.flightid.factory, name, role)))

    def drain(self, job_id: int | None = None) -> int:
        return run_queued(self.app, job_id)

    def stored_files(self) -> list[Path]:
        return sorted(p for p in (self.data_dir / "files").rglob("*") if p.is_file())

    def tmp_leftovers(self) -> list[Path]:
        return sorted((self.data_dir / "tmp").rglob("*"))

    def count(self, table: str) -> int:
        from sqlalchemy import text
        with self.app.state.flightid.engine.connect() as conn:
            return conn.execute(text(f"SELECT count(*) FROM {table}")).scalar_one()


def csv_text(n: int = 1000, dt_s: float = 0.02, *, name: str = "tp3_doublet_1", test_point: str = "TP3",
             maneuver: str = "doublet", axis: str = "pitch", spike_at: int | None = None) -> str:
    """A pitch record in the CSV record format: de doublet, q and az responses."""
    t = np.arange(n) * dt_s
    de = np.where((t > 1) & (t < 2), 1.0, 0.0) - np.where((t >= 2) & (t < 3), 1.0, 0.0)
    q = -2.0 * np.sin(2.0 * t) * np.exp(-0.3 * t)
    az = 0.5 * np.cos(1.5 * t)
    if spike_at is not None:
        q[spike_at] = 50.0
    lines = ["# flightid-record: 1", f"# name: {name}", f"# test_point: {test_point}",
             f"# maneuver: {maneuver}", f"# axis: {axis}", "# excited_input: de",
             "time [s],de [deg],q [deg/s],az [ft/s^2]"]
    lines += [",".join(repr(float(v)) for v in row) for row in zip(t, de, q, az)]
    return "\n".join(lines) + "\n"


def manifest_text(files: list[str]) -> str:
    return manifest(*(record_table(f, test_point="TP3", maneuver="doublet", axis="pitch", excited_input="de")
                      for f in files))


def campaign_files(n_records: int = 2, n_samples: int = 1000) -> dict[str, str]:
    names = [f"records/tp3_doublet_{i + 1}.csv" for i in range(n_records)]
    files = {name: csv_text(n_samples, name=Path(name).stem) for name in names}
    return {"campaign.toml": manifest_text(names)} | files


def campaign_zip(files: dict[str, str], folder: str = "demo") -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for rel, text in files.items():
            zf.writestr(f"{folder}/{rel}", text)
    return buf.getvalue()


def upload_campaign(client: TestClient, files: dict[str, str] | None = None, **kw) -> dict:
    files = files or campaign_files()
    r = client.post("/api/campaigns/upload", files={"files": ("demo.zip", campaign_zip(files), "application/zip")}, **kw)
    assert r.status_code == 201, r.text
    return r.json()


def assert_problem(r, status: int, code: str) -> dict:
    assert r.status_code == status, r.text
    assert r.headers["content-type"].startswith("application/problem+json"), r.headers
    body = r.json()
    assert body["status"] == status and body["code"] == code, body
    assert {"type", "title", "detail"} <= set(body), body
    return body


def free_port() -> int:
    import socket
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_serve(data_dir: Path, port: int, log: Path, *, workers: int = 1, env: dict[str, str] | None = None,
                timeout_s: float = 90.0):
    """A real ``flightid serve`` subprocess (the test job kinds loaded, heartbeat 0.2 s), polled
    until ``/api/health`` answers; fails the test when it exits or does not come up."""
    import os
    import subprocess
    import time

    import httpx
    import pytest

    env = dict(os.environ, FLIGHTID_EXTRA_EXECUTORS=EXTRA, FLIGHTID_HEARTBEAT_S="0.2",
               PYTHONPATH=os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")]), **(env or {}))
    proc = subprocess.Popen([sys.executable, "-m", "flightid", "serve", "--port", str(port), "--data-dir",
                             str(data_dir), "--workers", str(workers)], env=env, stdout=log.open("ab"),
                            stderr=subprocess.STDOUT)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            pytest.fail(f"server exited: {log.read_text()}")
        try:
            if httpx.get(f"http://127.0.0.1:{port}/api/health", timeout=1).status_code == 200:
                return proc
        except httpx.HTTPError:
            time.sleep(0.1)
    proc.kill()
    pytest.fail(f"server did not start: {log.read_text()}")


class LiveServer:
    """``create_app(settings)`` under a real uvicorn on a free port, in a daemon thread (the
    lifespan starts the settings' worker processes); ``base`` is its URL, ``headers`` authenticate
    as its first admin."""

    def __init__(self, settings) -> None:
        import uvicorn

        from flightid.api.app import create_app
        self.app = create_app(settings)
        self.headers = bearer(self.app.state.flightid.initial_admin_token)
        self.port = free_port()
        self.base = f"http://127.0.0.1:{self.port}"
        self.server = uvicorn.Server(uvicorn.Config(self.app, host="127.0.0.1", port=self.port, log_level="warning"))
        self.thread = None

    def __enter__(self) -> LiveServer:
        import threading
        import time
        self.thread = threading.Thread(target=self.server.run, name=f"uvicorn-{self.port}", daemon=True)
        self.thread.start()
        deadline = time.monotonic() + 30
        while not self.server.started:
            if time.monotonic() > deadline or not self.thread.is_alive():
                raise RuntimeError(f"uvicorn on port {self.port} did not start")
            time.sleep(0.05)
        return self

    def client(self, user: str | None = None, role: str = "reviewer", **kw):
        """An httpx client of the service acting as the admin, or as ``user`` (created with ``role``)."""
        import httpx
        headers = self.headers if user is None else bearer(ensure_user_token(self.app.state.flightid.factory, user, role))
        return httpx.Client(base_url=self.base, headers=headers, **{"timeout": 60, **kw})

    def __exit__(self, *exc) -> None:
        self.server.should_exit = True
        self.thread.join(30)
        self.app.state.flightid.engine.dispose()


def zip_folder(root: Path, skip: tuple[str, ...] = ("truth.json",)) -> bytes:
    """A campaign folder as one zip (paths relative to it), without the truth."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as zf:
        for path in sorted(root.rglob("*")):
            if path.is_file() and path.name not in skip:
                zf.write(path, path.relative_to(root).as_posix())
    return buf.getvalue()


def wait_job(client, location: str, timeout_s: float = 600.0) -> tuple[dict, list[tuple[float, str]]]:
    """Poll a job until it is final; returns it and the (progress, stage) pairs seen on the way."""
    import time
    seen: list[tuple[float, str]] = []
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        job = client.get(location).json()
        if not seen or seen[-1] != (job["progress"], job["stage"]):
            seen.append((job["progress"], job["stage"]))
        if job["status"] in ("succeeded", "failed", "cancelled"):
            return job, seen
        time.sleep(0.2)
    raise AssertionError(f"job at {location} not final after {timeout_s} s: {seen[-3:]}")


def engine_fingerprint() -> str:
    """sha256 of the engine's sources (the package minus api, db, jobs, cli). The end-to-end tests
    compare the service with an offline run only when both ran the same engine: in a checkout
    where other work edits the engine during the session the comparison is skipped, not failed."""
    import hashlib
    package = Path(__file__).resolve().parents[2] / "backend" / "flightid"
    h = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        rel = path.relative_to(package)
        if rel.parts[0] not in ("api", "db", "jobs", "cli"):
            h.update(rel.as_posix().encode() + path.read_bytes())
    return h.hexdigest()[:16]


class DaskCluster:
    """``dask scheduler`` and ``n_workers`` ``dask worker`` processes (one thread each, no nanny:
    a killed worker stays dead) on 127.0.0.1, free ports; ``address`` is the scheduler's."""

    def __init__(self, n_workers: int, log_dir: Path) -> None:
        self.n_workers, self.log_dir = n_workers, log_dir
        self.port = free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        self.procs: list = []

    def _spawn(self, args: list[str], log: str):
        import os
        import subprocess
        dask = Path(sys.executable).with_name("dask")
        return subprocess.Popen([str(dask), *args], stdout=(self.log_dir / log).open("wb"),
                                stderr=subprocess.STDOUT, env=dict(os.environ))

    def __enter__(self) -> DaskCluster:
        import time

        from distributed import Client
        self.procs.append(self._spawn(["scheduler", "--host", "127.0.0.1", "--port", str(self.port),
                                       "--no-dashboard"], "scheduler.log"))
        for i in range(self.n_workers):
            self.procs.append(self._spawn(["worker", self.address, "--host", "127.0.0.1", "--nthreads", "1",
                                           "--no-nanny", "--no-dashboard", "--name", f"w{i}"], f"worker{i}.log"))
        deadline = time.monotonic() + 120
        with Client(self.address, timeout="60s") as client:
            while len(client.scheduler_info()["workers"]) < self.n_workers:
                if time.monotonic() > deadline or any(p.poll() is not None for p in self.procs):
                    self.__exit__()
                    raise RuntimeError(f"dask cluster did not start: see {self.log_dir}")
                time.sleep(0.2)
        return self

    def workers(self, client) -> dict[str, int]:
        """Worker address -> pid, as the scheduler knows them."""
        import os
        return client.run(os.getpid)

    def __exit__(self, *exc) -> None:
        for p in reversed(self.procs):
            if p.poll() is None:
                p.terminate()
        for p in self.procs:
            try:
                p.wait(15)
            except Exception:  # noqa: BLE001 - a worker stuck in a task: kill it
                p.kill()
                p.wait(5)
