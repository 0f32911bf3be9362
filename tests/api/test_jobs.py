"""Jobs over REST: 202 + Location, polling to completion, cancel, result reuse, Idempotency-Key,
failures with reasons, worker-death recovery, and a real worker process."""

from __future__ import annotations

import threading
import time

from apihelpers import EXTRA, assert_problem, bearer, campaign_files, upload_campaign
from fastapi.testclient import TestClient

from flightid.api.app import create_app
from flightid.api.settings import Settings
from flightid.jobs import queue


def post_job(client, **body):
    return client.post("/api/jobs", json=body)


def test_validate_job_202_location_poll_to_completion(service):
    campaign = upload_campaign(service.client)
    r = post_job(service.client, kind="validate", campaign_id=campaign["id"])
    assert r.status_code == 202, r.text
    job = r.json()
    assert r.headers["location"] == f"/api/jobs/{job['id']}" and int(r.headers["retry-after"]) >= 0
    assert job["status"] == "queued" and job["progress"] == 0.0 and job["software_version"] == "0.1.0"
    assert job["input_hashes"] == campaign["files"] and job["result_url"] is None
    assert service.drain() == 1
    done = service.client.get(r.headers["location"]).json()
    print(done)
    assert done["status"] == "succeeded" and done["progress"] == 1.0 and done["attempts"] == 1
    assert done["result"] == {"ok": True, "problems": []}
    assert service.client.get(done["result_url"]).json() == {"ok": True, "problems": []}
    log = service.client.get(f"/api/jobs/{job['id']}/log")
    assert log.headers["content-type"].startswith("text/plain") and "succeeded" in log.text
    assert [j["id"] for j in service.client.get("/api/jobs", params={"status": "succeeded"}).json()] == [job["id"]]
    overview = service.client.get(f"/api/campaigns/{campaign['id']}").json()
    assert [j["id"] for j in overview["jobs"]] == [job["id"]]


def test_validate_job_reports_campaign_problems(service):
    files = campaign_files(1)
    files["campaign.toml"] = files["campaign.toml"].replace('excited_input = "de"', 'excited_input = "dlon"')
    # an upload is refused for it now, with the same problem the job reports ...
    from apihelpers import campaign_zip
    r = service.client.post("/api/campaigns/upload", files={"files": ("c.zip", campaign_zip(files))})
    assert r.status_code == 422 and r.json()["channel"] == "dlon"
    # ... so the campaign is stored as a database of an older version may hold it
    campaign = upload_campaign(service.client)
    _replace_manifest(service, campaign["id"], files["campaign.toml"])
    job = post_job(service.client, kind="validate", campaign_id=campaign["id"]).json()
    service.drain()
    result = service.client.get(f"/api/jobs/{job['id']}").json()["result"]
    assert result["ok"] is False and [p["code"] for p in result["problems"]] == ["missing_channel"]
    assert result["problems"][0]["channel"] == "dlon"


def _replace_manifest(service, campaign_id: int, text: str) -> None:
    """Store ``text`` as the campaign's manifest behind the API's back (its checks skipped)."""
    import tempfile
    from pathlib import Path

    from flightid.api.services.records import store_files
    from flightid.db import models

    state = service.app.state.flightid
    with tempfile.TemporaryDirectory(dir=state.store.tmp_dir) as tmp, state.factory() as session:
        path = Path(tmp) / "campaign.toml"
        path.write_text(text)
        hashes, _ = store_files(session, state.store, [(path, "application/toml")])
        session.flush()
        row = session.get(models.Campaign, campaign_id)
        row.files = {**row.files, "campaign.toml": hashes[path]}
        row.manifest_sha256 = hashes[path]
        session.commit()


def test_same_inputs_reuse_the_finished_result(service):
    campaign = upload_campaign(service.client)
    first = post_job(service.client, kind="count", campaign_id=campaign["id"], params={"n": 1})
    again_while_queued = post_job(service.client, kind="count", campaign_id=campaign["id"], params={"n": 1})
    assert again_while_queued.status_code == 202 and again_while_queued.json()["id"] == first.json()["id"]
    service.drain()
    again = post_job(service.client, kind="count", campaign_id=campaign["id"], params={"n": 1})
    assert again.status_code == 200 and again.json()["reused"] is True
    assert again.json()["id"] == first.json()["id"] and again.headers["location"] == first.headers["location"]
    other = post_job(service.client, kind="count", campaign_id=campaign["id"], params={"n": 2})
    assert other.status_code == 202 and other.json()["id"] != first.json()["id"]
    assert service.drain() == 1 and service.count("job") == 2


