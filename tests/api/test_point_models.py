"""Point models stored by the pipeline job's service function; review with ETag checks, audit
trail, versioning; stitched models from accepted point models only; export gate."""

from __future__ import annotations

import pytest
from apihelpers import assert_problem, upload_campaign

from flightid.db.store import store_point_models, store_stitched


def results(j_ave: float = 12.5, axes: tuple[str, ...] = ("longitudinal", "lateral")) -> dict:
    """A pipeline result shaped like flightid.pipeline.run_pipeline's (point models valid
    flightid.results.PointModel JSON but for their id, which the service takes from the row)."""
    pms = []
    for axis in axes:
        pms.append({
            "test_point": "TP3", "loading": "heavy", "axis": axis,
            "parameters": {"Mq": {"value": -1.2, "unit": "1/s", "cr_percent": 3.1, "insensitivity_percent": 0.8,
                                  "status": "free"},
                           "Mde": {"value": -9.8, "unit": "rad/s^2/deg", "cr_percent": 2.0,
                                   "insensitivity_percent": 0.5, "status": "free"}},
            "costs": {"q/de": 10.2, "az/de": 14.8}, "j_ave": j_ave,
            "modes": [{"name": "short period", "damping": 0.55, "frequency_radps": 3.2, "eigenvalue": [-1.76, 2.67],
                       "roots": [[-1.76, 2.67], [-1.76, -2.67]], "oscillatory": True, "stable": True}],
            "verification": {"jrms": {"tp3_doublet_1": 1.1}},
            "responses": [{"name": "q/de", "output": "q", "input": "de", "method": "conditioned",
                           "freq_radps": [1.0, 2.0], "mag_db": [0.0, -3.0], "phase_deg": [-10.0, -20.0],
                           "coherence": [0.9, 0.95], "fit_mag_db": [0.1, -2.9], "fit_phase_deg": [-11.0, -19.0],
                           "band_radps": [1.0, 2.0], "cost": 10.2}],
        })
    return {"point_models": pms, "stitched": {"tables": {}, "validation": {}}}


def seed(service, res: dict, campaign_id: int) -> list[int]:
    with service.app.state.flightid.factory() as session:
        rows = store_point_models(session, campaign_id, None, res)
        session.commit()
        return [r.id for r in rows]


@pytest.fixture
def campaign(service):
    return upload_campaign(service.client)


def test_list_get_etag_and_detail(service, campaign):
    ids = seed(service, results(), campaign["id"])
    listed = service.client.get("/api/point-models", params={"campaign_id": campaign["id"]}).json()
    assert sorted(p["id"] for p in listed) == sorted(ids) and {p["status"] for p in listed} == {"provisional"}
    r = service.client.get(f"/api/point-models/{ids[0]}")
    pm = r.json()
    assert r.headers["etag"] == pm["etag"] and pm["etag"].startswith('"')
    assert pm["parameters"]["Mde"]["value"] == -9.8 and pm["costs"]["q/de"] == 10.2 and pm["j_ave"] == 12.5
    assert pm["modes"][0]["name"] == "short period" and pm["verification"]["jrms"]["tp3_doublet_1"] == 1.1
    assert pm["responses"][0]["fit_mag_db"] == [0.1, -2.9] and pm["data"] is None
    full = service.client.get(f"/api/point-models/{ids[0]}", params={"include": ["data"]}).json()
    assert full["data"]["costs"] == {"q/de": 10.2, "az/de": 14.8}
    tp = service.client.get(f"/api/campaigns/{campaign['id']}").json()["test_points"][0]
    assert tp["point_models"]["longitudinal"] == {"id": ids[0], "version": 1, "status": "provisional"}


