"""The hostile-input corpus (issue 17): every input of ``hostile/corpus.py`` gets a named 4xx
problem document (its ``code``) within 5 s, no answer names a server path, and the service is
healthy after each.

Below the corpus: the limits that need their own set-up (rate limit, active jobs per client, a
lying or slow client on a real socket) and the security headers."""

from __future__ import annotations

import socket
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from apihelpers import EXTRA, MAX_UPLOAD, LiveServer, assert_problem, bearer, upload_campaign
from fastapi.testclient import TestClient
from hostile.corpus import Case, cases, setup_keys

from flightid.api.app import create_app
from flightid.api.settings import Settings

CASE_SECONDS = 5.0
CASES = cases()


def params() -> list:
    return [pytest.param(c, id=c.id) for c in CASES]


@pytest.fixture(scope="module")
def hostile(tmp_path_factory) -> Iterator[tuple[TestClient, dict[str, int], Path]]:
    """One service for the whole corpus (workers = 0, no rate limit: the corpus is about what
    each input gets), with a campaign, a record, a point model and a stitched model in it."""
    from flightid.db import models

    data_dir = tmp_path_factory.mktemp("hostile") / "data"
    settings = Settings(data_dir=data_dir, workers=0, extra_executors=EXTRA, max_upload_bytes=MAX_UPLOAD,
                        rate_limit_per_s=0, max_active_jobs_per_client=0)
    app = create_app(settings)
    with TestClient(app, raise_server_exceptions=False,
                    headers=bearer(app.state.flightid.initial_admin_token)) as client:
        campaign = upload_campaign(client)
        rid = client.get("/api/records", params={"campaign_id": campaign["id"]}).json()[0]["id"]
        with app.state.flightid.factory() as session:
            pm = models.PointModel(campaign_id=campaign["id"], test_point="TP3", loading="heavy", axis="pitch",
                                   version=1, data={"parameters": {}, "kias": 300}, status="provisional", etag='"e1"')
            sm = models.StitchedModel(campaign_id=campaign["id"], data={"tables": {"derivatives": {
                "Mq": {"unit": "1/s", "curve": [-1.0, -1.2]}}, "kias": [250, 300]}}, point_model_ids=[])
            session.add_all([pm, sm])
            session.commit()
            ctx = {"cid": campaign["id"], "rid": rid, "pm": pm.id, "sm": sm.id}
        setup_keys(client)
        yield client, ctx, data_dir
    app.state.flightid.engine.dispose()


def test_corpus_is_big_enough():
    ids = [c.id for c in CASES]
    assert len(ids) == len(set(ids)), "case ids must be unique"
    kinds = {i.split("-", 1)[0] for i in ids}
    print(len(ids), "cases;", {k: sum(i.startswith(k + "-") for i in ids) for k in sorted(kinds)})
    assert len(ids) >= 150
    assert kinds >= {"file", "filename", "form", "archive", "manifest", "json", "id", "query", "header"}


@pytest.mark.parametrize("case", params())
def test_hostile_input_gets_a_named_4xx(hostile, case: Case):
    client, ctx, data_dir = hostile
    method, path, kwargs = case.request(ctx)
    t0 = time.perf_counter()
    r = client.request(method, path, **kwargs)
    elapsed = time.perf_counter() - t0
    print(case.id, f"{elapsed:.2f} s ->", r.status_code, r.text[:300])
    body = assert_problem(r, case.status, case.code)
    assert elapsed < CASE_SECONDS, f"{case.id} took {elapsed:.1f} s"
    for root in {str(data_dir), str(data_dir.resolve()), str(data_dir.parent)}:
        assert root not in r.text, f"the answer names a server path: {body}"
    assert client.get("/api/health").status_code == 200


# --- limits with their own set-up ----------------------------------------------------------------

def service(tmp_path: Path, **settings) -> TestClient:
    app = create_app(Settings(data_dir=tmp_path / "data", workers=0, extra_executors=EXTRA, **settings))
    return TestClient(app, headers=bearer(app.state.flightid.initial_admin_token))


