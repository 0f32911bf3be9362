"""`flightid backup` / `flightid restore`: an online backup of a service's data directory (taken
while the service is open), restored into a fresh directory, holds the same rows and the same
files, passes integrity_check and serves; restore refuses a non-empty directory (unless --force),
a damaged backup and a non-SQLite database."""

from __future__ import annotations

import sqlite3
import sys
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "api"))
from apihelpers import EXTRA, bearer, campaign_files, upload_campaign  # noqa: E402

from flightid.api.app import create_app, run_queued  # noqa: E402
from flightid.api.auth.accounts import ensure_user_token  # noqa: E402
from flightid.api.settings import Settings  # noqa: E402
from flightid.cli import main  # noqa: E402
from flightid.db.check import check_data_dir  # noqa: E402
from flightid.db.store import store_point_models  # noqa: E402


def dump(db: Path) -> dict[str, list[tuple]]:
    """Every row of every table, in rowid order."""
    conn = sqlite3.connect(db)
    try:
        tables = [t for (t,) in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table' "
                                             "AND name NOT LIKE 'sqlite_%' ORDER BY name")]
        return {t: conn.execute(f'SELECT * FROM "{t}" ORDER BY rowid').fetchall() for t in tables}
    finally:
        conn.close()


def stored(data_dir: Path) -> dict[str, bytes]:
    return {p.relative_to(data_dir).as_posix(): p.read_bytes() for p in sorted((data_dir / "files").rglob("*"))
            if p.is_file()}


@pytest.fixture
def populated(tmp_path):
    """A data directory with a campaign, a finished job, point models and a review decision;
    the service is still open while the test runs (the backup is online)."""
    data = tmp_path / "data"
    app = create_app(Settings(data_dir=data, workers=0, extra_executors=EXTRA))
    with TestClient(app, headers=bearer(app.state.flightid.initial_admin_token)) as client:
        campaign = upload_campaign(client, campaign_files(2, 400))
        r = client.post("/api/records", files={"file": ("extra.csv", campaign_files(1, 300)["records/tp3_doublet_1.csv"]
                                                        .replace("tp3_doublet_1", "loose").encode())})
        assert r.status_code == 201, r.text
        job = client.post("/api/jobs", json={"kind": "validate", "campaign_id": campaign["id"]}).json()
        assert run_queued(app) == 1
        with app.state.flightid.factory() as session:
            pm = store_point_models(session, campaign["id"], job["id"], {"point_models": [
                {"test_point": "TP3", "loading": "heavy", "axis": "longitudinal", "parameters": {}, "j_ave": 9.0}]})[0]
            session.commit()
        etag = client.get(f"/api/point-models/{pm.id}").headers["etag"]
        ana = bearer(ensure_user_token(app.state.flightid.factory, "ana", "reviewer"))
        r = client.post(f"/api/point-models/{pm.id}/review", json={"decision": "accept"},
                        headers={"If-Match": etag, **ana})
        assert r.status_code == 200, r.text
        yield data, client, campaign, job
    app.state.flightid.engine.dispose()


def test_backup_restore_into_a_fresh_directory_is_identical(populated, tmp_path, capsys):
    data, _client, campaign, job = populated
    backup, fresh = tmp_path / "backup", tmp_path / "fresh"
    assert main(["backup", str(backup), "--data-dir", str(data)]) == 0
    print(capsys.readouterr().out)
    assert (backup / "backup.json").is_file() and not check_data_dir(backup).problems()
    assert main(["restore", str(backup), "--data-dir", str(fresh)]) == 0
    report = check_data_dir(fresh)
    print(report)
    assert not report.problems() and report.n_files == report.n_file_rows == 4  # manifest, 2 records, the loose one
    before, after = dump(data / "flightid.db"), dump(fresh / "flightid.db")
    assert set(before) == set(after) and {"campaign", "file", "record", "job", "point_model", "review"} <= set(after)
    for table in before:  # (a job's result_path would be moved to the new directory: none here)
        assert after[table] == before[table], table
    assert len(after["job"]) == 1 and len(after["review"]) == 1
    assert stored(fresh) == stored(data)
    # the restored directory serves: the job's result file moved with it
    app = create_app(Settings(data_dir=fresh, workers=0))
    assert app.state.flightid.initial_admin_token is None  # the accounts came back with it
    with TestClient(app, headers=bearer(ensure_user_token(app.state.flightid.factory, "ana", "reviewer"))) as c2:
        assert c2.get(f"/api/campaigns/{campaign['id']}").json()["files"] == campaign["files"]
        assert c2.get(f"/api/jobs/{job['id']}/result").status_code == 200
        assert [r["decision"] for r in c2.get("/api/point-models/1/reviews").json()] == ["accept"]
    app.state.flightid.engine.dispose()


def test_restore_refuses_a_non_empty_directory_unless_forced(populated, tmp_path, capsys):
    data, *_ = populated
    backup, target = tmp_path / "backup", tmp_path / "target"
    assert main(["backup", str(backup), "--data-dir", str(data)]) == 0
    assert main(["backup", str(backup), "--data-dir", str(data)]) == 2  # not over an existing backup
    assert "not empty" in capsys.readouterr().err
    target.mkdir()
    (target / "keep.txt").write_text("mine")
    assert main(["restore", str(backup), "--data-dir", str(target)]) == 2
    assert "not empty" in capsys.readouterr().err and (target / "keep.txt").read_text() == "mine"
    assert main(["restore", str(backup), "--data-dir", str(target), "--force"]) == 0
    assert not (target / "keep.txt").exists() and not check_data_dir(target).problems()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temporary folder left


def test_restore_refuses_a_damaged_backup(populated, tmp_path, capsys):
    data, *_ = populated
    backup, fresh = tmp_path / "backup", tmp_path / "fresh"
    assert main(["backup", str(backup), "--data-dir", str(data)]) == 0
    victim = next(p for p in (backup / "files").rglob("*") if p.is_file())
    victim.write_bytes(victim.read_bytes()[:-5] + b"XXXXX")
    assert main(["restore", str(backup), "--data-dir", str(fresh)]) == 2
    err = capsys.readouterr().err
    print(err)
    assert "does not match its sha256" in err and not fresh.exists()
    assert main(["restore", str(tmp_path / "nothing"), "--data-dir", str(fresh)]) == 2
    assert "not a flightid backup" in capsys.readouterr().err


def test_backup_refuses_a_non_sqlite_database(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("FLIGHTID_DATABASE_URL", "postgresql://flight:secret@db.example/flightid")
    assert main(["backup", str(tmp_path / "b"), "--data-dir", str(tmp_path / "d")]) == 2
    err = capsys.readouterr().err
    print(err)
    assert "SQLite only" in err and "pg_dump" in err and "secret" not in err
    assert main(["restore", str(tmp_path / "b"), "--data-dir", str(tmp_path / "d")]) == 2
