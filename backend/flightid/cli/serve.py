"""`flightid serve`: the REST service and its job workers (issue 7); `flightid worker`: job
workers alone, for a worker pool beside the API on a shared PostgreSQL database and file store."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from flightid.cli import add_executor_options, command


@command
def _register_serve(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("serve", help="run the REST service (FastAPI) and its job workers",
                       description="Serve the dashboard at /, the REST API under /api (OpenAPI at /docs) with N job worker "
                       "processes. Settings also come from FLIGHTID_* environment variables "
                       "(FLIGHTID_DATA_DIR, FLIGHTID_DATABASE_URL, FLIGHTID_WORKERS, ...).")
    p.add_argument("--host", default=None, help="interface to listen on (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=None, help="TCP port (default 8000)")
    p.add_argument("--data-dir", default=None, help="uploads, job outputs and SQLite database (default ./flightid-data)")
    p.add_argument("--workers", type=int, default=None, help="job worker processes (default 1; 0 = none)")
    p.add_argument("--no-auth", action="store_true", default=None,
                   help="no accounts: every request acts as the local admin (loopback host only)")
    add_executor_options(p)
    p.set_defaults(handler=cmd_serve)
    p = sub.add_parser("worker", help="run job worker processes only (no API), on the service's database",
                       description="N job worker processes claiming the jobs of the database (FLIGHTID_DATABASE_URL, "
                       "shared with the API), reading the file store (FLIGHTID_STORE_URL); until SIGTERM or Ctrl-C.")
    p.add_argument("--data-dir", default=None, help="job outputs and the store's local cache (default ./flightid-data)")
    p.add_argument("--workers", type=int, default=None, help="job worker processes (default 1)")
    add_executor_options(p)
    p.set_defaults(handler=cmd_worker)


def _settings(args: argparse.Namespace, **given: Any) -> Any:
    from flightid.api.settings import Settings

    given |= {"data_dir": args.data_dir, "workers": args.workers, "executor": args.executor,
              "scheduler": args.scheduler, "executor_workers": args.executor_workers}
    return Settings(**{k: v for k, v in given.items() if v is not None})


def cmd_worker(args: argparse.Namespace) -> int:
    import signal
    import threading

    from flightid.api.app import build_state
    from flightid.jobs.worker import WorkerPool
    from flightid.pipeline import fanout

    settings = _settings(args)
    state = build_state(settings)
    stop = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: stop.set())
    with fanout.serving(settings.fanout()) as tasks:
        pool = WorkerPool(settings.workers, settings.db_url, state.store, settings.extra_executors,
                          heartbeat_s=settings.heartbeat_s, stale_after_s=settings.stale_after_s,
                          busy_timeout_s=settings.db_busy_timeout_s, fanout=tasks)
        state.engine.dispose()  # no connection crosses into the workers
        pool.start(state.factory)
        print(f"flightid worker: {settings.workers} job workers on {state.engine.url.render_as_string()}",
              file=sys.stderr, flush=True)
        stop.wait()
        pool.stop(state.factory)
    state.engine.dispose()
    return 0


def cmd_serve(args: argparse.Namespace) -> int:
    import uvicorn

    from flightid.api.app import create_app

    settings = _settings(args, host=args.host, port=args.port, no_auth=args.no_auth)
    app = create_app(settings)  # refuses no_auth on a host that is not loopback (exit 2)
    url = f"http://{settings.host}:{settings.port}"
    print(f"flightid serve: dashboard {url}/  API {url}/docs  data {settings.data_dir.resolve()}  "
          f"workers {settings.workers}", file=sys.stderr, flush=True)
    print(banner(settings.no_auth, app.state.flightid.initial_admin_token), file=sys.stderr, flush=True)
    uvicorn.run(app, host=settings.host, port=settings.port, log_level="warning",
                timeout_keep_alive=max(1, round(settings.keep_alive_s)))
    return 0


def banner(no_auth: bool, admin_token: str | None) -> str:
    """What ``serve`` says about accounts: no authentication, or the first admin's token."""
    if no_auth:
        return ("flightid serve: NO AUTHENTICATION (--no-auth): every request acts as the local admin; "
                "for this machine only (loopback host and clients)")
    if admin_token:
        return ("flightid serve: new data directory: created user 'admin' (role admin). Its API token, shown this "
                f"once:\n    {admin_token}\n  send it as 'Authorization: Bearer <token>' or sign in with it in the dashboard; "
                "add people with 'flightid users add NAME --role ROLE'")
    return "flightid serve: accounts on (flightid users list)"
