"""RFC 9457 problem details: every 4xx (and 5xx) answer of the API is ``application/problem+json``
with ``type``, ``title``, ``status``, ``detail``, our ``code``, the place (``file``, ``row``,
``column``, ``channel``, ``field``) and, when there are several, a ``problems`` list."""

from __future__ import annotations

import logging
import re
from collections.abc import Callable, Sequence
from http import HTTPStatus
from pathlib import Path
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from sqlalchemy.exc import OperationalError
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.routing import Match, Mount

from flightid.api.schemas import ProblemOut
from flightid.db.session import is_busy
from flightid.errors import FlightIdError, Problem

MEDIA_TYPE = "application/problem+json"
TYPE_BASE = "urn:flightid:problem:"
STATUS_OF_CODE = {"file_too_large": 413, "too_many_entries": 413, "not_available": 501,
                  "stored_file_corrupt": 500, "stored_file_missing": 500}
"""FlightIdError codes whose HTTP status is not 422 (the input was understood but is unusable; or
the service's own file store is damaged: 500)."""
CODE_OF_STATUS = {400: "bad_request", 404: "not_found", 405: "method_not_allowed", 408: "request_timeout",
                  413: "body_too_large", 429: "rate_limited"}
"""The code of a Starlette/FastAPI HTTPException that carries none of its own."""
STATUS_DESCRIPTIONS = {400: "unreadable request (e.g. a malformed body)", 404: "no such resource",
                       408: "the request body stopped arriving", 409: "conflicts with the resource's state",
                       412: "the ETag sent in If-Match is stale", 413: "request body or file over its limit",
                       422: "invalid request or input file (the code and place say what and where)",
                       428: "If-Match is required", 429: "too many requests or queued jobs (see Retry-After)",
                       501: "not available in this version"}


def responses(*statuses: int) -> dict[int | str, dict[str, Any]]:
    """OpenAPI ``responses=`` entries: each status answered with a problem document."""
    return {s: {"model": ProblemOut, "description": STATUS_DESCRIPTIONS.get(s, HTTPStatus(s).phrase)}
            for s in statuses}


COMMON_RESPONSES = responses(400, 404, 408, 413, 422, 429)
"""What any API route may answer besides its success: bad body, unknown id, slow client, size
limit, validation, rate limit."""


class ApiError(Exception):
    """A request the service refuses: not found, conflict, precondition, not available."""

    def __init__(self, status: int, code: str, detail: str, **extra: Any) -> None:
        super().__init__(detail)
        self.status, self.code, self.detail, self.extra = status, code, detail, extra


def problem(status: int, code: str, detail: str, *, problems: list[Problem] | None = None,
            headers: dict[str, str] | None = None, hide: Callable[[str], str] | None = None,
            **extra: Any) -> JSONResponse:
    body: dict[str, Any] = {"type": TYPE_BASE + code, "title": HTTPStatus(status).phrase,
                            "status": status, "detail": detail, "code": code}
    if problems:
        body.update({k: v for k, v in problems[0].as_dict().items() if k not in ("code", "message")})
        if len(problems) > 1:
            body["problems"] = [p.as_dict() for p in problems]
    body.update({k: v for k, v in extra.items() if v is not None})
    if hide is not None:
        body = _hide_in(body, hide)
    return JSONResponse(body, status_code=status, media_type=MEDIA_TYPE, headers=headers)


def path_hider(data_dir: Path) -> Callable[[str], str]:
    """A function that removes the server's data directory from a message: a file in an
    upload's scratch folder becomes its upload-relative name, anything else under the data
    directory ``DATA_DIR/...``. Clients never learn server paths."""
    roots = sorted({str(data_dir), str(data_dir.resolve())}, key=len, reverse=True)
    alternatives = "|".join(re.escape(r) for r in roots)
    scratch = rf"(?:{alternatives})/tmp/[0-9a-f]{{32}}(?:/(?:in|zip))?"
    inside, folder = re.compile(scratch + "/"), re.compile(scratch)
    anywhere = re.compile(rf"(?:{alternatives})")

    def hide(text: str) -> str:
        return anywhere.sub("DATA_DIR", folder.sub("the upload", inside.sub("", text)))
    return hide


def _hide_in(value: Any, hide: Callable[[str], str]) -> Any:
    if isinstance(value, str):
        return hide(value)
    if isinstance(value, dict):
        return {k: _hide_in(v, hide) for k, v in value.items()}
    if isinstance(value, list):
        return [_hide_in(v, hide) for v in value]
    return value


def from_flightid_error(err: FlightIdError, hide: Callable[[str], str] | None = None) -> JSONResponse:
    status = STATUS_OF_CODE.get(err.code, 422)
    detail = err.problem.message if len(err.problems) == 1 else summarize(err.problems)
    return problem(status, err.code, detail, problems=err.problems, hide=hide, count=len(err.problems))


