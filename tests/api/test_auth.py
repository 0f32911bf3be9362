"""Accounts and roles (issue 17, item 2): who may do what, tokens and their revocation, the
reviewer taken from the credentials, the self-approval rule, ``only_approved`` limited to
accepted point models of the campaign, and the browser-session defences (CSRF token, Origin,
JSON bodies only)."""

from __future__ import annotations

import pytest
from apihelpers import EXTRA, assert_problem, bearer, upload_campaign
from fastapi.testclient import TestClient
from test_point_models import results

from flightid.api.app import create_app
from flightid.api.auth.accounts import ensure_user_token
from flightid.api.settings import Settings
from flightid.cli import main as cli
from flightid.db.store import store_point_models
from flightid.errors import FlightIdError

PASSWORD = "correct horse battery"


@pytest.fixture
def campaign(service):
    return upload_campaign(service.client)


def seed(service, campaign_id: int, job_id: int | None = None) -> list[int]:
    with service.app.state.flightid.factory() as session:
        ids = [r.id for r in store_point_models(session, campaign_id, job_id, results())]
        session.commit()
    return ids


def decide(client: TestClient, pm_id: int, decision: str = "accept", **extra):
    etag = client.get(f"/api/point-models/{pm_id}").headers["etag"]
    return client.post(f"/api/point-models/{pm_id}/review", json={"decision": decision, **extra},
                       headers={"If-Match": etag})


def browser(service, name: str, role: str, origin: str = "http://testserver") -> TestClient:
    """A TestClient signed in like the dashboard: session cookie, then Origin and CSRF header."""
    ensure_user_token(service.app.state.flightid.factory, name, role, PASSWORD)
    c = TestClient(service.app)
    r = c.post("/api/auth/login", json={"name": name, "password": PASSWORD})
    assert r.status_code == 200 and r.json()["user"] == {"name": name, "role": role, "via": "session"}, r.text
    c.headers.update({"Origin": origin, "X-CSRF-Token": c.cookies["flightid_csrf"]})
    return c


def test_unauthenticated_is_401_health_and_login_are_open(service):
    anonymous = TestClient(service.app)
    for path in ("/api/campaigns", "/api/jobs", "/api/point-models", "/api/users"):
        body = assert_problem(anonymous.get(path), 401, "not_authenticated")
        assert "Bearer" in body["detail"]
    assert anonymous.get("/api/campaigns").headers["www-authenticate"] == "Bearer"
    assert_problem(anonymous.post("/api/campaigns", json={"name": "x"}), 401, "not_authenticated")
    assert_problem(anonymous.get("/api/campaigns", headers=bearer("fid_made-up")), 401, "invalid_token")
    assert_problem(anonymous.get("/api/campaigns", headers={"Authorization": "Basic YTpi"}), 401, "invalid_token")
    assert anonymous.get("/api/health").status_code == 200
    assert anonymous.get("/api/auth/me").json() == {"user": None}
    assert anonymous.get("/").status_code == 200  # the dashboard's files: its login view needs them
    assert service.count("campaign") == 0


def test_roles_matrix(service, campaign):
    pm_id = seed(service, campaign["id"])[0]
    viewer, engineer, reviewer = (service.as_user(n, r) for n, r in
                                  (("v.iewer", "viewer"), ("e.ngineer", "engineer"), ("r.eviewer", "reviewer")))
    job = {"kind": "count", "params": {"n": 1}}
    for c in (viewer, engineer, reviewer, service.client):  # everybody reads
        assert c.get(f"/api/campaigns/{campaign['id']}").status_code == 200
        assert c.get(f"/api/point-models/{pm_id}/reviews").status_code == 200
    assert_problem(viewer.post("/api/jobs", json=job), 403, "forbidden")
    assert_problem(viewer.post("/api/campaigns", json={"name": "nope"}), 403, "forbidden")
    assert_problem(viewer.delete(f"/api/records/{campaign['id']}"), 403, "forbidden")
    assert_problem(decide(viewer, pm_id), 403, "forbidden")
    assert engineer.post("/api/jobs", json=job).status_code == 202
    assert engineer.post("/api/campaigns", json={"name": "by the engineer"}).status_code == 201
    body = assert_problem(decide(engineer, pm_id), 403, "forbidden")
    assert "reviewer role" in body["detail"]
    assert_problem(reviewer.get("/api/users"), 403, "forbidden")
    assert_problem(reviewer.post("/api/users", json={"name": "x", "role": "admin"}), 403, "forbidden")
    assert decide(reviewer, pm_id).status_code == 200
    assert service.client.get("/api/jobs").json()[0]["created_by"] == "e.ngineer"
    names = {u["name"]: u["role"] for u in service.client.get("/api/users").json()}
    assert names == {"admin": "admin", "v.iewer": "viewer", "e.ngineer": "engineer", "r.eviewer": "reviewer"}
    assert service.count("review") == 1