def test_force_computes_again_but_joins_a_running_job(service):
    campaign = upload_campaign(service.client)
    first = post_job(service.client, kind="validate", campaign_id=campaign["id"]).json()
    joined = post_job(service.client, kind="validate", campaign_id=campaign["id"], force=True)
    assert joined.status_code == 202 and joined.json()["id"] == first["id"]  # still queued: joined, not doubled
    service.drain()
    forced = post_job(service.client, kind="validate", campaign_id=campaign["id"], force=True)
    assert forced.status_code == 202 and forced.json()["reused"] is False and forced.json()["id"] != first["id"]
    assert service.drain() == 1
    reused = post_job(service.client, kind="validate", campaign_id=campaign["id"]).json()
    assert reused["reused"] is True and reused["id"] == forced.json()["id"]  # the newest result answers


def test_idempotency_key_returns_the_stored_response(service):
    key = {"Idempotency-Key": "job-42"}
    a = service.client.post("/api/jobs", json={"kind": "count", "params": {"n": 1}}, headers=key)
    service.drain()
    b = service.client.post("/api/jobs", json={"kind": "count", "params": {"n": 1}}, headers=key)
    assert (a.status_code, b.status_code) == (202, 202) and a.json() == b.json()
    assert b.headers["location"] == a.headers["location"] and b.headers["retry-after"] == a.headers["retry-after"]
    c = service.client.post("/api/jobs", json={"kind": "count", "params": {"n": 1}})
    assert c.status_code == 200 and c.json()["status"] == "succeeded"  # without the key: the finished job
    assert service.count("job") == 1


def test_cancel_queued_job_at_once(service):
    job = post_job(service.client, kind="sleep", params={"seconds": 5}).json()
    r = service.client.delete(f"/api/jobs/{job['id']}")
    assert r.status_code == 200 and r.json()["status"] == "cancelled"
    assert service.drain() == 0
    assert_problem(service.client.delete(f"/api/jobs/{job['id']}"), 409, "job_finished")
    assert_problem(service.client.delete("/api/jobs/999"), 404, "not_found")


def test_cancel_running_job_through_the_flag(service):
    job = post_job(service.client, kind="sleep", params={"seconds": 20, "steps": 200}).json()
    runner = threading.Thread(target=service.drain)
    runner.start()
    deadline = time.monotonic() + 10
    while service.client.get(f"/api/jobs/{job['id']}").json()["status"] != "running" and time.monotonic() < deadline:
        time.sleep(0.05)
    r = service.client.delete(f"/api/jobs/{job['id']}")
    assert r.status_code == 202 and r.json()["cancel_requested"] is True
    runner.join(15)
    assert not runner.is_alive()
    done = service.client.get(f"/api/jobs/{job['id']}").json()
    print(done["stage"], done["progress"])
    assert done["status"] == "cancelled" and done["progress"] < 0.5
    assert "cancelled while running" in service.client.get(f"/api/jobs/{job['id']}/log").text


def test_bad_job_requests_and_failures_with_reasons(service):
    assert_problem(post_job(service.client, kind="nope"), 422, "unknown_job_kind")
    assert_problem(post_job(service.client, kind="validate"), 422, "missing_campaign")
    assert_problem(post_job(service.client, kind="validate", campaign_id=7), 404, "not_found")
    assert_problem(service.client.post("/api/jobs", json={"kind": 3}), 422, "invalid_request")
    empty = service.client.post("/api/campaigns", json={"name": "empty"}).json()
    job = post_job(service.client, kind="validate", campaign_id=empty["id"]).json()
    service.drain()
    failed = service.client.get(f"/api/jobs/{job['id']}").json()
    assert failed["status"] == "failed" and failed["error"]["code"] == "no_manifest"
    assert_problem(service.client.get(f"/api/jobs/{job['id']}/result"), 409, "no_result")


def test_identification_override_is_checked_when_the_job_is_posted(service):
    """A pipeline or stage job's ``identification`` parameter is parsed as the manifest's
    [[identification]] tables are: bad tables are refused at once (422, each problem naming
    its field), nothing is queued."""
    campaign = upload_campaign(service.client)
    bad = [{"test_point": "TP3", "axis": "vertical", "fixed": {"Xde": "zero"}, "frozen": ["Mq"]}]
    for kind in ("pipeline", "identify"):
        body = assert_problem(post_job(service.client, kind=kind, campaign_id=campaign["id"],
                                       params={"identification": bad}), 422, "unknown_field")
        fields = {q["field"] for q in body["problems"]}
        assert fields == {"params.identification[1].axis", "params.identification[1].fixed.Xde",
                          "params.identification[1].frozen"}, body
    assert_problem(post_job(service.client, kind="identify", campaign_id=campaign["id"],
                            params={"identification": {"test_point": "TP3"}}), 422, "bad_value")
    assert service.client.get("/api/jobs").json() == []


