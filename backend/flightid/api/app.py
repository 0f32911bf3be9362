"""The FastAPI application: ``create_app(settings)`` builds one per process.

Start-up order: data folders, engine, ``alembic upgrade head``, recovery of jobs whose worker
died with the previous process, removal of stored files a crash left without their row, then (in
the lifespan) the worker processes and their supervisor. A SQLite database belongs to one
``flightid serve``: every job left running is re-queued at once. A PostgreSQL database may be
shared by several services, each with its worker pool: only jobs whose heartbeat is older than
``stale_after_s`` are re-queued (the others have a live worker elsewhere). Run it with ``flightid serve`` or ``uvicorn --factory flightid.api.app:create_app``.
"""

from __future__ import annotations

import asyncio
import logging
import shutil
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import Depends, FastAPI

from flightid import __version__
from flightid.api import auth, problems
from flightid.api.deps import AppState
from flightid.api.middleware import BodyGuard, RateLimit, SecurityHeaders
from flightid.api.routes import (
    campaigns,
    dashboard,
    frontend,
    jobs,
    point_models,
    records,
    stitched,
)
from flightid.api.settings import Settings
from flightid.db.session import make_engine, make_sessionmaker, upgrade
from flightid.db.store import BlobStore, sweep_orphans
from flightid.jobs import queue
from flightid.jobs.executors import load_registry
from flightid.jobs.worker import WorkerPool, drain, run_one
from flightid.pipeline import fanout


def build_state(settings: Settings) -> AppState:
    """Folders, engine, migrations, start-up recovery, and the first admin on a new database."""
    auth.check_settings(settings)
    settings.data_dir.mkdir(parents=True, exist_ok=True)
    store = BlobStore.open(settings.data_dir.resolve(), settings.store_url, settings.store_options)
    shutil.rmtree(store.tmp_dir, ignore_errors=True)  # leftovers of uploads cut off by a crash
    store.tmp_dir.mkdir(parents=True)
    fanout.check_serving(settings.fanout())
    engine = make_engine(settings.db_url, settings.db_busy_timeout_s)
    upgrade(engine)
    factory = make_sessionmaker(engine)
    shared = engine.dialect.name != "sqlite"
    queue.recover(factory, stale_after_s=settings.stale_after_s if shared else None)
    with factory.begin() as session:  # files a crash left without their row
        for sha in sweep_orphans(session, store):
            logging.getLogger("flightid.api").warning("start-up: removed a stored file without its row: %s", sha)
    return AppState(settings=settings, engine=engine, factory=factory, store=store,
                    registry=load_registry(settings.extra_executors),
                    initial_admin_token=None if settings.no_auth else auth.bootstrap(factory))


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or Settings()
    state = build_state(settings)

    @asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        serving = fanout.serving(settings.fanout())
        state.fanout = await asyncio.to_thread(serving.__enter__)  # a LocalCluster takes seconds to start
        pool = WorkerPool(settings.workers, settings.db_url, state.store, settings.extra_executors,
                          heartbeat_s=settings.heartbeat_s, stale_after_s=settings.stale_after_s,
                          busy_timeout_s=settings.db_busy_timeout_s, fanout=state.fanout)
        state.engine.dispose()  # no connection crosses into the workers
        pool.start(state.factory)  # with its supervisor: a dead worker is replaced
        state.pool = pool
        try:
            yield
        finally:
            pool.stop(state.factory)
            await asyncio.to_thread(serving.__exit__, None, None, None)
            state.engine.dispose()

    app = FastAPI(title="flightid", version=__version__, lifespan=lifespan, docs_url=None, redoc_url=None,
                  description="Closed-loop flight-test identification as a service: records, campaigns, "
                  "jobs, point models with review, stitched models. Errors are RFC 9457 problem documents.")
    app.state.flightid = state
    problems.install(app, state.store.data_dir, settings.busy_retry_after_s)
    for module in (campaigns, records, jobs, point_models, stitched, dashboard):
        app.include_router(module.router, dependencies=[Depends(auth.require("viewer"))],
                           responses={**problems.COMMON_RESPONSES, **auth.RESPONSES})
    auth.install(app)

    @app.get("/api/health", tags=["service"])
    def health() -> dict[str, object]:
        """``workers``: the worker processes alive now (``degraded`` while one is being replaced)."""
        alive = state.pool.alive() if state.pool is not None else 0
        return {"status": "ok" if alive >= settings.workers else "degraded", "version": __version__,
                "workers": alive, "workers_configured": settings.workers, "job_kinds": sorted(state.registry)}

    frontend.install(app, settings.frontend_dir)  # last: "/" must not shadow the API
    # the last added runs first: headers on every answer, then the credentials (401 before any
    # body is read), then the rate limit of the signed-in user (else of the address), then the
    # body limits
    app.add_middleware(BodyGuard, max_json_bytes=settings.max_json_bytes, max_upload_bytes=settings.max_upload_bytes,
                       max_campaign_bytes=settings.max_campaign_bytes, receive_timeout_s=settings.receive_timeout_s)
    app.add_middleware(RateLimit, per_s=settings.rate_limit_per_s, burst=settings.rate_limit_burst)
    app.add_middleware(auth.Guard, state=state)
    app.add_middleware(SecurityHeaders)
    return app


def run_queued(app: FastAPI, job_id: int | None = None) -> int:
    """Run queued jobs inside this process (services with ``workers = 0``, tests): one job
    (``job_id``) or all of them; returns how many ran."""
    state: AppState = app.state.flightid
    if job_id is not None:
        return int(run_one(state.factory, state.store, state.registry, job_id, fanout=state.fanout) is not None)
    return drain(state.factory, state.store, state.registry, state.fanout)
