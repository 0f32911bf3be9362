"""ASGI middleware every request passes: body size and receive-time limits, a per-client rate
limit, and the security headers of every response. Pure ASGI (no ``BaseHTTPMiddleware``), so a
refused request costs no thread and no body is buffered."""

from __future__ import annotations

import asyncio
import math
import time
from collections import OrderedDict
from typing import Any

from starlette.exceptions import HTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from flightid.api import problems

MULTIPART_SLACK_BYTES = 64 * 1024
"""Multipart framing (boundaries, part headers, small form fields) allowed on top of the file limit."""
CAMPAIGN_UPLOAD_PATH = "/api/campaigns/upload"
CSP = ("default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data: blob:; "
       "font-src 'self'; connect-src 'self'; object-src 'none'; base-uri 'none'; form-action 'self'; "
       "frame-ancestors 'none'")
"""The dashboard and Plotly.js are served from this origin: no inline or foreign script, no
framing. Inline styles stay allowed because Plotly.js writes its styles into a ``<style>``
element and ``style`` attributes (plotly.js issue 2355); a style cannot run code."""
DOCS_CSP = ("default-src 'self'; script-src 'self' 'unsafe-inline' https://cdn.jsdelivr.net; "
            "style-src 'self' 'unsafe-inline' https://cdn.jsdelivr.net; img-src 'self' data: https://fastapi.tiangolo.com; "
            "object-src 'none'; base-uri 'none'; frame-ancestors 'none'")
"""FastAPI's own /docs and /redoc pages load Swagger UI / ReDoc from a CDN with an inline
bootstrap script; they show no client data."""
DOCS_PATHS = ("/docs", "/docs/oauth2-redirect", "/redoc")
SECURITY_HEADERS = {"x-content-type-options": "nosniff", "x-frame-options": "DENY",
                    "referrer-policy": "no-referrer", "cross-origin-opener-policy": "same-origin"}


class BodyError(HTTPException):
    """A body refused while it is read. An HTTPException, so FastAPI's body parsing passes it
    on (instead of turning it into a 400) and the problem handler answers with ``code``."""

    def __init__(self, status: int, code: str, detail: str) -> None:
        super().__init__(status, detail)
        self.code = code


class BodyGuard:
    """Refuse a body over its limit before reading it when ``Content-Length`` announces it, and
    while reading it otherwise (chunked, or a client sending more than it announced): 413
    ``file_too_large`` for multipart uploads (``max_campaign_bytes`` for a campaign upload,
    ``max_upload_bytes`` for the others), 413 ``body_too_large`` for anything else
    (``max_json_bytes``). A client that stops sending before its body is complete (slow, or a
    Content-Length longer than the body) gets 408 ``request_timeout`` after
    ``receive_timeout_s`` instead of holding the request open."""

    def __init__(self, app: ASGIApp, *, max_json_bytes: int, max_upload_bytes: int, max_campaign_bytes: int,
                 receive_timeout_s: float) -> None:
        self.app, self.max_json_bytes, self.timeout_s = app, max_json_bytes, receive_timeout_s
        self.max_upload_bytes, self.max_campaign_bytes = max_upload_bytes, max_campaign_bytes

    def limit(self, scope: Scope, headers: dict[bytes, bytes]) -> tuple[int, str]:
        media = headers.get(b"content-type", b"").split(b";")[0].strip().lower()
        if media == b"multipart/form-data":
            files = self.max_campaign_bytes if scope["path"] == CAMPAIGN_UPLOAD_PATH else self.max_upload_bytes
            return files + MULTIPART_SLACK_BYTES, "file_too_large"
        return self.max_json_bytes, "body_too_large"

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = dict(scope["headers"])
        limit, code = self.limit(scope, headers)
        length = headers.get(b"content-length")
        if length and length.isdigit() and int(length) > limit:
            await problems.problem(413, code, f"request body of {int(length)} bytes exceeds the limit of "
                                   f"{limit} bytes", headers={"Connection": "close"})(scope, receive, send)
            return
        received, complete, started = 0, False, False

        async def guarded_receive() -> Message:
            nonlocal received, complete
            if complete:  # after the body only a disconnect can come: no deadline then
                return await receive()
            try:
                message = await asyncio.wait_for(receive(), self.timeout_s)
            except TimeoutError:
                raise BodyError(408, "request_timeout", f"the request body stopped arriving for {self.timeout_s:g} s "
                                "before it was complete") from None
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                complete = not message.get("more_body", False)
                if received > limit:
                    raise BodyError(413, code, f"request body exceeds the limit of {limit} bytes")
            return message

        async def watched_send(message: Message) -> None:
            nonlocal started
            started = started or message["type"] == "http.response.start"
            await send(message)

        try:
            await self.app(scope, guarded_receive, watched_send)
        except BodyError as err:  # raised outside the routes' body parsing (e.g. in a mount)
            if started:
                raise
            await problems.problem(err.status_code, err.code, str(err.detail),
                                   headers={"Connection": "close"})(scope, receive, send)


