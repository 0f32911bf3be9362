"""Campaign creation and upload (multipart files, zip, single HDF5), overview, failed uploads."""

from __future__ import annotations

import io

import h5py
import numpy as np
from apihelpers import (
    MANIFEST,
    assert_problem,
    bearer,
    campaign_files,
    campaign_zip,
    csv_text,
    manifest_text,
    upload_campaign,
)


def test_create_and_list(service):
    r = service.client.post("/api/campaigns", json={"name": "empty"})
    assert r.status_code == 201 and r.json()["files"] == {}
    assert [c["name"] for c in service.client.get("/api/campaigns").json()] == ["empty"]
    assert_problem(service.client.post("/api/campaigns", json={"name": ""}), 422, "invalid_request")


def test_upload_zip_and_overview(service):
    out = upload_campaign(service.client)
    assert out["n_records"] == 2 and set(out["files"]) == {"campaign.toml", "records/tp3_doublet_1.csv",
                                                           "records/tp3_doublet_2.csv"}
    assert len(service.stored_files()) == 3 and service.tmp_leftovers() == []
    detail = service.client.get(f"/api/campaigns/{out['id']}").json()
    assert detail["aircraft"]["name"] == "NF-16D VISTA (synthetic)"
    assert [tp["id"] for tp in detail["test_points"]] == ["TP3"]
    tp = detail["test_points"][0]
    assert tp["alt_ft"] == 20000 and tp["kias"] == 300 and tp["n_records"] == 2 and tp["point_models"] == {}
    assert [r["path"] for r in detail["records"]] == ["records/tp3_doublet_1.csv", "records/tp3_doublet_2.csv"]
    assert detail["records"][0]["maneuver"] == "doublet" and detail["records"][0]["metadata"]["loading"] == "heavy"
    # the channels of a campaign record are readable from the store
    ch = service.client.get(f"/api/records/{detail['records'][0]['id']}/channels", params={"names": "q"}).json()
    assert ch["n_samples"] == 1000


def test_upload_manifest_and_files_as_multipart(service):
    files = campaign_files()
    parts = [("manifest", ("campaign.toml", files.pop("campaign.toml").encode()))]
    parts += [("files", (name.split("/")[-1], text.encode())) for name, text in files.items()]  # base names only
    r = service.client.post("/api/campaigns/upload", files=parts, data={"name": "TP3 doublets"})
    assert r.status_code == 201, r.text
    assert r.json()["name"] == "TP3 doublets" and r.json()["n_records"] == 2
    assert r.headers["location"] == f"/api/campaigns/{r.json()['id']}"


def test_upload_single_hdf5_with_embedded_manifest(service, tmp_path):
    from flightid.io.records import read_csv, write_hdf5
    recs = []
    for i in (1, 2):
        p = tmp_path / f"tp3_doublet_{i}.csv"
        p.write_text(csv_text(400, name=p.stem))
        recs.append(read_csv(p))
    h5 = tmp_path / "all.h5"
    write_hdf5(recs, h5)
    manifest = MANIFEST + "".join(f'\n[[record]]\nfile = "all.h5"\nname = "tp3_doublet_{i}"\ntest_point = "TP3"\n'
                                  f'maneuver = "doublet"\naxis = "pitch"\n' for i in (1, 2))
    with h5py.File(h5, "a") as f:
        f.attrs["campaign.toml"] = manifest
    r = service.client.post("/api/campaigns/upload", files={"files": ("all.h5", h5.read_bytes())})
    assert r.status_code == 201, r.text
    assert r.json()["n_records"] == 2 and set(r.json()["files"]) == {"campaign.toml", "all.h5"}
    recs = service.client.get("/api/records", params={"campaign_id": r.json()["id"]}).json()
    assert [x["name"] for x in recs] == ["tp3_doublet_1", "tp3_doublet_2"]
    q = service.client.get(f"/api/records/{recs[1]['id']}/channels", params={"names": "q"}).json()
    assert np.allclose(q["channels"]["q"]["values"][:5], read_csv(tmp_path / "tp3_doublet_2.csv")["q"][:5])


