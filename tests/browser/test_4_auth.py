"""Accounts in the dashboard (issue 17): a reviewer signs in through the login view and accepts a
point model, and the audit trail shows the signed-in name; a viewer sees no decision buttons and
the API refuses the viewer's accept (403); a form posted to the service from a page on another
loopback port (same site, other origin: the session cookie goes along) is refused."""

from __future__ import annotations

import threading
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import pytest
from liveserver import PASSWORD, free_port

from flightid.api.auth.accounts import ensure_user_token
from flightid.db.store import store_point_models

pytestmark = pytest.mark.browser


def provisional_point_model(live) -> int:
    """A new version of one point model of the pipeline job (started by the admin), provisional
    whatever the earlier tests decided."""
    with live.client() as c:
        results = c.get(f"/api/jobs/{live.pipeline_job_id}/result").json()
    with live.app.state.flightid.factory() as session:
        (row,) = store_point_models(session, live.campaign_id, live.pipeline_job_id,
                                    {"point_models": results["point_models"][:1]})
        session.commit()
        return row.id


def sign_in_through_the_view(page, name: str) -> None:
    page.page.goto(f"{page.base_url}/")
    page.wait_view("login")
    page.page.fill("#login-name", name)
    page.page.fill("#login-password", PASSWORD)
    page.page.click("#login-submit")
    page.wait_view("home")
    assert page.page.locator("#user-name").text_content() == name


def test_reviewer_signs_in_and_the_audit_trail_shows_the_name(fresh_page, live):
    ensure_user_token(live.app.state.flightid.factory, "c.reviewer", "reviewer", PASSWORD)
    pm_id = provisional_point_model(live)
    page = fresh_page
    page.page.goto(f"{live.base_url}/#/campaign/{live.campaign_id}/point-model/{pm_id}")
    page.wait_view("login")  # not signed in: the login view, then back to the asked view
    page.screenshot("10-login")
    page.page.fill("#login-name", "c.reviewer")
    page.page.fill("#login-password", PASSWORD)
    page.page.click("#login-submit")
    page.wait_view("review")
    assert page.page.locator("#user-name").text_content() == "c.reviewer"
    assert page.page.locator("#user-role").text_content() == "reviewer"
    assert "c.reviewer" in page.page.locator("#review-as").text_content()
    page.page.fill("#review-note", "signed-in review")
    page.page.click("#accept")
    page.page.wait_for_selector("#pm-status .badge.accepted", timeout=20_000)
    assert "c.reviewer" in page.page.locator("#audit-table").text_content()
    with live.client() as c:
        trail = c.get(f"/api/point-models/{pm_id}/reviews").json()
    assert [(t["decision"], t["reviewer"], t["note"]) for t in trail] == [("accept", "c.reviewer", "signed-in review")]
    page.page.click("#logout")
    page.wait_view("login")
    assert page.page.locator("#user-name").count() == 0
    assert page.errors == []


def test_viewer_sees_no_decision_buttons_and_the_api_refuses(fresh_page, live):
    ensure_user_token(live.app.state.flightid.factory, "v.viewer", "viewer", PASSWORD)
    pm_id = provisional_point_model(live)
    page = fresh_page
    sign_in_through_the_view(page, "v.viewer")
    page.open(f"#/campaign/{live.campaign_id}/point-model/{pm_id}", "review")
    assert page.page.locator("#accept").count() == 0 and page.page.locator("#reject").count() == 0
    assert "only reviewers" in page.page.locator("#review-readonly").text_content()
    page.screenshot("11-review-as-viewer")
    # the API refuses the viewer's accept: with the browser session (cookie, CSRF header, Origin) ...
    req = page.page.context.request
    etag = req.get(f"{live.base_url}/api/point-models/{pm_id}").headers["etag"]
    csrf = next(c["value"] for c in page.page.context.cookies() if c["name"] == "flightid_csrf")
    r = req.post(f"{live.base_url}/api/point-models/{pm_id}/review", data={"decision": "accept"},
                 headers={"If-Match": etag, "X-CSRF-Token": csrf, "Origin": live.base_url})
    assert r.status == 403 and r.json()["code"] == "forbidden", r.text()
    with live.client("v.viewer", "viewer") as c:  # ... and with a token
        r = c.post(f"/api/point-models/{pm_id}/review", json={"decision": "accept"}, headers={"If-Match": etag})
        assert r.status_code == 403 and r.json()["code"] == "forbidden"
        assert c.get(f"/api/point-models/{pm_id}").json()["status"] == "provisional"
        assert c.get(f"/api/point-models/{pm_id}/reviews").json() == []
    assert page.errors == []


ATTACK = """<!doctype html><html><head><meta charset="utf-8"><title>another site</title></head><body>
<form id="plain" method="post" action="{api}/campaigns" enctype="text/plain">
  <input name='{{"name": "csrf-plain", "x": "' value='"}}'><button id="send-plain">send</button></form>
<form id="multi" method="post" action="{api}/campaigns/upload" enctype="multipart/form-data">
  <input name="name" value="csrf-multipart"><button id="send-multi">send</button></form>
<form id="urlenc" method="post" action="{api}/jobs">
  <input name="kind" value="count"><button id="send-urlenc">send</button></form>
</body></html>"""


@pytest.fixture
def other_origin(live) -> Iterator[str]:
    """A page served from another port of 127.0.0.1 with forms aimed at the service."""
    page = ATTACK.format(api=f"{live.base_url}/api").encode()

    class Handler(BaseHTTPRequestHandler):
        def do_GET(self) -> None:  # noqa: N802 - http.server's name
            self.send_response(200)
            self.send_header("Content-Type", "text/html; charset=utf-8")
            self.end_headers()
            self.wfile.write(page)

        def log_message(self, *args) -> None:
            pass

    port = free_port()
    server = ThreadingHTTPServer(("127.0.0.1", port), Handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{port}/"
    server.shutdown()
    thread.join(10)


def test_cross_origin_form_post_is_refused(context, live, other_origin):
    """The session's context is signed in (reviewer): its cookies are sent with the forms, as
    SameSite does not separate ports; the Origin check refuses them, nothing is created."""
    with live.client() as c:
        before = (len(c.get("/api/campaigns").json()), len(c.get("/api/jobs", params={"limit": 1000}).json()))
    page = context.new_page()
    try:
        codes = {}
        for form in ("plain", "multi", "urlenc"):
            page.goto(other_origin)
            with page.expect_response(lambda r: r.url.startswith(live.base_url)) as answer:
                page.click(f"#send-{form}")
            r = answer.value
            assert r.request.headers.get("origin") == other_origin.rstrip("/")
            codes[form] = (r.status, r.json()["code"])
        # a script of that page: fetch with text/plain and no preflight (no-cors), cookies included
        page.goto(other_origin)
        page.evaluate("""url => fetch(url, {method: 'POST', mode: 'no-cors', credentials: 'include',
                                            headers: {'Content-Type': 'text/plain'},
                                            body: JSON.stringify({name: 'csrf-fetch'})}).catch(() => null)""",
                      f"{live.base_url}/api/campaigns")
    finally:
        page.close()
    assert codes == {f: (403, "cross_origin") for f in ("plain", "multi", "urlenc")}, codes
    with live.client() as c:
        after = (len(c.get("/api/campaigns").json()), len(c.get("/api/jobs", params={"limit": 1000}).json()))
        assert after == before
        assert not [x for x in c.get("/api/campaigns").json() if x["name"].startswith("csrf")]