def test_tokens_are_shown_once_stored_hashed_and_revocable(service):
    admin = service.client
    assert admin.post("/api/users", json={"name": "ci bot", "role": "engineer"}).status_code == 201
    out = admin.post("/api/users/ci bot/tokens", json={"label": "nightly"}).json()
    token = out["token"]
    assert token.startswith("fid_") and len(token) > 40 and out["label"] == "nightly"
    from sqlalchemy import text
    with service.app.state.flightid.engine.connect() as conn:
        stored = conn.execute(text("SELECT token_sha256 FROM api_token WHERE id = :i"), {"i": out["id"]}).scalar_one()
    assert token not in stored and len(stored) == 64  # the hash only
    bot = TestClient(service.app, headers=bearer(token))
    assert bot.post("/api/jobs", json={"kind": "count", "params": {"n": 2}}).status_code == 202
    assert [u["n_tokens"] for u in admin.get("/api/users").json() if u["name"] == "ci bot"] == [1]
    assert admin.delete(f"/api/users/ci bot/tokens/{out['id']}").status_code == 204
    assert_problem(bot.get("/api/jobs"), 401, "invalid_token")
    assert_problem(admin.delete("/api/users/ci bot/tokens/999"), 404, "not_found")
    # revoking the user ends every token and session it has
    second = admin.post("/api/users/ci bot/tokens", json={}).json()["token"]
    assert TestClient(service.app, headers=bearer(second)).get("/api/jobs").status_code == 200
    assert admin.delete("/api/users/ci bot").status_code == 204
    assert_problem(TestClient(service.app, headers=bearer(second)).get("/api/jobs"), 401, "invalid_token")
    assert_problem(admin.post("/api/users", json={"name": "ci bot", "role": "viewer"}), 409, "user_exists")
    # the name rule is in the schema (so the OpenAPI says it): a 422 naming the field
    bad = assert_problem(admin.post("/api/users", json={"name": "../x", "role": "viewer"}), 422, "invalid_request")
    assert bad["field"] == "body.name"
    assert_problem(admin.post("/api/users", json={"name": "short", "role": "viewer", "password": "1234"}),
                   422, "invalid_request")


def test_the_reviewer_is_the_authenticated_user_never_the_body(service, campaign):
    pm_id = seed(service, campaign["id"])[0]
    doe = service.as_user("j.doe")
    body = assert_problem(decide(doe, pm_id, reviewer="mallory"), 422, "invalid_request")
    assert body["field"] == "body.reviewer"
    r = decide(doe, pm_id, note="fine")
    assert r.status_code == 200 and r.json()["review"]["reviewer"] == "j.doe"
    trail = service.client.get(f"/api/point-models/{pm_id}/reviews").json()
    assert [(t["decision"], t["reviewer"], t["note"]) for t in trail] == [("accept", "j.doe", "fine")]


def test_a_reviewer_may_not_decide_on_models_of_their_own_job_unless_allowed(service, campaign):
    doe = service.as_user("j.doe")
    job = doe.post("/api/jobs", json={"kind": "count", "campaign_id": campaign["id"], "params": {"n": 3}}).json()
    assert job["created_by"] == "j.doe"
    own, other = seed(service, campaign["id"], job_id=job["id"])
    body = assert_problem(decide(doe, own), 403, "self_approval")
    assert f"job {job['id']}" in body["detail"]
    assert_problem(decide(doe, other, "reject"), 403, "self_approval")
    assert decide(service.as_user("a.smith"), own).status_code == 200  # another reviewer may
    assert decide(service.client, other).status_code == 200  # the admin too: the admin did not start it
    service.app.state.flightid.settings.allow_self_approval = True  # the admin's setting
    assert decide(doe, own, "reject").status_code == 200
    trail = service.client.get(f"/api/point-models/{own}/reviews").json()
    assert [(t["decision"], t["reviewer"]) for t in trail] == [("accept", "a.smith"), ("reject", "j.doe")]