def test_rate_limit_answers_429_with_retry_after(tmp_path):
    with service(tmp_path, rate_limit_per_s=0.5, rate_limit_burst=3) as client:
        answers = [client.get("/api/campaigns") for _ in range(4)]
        assert [r.status_code for r in answers] == [200, 200, 200, 429]
        body = assert_problem(answers[-1], 429, "rate_limited")
        assert int(answers[-1].headers["retry-after"]) == 2, body  # half a token back at 0.5 / s
        assert client.get("/api/health").status_code == 200  # monitors are never limited


def test_rate_limit_is_per_signed_in_user(tmp_path):
    """The credentials are checked before the rate limit: one user's burst does not block another
    user at the same address."""
    from flightid.api.auth.accounts import ensure_user_token

    with service(tmp_path, rate_limit_per_s=0.5, rate_limit_burst=3) as client:
        other = bearer(ensure_user_token(client.app.state.flightid.factory, "o.ther", "viewer"))
        assert [client.get("/api/campaigns").status_code for _ in range(4)] == [200, 200, 200, 429]
        assert client.get("/api/campaigns", headers=other).status_code == 200


def test_active_jobs_per_client_are_limited(tmp_path):
    with service(tmp_path, max_active_jobs_per_client=2) as client:
        for n in (1, 2):
            assert client.post("/api/jobs", json={"kind": "count", "params": {"n": n}}).status_code == 202
        again = client.post("/api/jobs", json={"kind": "count", "params": {"n": 1}})
        assert again.status_code == 429 and int(again.headers["retry-after"]) >= 1, again.text
        r = client.post("/api/jobs", json={"kind": "count", "params": {"n": 3}})
        assert_problem(r, 429, "too_many_jobs")
        assert int(r.headers["retry-after"]) >= 1
        from flightid.api.app import run_queued
        assert run_queued(client.app) == 2  # the queue drains: the client may queue again
        assert client.post("/api/jobs", json={"kind": "count", "params": {"n": 3}}).status_code == 202


def test_idempotency_key_replays_the_same_body_and_refuses_another(tmp_path):
    with service(tmp_path) as client:
        key = {"Idempotency-Key": "k-1"}
        a = client.post("/api/jobs", json={"kind": "count", "params": {"n": 1}}, headers=key)
        b = client.post("/api/jobs", json={"params": {"n": 1}, "kind": "count"}, headers=key)  # same content
        assert a.status_code == b.status_code == 202 and b.headers["idempotent-replayed"] == "true"
        assert a.json()["id"] == b.json()["id"]
        c = client.post("/api/jobs", json={"kind": "count", "params": {"n": 2}}, headers=key)
        assert_problem(c, 422, "idempotency_mismatch")


def _raw(port: int, request: bytes, timeout_s: float) -> tuple[bytes, float]:
    """Send ``request`` as is on a fresh connection; the answer (until the server closes or
    ``timeout_s``) and how long it took."""
    t0 = time.perf_counter()
    with socket.create_connection(("127.0.0.1", port), timeout=timeout_s) as s:
        s.sendall(request)
        answer = b""
        try:
            while chunk := s.recv(65536):
                answer += chunk
                if b"\r\n\r\n" in answer and b'"code"' in answer:
                    break
        except TimeoutError:
            pass
    return answer, time.perf_counter() - t0


RECEIVE_TIMEOUT_S = 3.0


@pytest.fixture(scope="module")
def live_short(tmp_path_factory) -> Iterator[LiveServer]:
    settings = Settings(data_dir=tmp_path_factory.mktemp("hostile-live") / "data", workers=0,
                        receive_timeout_s=RECEIVE_TIMEOUT_S, max_upload_bytes=MAX_UPLOAD)
    with LiveServer(settings) as server:
        server.auth_line = f"Authorization: {server.headers['Authorization']}\r\n".encode()
        yield server


