"""docker-compose.yml validates against the compose specification (offline, check-jsonschema),
with its two profiles: ``embedded`` (the API alone on SQLite) and ``cluster`` (API, worker pool,
PostgreSQL, Dask scheduler and workers, the file store on a named volume).

No Docker engine on this machine kind: the same cluster topology is started without Docker by
tests/api/test_cluster.py.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def check_jsonschema() -> str:
    exe = Path(sys.executable).parent / "check-jsonschema"
    found = str(exe) if exe.exists() else shutil.which("check-jsonschema")
    if found is None:
        pytest.fail("check-jsonschema not installed (pip install -c constraints.txt '.[test]')")
    return found


def test_compose_file_is_valid() -> None:
    run = subprocess.run([check_jsonschema(), "--builtin-schema", "vendor.compose-spec",
                          str(ROOT / "docker-compose.yml")], capture_output=True, text=True,
                         timeout=120)
    print(run.stdout, run.stderr)
    assert run.returncode == 0


def test_compose_names_dockerfile_port_and_volume() -> None:
    text = (ROOT / "docker-compose.yml").read_text()
    assert re.search(r"^  api:$", text, re.M)
    assert re.search(r"^\s+dockerfile: Dockerfile$", text, re.M)
    assert re.search(r'^\s+- "8000:8000"$', text, re.M)
    assert re.search(r"^\s+- flightid-data:/data$", text, re.M)
    assert re.search(r"^\s+FLIGHTID_DATA_DIR: /data$", text, re.M)
    assert re.search(r"^volumes:\n  flightid-data:", text, re.M)


def test_profiles_embedded_and_cluster() -> None:
    import yaml

    doc = yaml.safe_load((ROOT / "docker-compose.yml").read_text())
    services = doc["services"]
    profiles = {name: tuple(s.get("profiles", ())) for name, s in services.items()}
    assert profiles["api"] == ("embedded",)
    cluster = {name for name, p in profiles.items() if p == ("cluster",)}
    assert cluster == {"postgres", "dask-scheduler", "dask-worker", "api-cluster", "worker-pool"}
    env = services["api-cluster"]["environment"]
    assert env["FLIGHTID_DATABASE_URL"].startswith("postgresql+psycopg://") and "@postgres:5432/" in env["FLIGHTID_DATABASE_URL"]
    assert env["FLIGHTID_EXECUTOR"] == "dask" and env["FLIGHTID_SCHEDULER"] == "tcp://dask-scheduler:8786"
    assert services["worker-pool"]["environment"] == env and services["worker-pool"]["command"][:2] == ["flightid", "worker"]
    store = env["FLIGHTID_STORE_URL"].removeprefix("file://")
    for name in ("api-cluster", "worker-pool"):
        assert f"flightid-store:{store}" in services[name]["volumes"]
    assert "flightid-store" in doc["volumes"]
    assert services["dask-worker"]["command"][:3] == ["dask", "worker", env["FLIGHTID_SCHEDULER"]]


def test_dockerfile() -> None:
    text = (ROOT / "Dockerfile").read_text()
    assert re.search(r"^FROM python:3\.11-slim$", text, re.M)
    assert "pip install -c constraints.txt ." in text
    assert ('CMD ["flightid", "serve", "--host", "0.0.0.0", "--port", "8000", "--data-dir", '
            '"/data"]') in text
    assert ".venv" in (ROOT / ".dockerignore").read_text().split()


def test_dockerfile_runs_as_an_unprivileged_user() -> None:
    """Issue 17: the image ran as root, so a path escaping an upload could write anywhere."""
    text = (ROOT / "Dockerfile").read_text()
    users = re.findall(r"^USER\s+(\S+)", text, re.M)
    assert users and users[-1].split(":")[0] not in ("root", "0"), users
    assert re.search(r"useradd .*--uid 10001 .*flightid", text) and "chown flightid:flightid /data" in text
    assert text.index("USER") < text.index("CMD")
