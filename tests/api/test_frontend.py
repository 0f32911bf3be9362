"""The dashboard's static files: frontend/ at /, the vendored bundles under /vendor (no CDN), the
offline /docs page, the favicon; the API keeps priority over the mount; a clear page while no
dashboard exists."""

from __future__ import annotations

from apihelpers import assert_problem, bearer
from fastapi.testclient import TestClient

from flightid.api.app import create_app
from flightid.api.settings import REPO_FRONTEND, Settings


def client_for(tmp_path, frontend_dir):
    app = create_app(Settings(data_dir=tmp_path / "data", workers=0, frontend_dir=frontend_dir))
    return app, TestClient(app, headers=bearer(app.state.flightid.initial_admin_token))


def test_default_frontend_dir_is_the_repository_folder():
    assert REPO_FRONTEND.name == "frontend" and (REPO_FRONTEND.parent / "backend" / "flightid").is_dir()
    assert Settings().frontend_dir == REPO_FRONTEND


def test_serves_index_assets_plotly_and_favicon(tmp_path):
    fe = tmp_path / "fe"
    (fe / "js").mkdir(parents=True)
    (fe / "index.html").write_text("<!doctype html><title>flightid dashboard</title>")
    (fe / "js" / "app.js").write_text("console.log('hi')")
    app, client = client_for(tmp_path, fe)
    with client:
        r = client.get("/")
        assert r.status_code == 200 and "flightid dashboard" in r.text and r.headers["content-type"].startswith("text/html")
        assert client.get("/js/app.js").text == "console.log('hi')"
        ico = client.get("/favicon.ico")
        assert ico.status_code == 200 and ico.content.startswith(b"\x89PNG") and ico.headers["content-type"] == "image/png"
        # the API wins over the mount, and unknown paths are problem documents
        assert client.get("/api/health").json()["status"] == "ok"
        docs = client.get("/docs")
        assert docs.status_code == 200 and "/vendor/swagger-ui/swagger-ui-bundle.js" in docs.text
        assert "<script>" not in docs.text and "//cdn" not in docs.text  # no inline script, no CDN
        assert client.get("/redoc").status_code == 404  # ReDoc would load from a CDN
        assert_problem(client.get("/nope.html"), 404, "not_found")
        assert_problem(client.get("/api/nope"), 404, "not_found")
    app.state.flightid.engine.dispose()


def test_without_a_frontend_the_root_says_so_and_picks_it_up_later(tmp_path):
    fe = tmp_path / "absent"
    app, client = client_for(tmp_path, fe)
    with client:
        r = client.get("/")
        assert r.status_code == 200 and "dashboard is not installed" in r.text and str(fe.resolve()) in r.text
        assert "/docs" in r.text
        assert client.get("/favicon.ico").status_code == 200
        assert_problem(client.get("/app.js"), 404, "not_found")
        fe.mkdir()
        (fe / "index.html").write_text("<p>now here</p>")
        assert "now here" in client.get("/").text
    app.state.flightid.engine.dispose()


def test_repository_dashboard_serves_the_vendored_bundles(tmp_path):
    app, client = client_for(tmp_path, REPO_FRONTEND)
    with client:
        index = client.get("/").text
        for url in ("/vendor/plotly/plotly-cartesian-4.1.1.min.js", "/vendor/plotly/plotly-cartesian-4.1.1.css",
                    "/vendor/swagger-ui/swagger-ui-bundle.js", "/vendor/swagger-ui/swagger-ui.css", "/js/docs.js"):
            r = client.get(url)
            assert r.status_code == 200 and len(r.content) > 40, url
        assert "/vendor/plotly/plotly-cartesian-4.1.1.min.js" in index
    app.state.flightid.engine.dispose()