def client_key(scope: Scope) -> str:
    """Who is asking: the authenticated user when a middleware before this one put one in
    ``request.state.user``, else the client's IP address."""
    user = (scope.get("state") or {}).get("user")
    if user is not None:
        return f"user:{getattr(user, 'id', None) or getattr(user, 'name', None) or user}"
    client = scope.get("client")
    return f"ip:{client[0] if client else 'unknown'}"


class RateLimit:
    """A token bucket per client (:func:`client_key`): ``burst`` requests at once, refilled at
    ``per_s``; beyond, 429 ``rate_limited`` with ``Retry-After`` (whole seconds until a token is
    back). ``/api/health`` is never limited (monitors poll it). In memory, per process: with
    several server processes each limits on its own."""

    def __init__(self, app: ASGIApp, *, per_s: float, burst: int, max_clients: int = 10_000) -> None:
        self.app, self.per_s, self.burst, self.max_clients = app, per_s, burst, max_clients
        self.buckets: OrderedDict[str, tuple[float, float]] = OrderedDict()  # key -> (tokens, at)

    def take(self, key: str, now: float) -> float:
        """Take a token of ``key``: 0 when granted, else the seconds until one is back."""
        tokens, at = self.buckets.pop(key, (float(self.burst), now))
        tokens = min(float(self.burst), tokens + (now - at) * self.per_s)
        wait = 0.0 if tokens >= 1.0 else (1.0 - tokens) / self.per_s
        self.buckets[key] = (tokens - 1.0 if wait == 0.0 else tokens, now)
        while len(self.buckets) > self.max_clients:  # forget the longest-idle clients
            self.buckets.popitem(last=False)
        return wait

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http" and self.per_s > 0 and scope["path"] != "/api/health":
            wait = self.take(client_key(scope), time.monotonic())
            if wait > 0:
                retry = str(max(1, math.ceil(wait)))
                await problems.problem(429, "rate_limited", f"too many requests: at most {self.per_s:g} per second "
                                       f"(bursts of {self.burst}); retry after {retry} s",
                                       headers={"Retry-After": retry})(scope, receive, send)
                return
        await self.app(scope, receive, send)


class SecurityHeaders:
    """Content-Security-Policy, X-Content-Type-Options, X-Frame-Options and Referrer-Policy on
    every response (the API's, the dashboard's files, errors)."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        csp = (DOCS_CSP if scope["path"] in DOCS_PATHS else CSP).encode()

        async def send_with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                headers: list[Any] = [(k, v) for k, v in message.get("headers", [])
                                      if k.lower() not in SECURITY_KEYS]
                headers += [(b"content-security-policy", csp)] + SECURITY_ITEMS
                message = {**message, "headers": headers}
            await send(message)

        await self.app(scope, receive, send_with_headers)


SECURITY_ITEMS = [(k.encode(), v.encode()) for k, v in SECURITY_HEADERS.items()]
SECURITY_KEYS = {k for k, _ in SECURITY_ITEMS} | {b"content-security-policy"}