def test_only_approved_takes_ids_of_accepted_point_models_of_the_campaign(service, campaign):
    ids = seed(service, campaign["id"])
    assert decide(service.as_user("j.doe"), ids[0]).status_code == 200
    made_up = service.client.get(f"/api/point-models/{ids[0]}", params={"include": ["data"]}).json()["data"]
    made_up["source"] = {"reviewer": "nobody", "model_id": 1}
    n_jobs = service.count("job")

    def job(kind: str, params: dict, campaign_id: int | None = campaign["id"]):
        return service.client.post("/api/jobs", json={"kind": kind, "campaign_id": campaign_id, "params": params})

    for kind in ("pipeline", "validate_stitched"):
        body = assert_problem(job(kind, {"only_approved": [made_up]}), 422, "invalid_point_model_ids")
        assert body["field"] == "params.only_approved" and "ids of accepted point models" in body["detail"]
    assert_problem(job("pipeline", {"only_approved": [True]}), 422, "invalid_point_model_ids")
    assert_problem(job("pipeline", {"only_approved": [2**70]}), 422, "invalid_point_model_ids")
    assert_problem(job("pipeline", {"only_approved": [ids[0], ids[0]]}), 422, "invalid_point_model_ids")
    body = assert_problem(job("pipeline", {"only_approved": [ids[0], ids[1]]}), 422, "not_accepted")
    assert body["point_model_id"] == ids[1] and f"point model {ids[1]} is provisional" in body["detail"]
    body = assert_problem(job("pipeline", {"only_approved": [999]}), 422, "unknown_point_model")
    assert body["point_model_id"] == 999
    empty = service.client.post("/api/campaigns", json={"name": "another"}).json()
    body = assert_problem(job("pipeline", {"only_approved": [ids[0]]}, empty["id"]), 422, "unknown_point_model")
    assert f"campaign {empty['id']}" in body["detail"]
    assert_problem(job("stitch", {"point_model_ids": [ids[1]]}), 422, "not_accepted")
    assert service.count("job") == n_jobs  # nothing queued
    accepted = job("pipeline", {"only_approved": [ids[0]]})
    assert accepted.status_code == 202, accepted.text


def test_the_job_stitches_the_stored_rows_with_their_reviewer(service, campaign):
    """What the executor hands to the pipeline for ``only_approved``: the database rows with the
    authenticated reviewer and time as their source; refused once one is no longer accepted."""
    from flightid.jobs.executors import JobContext, with_approved

    ids = seed(service, campaign["id"])
    assert decide(service.as_user("j.doe"), ids[0]).status_code == 200
    state = service.app.state.flightid
    ctx = JobContext(job_id=0, kind="pipeline", params={"only_approved": [ids[0]], "axes": ["longitudinal"]},
                     campaign_id=campaign["id"], input_files={}, work_dir=service.data_dir, store=state.store,
                     factory=state.factory, progress=lambda *_: None, cancel=lambda: False, log=lambda _: None)
    params = with_approved(ctx)
    (pm,) = params["only_approved"]
    assert params["axes"] == ["longitudinal"] and pm["point_model_id"] == ids[0]
    assert pm["source"]["reviewer"] == "j.doe" and pm["source"]["approved_at"]
    assert pm["parameters"]["Mq"]["value"] == -1.2
    # what the pipeline returns for them is not stored again as new provisional versions
    from flightid.db import models
    from flightid.jobs.executors import persist_pipeline
    with state.factory() as session:
        job = models.Job(kind="pipeline", params={"only_approved": [ids[0]]}, campaign_id=campaign["id"],
                         input_hashes={}, cache_key="k", software_version="t")
        session.add(job)
        session.flush()
        summary = persist_pipeline(session, job, {"point_models": [pm]})
        session.commit()
    assert summary["point_model_ids"] == [] and summary["only_approved"] == [ids[0]]
    assert service.count("point_model") == len(ids)
    assert decide(service.as_user("a.smith"), ids[0], "reject").status_code == 200
    with pytest.raises(FlightIdError, match="no longer"):
        with_approved(ctx)