def test_bad_campaigns_store_nothing(service):
    files = campaign_files()
    missing = dict(files)
    del missing["records/tp3_doublet_2.csv"]
    r = service.client.post("/api/campaigns/upload", files={"files": ("c.zip", campaign_zip(missing))})
    body = assert_problem(r, 422, "missing_file")
    assert body["file"] == "records/tp3_doublet_2.csv"

    bad_record = dict(files, **{"records/tp3_doublet_2.csv": "time [s],q [deg/s]\n0.0,1.0\n0.0,2.0\n0.1,3\n"})
    body = assert_problem(service.client.post("/api/campaigns/upload", files={"files": ("c.zip", campaign_zip(bad_record))}),
                          422, "time_not_increasing")
    assert body["file"] == "records/tp3_doublet_2.csv" and body["row"] == 3

    bad_toml = dict(files, **{"campaign.toml": "[aircraft\nname = 1"})
    assert_problem(service.client.post("/api/campaigns/upload", files={"files": ("c.zip", campaign_zip(bad_toml))}),
                   422, "bad_manifest")
    no_manifest = {k: v for k, v in files.items() if k != "campaign.toml"}
    assert_problem(service.client.post("/api/campaigns/upload", files={"files": ("c.zip", campaign_zip(no_manifest))}),
                   422, "missing_manifest")
    assert_problem(service.client.post("/api/campaigns/upload", files={"files": ("c.zip", b"PK\x03\x04 broken")}),
                   422, "missing_manifest")
    assert service.count("campaign") == 0 and service.count("record") == 0 and service.count("file") == 0
    assert service.stored_files() == [] and service.tmp_leftovers() == []


def test_zip_paths_cannot_escape(service):
    files = campaign_files(1)
    buf = io.BytesIO()
    import zipfile
    with zipfile.ZipFile(buf, "w") as zf:
        for rel, text in files.items():
            zf.writestr(rel, text)
        zf.writestr("../../evil.txt", "x")
    r = service.client.post("/api/campaigns/upload", files={"files": ("c.zip", buf.getvalue())})
    assert assert_problem(r, 422, "unsafe_path")["file"] == "../../evil.txt"  # refused, not renamed
    assert not (service.data_dir.parent / "evil.txt").exists() and not (service.data_dir / "evil.txt").exists()
    assert service.count("campaign") == 0 and service.stored_files() == [] and service.tmp_leftovers() == []


def test_manifest_alone_names_its_missing_files(service):
    r = service.client.post("/api/campaigns/upload",
                            files={"manifest": ("campaign.toml", manifest_text(["x.csv"]).encode())})
    assert assert_problem(r, 422, "missing_file")["file"] == "x.csv"


def test_same_campaign_twice_is_stored_once(service):
    first = upload_campaign(service.client)
    assert first["created"] is True
    n_files = len(service.stored_files())
    r = service.client.post("/api/campaigns/upload", files={"files": ("again.zip", campaign_zip(campaign_files()))})
    assert r.status_code == 200 and r.json()["created"] is False and r.json()["id"] == first["id"], r.text
    assert r.json()["n_records"] == 2 and r.headers["location"] == f"/api/campaigns/{first['id']}"
    assert service.count("campaign") == 1 and service.count("record") == 2 and len(service.stored_files()) == n_files
    assert service.tmp_leftovers() == []
    # one changed record is another campaign
    other = campaign_files()
    other["records/tp3_doublet_2.csv"] = csv_text(1200, name="tp3_doublet_2")
    assert upload_campaign(service.client, other)["id"] != first["id"]


def test_campaign_size_limits(tmp_path):
    """One file of a campaign may be at most max_upload_bytes, the whole campaign (unpacked) at
    most max_campaign_bytes: 413 problems naming the file, nothing stored."""
    from apihelpers import Service
    from fastapi.testclient import TestClient

    from flightid.api.app import create_app
    from flightid.api.settings import Settings
    settings = Settings(data_dir=tmp_path / "data", workers=0, max_upload_bytes=100_000, max_campaign_bytes=300_000)
    app = create_app(settings)
    with TestClient(app, headers=bearer(app.state.flightid.initial_admin_token)) as client:
        svc = Service(app, client, settings.data_dir)
        ok = campaign_files(2, 1500)
        assert max(len(t) for t in ok.values()) < 100_000 < sum(len(t) for t in ok.values()) < 300_000
        assert upload_campaign(client, ok)["n_records"] == 2
        big = dict(ok, **{"records/tp3_doublet_2.csv": csv_text(2500, name="tp3_doublet_2")})
        body = assert_problem(client.post("/api/campaigns/upload", files={"files": ("c.zip", campaign_zip(big))}),
                              413, "file_too_large")
        assert body["file"] == "records/tp3_doublet_2.csv", body
        many = campaign_files(6, 1500)
        assert_problem(client.post("/api/campaigns/upload", files={"files": ("c.zip", campaign_zip(many))}),
                       413, "file_too_large")
        assert svc.count("campaign") == 1 and svc.tmp_leftovers() == []
    app.state.flightid.engine.dispose()


