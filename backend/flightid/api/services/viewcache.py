"""The dashboard's read models, computed once per state of the data and kept as JSON bytes.

A dashboard view (overview, trends, stitched model, ...) is a pure function of the campaign's
rows: its jobs, records, point models, reviews and stitched models. :func:`data_version` reads
one small aggregate of them (the newest id of each, and their counts), so any job that
finishes, any upload, review or stitch gives a new version; the view for ``(database, view,
arguments, version)`` is built once, its floats rounded to what a plot or a table shows, encoded
once, and served from an in-process LRU (each service process keeps its own). The ETag is the
version: a browser that has the view gets ``304 Not Modified``.

The views a campaign's pages open with (:data:`WARM_VIEWS`) are also computed by the worker when a
job of the campaign has finished and its results are stored (:func:`warm_views`), for the data
version that job made, and kept in the ``dashboard_view`` table: a process whose LRU lacks a view
reads it from there before building it, so the first plot after a pipeline job is a cache hit
in every service process. The ``X-View-Cache`` header says where a view came from (``memory``,
``stored`` or ``built``).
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
from sqlalchemy import delete, func, select
from sqlalchemy.exc import SQLAlchemyError
from sqlalchemy.orm import Session, sessionmaker

from flightid.db import models
from flightid.db.session import read_session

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
        body, etag, _ = self.lookup(key, build)
        return body, etag

    def lookup(self, key: tuple[Any, ...], build: Callable[[], Any],
               stored: Callable[[], bytes | None] | None = None) -> tuple[bytes, str, str]:
        """(body, ETag, where from): ``memory`` (this LRU), ``stored`` (``stored()`` gave the
        encoded view, e.g. the worker's) or ``built`` (``build()`` ran)."""
        with self._lock:
            hit = self._views.get(key)
            if hit is not None:
                self._views.move_to_end(key)
                return (*hit, "memory")
            gate = self._building.setdefault(key, threading.Lock())
        source = "memory"
        try:
            with gate:
                with self._lock:
                    hit = self._views.get(key)
                if hit is None:
                    body = stored() if stored is not None else None
                    source = "stored" if body is not None else "built"
                    if body is None:
                        body = encode(build())
                    hit = (body, '"' + hashlib.sha256(repr(key).encode()).hexdigest()[:32] + '"')
                    with self._lock:
                        self._views[key] = hit
                        while len(self._views) > self.size:
                            self._views.popitem(last=False)
        finally:
            with self._lock:
                self._building.pop(key, None)
        return (*hit, source)


def encode(view: Any) -> bytes:
    """A view as the response body: rounded (:func:`rounded`), compact, strict JSON."""
    return json.dumps(rounded(view), separators=(",", ":"), allow_nan=False).encode()


VIEWS = ViewCache()


def cached_view(request: Request, session: Session, campaign_id: int | None, name: str, args: tuple[Any, ...],
                build: Callable[[], Any]) -> Response:
    """The JSON response of view ``name(args)`` at the campaign's current data version (``304``
    when the request's If-None-Match has it already)."""
    bind = session.get_bind()
    url = bind.engine.url if hasattr(bind, "engine") else getattr(bind, "url", "")
    version = data_version(session, campaign_id)
    key = (str(url), name, campaign_id, args, version)
    digest = stored_key(name, campaign_id, args, version)
    body, etag, source = VIEWS.lookup(key, build, lambda: stored_view(session, digest))
    headers = {"ETag": etag, "Cache-Control": "no-cache", "X-View-Cache": source}
    if request.headers.get("if-none-match") == etag:
        return Response(status_code=304, headers=headers)
    return Response(body, media_type="application/json", headers=headers)


# --- views computed by the worker when a job finishes -------------------------------------------

WARM_VIEWS: tuple[tuple[str, tuple[Any, ...]], ...] = (
    ("overview", ()), ("review-queue", ()), ("trends", ((),)), ("stitched", ()),
    ("checks", (None,)), ("frequency-responses", (None, None)))
"""The views (name, arguments as the routes key them) a campaign's pages open with: the three
slow ones (overview, trends, stitched) and the others a job changes."""


def stored_key(name: str, campaign_id: int | None, args: tuple[Any, ...], version: tuple[int, ...]) -> str:
    """The ``dashboard_view.key`` of a view: digest of what decides its content."""
    return hashlib.sha256(repr((name, campaign_id, args, version)).encode()).hexdigest()


def stored_view(session: Session, digest: str) -> bytes | None:
    """The view the worker stored under ``digest``, or None (also on a database without the
    table: a cache never fails a request)."""
    try:
        return session.scalar(select(models.DashboardView.body).where(models.DashboardView.key == digest))
    except SQLAlchemyError:
        session.rollback()
        return None


def _builders(state: Any, session: Session, campaign_id: int) -> dict[str, Callable[[], Any]]:
    from flightid.api.services import dashboard as svc

    return {"overview": lambda: svc.overview(session, campaign_id),
            "review-queue": lambda: svc.review_queue(session, campaign_id),
            "trends": lambda: svc.trends(session, campaign_id, None),
            "stitched": lambda: svc.stitched_view(state, session, campaign_id),
            "checks": lambda: svc.checks(session, campaign_id, None),
            "frequency-responses": lambda: svc.frequency_responses(session, campaign_id, None, None)}


def warm_views(factory: sessionmaker[Session], store: Any, campaign_id: int) -> dict[str, str]:
    """Compute :data:`WARM_VIEWS` of ``campaign_id`` at its current data version and store them
    (``dashboard_view``), replacing the campaign's older rows. Called by the worker after a job's
    outcome is stored. Returns {view: "stored" | why not}: a view that cannot be built (e.g. no
    pipeline results yet: the request answers its 404 itself) is skipped."""
    from types import SimpleNamespace

    from flightid.api.problems import ApiError
    from flightid.api.settings import Settings

    state = SimpleNamespace(store=store, settings=Settings())  # what the views read of AppState
    out: dict[str, str] = {}
    rows = []
    with read_session(factory) as session:
        version = data_version(session, campaign_id)
        builders = _builders(state, session, campaign_id)
        for name, args in WARM_VIEWS:
            try:
                body = encode(builders[name]())
            except ApiError as err:  # e.g. no pipeline results yet: the request answers it
                out[name] = f"not built: {err.code}"
                continue
            except Exception as err:  # noqa: BLE001 - one view's fault must not keep the others
                out[name] = f"not built: {type(err).__name__}: {err}"
                continue
            rows.append(models.DashboardView(key=stored_key(name, campaign_id, args, version),
                                             campaign_id=campaign_id, name=name, body=body))
            out[name] = "stored"
    with factory() as session:
        session.execute(delete(models.DashboardView).where(models.DashboardView.campaign_id == campaign_id))
        session.add_all(rows)
        session.commit()
    return out