def test_review_needs_a_fresh_etag_and_keeps_an_audit_trail(service, campaign):
    pm_id = seed(service, results(), campaign["id"])[0]
    url = f"/api/point-models/{pm_id}"
    etag0 = service.client.get(url).headers["etag"]
    doe, smith = service.as_user("j.doe"), service.as_user("a.smith")
    accept = {"decision": "accept", "note": "coherent band fine"}
    assert_problem(doe.post(f"{url}/review", json=accept), 428, "precondition_required")
    assert_problem(doe.post(f"{url}/review", json=accept, headers={"If-Match": '"stale"'}), 412, "etag_mismatch")
    r = doe.post(f"{url}/review", json=accept, headers={"If-Match": etag0})
    assert r.status_code == 200, r.text
    etag1 = r.headers["etag"]
    assert etag1 != etag0 and r.json()["point_model"]["status"] == "accepted" and r.json()["point_model"]["etag"] == etag1
    # a second reviewer who read before the decision is refused
    reject = {"decision": "reject", "note": "Mq looks off"}
    assert_problem(smith.post(f"{url}/review", json=reject, headers={"If-Match": etag0}), 412, "etag_mismatch")
    r = smith.post(f"{url}/review", json=reject, headers={"If-Match": f"W/{etag1}"})
    assert r.status_code == 200 and r.json()["point_model"]["status"] == "rejected"
    assert service.client.get(url).headers["etag"] == r.headers["etag"] != etag1
    trail = service.client.get(f"{url}/reviews").json()
    print(trail)
    assert [(x["decision"], x["reviewer"], x["etag_before"]) for x in trail] == [
        ("accept", "j.doe", etag0), ("reject", "a.smith", etag1)]
    assert_problem(smith.post(f"{url}/review", json={"decision": "maybe"},
                                       headers={"If-Match": r.headers["etag"]}), 422, "invalid_request")
    assert_problem(doe.post("/api/point-models/999/review", json=accept, headers={"If-Match": etag0}),
                   404, "not_found")


def test_accepting_a_model_with_inadequate_data_needs_a_note(service, campaign):
    """Issue 19 §2: a point model whose diagnostics flag its data as inadequate is accepted only with
    a note (422 naming the field ``note`` otherwise, nothing recorded); the note is kept in the audit
    trail; a reject, and an accept of an unflagged model, need none."""
    res = results()
    flag = "data inadequate for the Dutch roll: |lambda| 2.5 rad/s outside every input's fit band"
    res["point_models"][1]["diagnostics"] = {"method": "frequency_response", "inadequate": [flag]}
    res["point_models"][0]["diagnostics"] = {"method": "frequency_response", "inadequate": []}
    clean, flagged = seed(service, res, campaign["id"])
    doe = service.as_user("j.doe")
    url = f"/api/point-models/{flagged}"
    etag = service.client.get(url).headers["etag"]
    for note in ("", "   \n"):
        body = assert_problem(doe.post(f"{url}/review", json={"decision": "accept", "note": note},
                                       headers={"If-Match": etag}), 422, "note_required")
        assert body["field"] == "note" and "Dutch roll" in body["detail"]
    assert service.client.get(f"{url}/reviews").json() == []
    assert service.client.get(url).json()["status"] == "provisional" and service.client.get(url).headers["etag"] == etag
    queue = service.client.get(f"/api/dashboard/campaigns/{campaign['id']}/review-queue").json()
    row = next(r for r in queue["rows"] if r["id"] == flagged)
    assert row["inadequate"] == [flag] and flag in row["outside_guidelines"]
    assert service.client.get(f"/api/dashboard/point-models/{flagged}/plots").json()["inadequate"] == [flag]
    note = "band checked against the flight card: the Dutch roll is taken from TP2"
    r = doe.post(f"{url}/review", json={"decision": "accept", "note": note}, headers={"If-Match": etag})
    assert r.status_code == 200, r.text
    assert [(t["decision"], t["note"]) for t in service.client.get(f"{url}/reviews").json()] == [("accept", note)]
    r = doe.post(f"{url}/review", json={"decision": "reject"}, headers={"If-Match": r.headers["etag"]})
    assert r.status_code == 200, r.text
    curl = f"/api/point-models/{clean}"
    r = doe.post(f"{curl}/review", json={"decision": "accept"}, headers={"If-Match": service.client.get(curl).headers["etag"]})
    assert r.status_code == 200, r.text