def test_every_problem_of_an_upload_in_one_answer(service):
    """Missing files, an unreadable record and a record without a channel its maneuver needs
    are all reported at once, with the true count and no server path."""
    files = campaign_files()
    names = [manifest_text([f"records/gone_{i}.csv" for i in range(5)] + list(files)[1:])]
    broken = dict(files, **{"campaign.toml": names[0],
                            "records/tp3_doublet_2.csv": "time [s],q [deg/s]\n0.0,1.0\n0.0,2.0\n0.1,3\n"})
    lacking = csv_text(400, name="tp3_doublet_1").splitlines()
    header = next(line for line in lacking if line.startswith("time")).split(",")
    drop = header.index("de [deg]")
    broken["records/tp3_doublet_1.csv"] = "\n".join(
        line if line.startswith("#") else ",".join(v for j, v in enumerate(line.split(",")) if j != drop)
        for line in lacking) + "\n"
    r = service.client.post("/api/campaigns/upload", files={"files": ("c.zip", campaign_zip(broken))})
    body = assert_problem(r, 422, "missing_file")
    codes = [p["code"] for p in body["problems"]]
    assert codes.count("missing_file") == 5 and "time_not_increasing" in codes and "missing_channel" in codes
    assert body["count"] == len(body["problems"]) == 7
    assert body["detail"].startswith("7 problems: 5 x missing_file (records/gone_0.csv, records/gone_1.csv, "
                                     "records/gone_2.csv and 2 more)")
    assert str(service.data_dir) not in r.text and "/tmp/" not in r.text
    assert service.count("campaign") == 0 and service.stored_files() == [] and service.tmp_leftovers() == []


def test_a_record_uploaded_on_its_own_joins_a_test_point_and_the_next_job(service):
    campaign = upload_campaign(service.client)
    first = service.client.post("/api/jobs", json={"kind": "validate", "campaign_id": campaign["id"]}).json()
    up = service.client.post("/api/records", files={"file": ("flight 12 pitch.csv", csv_text(800, name="f12_pitch"))})
    assert up.status_code == 201, up.text
    rec = up.json()["records"][0]
    assert rec["campaign_id"] is None and rec["path"] is None
    url = f"/api/campaigns/{campaign['id']}/records"
    # refused, nothing changes: a test point the manifest does not have, a record lacking a channel
    body = assert_problem(service.client.post(url, json={"record_id": rec["id"], "test_point": "TP9",
                                                         "maneuver": "doublet", "axis": "pitch"}), 422, "unknown_test_point")
    assert body["field"] == "test_point"
    body = assert_problem(service.client.post(url, json={"record_id": rec["id"], "test_point": "TP3",
                                                         "maneuver": "doublet", "axis": "pitch", "excited_input": "dt"}),
                          422, "missing_channel")
    assert body["channel"] == "dt"
    assert_problem(service.client.post(url, json={"record_id": rec["id"], "test_point": "TP3", "maneuver": "loop",
                                                  "axis": "pitch"}), 422, "invalid_request")
    assert service.client.get(f"/api/campaigns/{campaign['id']}").json()["files"] == campaign["files"]

    r = service.client.post(url, json={"record_id": rec["id"], "test_point": "TP3", "maneuver": "doublet",
                                       "axis": "pitch", "excited_input": "de"})
    assert r.status_code == 200, r.text
    detail = r.json()
    attached = next(x for x in detail["records"] if x["id"] == rec["id"])
    assert attached["path"].startswith("records/attached/") and attached["path"].endswith("-flight 12 pitch.csv")
    assert attached["test_point"] == "TP3" and attached["maneuver"] == "doublet"
    assert detail["files"][attached["path"]] == rec["file_sha256"]
    assert detail["manifest_sha256"] != campaign["manifest_sha256"] and detail["test_points"][0]["n_records"] == 3
    manifest = (service.data_dir / "files").rglob(detail["manifest_sha256"][2:])
    text = next(p for p in manifest if p.is_file()).read_text()
    assert attached["path"] in text and 'name = "f12_pitch"' in text
    assert_problem(service.client.post(url, json={"record_id": rec["id"], "test_point": "TP3", "maneuver": "doublet",
                                                  "axis": "pitch"}), 409, "already_attached")
    # the next job reads the new manifest and the attached record; the earlier one is not reused
    job = service.client.post("/api/jobs", json={"kind": "validate", "campaign_id": campaign["id"]}).json()
    assert job["id"] != first["id"] and job["input_hashes"] == detail["files"]
    service.drain()
    done = service.client.get(f"/api/jobs/{job['id']}").json()
    assert done["status"] == "succeeded" and done["result"] == {"ok": True, "problems": []}
