"""Issue 7 end to end over HTTP against a real service (uvicorn + one spawned worker process):
upload the quick synthetic campaign, run the pipeline job, poll its progress to the end, read
the point models, review them under ETag rules, build the stitched model and export it; the
service's numbers equal the offline pipeline's for the same inputs.

The pipeline runs once for the session (fixtures ``quick_flow`` and ``quick_stitched`` in
conftest.py keep every response); the tests here check what came back.
"""

from __future__ import annotations

import io
import json
import zipfile

import h5py
import numpy as np
import pytest
from apihelpers import engine_fingerprint, wait_job

pytestmark = pytest.mark.slow

VOLATILE_RESULTS = ("created_utc", "timings_s", "campaign_file")
"""results.json keys that name the run, not its numbers (time stamps, durations, the path of the
manifest the run read)."""


def test_upload_idempotency_and_dedup(quick_flow, quick_campaign):
    up, replay, again = quick_flow["upload"], quick_flow["upload_replay"], quick_flow["upload_again"]
    n_records = len([line for line in quick_campaign.read_text().splitlines() if line.strip() == "[[record]]"])
    body = up.json()
    assert up.status_code == 201 and body["created"] is True and body["n_records"] == n_records
    assert up.headers["location"] == f"/api/campaigns/{body['id']}"
    assert "truth.json" not in body["files"] and "campaign.toml" in body["files"]
    # same Idempotency-Key: the stored response, nothing done again
    assert replay.status_code == 201 and replay.json() == body and replay.headers["idempotent-replayed"] == "true"
    # same files without a key: the stored campaign
    assert again.status_code == 200 and again.json()["id"] == body["id"] and again.json()["created"] is False


def test_pipeline_job_202_polled_to_completion(quick_flow):
    post, replay, job = quick_flow["job_post"], quick_flow["job_replay"], quick_flow["job"]
    assert post.status_code == 202 and post.headers["location"] == f"/api/jobs/{post.json()['id']}"
    assert int(post.headers["retry-after"]) >= 0 and post.json()["status"] == "queued"
    assert replay.status_code == 202 and replay.json() == post.json() and replay.headers["idempotent-replayed"] == "true"
    seen = quick_flow["progress_seen"]
    print(f"pipeline job {job['id']}: {quick_flow['pipeline_s']:.1f} s, polled {len(seen)} states:",
          [f"{p:.2f} {s}" for p, s in seen])
    assert job["status"] == "succeeded", quick_flow["job_log"][-3000:]
    assert job["attempts"] == 1 and job["error"] is None and job["result_url"] == f"/api/jobs/{job['id']}/result"
    fractions = [p for p, _ in seen]
    assert fractions == sorted(fractions) and seen[-1] == (1.0, "done")
    stages = {s.split()[0] for _, s in seen}
    assert {"identify", "done"} <= stages and len(stages) >= 4, stages  # progress was visible on the way
    assert any(0.0 < p < 1.0 for p in fractions)
    assert "succeeded" in quick_flow["job_log"]
    # the same inputs and parameters: the finished job answers, nothing recomputed
    again = quick_flow["job_again"]
    assert again.status_code == 200 and again.json()["id"] == job["id"] and again.json()["reused"] is True


def same_engine(live) -> None:
    """Skip a service-versus-offline comparison when the engine's sources changed while the
    session ran (parallel work in this checkout): the two runs would not run the same code."""
    if engine_fingerprint() != live.engine_at_start:
        pytest.skip("the engine's sources changed during this session: the service and the offline run "
                    "did not run the same code")


def _strip(results: dict) -> dict:
    return {k: v for k, v in results.items() if k not in VOLATILE_RESULTS}


def test_results_equal_the_offline_pipeline(live, quick_flow, quick_results):
    """The job's results.json against ``run_pipeline(quick_campaign)`` run offline (fixture
    quick_pipeline): every key except the run's names and times, exactly."""
    same_engine(live)
    with live.client() as c:
        served = c.get(quick_flow["job"]["result_url"]).json()
    print("keys compared:", sorted(_strip(quick_results)))
    assert served["schema_version"] == quick_results["schema_version"]
    for key in sorted(_strip(quick_results)):
        assert served[key] == quick_results[key], key