def test_json_endpoints_refuse_text_plain(service):
    """A cross-origin ``fetch`` with ``text/plain`` needs no CORS preflight: JSON endpoints must
    not take it (415), with a token or with a signed-in browser session."""
    body = '{"name": "from another origin"}'
    for c in (service.client, browser(service, "b.rowser", "engineer")):
        r = c.post("/api/campaigns", content=body, headers={"Content-Type": "text/plain"})
        assert_problem(r, 415, "unsupported_media_type")
        r = c.post("/api/jobs", content='{"kind": "count"}', headers={"Content-Type": "application/x-www-form-urlencoded"})
        assert_problem(r, 415, "unsupported_media_type")
        assert_problem(c.post("/api/jobs", content='{"kind": "count"}', headers={"Content-Type": ""}),
                       415, "unsupported_media_type")
    assert service.count("campaign") == 0 and service.count("job") == 0


def test_browser_session_cookies_and_csrf(service, campaign):
    pm_id = seed(service, campaign["id"])[0]
    c = browser(service, "t.pilot", "reviewer")
    cookies = c.post("/api/auth/login", json={"name": "t.pilot", "password": PASSWORD}).headers.get_list("set-cookie")
    session_cookie = next(x for x in cookies if x.startswith("flightid_session="))
    csrf_cookie = next(x for x in cookies if x.startswith("flightid_csrf="))
    assert "HttpOnly" in session_cookie and "samesite=strict" in session_cookie.lower()
    assert "HttpOnly" not in csrf_cookie and "samesite=strict" in csrf_cookie.lower()  # the page reads it
    assert "Secure" not in session_cookie  # plain http here; over https see below
    c.headers["X-CSRF-Token"] = c.cookies["flightid_csrf"]  # the second login's token
    assert c.get("/api/auth/me").json()["user"]["name"] == "t.pilot"
    etag = c.get(f"/api/point-models/{pm_id}").headers["etag"]
    url, accept = f"/api/point-models/{pm_id}/review", {"decision": "accept"}
    assert_problem(c.post(url, json=accept, headers={"If-Match": etag, "X-CSRF-Token": ""}), 403, "csrf_failed")
    assert_problem(c.post(url, json=accept, headers={"If-Match": etag, "X-CSRF-Token": "guess"}), 403, "csrf_failed")
    assert_problem(c.post(url, json=accept, headers={"If-Match": etag, "Origin": "http://127.0.0.1:9"}),
                   403, "cross_origin")
    assert_problem(c.post(url, json=accept, headers={"If-Match": etag, "Origin": "null"}), 403, "cross_origin")
    plain = TestClient(service.app, cookies=c.cookies)  # neither Origin nor Referer
    assert_problem(plain.post(url, json=accept, headers={"If-Match": etag}), 403, "origin_missing")
    referer = TestClient(service.app, cookies=c.cookies, headers={"Referer": "http://testserver/#/review",
                                                                  "X-CSRF-Token": c.cookies["flightid_csrf"]})
    assert service.count("review") == 0
    r = referer.post(url, json=accept, headers={"If-Match": etag})
    assert r.status_code == 200 and r.json()["review"]["reviewer"] == "t.pilot"
    assert c.post("/api/auth/logout").status_code == 204
    assert_problem(c.get("/api/campaigns"), 401, "not_authenticated")
    assert c.get("/api/auth/me").json() == {"user": None}


