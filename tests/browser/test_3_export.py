"""Export from the stitched-model view: disabled with the reason until point models are
approved; after every point model is accepted and the stitched model is built from them (the
button in the view, a real ``stitch`` job), each export button downloads exactly the file the
API's export endpoint gives."""

from __future__ import annotations

import io
import zipfile

import pytest

pytestmark = pytest.mark.browser


def latest(live):
    with live.client() as c:
        return c.get("/api/point-models", params={"campaign_id": live.campaign_id, "latest": "true"}).json()


def test_export_disabled_with_reason_then_downloads_the_api_export(page, live):
    if any(p["status"] != "provisional" for p in latest(live)):
        with live.client() as c:  # another test reviewed some: the disabled state needs none accepted
            assert not c.get("/api/stitched-models", params={"campaign_id": live.campaign_id}).json()
    page.open(f"#/campaign/{live.campaign_id}/stitched", "stitched")
    if not any(p["status"] == "accepted" for p in latest(live)):
        for fmt in ("csv", "json", "hdf5"):
            assert page.page.locator(f"#export-{fmt}").is_disabled()
        assert "no point model is accepted yet" in page.page.locator("#export-reason").text_content()
        assert page.page.locator("#build-stitched").is_disabled()
    with live.client("export test") as c:  # approve every point model (the UI path of one is test_workflows)
        for pm in latest(live):
            if pm["status"] != "accepted":
                etag = c.get(f"/api/point-models/{pm['id']}").headers["etag"]
                c.post(f"/api/point-models/{pm['id']}/review", headers={"If-Match": etag},
                       json={"decision": "accept", "note": "export test"}).raise_for_status()
    page.open(f"#/campaign/{live.campaign_id}/stitched", "stitched")
    assert "no stitched model has been built" in page.page.locator("#export-reason").text_content()
    assert page.page.locator("#export-json").is_disabled()
    page.page.click("#build-stitched")
    page.page.wait_for_selector('#stitched-source.success', timeout=180_000)  # the stitch job ran
    page.wait_view("stitched")
    with live.client() as c:
        sm = c.get("/api/stitched-models", params={"campaign_id": live.campaign_id}).json()[-1]
        assert sorted(sm["point_model_ids"]) == sorted(p["id"] for p in latest(live))
        downloads = {}
        for fmt in ("json", "csv", "hdf5"):
            with page.page.expect_download() as dl:
                page.page.click(f"#export-{fmt}")
            got = downloads[fmt] = open(dl.value.path(), "rb").read()
            want = c.get(f"/api/stitched-models/{sm['id']}/export", params={"format": fmt})
            assert want.status_code == 200
            assert dl.value.suggested_filename == want.headers["content-disposition"].split('filename="')[1].rstrip('"')
            if fmt == "csv":  # a zip: same members with the same bytes (zip timestamps are the write time)
                a, b = zipfile.ZipFile(io.BytesIO(got)), zipfile.ZipFile(io.BytesIO(want.content))
                assert a.namelist() == b.namelist() and all(a.read(n) == b.read(n) for n in a.namelist())
            else:
                assert got == want.content, fmt
    assert b'"provenance"' in downloads["json"] and b"export test" in downloads["json"]  # who approved
    page.screenshot("8-stitched-approved")
    assert page.errors == []