def test_stage_kinds_call_the_pipeline_stage_functions(service, monkeypatch, tmp_path):
    """Each single-stage kind (listed by /api/health) calls ``flightid.pipeline.run_<kind>`` by
    import, with the job's parameters as keywords."""
    from types import SimpleNamespace

    import flightid.pipeline
    from flightid.jobs.executors import STAGE_KINDS, load_registry
    kinds = service.client.get("/api/health").json()["job_kinds"]
    registry = load_registry()
    for kind in STAGE_KINDS:
        calls: list = []

        def fake(path, out, calls=calls, **kw):
            calls.append((path, out, kw))
            return {"ran": True}
        monkeypatch.setattr(flightid.pipeline, f"run_{kind}", fake)
        ctx = SimpleNamespace(params={"axes": ["lateral"]}, work_dir=tmp_path, progress=None,
                              cancel=None, manifest_path=lambda: tmp_path / "campaign.toml",
                              check_cancel=lambda: None)
        assert kind in kinds and registry[kind].run(ctx) == {"ran": True}
        (path, out, kw), = calls
        assert path == tmp_path / "campaign.toml" and out == tmp_path / "out"
        assert kw == {"progress": None, "cancel": None, "axes": ["lateral"]}


def test_params_are_checked_against_the_kinds_model_when_the_job_is_posted(service):
    """Each built-in kind types its parameters (flightid.jobs.params): a value of the wrong type
    is refused at once with 422, one problem per bad value, each naming its field."""
    campaign = upload_campaign(service.client)
    body = assert_problem(post_job(service.client, kind="identify", campaign_id=campaign["id"],
                                   params={"axes": ["pitch"], "test_points": "TP3"}), 422, "bad_param")
    assert {q["field"] for q in body["problems"]} == {"params.axes[0]", "params.test_points"}, body
    body = assert_problem(post_job(service.client, kind="stitch", campaign_id=campaign["id"]), 422,
                          "invalid_point_model_ids")
    assert body["field"] == "params.point_model_ids"
    body = assert_problem(post_job(service.client, kind="pipeline", campaign_id=campaign["id"],
                                   params={"only_approved": "all"}), 422, "invalid_point_model_ids")
    assert body["field"] == "params.only_approved"
    assert service.client.get("/api/jobs").json() == []


def test_claim_is_atomic_under_concurrent_workers(service):
    factory = service.app.state.flightid.factory
    service.app.state.flightid.settings.max_active_jobs_per_client = 0  # 40 queued jobs of one client
    for i in range(40):
        post_job(service.client, kind="count", params={"n": i})
    claimed: list[int] = []

    def grab(name: str) -> None:
        while (c := queue.claim(factory, name)) is not None:
            claimed.append(c[0])
    threads = [threading.Thread(target=grab, args=(f"w{i}",)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    print(f"{len(claimed)} claims for 40 jobs, {len(set(claimed))} distinct")
    assert sorted(claimed) == list(range(1, 41))


def test_worker_death_requeues_once_then_fails_with_the_reason(service):
    factory = service.app.state.flightid.factory
    job = post_job(service.client, kind="count", params={"n": 5}).json()
    first = queue.claim(factory, "host:1")
    assert first == (job["id"], 1)
    assert queue.recover(factory) == [job["id"]]  # as at start-up after a crash
    assert service.client.get(f"/api/jobs/{job['id']}").json()["status"] == "queued"
    second = queue.claim(factory, "host:2")
    assert second == (job["id"], 2)
    assert not queue.complete(factory, job["id"], 1, {"n": "stale"})  # the dead attempt cannot write
    queue.recover(factory)
    dead = service.client.get(f"/api/jobs/{job['id']}").json()
    assert dead["status"] == "failed" and dead["error"]["code"] == "worker_died"
    assert "worker died twice" in dead["error"]["detail"]
    assert not queue.complete(factory, job["id"], 2, {"n": 5})


def test_stale_heartbeat_is_recovered(service):
    factory = service.app.state.flightid.factory
    job = post_job(service.client, kind="count").json()
    queue.claim(factory, "host:1")
    assert queue.recover(factory, stale_after_s=60) == []
    time.sleep(0.05)
    assert queue.recover(factory, stale_after_s=0.01) == [job["id"]]


def test_real_worker_process_runs_jobs(tmp_path):
    settings = Settings(data_dir=tmp_path / "data", workers=1, extra_executors=EXTRA, heartbeat_s=0.2)
    app = create_app(settings)
    with TestClient(app, headers=bearer(app.state.flightid.initial_admin_token)) as client:
        ids = [client.post("/api/jobs", json={"kind": "count", "params": {"n": i}}).json()["id"] for i in range(5)]
        slow = client.post("/api/jobs", json={"kind": "sleep", "params": {"seconds": 1.0, "steps": 5}}).json()["id"]
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            jobs = {j["id"]: j for j in client.get("/api/jobs").json()}
            if all(jobs[i]["status"] == "succeeded" for i in ids + [slow]):
                break
            time.sleep(0.1)
        assert [jobs[i]["result"] for i in ids] == [{"n": i} for i in range(5)]
        assert jobs[slow]["result"] == {"slept_s": 1.0} and jobs[slow]["attempts"] == 1
        log = client.get(f"/api/jobs/{slow}/log").text
        assert "step 5" in log and "succeeded" in log
    app.state.flightid.engine.dispose()
