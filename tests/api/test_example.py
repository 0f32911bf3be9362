"""examples/rest_flow.py run as a script against the live service of the session (uvicorn in a
thread, one worker process), on the quick synthetic campaign.

It runs after ``quick_stitched`` (the pipeline job is the session's one: the script's POST gets
the finished job back, as a re-run of the script would). So that the script's review and stitch
steps do real work, the point models are identified again first: a new version of each (what a
new pipeline run of the same points stores, here the same numbers stored through the same
service function), all provisional. The script acts as the reviewer ``example-script`` (its
token in ``FLIGHTID_TOKEN``), who did not start the pipeline job.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from flightid.api.auth.accounts import ensure_user_token
from flightid.db.store import store_point_models

pytestmark = pytest.mark.slow
EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "rest_flow.py"


def test_rest_flow_example_drives_the_whole_flow(live, quick_flow, quick_stitched, quick_campaign, tmp_path):
    cid = quick_flow["campaign_id"]
    with live.client() as c:
        results = c.get(quick_flow["job"]["result_url"]).json()
    with live.app.state.flightid.factory() as session:
        v2 = store_point_models(session, cid, quick_flow["job"]["id"], results)
        session.commit()
        v2_ids = sorted(r.id for r in v2)
    out = tmp_path / "exports"
    token = ensure_user_token(live.app.state.flightid.factory, "example-script", "reviewer")
    proc = subprocess.run([sys.executable, str(EXAMPLE), str(quick_campaign.parent), "--base", live.base,
                           "--out", str(out)], env=dict(os.environ, FLIGHTID_TOKEN=token),
                          capture_output=True, text=True, timeout=900)
    print(proc.stdout[-4000:], proc.stderr[-4000:])
    assert proc.returncode == 0, proc.stderr
    assert "(stored before)" in proc.stdout and "reused" in proc.stdout  # upload and pipeline job: nothing twice
    with live.client() as c:
        latest = c.get("/api/point-models", params={"campaign_id": cid, "latest": True}).json()
        assert sorted(p["id"] for p in latest) == v2_ids and {p["version"] for p in latest} == {2}
        for pm in latest:  # the script decided each one by the J_ave guideline, under its ETag
            trail = c.get(f"/api/point-models/{pm['id']}/reviews").json()
            assert [(t["reviewer"], t["decision"]) for t in trail] == [
                ("example-script", "accept" if pm["j_ave"] <= 100 else "reject")]
        accepted = [p["id"] for p in latest if p["status"] == "accepted"]
        sms = c.get("/api/stitched-models", params={"campaign_id": cid}).json()
        assert sorted(sms[-1]["point_model_ids"]) == sorted(accepted) and len(sms) == 2
    assert f"stitched model {sms[-1]['id']}" in proc.stdout
    files = sorted(p.name for p in out.iterdir())
    assert files == [f"stitched_{sms[-1]['id']}.{ext}" for ext in ("h5", "json", "zip")]
    doc = json.loads((out / f"stitched_{sms[-1]['id']}.json").read_text())
    assert doc["format"] == "flightid-stitched" and "example-script" in json.dumps(doc["provenance"])
    from flightid.stitch.export import load_stitched
    for name in files[:2]:  # the library reads them back (digest checked)
        assert load_stitched(out / name).tables.anchor_names
