"""Bounded route parameters, shared by the routers: ids 1..2^53 (no 2^63 or 2^70 reaches the
database: 422 instead), offsets and names of bounded length."""

from __future__ import annotations

from typing import Annotated

from fastapi import Path, Query

from flightid.api.schemas import MAX_ID

MAX_NAME = 200
"""Longest name in a query (test point, axis, job kind, channel list entry)."""
MAX_OFFSET = 10**9

IdPath = Annotated[int, Path(ge=1, le=MAX_ID, description="an id (1 .. 2^53)")]
IdQuery = Annotated[int | None, Query(ge=1, le=MAX_ID, description="an id (1 .. 2^53)")]
NameQuery = Annotated[str | None, Query(max_length=MAX_NAME)]
ListQuery = Annotated[str | None, Query(max_length=20 * MAX_NAME, description="comma-separated names")]
Offset = Annotated[int, Query(ge=0, le=MAX_OFFSET)]
