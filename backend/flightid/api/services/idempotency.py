"""``Idempotency-Key``: a repeated request with the same key gets the stored response (same
status, body and Location) without doing the work again. Only successful (2xx) responses are
stored, so a request that failed can be corrected and re-sent with the same key."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from fastapi.encoders import jsonable_encoder
from fastapi.responses import JSONResponse
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from flightid.api.deps import AppState
from flightid.api.problems import ApiError
from flightid.db.models import Idempotency
from flightid.db.session import read_session

Outcome = tuple[int, Any, dict[str, str]]
STORED_HEADERS = ("Location", "Retry-After", "ETag")


def respond(state: AppState, session: Session, key: str | None, method: str, path: str,
            compute: Callable[[], Outcome]) -> JSONResponse:
    """Replay the stored response of ``key`` or compute, store and return a new one."""
    if key:
        with read_session(state.factory) as session:
            stored = session.get(Idempotency, key)
            if stored is not None:
                if (stored.method, stored.path) != (method, path):
                    raise ApiError(422, "idempotency_key_reused",
                                   f"Idempotency-Key {key!r} was used for {stored.method} {stored.path}")
                return JSONResponse(stored.response, status_code=stored.status_code,
                                    headers={**stored.headers, "Idempotent-Replayed": "true"})
    status, body, headers = compute()
    body = jsonable_encoder(body)
    session.rollback()  # end any read the service made after its commit (it would hold the lock)
    if key and 200 <= status < 300:
        kept = {h: v for h, v in headers.items() if h in STORED_HEADERS}
        try:
            session.add(Idempotency(key=key, method=method, path=path, status_code=status, response=body, headers=kept))
            session.commit()
        except IntegrityError:
            session.rollback()  # a concurrent request with the same key stored its response first
    return JSONResponse(body, status_code=status, headers=headers)
