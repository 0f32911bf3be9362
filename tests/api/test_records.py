"""Record upload, listing, metadata, decimated channels, delete."""

from __future__ import annotations

import numpy as np
from apihelpers import assert_problem, csv_text, upload_campaign

from flightid.io.records import read_csv


def upload(client, text: str, name: str = "tp3_doublet_1.csv", **data):
    return client.post("/api/records", files={"file": (name, text.encode(), "text/csv")}, data=data)


def test_upload_list_get_channels_delete(service, tmp_path):
    text = csv_text(5000, spike_at=1234)
    r = upload(service.client, text)
    assert r.status_code == 201, r.text
    body = r.json()
    rec = body["records"][0]
    assert r.headers["location"] == f"/api/records/{rec['id']}"
    assert rec["name"] == "tp3_doublet_1" and rec["test_point"] == "TP3" and rec["maneuver"] == "doublet"
    assert rec["n_samples"] == 5000 and abs(rec["sample_rate_hz"] - 50.0) < 1e-9
    assert abs(rec["duration_s"] - 4999 * 0.02) < 1e-9
    assert rec["channels"] == {"de": "deg", "q": "deg/s", "az": "ft/s^2"}
    sha = body["file"]["sha256"]
    assert service.stored_files() == [service.data_dir / "files" / sha[:2] / sha[2:]]

    assert [x["id"] for x in service.client.get("/api/records").json()] == [rec["id"]]
    assert service.client.get(f"/api/records/{rec['id']}").json()["metadata"]["excited_input"] == "de"

    (tmp_path / "r.csv").write_text(text)
    truth = read_csv(tmp_path / "r.csv")
    r = service.client.get(f"/api/records/{rec['id']}/channels", params={"names": "q,de", "max_points": 400})
    assert r.status_code == 200, r.text
    ch = r.json()
    assert ch["method"] == "minmax" and ch["n_samples"] == 5000 and set(ch["channels"]) == {"q", "de"}
    q = ch["channels"]["q"]
    print(f"minmax: {len(q['values'])} of 5000 samples; max {max(q['values'])} (truth {truth['q'].max()}), "
          f"min {min(q['values']):.6f} (truth {truth['q'].min():.6f})")
    assert len(q["values"]) <= 400 and len(q["time_s"]) == len(q["values"])
    assert max(q["values"]) == truth["q"].max() == 50.0  # the envelope keeps the spike
    assert min(q["values"]) == truth["q"].min()
    assert np.all(np.diff(q["time_s"]) > 0) and q["unit"] == "deg/s"
    # each plotted sample is a true sample
    idx = np.round(np.array(q["time_s"]) / 0.02).astype(int)
    assert np.array_equal(np.array(q["values"]), truth["q"][idx])

    r = service.client.get(f"/api/records/{rec['id']}/channels", params={"names": "az", "max_points": 500, "method": "stride"})
    az = r.json()["channels"]["az"]
    assert r.json()["method"] == "stride" and len(az["values"]) == 500 and az["time_s"][1] - az["time_s"][0] == 0.2
    r = service.client.get(f"/api/records/{rec['id']}/channels", params={"max_points": 10000})
    assert r.json()["method"] == "none" and len(r.json()["channels"]["de"]["values"]) == 5000
    assert_problem(service.client.get(f"/api/records/{rec['id']}/channels", params={"names": "zz"}), 404, "unknown_channel")

    assert service.client.delete(f"/api/records/{rec['id']}").status_code == 204
    assert_problem(service.client.get(f"/api/records/{rec['id']}"), 404, "not_found")
    assert service.stored_files() == [] and service.count("file") == 0 and service.count("record") == 0


def test_same_file_twice_is_stored_once(service):
    text = csv_text(300)
    first = upload(service.client, text)
    second = upload(service.client, text)
    assert (first.status_code, second.status_code) == (201, 200)
    assert second.json()["created"] is False
    assert second.json()["records"][0]["id"] == first.json()["records"][0]["id"]
    assert service.count("record") == 1 and len(service.stored_files()) == 1


def test_mapping_metadata_and_units_fields(service):
    text = "time [s],ELEV,pitch_rate [deg/s]\n" + "".join(f"{i * 0.01!r},{i % 7}.0,{i % 3}.0\n" for i in range(200))
    r = upload(service.client, text, "raw.csv", mapping='{"ELEV": "de", "pitch_rate": "q"}', units='{"de": "deg"}',
               metadata='{"test_point": "TP9", "maneuver": "other"}')
    assert r.status_code == 201, r.text
    rec = r.json()["records"][0]
    assert rec["channels"] == {"de": "deg", "q": "deg/s"} and rec["test_point"] == "TP9"
    ch = service.client.get(f"/api/records/{rec['id']}/channels", params={"names": "de"}).json()
    assert ch["channels"]["de"]["values"][:8] == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 0.0]
    assert_problem(upload(service.client, text, mapping="{not json"), 422, "invalid_request")


def test_upload_idempotency_key_replays_the_stored_response(service):
    key = {"Idempotency-Key": "upload-1"}
    a = service.client.post("/api/records", files={"file": ("a.csv", csv_text(300).encode())}, headers=key)
    b = service.client.post("/api/records", files={"file": ("a.csv", csv_text(300).encode())}, headers=key)
    assert (a.status_code, b.status_code) == (201, 201) and a.json() == b.json()
    assert b.headers["location"] == a.headers["location"] and b.headers["idempotent-replayed"] == "true"
    assert_problem(service.client.post("/api/jobs", json={"kind": "count"}, headers=key), 422, "idempotency_key_reused")


def test_delete_refused_while_a_campaign_uses_the_record(service):
    upload_campaign(service.client)
    rec = service.client.get("/api/records").json()[0]
    assert_problem(service.client.delete(f"/api/records/{rec['id']}"), 409, "record_in_use")
    assert service.count("record") == 2