def test_point_models_read_for_review(live, quick_flow, quick_results):
    same_engine(live)
    cid = quick_flow["campaign_id"]
    with live.client() as c:
        ids = quick_flow["job"]["result"]["point_model_ids"]  # version 1 of each (test_example adds a version 2)
        listed = [p for p in c.get("/api/point-models", params={"campaign_id": cid}).json() if p["id"] in ids]
        offline = {(p["test_point"], p["loading"], p["axis"]): p for p in quick_results["point_models"]}
        assert len(listed) == len(ids) == len(offline) == quick_flow["job"]["result"]["n_point_models"]
        for item in listed:
            r = c.get(f"/api/point-models/{item['id']}")
            pm = r.json()
            want = offline[(pm["test_point"], pm["loading"], pm["axis"])]
            assert r.headers["etag"] == pm["etag"] and pm["version"] == 1 and pm["job_id"] == quick_flow["job"]["id"]
            assert pm["parameters"] == want["parameters"] and pm["costs"] == want["costs"]
            assert pm["j_ave"] == want["j_ave"] and pm["modes"] == want["modes"] and pm["flags"] == want["flags"]
            assert pm["responses"] == want["responses"] and all("fit_mag_db" in x for x in pm["responses"])
            assert pm["verification"]["jrms"] == want["verification"]["jrms"]
            assert "time_histories" not in pm["verification"] and pm["data"] is None
            print(f"  {pm['test_point']}/{pm['axis']}: J_ave {pm['j_ave']:.2f}, "
                  f"{sum(p['status'] == 'free' for p in pm['parameters'].values())} free, {len(r.content)} bytes")
        full = c.get(f"/api/point-models/{listed[0]['id']}", params={"include": ["time_histories"]}).json()
        assert full["verification"]["time_histories"]
        overview = c.get(f"/api/campaigns/{cid}").json()
        assert sum(overview["review_counts"].values()) == len(offline)  # one newest version per point and axis


def test_review_etag_rules_and_audit_trail(quick_stitched):
    rv = quick_stitched["review"]
    assert rv["no_if_match"].status_code == 428 and rv["no_if_match"].json()["code"] == "precondition_required"
    assert rv["stale"].status_code == 412 and rv["stale"].json()["code"] == "etag_mismatch"
    assert rv["reject"].status_code == 200 and rv["reject"].json()["point_model"]["status"] == "rejected"
    assert rv["old_etag"].status_code == 412  # the ETag read before the rejection is stale now
    assert rv["accept"].status_code == 200 and rv["accept"].json()["point_model"]["status"] == "accepted"
    trail = [(x["decision"], x["reviewer"]) for x in rv["trail"]]
    assert trail == [("reject", "t.reviewer"), ("accept", "t.reviewer")]
    assert rv["trail"][1]["etag_before"] == rv["reject"].headers["etag"]
    assert all(r.status_code == 200 for r in quick_stitched["accept_rest"])


def _csv_tables(zip_bytes: bytes) -> dict[str, list[str]]:
    """The CSV export's tables without the ``# meta:`` line (it holds the provenance)."""
    with zipfile.ZipFile(io.BytesIO(zip_bytes)) as zf:
        return {n: [line for line in zf.read(n).decode().splitlines() if not line.startswith("# meta:")]
                for n in sorted(zf.namelist())}


def _h5_arrays(data: bytes) -> dict[str, np.ndarray]:
    with h5py.File(io.BytesIO(data), "r") as f:
        return {k: f[k][()] for k in f}


