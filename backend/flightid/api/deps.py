"""Dependencies injected into the routes: the service state and database sessions."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Annotated

from fastapi import Depends, Header, Request
from sqlalchemy import Engine
from sqlalchemy.orm import Session, sessionmaker

from flightid.api.settings import Settings
from flightid.db.session import read_session
from flightid.db.store import BlobStore
from flightid.jobs.executors import Executor


@dataclass
class AppState:
    """Everything a request may need, built once per process by ``create_app``."""

    settings: Settings
    engine: Engine
    factory: sessionmaker[Session]
    store: BlobStore
    registry: dict[str, Executor]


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
IdempotencyKey = Annotated[str | None, Header(alias="Idempotency-Key", max_length=200)]