def test_new_identification_is_a_new_version(service, campaign):
    v1 = seed(service, results(12.5), campaign["id"])
    url = f"/api/point-models/{v1[0]}"
    service.as_user("j.doe").post(f"{url}/review", json={"decision": "accept"},
                                  headers={"If-Match": service.client.get(url).headers["etag"]})
    v2 = seed(service, results(9.0, axes=("longitudinal",)), campaign["id"])
    everything = service.client.get("/api/point-models", params={"campaign_id": campaign["id"]}).json()
    longi = [(p["version"], p["status"], p["j_ave"]) for p in everything if p["axis"] == "longitudinal"]
    assert longi == [(1, "accepted", 12.5), (2, "provisional", 9.0)]  # v1 unchanged
    latest = service.client.get("/api/point-models", params={"campaign_id": campaign["id"], "latest": True}).json()
    assert sorted((p["axis"], p["version"]) for p in latest) == [("lateral", 1), ("longitudinal", 2)]
    assert v2[0] not in v1
    counts = service.client.get(f"/api/campaigns/{campaign['id']}").json()["review_counts"]
    assert counts == {"provisional": 2}


def test_stitch_needs_accepted_point_models(service, campaign):
    assert_problem(service.client.post("/api/stitched-models", json={"campaign_id": campaign["id"]}), 409,
                   "no_accepted_point_models")
    ids = seed(service, results(), campaign["id"])
    url = f"/api/point-models/{ids[0]}"
    service.as_user("j.doe").post(f"{url}/review", json={"decision": "accept"},
                                  headers={"If-Match": service.client.get(url).headers["etag"]})
    # one axis accepted, the other not: refused at once, naming the point model it lacks
    r = assert_problem(service.client.post("/api/stitched-models", json={"campaign_id": campaign["id"]}), 409,
                       "stitch_refused")
    assert "no accepted lateral point model" in r["detail"] and "TP3/heavy/lateral" in r["detail"]
    url = f"/api/point-models/{ids[1]}"
    service.as_user("j.doe").post(f"{url}/review", json={"decision": "accept"},
                                  headers={"If-Match": service.client.get(url).headers["etag"]})
    r = service.client.post("/api/stitched-models", json={"campaign_id": campaign["id"]})
    assert r.status_code == 202 and r.json()["kind"] == "stitch"
    assert r.json()["params"]["point_model_ids"] == ids  # only the accepted ones
    service.drain()
    job = service.client.get(r.headers["location"]).json()
    print(job["status"], job["error"])
    # these hand-made models have no trim: the pipeline refuses them and the job says why
    assert job["status"] == "failed" and job["error"]["code"] == "stitch_failed"
    assert "bad_point_model" in job["error"]["detail"]


def test_stitched_read_and_export_with_provenance(service, campaign):
    ids = seed(service, results(), campaign["id"])
    with service.app.state.flightid.factory() as session:
        sm = store_stitched(session, campaign["id"], None, {"tables": {"Mq": [[0.0, -1.2]]}, "validation": {"r1": 1.3},
                                                             "trends": {"Mq": []}}, ids)
        session.commit()
        sm_id = sm.id
    got = service.client.get(f"/api/stitched-models/{sm_id}").json()
    assert got["tables"] == {"Mq": [[0.0, -1.2]]} and got["validation"] == {"r1": 1.3}
    assert [s["id"] for s in service.client.get("/api/stitched-models", params={"campaign_id": campaign["id"]}).json()] == [sm_id]
    assert got["approvals"][0]["id"] == ids[0] and got["exports"] == {}
    assert service.client.get(f"/api/stitched-models/{sm_id}", params={"include": ["validation"]}).json()["tables"] is None
    # stored without a stitch job: there is no export file to send
    assert_problem(service.client.get(f"/api/stitched-models/{sm_id}/export", params={"format": "json"}),
                   404, "no_export")
    assert_problem(service.client.get(f"/api/stitched-models/{sm_id}/export", params={"format": "xls"}), 422, "invalid_request")


def test_provenance_names_models_reviewers_and_inputs(service, campaign):
    from flightid.api.services.stitched import provenance
    ids = seed(service, results(), campaign["id"])
    url = f"/api/point-models/{ids[0]}"
    service.as_user("j.doe").post(f"{url}/review", json={"decision": "accept"},
                                  headers={"If-Match": service.client.get(url).headers["etag"]})
    with service.app.state.flightid.factory() as session:
        sm = store_stitched(session, campaign["id"], None, {"tables": {}}, ids[:1])
        session.commit()
        prov = provenance(session, sm)
    assert prov["point_models"][0]["accepted_by"] == "j.doe" and prov["point_models"][0]["accepted_at"]
    assert prov["input_files"] == campaign["files"] and prov["software_version"] == "0.1.0"