def test_login_refusals_the_first_admin_token_and_https_cookies(service):
    ensure_user_token(service.app.state.flightid.factory, "t.pilot", "reviewer", PASSWORD)
    anonymous = TestClient(service.app)
    for creds in ({"name": "t.pilot", "password": "wrong password"}, {"name": "nobody", "password": PASSWORD},
                  {"name": "admin", "password": PASSWORD}, {"token": "fid_nope"}):
        assert_problem(anonymous.post("/api/auth/login", json=creds), 401, "invalid_credentials")
    assert_problem(anonymous.post("/api/auth/login", json={"name": "t.pilot"}), 422, "invalid_request")
    assert_problem(anonymous.post("/api/auth/login", json={"name": "t.pilot", "password": PASSWORD},
                                  headers={"Origin": "http://evil.example"}), 403, "cross_origin")
    tls = TestClient(service.app, base_url="https://testserver")
    r = tls.post("/api/auth/login", json={"token": service.app.state.flightid.initial_admin_token})
    assert r.json()["user"] == {"name": "admin", "role": "admin", "via": "session"}
    assert all("Secure" in x for x in r.headers.get_list("set-cookie"))


def test_no_auth_is_loopback_only(tmp_path):
    with pytest.raises(FlightIdError, match="loopback"):
        create_app(Settings(data_dir=tmp_path / "a", workers=0, no_auth=True, host="0.0.0.0"))
    assert cli(["serve", "--no-auth", "--host", "0.0.0.0", "--data-dir", str(tmp_path / "b")]) == 2
    app = create_app(Settings(data_dir=tmp_path / "c", workers=0, no_auth=True, extra_executors=EXTRA))
    assert app.state.flightid.initial_admin_token is None
    local = TestClient(app, client=("127.0.0.1", 5000))
    assert local.get("/api/auth/me").json()["user"] == {"name": "local", "role": "admin", "via": "none"}
    assert local.post("/api/jobs", json={"kind": "count"}).status_code == 202
    assert_problem(TestClient(app, client=("192.0.2.7", 5000)).get("/api/jobs"), 403, "not_loopback")
    app.state.flightid.engine.dispose()
    from flightid.cli.serve import banner
    assert "NO AUTHENTICATION" in banner(True, None) and "fid_x" in banner(False, "fid_x")


def test_first_start_creates_the_admin_once_and_cli_manages_users(tmp_path, capsys, monkeypatch):
    import io

    data = tmp_path / "data"
    first = create_app(Settings(data_dir=data, workers=0))
    token = first.state.flightid.initial_admin_token
    first.state.flightid.engine.dispose()
    again = create_app(Settings(data_dir=data, workers=0))
    assert token and again.state.flightid.initial_admin_token is None  # shown once, on the new directory

    assert cli(["users", "--data-dir", str(data), "add", "bot", "--role", "viewer", "--no-password", "--token"]) == 0
    bot_token = capsys.readouterr().out.split("API token (shown once): ")[1].strip()
    assert cli(["users", "--data-dir", str(data), "add", "bot", "--role", "viewer", "--no-password"]) == 2
    assert "user_exists" in capsys.readouterr().err
    monkeypatch.setattr("sys.stdin", io.StringIO("short\n"))
    assert cli(["users", "--data-dir", str(data), "add", "eve", "--role", "viewer", "--password-stdin"]) == 2
    assert "weak_password" in capsys.readouterr().err
    monkeypatch.setattr("sys.stdin", io.StringIO(PASSWORD + "\n"))
    assert cli(["users", "--data-dir", str(data), "add", "eve", "--role", "reviewer", "--password-stdin"]) == 0
    login = TestClient(again).post("/api/auth/login", json={"name": "eve", "password": PASSWORD})
    assert login.json()["user"] == {"name": "eve", "role": "reviewer", "via": "session"}
    assert cli(["users", "--data-dir", str(data), "list"]) == 0
    listing = capsys.readouterr().out
    assert "admin" in listing and "bot" in listing and "viewer" in listing
    c = TestClient(again, headers=bearer(bot_token))
    assert c.get("/api/campaigns").status_code == 200
    assert_problem(c.post("/api/campaigns", json={"name": "x"}), 403, "forbidden")
    assert cli(["users", "--data-dir", str(data), "revoke", "bot"]) == 0
    assert_problem(c.get("/api/campaigns"), 401, "invalid_token")
    assert TestClient(again, headers=bearer(token)).get("/api/campaigns").status_code == 200
    assert cli(["users", "--data-dir", str(data), "revoke", "nobody"]) == 2
    again.state.flightid.engine.dispose()
