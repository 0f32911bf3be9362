"""Issue 20 in the browser: a rejected point model is bridged, never exported as zeros; a build
the accepted point models cannot support is refused with the reason, and the reason is still
there after a reload. Runs after ``test_3_export`` and ``test_4_auth`` (every point model accepted, one stitched
model built) on the quick campaign: lateral anchors TP1 (200 KIAS) and TP3 (300 KIAS), heavy.
"""

from __future__ import annotations

import json

import pytest

pytestmark = pytest.mark.browser


def latest(live) -> list[dict]:
    with live.client() as c:
        return c.get("/api/point-models", params={"campaign_id": live.campaign_id, "latest": "true"}).json()


def review(live, pm: dict, decision: str) -> None:
    with live.client("rejection.test") as c:  # a reviewer who did not start the pipeline job
        etag = c.get(f"/api/point-models/{pm['id']}").headers["etag"]
        c.post(f"/api/point-models/{pm['id']}/review", headers={"If-Match": etag},
               json={"decision": decision, "note": "issue 20"}).raise_for_status()


def find(pms: list[dict], test_point: str, axis: str) -> dict:
    return next(p for p in pms if p["test_point"] == test_point and p["axis"] == axis)


def test_rejected_anchor_is_bridged_in_the_export(page, live):
    pms = latest(live)
    for pm in pms:
        if pm["status"] != "accepted":
            review(live, pm, "accept")
    review(live, find(pms, "TP1", "lateral"), "reject")
    page.open(f"#/campaign/{live.campaign_id}/stitched", "stitched")
    # the stitched model built before the rejection is not exported any more
    assert "no longer accepted" in page.page.locator("#export-reason").text_content()
    assert page.page.locator("#export-json").is_disabled()
    page.page.click("#build-stitched")
    page.page.wait_for_selector("a#export-json", timeout=180_000)  # the stitch job ran
    page.wait_view("stitched")
    with page.page.expect_download() as dl:
        page.page.click("#export-json")
    doc = json.loads(open(dl.value.path(), "rb").read())
    cols = doc["derivative_table"]["columns"]
    rows = {r[0]: dict(zip(cols, r)) for r in doc["derivative_table"]["rows"]}
    cells = {c["test_point"]: c for c in doc["provenance"]["cells"]}
    assert cells["TP1"]["lateral"] == {"status": "extrapolated-held", "held_from": "TP3"}
    assert cells["TP1"]["longitudinal"]["status"] == "anchor"
    assert doc["provenance"]["bridged"] == ["TP1/lateral: extrapolated-held"]
    lateral = doc["provenance"]["cell_columns"]["lateral"]
    for name in lateral:  # no zero where the accepted neighbour is not zero: its value, held
        assert rows["TP1"][name] == rows["TP3"][name], name
    assert all(rows["TP1"][n] != 0.0 for n in ("L_p", "N_r", "L_da", "Y_v", "N_v"))
    reg = doc["provenance"]["checks"]["regression"]
    assert reg["available"] and reg["flagged"] == [], reg
    table = page.page.locator("#bridged-cells").text_content()
    assert "TP1" in table and "extrapolated-held from TP3" in table
    assert "Regression check" in page.page.locator("#regression-flag").text_content()
    page.screenshot("8-stitched-bridged")
    assert page.errors == []


def test_refused_build_keeps_its_reason_after_reload(page, live):
    pms = latest(live)
    page.open(f"#/campaign/{live.campaign_id}/stitched", "stitched")
    assert page.page.locator("#build-stitched").is_enabled()
    for pm in pms:  # another reviewer rejects every lateral model while the page is open
        if pm["axis"] == "lateral" and pm["status"] != "rejected":
            review(live, pm, "reject")
    page.page.click("#build-stitched")
    box = page.page.wait_for_selector(".problem", timeout=20_000)
    assert "no accepted lateral point model" in box.text_content()
    page.page.reload()
    page.wait_view("stitched")
    why = page.page.locator("#stitch-refusal").text_content()
    assert "no accepted lateral point model" in why
    for p in pms:
        if p["axis"] == "lateral":
            assert f"{p['test_point']}/{p['loading']}/lateral" in why
    assert page.page.locator("#build-stitched").is_disabled()
    assert page.page.locator("#export-json").is_disabled()
    page.screenshot("8-stitched-refused")
    # the 409 of the refused build is a console error of the failed fetch; nothing else
    assert all("409" in e for e in page.errors), page.errors
