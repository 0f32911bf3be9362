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
