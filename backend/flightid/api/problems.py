"""RFC 9457 problem details: every 4xx (and 5xx) answer of the API is ``application/problem+json``
with ``type``, ``title``, ``status``, ``detail``, our ``code``, the place (``file``, ``row``,
``column``, ``channel``, ``field``) and, when there are several, a ``problems`` list."""

from __future__ import annotations

import logging
from http import HTTPStatus
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from sqlalchemy.exc import OperationalError
from starlette.exceptions import HTTPException as StarletteHTTPException

from flightid.db.session import is_busy
from flightid.errors import FlightIdError, Problem

MEDIA_TYPE = "application/problem+json"
TYPE_BASE = "urn:flightid:problem:"
STATUS_OF_CODE = {"file_too_large": 413, "not_available": 501, "stored_file_corrupt": 500, "stored_file_missing": 500}
"""FlightIdError codes whose HTTP status is not 422 (the input was understood but is unusable; or
the service's own file store is damaged: 500)."""


class ApiError(Exception):
    """A request the service refuses: not found, conflict, precondition, not available."""

    def __init__(self, status: int, code: str, detail: str, **extra: Any) -> None:
        super().__init__(detail)
        self.status, self.code, self.detail, self.extra = status, code, detail, extra


def problem(status: int, code: str, detail: str, *, problems: list[Problem] | None = None,
            headers: dict[str, str] | None = None, **extra: Any) -> JSONResponse:
    body: dict[str, Any] = {"type": TYPE_BASE + code, "title": HTTPStatus(status).phrase,
                            "status": status, "detail": detail, "code": code}
    if problems:
        body.update({k: v for k, v in problems[0].as_dict().items() if k not in ("code", "message")})
        if len(problems) > 1:
            body["problems"] = [p.as_dict() for p in problems]
    body.update({k: v for k, v in extra.items() if v is not None})
    return JSONResponse(body, status_code=status, media_type=MEDIA_TYPE, headers=headers)


def from_flightid_error(err: FlightIdError) -> JSONResponse:
    status = STATUS_OF_CODE.get(err.code, 422)
    detail = err.problem.message if len(err.problems) == 1 else f"{len(err.problems)} problems: {err}"
    return problem(status, err.code, detail, problems=err.problems)


def install(app: FastAPI, busy_retry_after_s: int = 2) -> None:
    """Register the exception handlers that turn every error into a problem document."""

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
        return from_flightid_error(err)

    @app.exception_handler(ApiError)
    async def _api(_request: Request, err: ApiError) -> JSONResponse:
        return problem(err.status, err.code, err.detail, **err.extra)

    @app.exception_handler(RequestValidationError)
    async def _validation(_request: Request, err: RequestValidationError) -> JSONResponse:
        problems = [Problem("invalid_request", e.get("msg", "invalid"),
                            field=".".join(str(x) for x in e.get("loc", ()))) for e in err.errors()]
        return problem(422, "invalid_request", "; ".join(f"{p.field}: {p.message}" for p in problems),
                       problems=problems if len(problems) > 1 else None, field=problems[0].field if problems else None)

    @app.exception_handler(StarletteHTTPException)
    async def _http(_request: Request, err: StarletteHTTPException) -> JSONResponse:
        code = {404: "not_found", 405: "method_not_allowed"}.get(err.status_code, "http_error")
        return problem(err.status_code, code, str(err.detail), headers=getattr(err, "headers", None))
