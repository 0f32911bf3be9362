"""The dashboard's static files: ``frontend/`` at ``/`` (``index.html`` for ``/``), including the
third-party bundles vendored under ``frontend/vendor/`` (Plotly.js, Swagger UI; listed with their
published npm integrity in ``frontend/vendor/manifest.json``: never a CDN, the dashboard and
``/docs`` work offline), the OpenAPI page at ``/docs`` and a favicon (Chromium logs a console error
for a missing one).

Mounted after the API routers, so ``/api/...`` and ``/docs`` always win over a file of the same
name. Without a ``frontend/`` folder, ``/`` answers with a page that says where it was looked for.
"""

from __future__ import annotations

import struct
import zlib
from functools import lru_cache
from pathlib import Path

from fastapi import FastAPI
from fastapi.responses import FileResponse, HTMLResponse, Response
from fastapi.staticfiles import StaticFiles
from starlette.types import Receive, Scope, Send

from flightid.api.problems import allowed_methods, problem

CACHE_STATIC = "public, max-age=86400"
FAVICON_NAMES = ("favicon.ico", "favicon.svg", "favicon.png")


DOCS_PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>flightid API</title>
<link rel="icon" href="/favicon.ico">
<link rel="stylesheet" href="/vendor/swagger-ui/swagger-ui.css">
</head><body><div id="swagger-ui"></div>
<script src="/vendor/swagger-ui/swagger-ui-bundle.js"></script>
<script src="/js/docs.js"></script>
</body></html>"""
"""Swagger UI from the vendored bundle; its start-up call lives in ``frontend/js/docs.js`` because
a Content-Security-Policy without ``'unsafe-inline'`` refuses inline scripts (FastAPI's own
``get_swagger_ui_html`` writes one, and loads the bundle from a CDN)."""


@lru_cache(maxsize=1)
def default_favicon_png() -> bytes:
    """A 16 x 16 PNG (a dark-blue square with a light diagonal), built once in code so the
    service needs no binary asset of its own."""
    size = 16
    rows = []
    for y in range(size):
        row = bytearray([0])  # PNG filter type 0 for the row
        for x in range(size):
            row += bytes((230, 236, 245)) if abs(x - (size - 1 - y)) <= 1 else bytes((20, 50, 110))
        rows.append(bytes(row))

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", size, size, 8, 2, 0, 0, 0)  # 8-bit RGB
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(b"".join(rows)))
            + chunk(b"IEND", b""))


def _missing_page(frontend_dir: Path) -> str:
    return ("<!doctype html><html><head><meta charset='utf-8'><title>flightid</title>"
            "<link rel='icon' href='/favicon.ico'></head><body>"
            "<h1>flightid service</h1>"
            f"<p>The dashboard is not installed: no <code>index.html</code> in <code>{frontend_dir}</code> "
            "(setting <code>FLIGHTID_FRONTEND_DIR</code>).</p>"
            "<p>The REST API runs: see <a href='/docs'>/docs</a> (OpenAPI) and "
            "<a href='/api/health'>/api/health</a>.</p></body></html>")


def install(app: FastAPI, frontend_dir: Path) -> None:
    """Add ``/docs``, ``/favicon.ico`` and the ``/`` mount to ``app`` (call last; the app is
    created with ``docs_url=None``)."""
    frontend_dir = frontend_dir.resolve()

    @app.get("/docs", include_in_schema=False)
    def docs() -> HTMLResponse:
        return HTMLResponse(DOCS_PAGE)

    @app.get("/favicon.ico", include_in_schema=False)
    def favicon() -> Response:
        for name in FAVICON_NAMES:
            path = frontend_dir / name
            if path.is_file():
                media = {"ico": "image/x-icon", "svg": "image/svg+xml", "png": "image/png"}[name.rsplit(".", 1)[1]]
                return FileResponse(path, media_type=media, headers={"Cache-Control": CACHE_STATIC})
        return Response(default_favicon_png(), media_type="image/png", headers={"Cache-Control": CACHE_STATIC})

    app.mount("/", Frontend(frontend_dir), name="frontend")


class Frontend:
    """``StaticFiles(html=True)`` over ``frontend_dir``, decided per request, so a dashboard
    written after the service started is served without a restart; while it has no
    ``index.html``, ``/`` explains that (200, HTML) and other paths are 404 problems."""

    def __init__(self, frontend_dir: Path) -> None:
        self.frontend_dir = frontend_dir
        self._static: StaticFiles | None = None

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http" and scope["path"].startswith("/api/"):
            # an API path no route took with this method: 405 naming the methods, else 404
            allowed = allowed_methods(scope)
            refusal = (problem(405, "method_not_allowed", f"{scope['method']} is not allowed here",
                               headers={"Allow": ", ".join(allowed)}) if allowed else
                       problem(404, "not_found", f"no API endpoint {scope['path']}"))
            await refusal(scope, receive, send)
            return
        if (self.frontend_dir / "index.html").is_file():
            if self._static is None:
                self._static = StaticFiles(directory=self.frontend_dir, html=True)
            await self._static(scope, receive, send)
            return
        if scope["type"] == "http" and scope["path"] in ("/", "/index.html"):
            response: Response = HTMLResponse(_missing_page(self.frontend_dir))
        else:
            response = problem(404, "not_found", f"{scope.get('path')} is not a file of the dashboard "
                               "(no dashboard installed: setting FLIGHTID_FRONTEND_DIR)")
        await response(scope, receive, send)
