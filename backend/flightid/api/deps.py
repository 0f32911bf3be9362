"""Dependencies injected into the routes: the service state and database sessions; and the one
parser of JSON-object form fields that multipart routes share."""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Annotated, Any

from fastapi import Depends, Header, Request
from sqlalchemy import Engine
from sqlalchemy.orm import Session, sessionmaker

from flightid.api.problems import ApiError
from flightid.api.schemas import check_json_value
from flightid.api.settings import Settings
from flightid.db.session import read_session
from flightid.db.store import BlobStore
from flightid.jobs.executors import Executor
from flightid.jobs.worker import WorkerPool


@dataclass
class AppState:
    """Everything a request may need, built once per process by ``create_app``."""

    settings: Settings
    engine: Engine
    factory: sessionmaker[Session]
    store: BlobStore
    registry: dict[str, Executor]
    pool: WorkerPool | None = None  # the lifespan's worker processes (None before it starts)
    initial_admin_token: str | None = None
    """The first admin's API token when this start created it (shown once by ``flightid serve``)."""
    fanout: Any = None  # where pipeline jobs run their per-point tasks (set by the lifespan; None: inline)


def get_state(request: Request) -> AppState:
    return request.app.state.flightid


def get_db(state: Annotated[AppState, Depends(get_state)]) -> Iterator[Session]:
    """A session for a request that writes; services commit explicitly (``BEGIN IMMEDIATE`` on
    first use, so they do file work before touching it)."""
    with state.factory() as session:
        yield session


def get_read_db(state: Annotated[AppState, Depends(get_state)]) -> Iterator[Session]:
    """A read-only session (deferred ``BEGIN`` on SQLite: never waits for writers)."""
    with read_session(state.factory) as session:
        yield session


State = Annotated[AppState, Depends(get_state)]
WriteDb = Annotated[Session, Depends(get_db)]
ReadDb = Annotated[Session, Depends(get_read_db)]
IdempotencyKey = Annotated[str | None, Header(alias="Idempotency-Key", min_length=1, max_length=200)]
FORM_JSON_DEPTH = 4
"""Deepest nesting of a JSON form field (mapping, units, metadata: flat objects of names)."""
FORM_JSON_BYTES = 64 * 1024
"""Largest JSON form field (bytes)."""


def json_form_field(name: str, text: str | None) -> dict[str, Any] | None:
    """A multipart form field holding a JSON object (``mapping``, ``units``, ``metadata``);
    None when absent or empty; 422 ``invalid_request`` naming the field otherwise."""
    if not text:
        return None
    try:
        value = json.loads(text)
    except json.JSONDecodeError as e:
        raise ApiError(422, "invalid_request", f"form field {name!r} is not JSON: {e}", field=name) from None
    except RecursionError:
        raise ApiError(422, "invalid_request", f"form field {name!r} is nested too deeply", field=name) from None
    if not isinstance(value, dict):
        raise ApiError(422, "invalid_request", f"form field {name!r} must be a JSON object", field=name)
    try:
        check_json_value(value, name, max_depth=FORM_JSON_DEPTH)
    except ValueError as e:
        raise ApiError(422, "invalid_request", f"form field {e}", field=name) from None
    return value
