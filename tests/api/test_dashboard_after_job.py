"""The dashboard after a pipeline job (issues 19 §3 and 20): the worker computes the campaign's
views when the job's results are stored, so the first request after the job is served from them
(``X-View-Cache: stored``), not built; and a campaign that gives point models but no stitched model
(one test point) has trends and stitched views that say why, instead of a 404."""

from __future__ import annotations

import json

import pytest
from apihelpers import upload_campaign

from flightid.api.services import dashboard as svc
from flightid.api.services.viewcache import encode
from flightid.jobs.executors import Executor, JobContext, persist_pipeline

REASON = ("one test point: the stitched model needs at least two anchors per axis (test points at different "
          "airspeeds) to interpolate between; longitudinal has TP3 at 20000 ft, 300 KIAS only: the point models "
          "stand on their own")


@pytest.fixture
def one_point_results(quick_results) -> dict:
    """The quick pipeline's TP3 point models as a one-test-point campaign's pipeline gives them."""
    pms = [p for p in quick_results["point_models"] if p["test_point"] == "TP3"]
    return {k: v for k, v in quick_results.items() if k not in ("stitched", "stitch_status")} | {
        "point_models": pms, "stitched": None, "stitch_status": {"status": "not_stitched", "reason": REASON}}


@pytest.fixture
def finished(service, one_point_results):
    """A campaign whose pipeline job (the worker's path: run, store, complete) gave ``one_point_results``."""
    def run(ctx: JobContext) -> dict:
        out = ctx.work_dir / "out"
        out.mkdir(parents=True, exist_ok=True)
        (out / "results.json").write_text(json.dumps(one_point_results), encoding="utf-8")
        return one_point_results

    state = service.app.state.flightid
    real = state.registry["pipeline"]
    state.registry["pipeline"] = Executor(run, persist_pipeline, params=real.params)
    campaign = upload_campaign(service.client)
    r = service.client.post("/api/jobs", json={"kind": "pipeline", "campaign_id": campaign["id"]})
    assert r.status_code == 202, r.text
    assert service.drain() == 1
    assert service.client.get(r.headers["location"]).json()["status"] == "succeeded"
    return campaign["id"]


def test_the_first_request_after_a_job_is_a_cache_hit(service, finished):
    cid = finished
    state = service.app.state.flightid
    base = f"/api/dashboard/campaigns/{cid}"
    for view in ("overview", "review-queue", "trends", "stitched"):
        r = service.client.get(f"{base}/{view}")
        assert r.status_code == 200, r.text
        assert r.headers["x-view-cache"] == "stored", view  # computed by the worker, not by this request
        again = service.client.get(f"{base}/{view}")
        assert again.headers["x-view-cache"] == "memory" and again.content == r.content
    # what the worker stored is what this process would have built
    from flightid.db.session import read_session
    with read_session(state.factory) as session:
        assert service.client.get(f"{base}/overview").content == encode(svc.overview(session, cid))
        assert service.client.get(f"{base}/stitched").content == encode(svc.stitched_view(state, session, cid))
    # a review is a new data version: built on request (no job ran), then kept
    pm = service.client.get("/api/point-models", params={"campaign_id": cid}).json()[0]
    etag = service.client.get(f"/api/point-models/{pm['id']}").headers["etag"]
    doe = service.as_user("j.doe")
    assert doe.post(f"/api/point-models/{pm['id']}/review", json={"decision": "reject"},
                    headers={"If-Match": etag}).status_code == 200
    assert service.client.get(f"{base}/overview").headers["x-view-cache"] == "built"
    assert service.client.get(f"{base}/overview").headers["x-view-cache"] == "memory"


def test_one_test_point_trends_and_stitched_say_why_there_is_no_stitched_model(service, finished):
    cid = finished
    tr = service.client.get(f"/api/dashboard/campaigns/{cid}/trends")
    assert tr.status_code == 200, tr.text  # not 404: the point models exist
    tr = tr.json()
    assert tr["stitch_status"] == {"status": "not_stitched", "reason": REASON}
    assert tr["source"]["note"] == f"no stitched model: {REASON}"
    names = [p["name"] for p in tr["derivatives"]]
    assert {"Mq", "Lp", "Nr"} <= set(names)
    for p in tr["derivatives"]:
        assert p["curve"]["values"] == [] and p["anchors"]["values"] == []
        (group,) = [g for g in p["point_models"] if g["key"] == "identified"] or [None]
        assert group is not None and group["test_points"] == ["TP3"] and group["kias"] == [pytest.approx(300.0, abs=1)]
    sv = service.client.get(f"/api/dashboard/campaigns/{cid}/stitched").json()
    assert sv["stitch_status"]["status"] == "not_stitched"
    assert sv["refusal"] == {"code": "stitch_not_applicable", "detail": REASON, "job_id": None}
    assert sv["export"]["enabled"] is False and sv["export"]["reason"] == f"nothing to export: {REASON}"