def test_stitched_export_equals_the_offline_pipeline(live, quick_stitched, quick_campaign, tmp_path):
    """Stitched from the accepted point models by the service; offline, ``run_pipeline`` with the
    same ``only_approved`` list. Compared: the derivative and trim tables (JSON rows, every CSV
    line but ``# meta``, every HDF5 dataset, bit for bit), the reference loading, reference
    altitude, filter time constant and digest; in the provenance the anchors, trim fits, software
    version and input hashes. Not compared: ``created_at`` (time of writing)."""
    from flightid.pipeline import run_pipeline
    same_engine(live)
    job = quick_stitched["stitch_job"]
    assert job["status"] == "succeeded", quick_stitched["stitch_log"][-3000:]
    offline_dir = tmp_path / "offline"
    offline = run_pipeline(quick_campaign, offline_dir, only_approved=quick_stitched["approved"]).to_json()
    files = {fmt: offline_dir / rel for fmt, rel in offline["stitched"]["exports"].items()}
    served = quick_stitched["exports"]

    a, b = json.loads(served["json"]), json.loads(files["json"].read_text())
    for doc in (a, b):
        doc["provenance"].pop("created_at")
    print("json keys compared:", sorted(a), "provenance:", sorted(a["provenance"]))
    assert a == b

    offline_zip = io.BytesIO()
    with zipfile.ZipFile(offline_zip, "w") as zf:
        for p in sorted(files["csv"].iterdir()):
            zf.write(p, p.name)
    assert _csv_tables(served["csv"]) == _csv_tables(offline_zip.getvalue())

    ha, hb = _h5_arrays(served["hdf5"]), _h5_arrays(files["hdf5"].read_bytes())
    assert sorted(ha) == sorted(hb) and all(np.array_equal(ha[k], hb[k]) for k in ha)

    sm = quick_stitched["stitched"]
    assert sorted(sm["point_model_ids"]) == sorted(p["point_model_id"] for p in quick_stitched["approved"])
    assert {x["accepted_by"] for x in sm["approvals"]} == {"t.reviewer"}
    assert set(sm["exports"]) == {"json", "hdf5", "csv"} and sm["tables"] and sm["validation"] is not None
    again = quick_stitched["stitch_again"]
    assert again.status_code == 200 and again.json()["id"] == job["id"]  # same accepted set: reused


def test_stitched_export_provenance_names_the_review(quick_stitched):
    """The export says which accepted point models (database ids and versions) it is built from,
    who accepted them and when, the software version and every input file's sha256."""
    assert quick_stitched["stitch_job"]["status"] == "succeeded", quick_stitched["stitch_log"][-3000:]
    prov = json.loads(quick_stitched["exports"]["json"])["provenance"]
    print(json.dumps(prov["anchors"][0], indent=1))
    approved = {p["point_model_id"]: p for p in quick_stitched["approved"]}
    sources = [a["source"][axis] for a in prov["anchors"] for axis in ("longitudinal", "lateral") if axis in a["source"]]
    # the anchors are the point models at the reference loading (the other loading's models
    # inform the loading scaling, and the stitched model's ``approvals`` lists all of them)
    ref = prov["reference_loading"]["name"] if isinstance(prov["reference_loading"], dict) else prov["reference_loading"]
    at_ref = {i for i, p in approved.items() if p["loading"] == ref}
    assert {src["model_id"] for src in sources} == at_ref and len(sources) == len(at_ref) >= 4
    for src in sources:
        assert src["model_id"] in approved and src["version"] == approved[src["model_id"]]["version"]
        assert src["reviewer"] == "t.reviewer" and src["approved_at"]
    assert prov["software_version"] == quick_stitched["stitch_job"]["software_version"]
    assert prov["input_hashes"] == quick_stitched["campaign_files"]


def test_identify_job_with_an_identification_override(live, quick_flow, quick_results):
    """Issue 5 over HTTP: an ``identify`` job whose ``identification`` parameter declares a
    structure (here TP3L longitudinal with Xdf eliminated besides the pipeline's own Xq and Zq)
    identifies with it: the point model in the job result has those statuses, its config
    names them, and the fit meets the J_ave guideline (offline: 3.17 against the pipeline's own
    structure's 2.82)."""
    same_engine(live)
    pm = next(m for m in quick_results["point_models"]
              if m["test_point"] == "TP3L" and m["axis"] == "longitudinal")
    dropped = ["Xq", "Zq", "Xdf"]
    spec = {"test_point": "TP3L", "axis": "longitudinal", "eliminated": dropped}
    params = {"test_points": ["TP3L"], "axes": ["longitudinal"], "identification": [spec]}
    with live.client() as c:
        body = {"kind": "identify", "campaign_id": quick_flow["campaign_id"], "params": params}
        post = c.post("/api/jobs", json=body)
        assert post.status_code == 202, post.text
        job, _ = wait_job(c, post.headers["location"], timeout_s=600)
    assert job["status"] == "succeeded", job["error"]
    models = job["result"]["point_models"]
    assert [m["id"] for m in models] == ["TP3L/light/longitudinal"]
    got = models[0]
    for name in dropped:
        assert got["parameters"][name]["status"] == "eliminated", name
    assert got["config"]["eliminated"] == dropped
    print(f"\nTP3L longitudinal with {dropped} eliminated: J_ave {got['j_ave']:.2f} "
          f"(pipeline's own structure {pm['j_ave']:.2f})")
    assert got["j_ave"] <= 50.0 and got["flags"]["j_ave_ok"]
