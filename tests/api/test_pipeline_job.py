"""The pipeline job end to end on the synthetic quick campaign: upload, run, point models stored
as provisional version 1, identical request reused. Gated until flightid.pipeline exists."""

from __future__ import annotations

import io
import zipfile

import pytest

pipeline = pytest.importorskip("flightid.pipeline")  # the coordinator removes this gate once it exists


@pytest.mark.slow
def test_pipeline_job_stores_point_models(service, tmp_path):
    from flightid.flightsim.campaign import generate_campaign
    summary = generate_campaign(tmp_path / "camp", quick=True)
    root = summary.manifest_path.parent
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for path in sorted(root.rglob("*")):
            if path.is_file() and path.name != "truth.json":
                zf.write(path, path.relative_to(root).as_posix())
    up = service.client.post("/api/campaigns/upload", files={"files": ("camp.zip", buf.getvalue())})
    assert up.status_code == 201, up.text
    campaign = up.json()
    r = service.client.post("/api/jobs", json={"kind": "pipeline", "campaign_id": campaign["id"]})
    assert r.status_code == 202
    service.drain()
    job = service.client.get(r.headers["location"]).json()
    print(job["status"], job["error"], job["result"])
    assert job["status"] == "succeeded", service.client.get(f"/api/jobs/{job['id']}/log").text
    ids = job["result"]["point_model_ids"]
    assert ids and job["result"]["n_point_models"] == len(ids)
    pms = service.client.get("/api/point-models", params={"campaign_id": campaign["id"]}).json()
    assert sorted(p["id"] for p in pms) == sorted(ids)
    assert {(p["version"], p["status"]) for p in pms} == {(1, "provisional")}
    one = service.client.get(f"/api/point-models/{ids[0]}").json()
    assert one["parameters"] and one["costs"] and "j_ave" in one["data"]
    full = service.client.get(job["result_url"]).json()
    assert len(full["point_models"]) == len(ids)
    again = service.client.post("/api/jobs", json={"kind": "pipeline", "campaign_id": campaign["id"]})
    assert again.status_code == 200 and again.json()["id"] == job["id"]
