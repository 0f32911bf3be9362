"""The dashboard's read endpoints without a browser: the upload preview (CSV and HDF5) names
each problem's place and stores nothing; a campaign without a pipeline run answers 404
``no_results`` (a problem document), not a 500."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from flightid.api.app import create_app
from flightid.api.settings import Settings
from flightid.io.records import read_records, write_hdf5

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_2_workflows import GOOD_CSV, bad_csv  # noqa: E402


@pytest.fixture
def client(tmp_path):
    app = create_app(Settings(data_dir=tmp_path / "data", workers=0))
    with TestClient(app, headers={"Authorization": f"Bearer {app.state.flightid.initial_admin_token}"}) as c:
        yield c
    app.state.flightid.engine.dispose()


def test_preview_csv_problem_has_row_and_column(client, tmp_path):
    text, line_no = bad_csv()
    r = client.post("/api/dashboard/records/preview", files={"file": ("bad.csv", text.encode(), "text/csv")})
    assert r.status_code == 200, r.text
    pv = r.json()
    assert pv["format"] == "csv" and [c["column"] for c in pv["columns"]] == ["time", "elevator", "q"]
    assert [c["unit"] for c in pv["columns"]] == ["s", "deg", "deg/s"]
    assert not pv["ok"] and pv["problems"][0] | {"message": None} == {
        "code": "not_a_number", "file": "bad.csv", "row": line_no, "column": "q", "channel": "q", "message": None}
    assert client.get("/api/records").json() == []  # nothing stored
    assert not list((tmp_path / "data" / "tmp").iterdir())


def test_preview_hdf5_lists_datasets_with_units_and_applies_the_mapping(client, tmp_path):
    csv = tmp_path / "rec.csv"
    csv.write_text(GOOD_CSV)
    h5 = tmp_path / "rec.h5"
    write_hdf5(read_records(csv), h5)
    r = client.post("/api/dashboard/records/preview", files={"file": ("rec.h5", h5.read_bytes())},
                    data={"mapping": '{"elevator": "de"}'})
    pv = r.json()
    assert pv["format"] == "hdf5" and pv["ok"], pv
    cols = {c["column"]: c for c in pv["columns"]}
    assert cols["q"]["unit"] == "deg/s" and cols["elevator"]["canonical"] == "de" and cols["elevator"]["known"]
    assert set(pv["records"][0]["channels"]) == {"de", "q"}


def test_views_before_any_pipeline_run_are_404_problems(client):
    cid = client.post("/api/campaigns", json={"name": "empty"}).json()["id"]
    assert client.get(f"/api/dashboard/campaigns/{cid}/overview").json()["has_results"] is False
    for path in ("checks", "frequency-responses", "trends", "stitched"):
        r = client.get(f"/api/dashboard/campaigns/{cid}/{path}")
        assert r.status_code == 404 and r.json()["code"] == "no_results", (path, r.text)
        assert r.headers["content-type"].startswith("application/problem+json")
    assert client.get("/api/dashboard/point-models/999/plots").status_code == 404