def test_lying_content_length_times_out_without_holding_the_server(live_short):
    import threading

    import httpx
    got: dict = {}

    def liar() -> None:
        got["answer"], got["s"] = _raw(live_short.port, b"POST /api/campaigns HTTP/1.1\r\nHost: x\r\n" + live_short.auth_line +
                                       b"Content-Type: application/json\r\nContent-Length: 1000\r\n\r\n{\"name\":", 10)
    t = threading.Thread(target=liar)
    t.start()
    time.sleep(0.2)
    assert httpx.get(f"{live_short.base}/api/health", timeout=5).status_code == 200
    assert t.is_alive(), "the lying client was answered before the server served anyone else"
    t.join(15)
    print(got["answer"][:400], f"{got['s']:.2f} s")
    assert got["answer"].startswith(b"HTTP/1.1 408") and b'"code":"request_timeout"' in got["answer"]
    assert RECEIVE_TIMEOUT_S <= got["s"] < RECEIVE_TIMEOUT_S + 2.0


def test_huge_content_length_is_refused_before_reading(live_short):
    answer, seconds = _raw(live_short.port, b"POST /api/records HTTP/1.1\r\nHost: x\r\n" + live_short.auth_line + b"Content-Type: "
                           b"multipart/form-data; boundary=b\r\nContent-Length: 1000000000000\r\n\r\n", 5)
    assert answer.startswith(b"HTTP/1.1 413") and b'"code":"file_too_large"' in answer and seconds < 1.0, answer


def test_chunked_body_over_the_json_limit_is_stopped_while_streaming(live_short):
    import httpx

    def chunks() -> Iterator[bytes]:
        yield b'{"name": "'
        for _ in range(40):
            yield b"a" * 65536
        yield b'"}'
    r = httpx.post(f"{live_short.base}/api/campaigns", content=chunks(),
                   headers={"Content-Type": "application/json", **live_short.headers}, timeout=10)
    assert_problem(r, 413, "body_too_large")


# --- security headers -----------------------------------------------------------------------

def test_every_response_carries_the_security_headers(tmp_path):
    with service(tmp_path, max_json_bytes=100) as client:
        answers = {"api": client.get("/api/health"), "problem": client.get("/api/campaigns/999"),
                   "too_large": client.post("/api/campaigns", json={"name": "x" * 200}),
                   "dashboard": client.get("/"), "script": client.get("/js/app.js"),
                   "plotly": client.get("/vendor/plotly.min.js"), "openapi": client.get("/openapi.json")}
    for name, r in answers.items():
        csp = r.headers.get("content-security-policy", "")
        assert "default-src 'self'" in csp and "frame-ancestors 'none'" in csp, (name, r.headers)
        script_src = next(d for d in csp.split(";") if d.strip().startswith("script-src"))
        assert script_src.split() == ["script-src", "'self'"], (name, csp)  # no inline, no foreign script
        assert r.headers["x-content-type-options"] == "nosniff", name
        assert r.headers["x-frame-options"] == "DENY", name
        assert r.headers["referrer-policy"] == "no-referrer", name
    assert answers["too_large"].status_code == 413


def test_the_dashboard_needs_no_inline_script():
    """What the CSP forbids, the dashboard does not do: every script has a ``src`` on this
    origin, no ``on...=`` handler attributes, no ``javascript:`` URLs."""
    import re
    html = (Path(__file__).resolve().parents[2] / "frontend" / "index.html").read_text()
    scripts = re.findall(r"<script([^>]*)>(.*?)</script>", html, re.DOTALL)
    assert scripts and all('src="/' in attrs and not body.strip() for attrs, body in scripts), scripts
    assert not re.search(r"\son[a-z]+\s*=", html) and "javascript:" not in html
    js = "".join(p.read_text() for p in (Path(__file__).resolve().parents[2] / "frontend" / "js").rglob("*.js"))
    assert "eval(" not in js and "new Function" not in js and "javascript:" not in js