def summarize(problems: Sequence[Problem], shown: int = 3) -> str:
    """One line for many problems: the true count, then per code how many and where the first
    ``shown`` are ("113 x missing_file (records/a.csv, records/b.csv, records/c.csv and 110
    more)"), so a campaign with every file missing reads as one finding, not a page of them.
    The full list stays in the document's ``problems``."""
    by_code: dict[str, list[Problem]] = {}
    for p in problems:
        by_code.setdefault(p.code, []).append(p)
    parts = []
    for code, group in by_code.items():
        if len(group) == 1:
            parts.append(str(group[0]))
            continue
        places = [p.file or p.field or p.channel or "?" for p in group]
        more = f" and {len(group) - shown} more" if len(group) > shown else ""
        parts.append(f"{len(group)} x {code} ({', '.join(places[:shown])}{more})")
    return f"{len(problems)} problems: " + "; ".join(parts)


def install(app: FastAPI, data_dir: Path, busy_retry_after_s: int = 2) -> None:
    """Register the exception handlers that turn every error into a problem document (with no
    path under ``data_dir`` in it), and the OpenAPI that says so."""
    hide = path_hider(data_dir)

    @app.exception_handler(OperationalError)
    async def _database(_request: Request, err: OperationalError) -> JSONResponse:
        # another writer held the lock for the whole busy timeout: transient, the client retries;
        # other database failures are the service's own (500), and their SQL stays in the log
        if is_busy(err):
            return problem(503, "database_busy", "the database is busy with another writer: retry later",
                           headers={"Retry-After": str(busy_retry_after_s)})
        logging.getLogger("flightid.api").error("database error", exc_info=err)
        return problem(500, "database_error", "the database failed to answer this request")

    @app.exception_handler(FlightIdError)
    async def _flightid(_request: Request, err: FlightIdError) -> JSONResponse:
        return from_flightid_error(err, hide)

    @app.exception_handler(ApiError)
    async def _api(_request: Request, err: ApiError) -> JSONResponse:
        return problem(err.status, err.code, err.detail, hide=hide, **err.extra)

    @app.exception_handler(RequestValidationError)
    async def _validation(_request: Request, err: RequestValidationError) -> JSONResponse:
        problems = [Problem("invalid_request", e.get("msg", "invalid"),
                            field=".".join(str(x) for x in e.get("loc", ()))) for e in err.errors()]
        return problem(422, "invalid_request", "; ".join(f"{p.field}: {p.message}" for p in problems),
                       problems=problems if len(problems) > 1 else None, field=problems[0].field if problems else None,
                       hide=hide)

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, err: StarletteHTTPException) -> JSONResponse:
        code = getattr(err, "code", None) or CODE_OF_STATUS.get(err.status_code, "http_error")
        headers = dict(getattr(err, "headers", None) or {})
        if err.status_code == 405:
            headers["Allow"] = ", ".join(allowed_methods(request.scope))
        return problem(err.status_code, code, str(err.detail), headers=headers or None, hide=hide)

    @app.exception_handler(Exception)
    async def _internal(_request: Request, _err: Exception) -> JSONResponse:
        # the traceback goes to the server log, never to the client
        return problem(500, "internal_error", "the server failed on this request; it is logged")

    base_openapi = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            app.openapi_schema = problem_media_types(base_openapi())
        return app.openapi_schema
    app.openapi = openapi  # type: ignore[method-assign]


def allowed_methods(scope: Any) -> list[str]:
    """Every method some endpoint takes at this path, for the ``Allow`` of a 405 (Starlette's
    own names only the first route's, while e.g. GET and POST /api/campaigns are two routes).
    Asked route by route, as routers included in the app match as a whole; the dashboard's
    catch-all mount does not count."""
    routes = [r for r in scope["app"].router.routes if not isinstance(r, Mount)]
    return [m for m in ("GET", "HEAD", "POST", "PUT", "PATCH", "DELETE")
            if any(r.matches({**scope, "method": m})[0] == Match.FULL for r in routes)]


def problem_media_types(spec: dict[str, Any]) -> dict[str, Any]:
    """Every 4xx/5xx response of the OpenAPI as what is sent: ``application/problem+json`` with
    the problem-document schema (FastAPI's own 422 validation schema included)."""
    ref = {"$ref": "#/components/schemas/ProblemOut"}
    for operations in spec.get("paths", {}).values():
        for op in operations.values():
            for status, resp in (op.get("responses") or {}).items():
                if status[0] in "45":
                    resp["content"] = {MEDIA_TYPE: {"schema": ref}}
    schemas = spec.get("components", {}).get("schemas", {})
    for unused in ("HTTPValidationError", "ValidationError"):
        schemas.pop(unused, None)
    return spec
