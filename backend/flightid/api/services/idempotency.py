"""``Idempotency-Key``: a repeated request with the same key gets the stored response (same
status, body and Location) without doing the work again. Only successful (2xx) responses are
stored, so a request that failed can be corrected and re-sent with the same key. The key is
bound to a fingerprint of the request's content: the same key with another body is refused
(422 ``idempotency_mismatch``), never answered with the first request's response."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Sequence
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
CHUNK = 1 << 20


def fingerprint(content: Sequence[Any]) -> str:
    """sha256 of a request's content: files (objects with ``read`` and ``seek``: their bytes,
    rewound after) and JSON-able values (canonical JSON), in order."""
    h = hashlib.sha256()
    for part in content:
        if hasattr(part, "read") and hasattr(part, "seek"):
            part.seek(0)
            while chunk := part.read(CHUNK):
                h.update(chunk)
            part.seek(0)
        else:
            h.update(json.dumps(jsonable_encoder(part), sort_keys=True, separators=(",", ":")).encode())
        h.update(b"\0")
    return h.hexdigest()


def respond(state: AppState, session: Session, key: str | None, method: str, path: str,
            compute: Callable[[], Outcome], content: Sequence[Any] = ()) -> JSONResponse:
    """Replay the stored response of ``key`` or compute, store and return a new one;
    ``content`` is what the key is bound to (the body, the uploaded files and form fields)."""
    digest = fingerprint(content) if key else None
    if key:
        with read_session(state.factory) as session:
            stored = session.get(Idempotency, key)
            if stored is not None:
                if (stored.method, stored.path) != (method, path):
                    raise ApiError(422, "idempotency_key_reused",
                                   f"Idempotency-Key {key!r} was used for {stored.method} {stored.path}")
                if stored.fingerprint is not None and stored.fingerprint != digest:
                    raise ApiError(422, "idempotency_mismatch", f"Idempotency-Key {key!r} was used with another "
                                   "request body: send a new key for a new request", field="Idempotency-Key")
                return JSONResponse(stored.response, status_code=stored.status_code,
                                    headers={**stored.headers, "Idempotent-Replayed": "true"})
    status, body, headers = compute()
    body = jsonable_encoder(body)
    session.rollback()  # end any read the service made after its commit (it would hold the lock)
    if key and 200 <= status < 300:
        kept = {h: v for h, v in headers.items() if h in STORED_HEADERS}
        try:
            session.add(Idempotency(key=key, method=method, path=path, fingerprint=digest, status_code=status,
                                    response=body, headers=kept))
            session.commit()
        except IntegrityError:
            session.rollback()  # a concurrent request with the same key stored its response first
    return JSONResponse(body, status_code=status, headers=headers)
