"""The request guard: every ``/api/...`` request is authenticated before its body is read.

Order of the checks (each refusal is a problem document):

1. credentials: ``Authorization: Bearer <token>`` or the session cookie; none or a bad one is
   401 (``/api/health``, ``/api/auth/login`` and ``/api/auth/me`` answer without);
2. for a cookie-authenticated unsafe request (anything but GET/HEAD/OPTIONS): the ``Origin``
   (else ``Referer``) must be this service's own origin or a trusted one, and ``X-CSRF-Token``
   must equal the session's token, else 403: a page of another origin (another port of the same
   host included, cookies ignore ports) can neither send the header nor fake its origin;
3. an unsafe request with a body must be JSON or multipart (415 otherwise): a cross-origin
   ``fetch`` with ``text/plain`` (sent without a CORS preflight) never reaches a JSON endpoint;
4. the least role: ``viewer`` to read, ``engineer`` to write; routes that need more
   (``reviewer``, ``admin``) say so with :func:`flightid.api.auth.require`.

With ``--no-auth`` every request is the local admin, and only from a loopback address.
"""

from __future__ import annotations

import hmac
from email.message import Message
from typing import TYPE_CHECKING
from urllib.parse import urlsplit

from starlette.concurrency import run_in_threadpool
from starlette.requests import Request
from starlette.types import ASGIApp, Receive, Scope, Send

from flightid.api.auth.accounts import Principal, principal, session_of_cookie, user_of_token
from flightid.api.problems import ApiError, problem
from flightid.db.session import read_session

if TYPE_CHECKING:
    from flightid.api.deps import AppState

SAFE_METHODS = ("GET", "HEAD", "OPTIONS")
SESSION_COOKIE = "flightid_session"
CSRF_COOKIE = "flightid_csrf"
CSRF_HEADER = "X-CSRF-Token"
OPEN_PATHS = ("/api/health", "/api/auth/login", "/api/auth/me")
"""Answered without credentials (``me`` says whether there are any)."""
SELF_PATHS = "/api/auth/"
"""A user's own session (``logout``): every role may write here."""
BODY_TYPES = ("application/json", "multipart/form-data")
LOCAL_USER = Principal(name="local", role="admin", via="none")


def is_loopback(host: str) -> bool:
    import ipaddress
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def media_type(value: str) -> str:
    msg = Message()
    msg["content-type"] = value
    return msg.get_content_type()


def origin_of(url: str) -> str:
    parts = urlsplit(url)
    return f"{parts.scheme}://{parts.netloc}" if parts.scheme and parts.netloc else ""


class Guard:
    """Pure ASGI middleware running the checks above; the principal goes to
    ``request.state.user`` (None on the open paths when nobody is signed in)."""

    def __init__(self, app: ASGIApp, state: AppState) -> None:
        self.app, self.state = app, state

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http" and scope["path"].startswith("/api/"):
            request = Request(scope)
            try:
                user = await run_in_threadpool(self.check, request)
            except ApiError as err:
                headers = {"WWW-Authenticate": "Bearer"} if err.status == 401 else None
                await problem(err.status, err.code, err.detail, headers=headers, **err.extra)(scope, receive, send)
                return
            scope.setdefault("state", {})["user"] = user
        await self.app(scope, receive, send)

    def check(self, request: Request) -> Principal | None:
        unsafe = request.method not in SAFE_METHODS
        path = request.url.path
        if self.state.settings.no_auth:
            client = request.client.host if request.client else ""
            if not is_loopback(client):
                raise ApiError(403, "not_loopback", "this service runs without accounts (--no-auth) and answers "
                               "loopback clients only")
            user: Principal | None = LOCAL_USER
        else:
            user = self.authenticate(request)
        if user is None:
            if path in OPEN_PATHS:
                if unsafe:
                    self.check_origin(request, required=False)
                    self.check_body_type(request)
                return None
            raise ApiError(401, "not_authenticated", "sign in (session cookie) or send 'Authorization: Bearer "
                           "<token>'")
        if unsafe:
            if user.via == "session":
                self.check_origin(request, required=True)
                self.check_csrf(request, user)
            self.check_body_type(request)
            if not path.startswith(SELF_PATHS) and not user.can("engineer"):
                raise ApiError(403, "forbidden", f"{user.name} is a {user.role}: changing anything needs the "
                               "engineer role", role=user.role)
        return user

    def authenticate(self, request: Request) -> Principal | None:
        header = request.headers.get("authorization")
        cookie = request.cookies.get(SESSION_COOKIE)
        if header is None and cookie is None:
            return None
        with read_session(self.state.factory) as db:
            if header is not None:
                scheme, _, token = header.partition(" ")
                found = user_of_token(db, token.strip()) if scheme.lower() == "bearer" and token.strip() else None
                if found is None:
                    raise ApiError(401, "invalid_token", "the bearer token is unknown, revoked or malformed")
                return principal(found, "token")
            pair = session_of_cookie(db, cookie or "")
            if pair is None:
                if request.url.path in OPEN_PATHS:
                    return None
                raise ApiError(401, "session_expired", "the session ended: sign in again")
            return principal(pair[0], "session", pair[1])

    def check_origin(self, request: Request, *, required: bool) -> None:
        sent = request.headers.get("origin") or origin_of(request.headers.get("referer") or "")
        if not sent:
            if required:
                raise ApiError(403, "origin_missing", "a signed-in browser request that changes something must "
                               "carry Origin or Referer")
            return
        own = f"{request.url.scheme}://{request.headers.get('host', '')}"
        trusted = {own, *(o.strip().rstrip("/") for o in self.state.settings.trusted_origins.split(",") if o.strip())}
        if sent not in trusted:
            raise ApiError(403, "cross_origin", f"a request from {sent} may not act on this service", origin=sent)

    def check_csrf(self, request: Request, user: Principal) -> None:
        sent = request.headers.get(CSRF_HEADER, "")
        expected = user.csrf_token or ""
        if not sent or not hmac.compare_digest(sent.encode(), expected.encode()):
            raise ApiError(403, "csrf_failed", f"send the {CSRF_HEADER} header with the value of the "
                           f"{CSRF_COOKIE} cookie")

    def check_body_type(self, request: Request) -> None:
        has_body = request.headers.get("content-length", "0") not in ("", "0") or "transfer-encoding" in request.headers
        if not has_body:
            return
        kind = media_type(request.headers.get("content-type", ""))
        if kind not in BODY_TYPES and not kind.endswith("+json"):
            raise ApiError(415, "unsupported_media_type", f"a request body must be application/json (or "
                           f"multipart/form-data for uploads), not {kind or 'untyped'}", content_type=kind)
