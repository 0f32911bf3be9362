"""The dashboard's read models, computed once per state of the data and kept as JSON bytes.

A dashboard view (overview, trends, stitched model, ...) is a pure function of the campaign's
rows: its jobs, records, point models, reviews and stitched models. :func:`data_version` reads
one small aggregate of them (the newest id of each, and their counts), so any job that
finishes, any upload, review or stitch gives a new version; the view for ``(database, view,
arguments, version)`` is built once, its floats rounded to what a plot or a table shows, encoded
once, and served from an in-process LRU (each service process keeps its own). The ETag is the
version: a browser that has the view gets ``304 Not Modified``.
"""

from __future__ import annotations

import hashlib
import json
import math
import threading
from collections import OrderedDict
from collections.abc import Callable
from typing import Any

from fastapi import Request, Response
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from flightid.db import models

SIGNIFICANT_DIGITS = 6
"""Floats are sent with 6 significant digits: 0.1 ppm of a plotted range, below what any table
prints (4) and far below the data's own scatter; it halves the payloads."""
MAX_VIEWS = 64
"""Views kept per process (each is tens to hundreds of kB)."""


def rounded(x: Any) -> Any:
    """``x`` with every float rounded to :data:`SIGNIFICANT_DIGITS` and NaN/inf as None (JSON)."""
    if isinstance(x, float):
        return float(f"{x:.{SIGNIFICANT_DIGITS}g}") if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: rounded(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [rounded(v) for v in x]
    return x


def data_version(session: Session, campaign_id: int | None) -> tuple[int, ...]:
    """Newest id and count of each table a dashboard view reads, for one campaign: succeeded
    jobs (a finished pipeline or stitch), records, point models, their reviews (a review changes
    a point model's status) and stitched models."""
    m = models
    pm = select(m.PointModel.id).where(m.PointModel.campaign_id == campaign_id)
    parts = []
    for col, where in ((m.Job.id, (m.Job.campaign_id == campaign_id, m.Job.status == "succeeded")),
                       (m.Record.id, (m.Record.campaign_id == campaign_id,)),
                       (m.PointModel.id, (m.PointModel.campaign_id == campaign_id,)),
                       (m.Review.id, (m.Review.point_model_id.in_(pm),)),
                       (m.StitchedModel.id, (m.StitchedModel.campaign_id == campaign_id,))):
        parts += [select(func.coalesce(func.max(col), 0)).where(*where).scalar_subquery(),
                  select(func.count(col)).where(*where).scalar_subquery()]
    return tuple(int(v or 0) for v in session.execute(select(*parts)).one())  # one round trip per request


class ViewCache:
    """A thread-safe LRU of encoded views; concurrent requests for a missing view build it once."""

    def __init__(self, size: int = MAX_VIEWS) -> None:
        self.size = size
        self._views: OrderedDict[tuple[Any, ...], tuple[bytes, str]] = OrderedDict()
        self._lock = threading.Lock()
        self._building: dict[tuple[Any, ...], threading.Lock] = {}

    def get(self, key: tuple[Any, ...], build: Callable[[], Any]) -> tuple[bytes, str]:
        with self._lock:
            hit = self._views.get(key)
            if hit is not None:
                self._views.move_to_end(key)
                return hit
            gate = self._building.setdefault(key, threading.Lock())
        try:
            with gate:
                with self._lock:
                    hit = self._views.get(key)
                if hit is None:
                    body = json.dumps(rounded(build()), separators=(",", ":"), allow_nan=False).encode()
                    hit = (body, '"' + hashlib.sha256(repr(key).encode()).hexdigest()[:32] + '"')
                    with self._lock:
                        self._views[key] = hit
                        while len(self._views) > self.size:
                            self._views.popitem(last=False)
        finally:
            with self._lock:
                self._building.pop(key, None)
        return hit


VIEWS = ViewCache()


def cached_view(request: Request, session: Session, campaign_id: int | None, name: str, args: tuple[Any, ...],
                build: Callable[[], Any]) -> Response:
    """The JSON response of view ``name(args)`` at the campaign's current data version (``304``
    when the request's If-None-Match has it already)."""
    bind = session.get_bind()
    url = bind.engine.url if hasattr(bind, "engine") else getattr(bind, "url", "")
    key = (str(url), name, campaign_id, args, data_version(session, campaign_id))
    body, etag = VIEWS.get(key, build)
    headers = {"ETag": etag, "Cache-Control": "no-cache"}
    if request.headers.get("if-none-match") == etag:
        return Response(status_code=304, headers=headers)
    return Response(body, media_type="application/json", headers=headers)
