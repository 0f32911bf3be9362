"""What an engineer does in the dashboard: a bad upload shows its error inline (row and column),
a good one is stored; accepting a point model changes its status in the API and the overview
(guarded by the ETag: a stale page gets told, not overwritten)."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.browser

GOOD_CSV = "\n".join(["# flightid-record: 1", "# name: ui_upload_doublet", "# test_point: TP3", "# maneuver: doublet",
                      "# axis: pitch", "time [s],elevator [deg],q [deg/s]"]
                     + [f"{0.02 * i:.2f},{1.0 if 50 <= i < 100 else 0.0},{0.1 * (i % 7)}" for i in range(300)]) + "\n"


def bad_csv() -> tuple[str, int]:
    """A record whose q column holds a word at one row: (text, 1-based line number of it)."""
    lines = GOOD_CSV.splitlines()
    line_no = 6 + 42  # header on line 6, the 42nd data row
    t, de, _ = lines[line_no - 1].split(",")
    lines[line_no - 1] = f"{t},{de},oops"
    return "\n".join(lines) + "\n", line_no


def test_bad_upload_shows_row_and_column_inline(page, live, tmp_path):
    text, line_no = bad_csv()
    path = tmp_path / "bad_record.csv"
    path.write_text(text)
    page.open("#/upload", "upload")
    page.page.set_input_files("#file-input", str(path))
    item = page.page.locator("#upload-errors .problem-item").first
    item.wait_for(timeout=20_000)
    msg = item.text_content()
    assert f"row {line_no}" in msg and "column 'q'" in msg and "not_a_number" in msg, msg
    assert page.page.locator('#column-table code.invalid[data-column="q"]').count() == 1
    # the real upload is refused by the API the same way (RFC 9457 problem), shown inline too
    page.page.click("#upload-record")
    page.page.wait_for_selector("#upload-errors .problem:has-text('Upload refused (422')", timeout=20_000)
    assert f"row {line_no}" in page.page.locator("#upload-errors").text_content()
    page.screenshot("2-upload-error")
    # the browser logs the refused request itself (a 422 resource error); nothing else
    assert [e for e in page.errors if "status of 422" not in e] == []
    with live.client() as c:
        assert all(r["name"] != "ui_upload_doublet" for r in c.get("/api/records").json())


def test_mapping_editor_fixes_an_upload(page, live, tmp_path):
    path = tmp_path / "mapped_record.csv"
    path.write_text(GOOD_CSV)
    page.open("#/upload", "upload")
    page.page.set_input_files("#file-input", str(path))
    page.page.wait_for_selector("#column-table")
    page.page.fill('input.map-name[data-column="elevator"]', "de")
    page.page.fill("#mapping-name", "elevator-to-de")
    page.page.click("#save-mapping")
    page.page.click("#check-again")
    page.page.wait_for_selector("#preview-ok")
    assert page.page.locator("#saved-mappings option", has_text="elevator-to-de").count() == 1
    page.page.click("#upload-record")
    page.page.wait_for_selector("#upload-ok", timeout=20_000)
    with live.client() as c:
        rec = next(r for r in c.get("/api/records").json() if r["name"] == "ui_upload_doublet")
    assert set(rec["channels"]) == {"de", "q"} and rec["channels"]["de"] == "deg"
    page.screenshot("2-upload")
    assert page.errors == []


def test_accept_in_the_ui_changes_api_and_overview(page, live):
    with live.client() as c:
        pm = next(p for p in c.get("/api/point-models", params={"campaign_id": live.campaign_id, "latest": "true"}).json()
                  if p["status"] == "provisional")
        etag_before = c.get(f"/api/point-models/{pm['id']}").headers["etag"]
    page.open(f"#/campaign/{live.campaign_id}/point-model/{pm['id']}", "review")
    assert "test pilot" in page.page.locator("#review-as").text_content()  # the signed-in reviewer
    page.page.fill("#review-note", "fits within the guidelines; verification J_rms acceptable")
    page.page.click("#accept")
    page.page.wait_for_selector("#pm-status .badge.accepted", timeout=20_000)
    assert "test pilot" in page.page.locator("#audit-table").text_content()
    with live.client() as c:
        r = c.get(f"/api/point-models/{pm['id']}")
        assert r.json()["status"] == "accepted" and r.headers["etag"] != etag_before
        trail = c.get(f"/api/point-models/{pm['id']}/reviews").json()
    assert [(t["decision"], t["reviewer"], t["etag_before"]) for t in trail] == [("accept", "test pilot", etag_before)]
    page.open(f"#/campaign/{live.campaign_id}", "overview")
    link = page.page.locator(f'#test-point-table a.pm-link[data-point-model="{pm["id"]}"]')
    assert link.get_attribute("data-status") == "accepted" and "accepted" in link.text_content()
    page.screenshot("1-overview-after-accept")
    assert page.errors == []


def test_stale_page_gets_412_and_is_told(page, live):
    with live.client() as c:
        pm = next(p for p in c.get("/api/point-models", params={"campaign_id": live.campaign_id, "latest": "true"}).json()
                  if p["status"] == "provisional")
    page.open(f"#/campaign/{live.campaign_id}/point-model/{pm['id']}", "review")
    with live.client("other engineer") as c:  # someone else decides meanwhile
        etag = c.get(f"/api/point-models/{pm['id']}").headers["etag"]
        assert c.post(f"/api/point-models/{pm['id']}/review", headers={"If-Match": etag},
                      json={"decision": "reject", "note": "needs another look"}).status_code == 200
    page.page.fill("#review-note", "flags understood: acceptable for the stitch")  # a flagged model needs one
    page.page.click("#accept")
    page.page.wait_for_selector("#review-message .notice", timeout=20_000)
    assert "Reload it" in page.page.locator("#review-message").text_content()
    with live.client("other engineer") as c:
        assert c.get(f"/api/point-models/{pm['id']}").json()["status"] == "rejected"
        # put it back for the other tests: accept with the current ETag
        etag = c.get(f"/api/point-models/{pm['id']}").headers["etag"]
        c.post(f"/api/point-models/{pm['id']}/review", headers={"If-Match": etag},
               json={"decision": "accept", "note": "ok after all"}).raise_for_status()
    assert [e for e in page.errors if "status of 412" not in e] == []


def test_a_record_uploaded_alone_is_attached_to_a_test_point_in_the_ui(page, live):
    """A record outside any manifest is marked so, and the attach form puts it into the
    campaign's manifest (the next pipeline job's inputs), refusing first what does not fit."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "api"))
    from apihelpers import campaign_files, campaign_zip, csv_text

    with live.client() as c:
        r = c.post("/api/campaigns/upload", files={"files": ("small.zip", campaign_zip(campaign_files(1), "small"))},
                   data={"name": "attach demo"})
        assert r.status_code == 201, r.text
        campaign = r.json()
        r = c.post("/api/records", files={"file": ("loose pitch.csv", csv_text(600, name="loose_pitch"))})
        assert r.status_code == 201, r.text
        rec = r.json()["records"][0]
    page.open(f"#/campaign/{campaign['id']}/records/{rec['id']}", "records")
    assert page.page.locator("#loose-record-list a", has_text="loose_pitch").count() == 1
    page.page.wait_for_selector("#attach-panel")
    page.page.select_option("#attach-maneuver", "doublet")
    page.page.select_option("#attach-axis", "pitch")
    page.page.fill("#attach-excited-input", "dt")  # not in the record: refused, nothing changes
    page.page.click("#attach-record")
    page.page.wait_for_selector("#attach-status .problem:has-text('missing_channel')", timeout=20_000)
    page.page.fill("#attach-excited-input", "de")
    page.page.click("#attach-record")
    page.page.wait_for_selector("#attach-ok", timeout=20_000)
    page.wait_view("records")
    assert "TP3" in page.page.locator("#attach-ok").text_content()
    with live.client() as c:
        detail = c.get(f"/api/campaigns/{campaign['id']}").json()
    path = next(x["path"] for x in detail["records"] if x["id"] == rec["id"])
    assert path.startswith("records/attached/") and detail["files"][path] == rec["file_sha256"]
    assert [e for e in page.errors if "status of 422" not in e] == []
