"""`flightid serve`: the REST service and its job workers (issue 7)."""

from __future__ import annotations

import argparse
import sys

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
    add_executor_options(p)
    p.set_defaults(handler=cmd_serve)


def cmd_serve(args: argparse.Namespace) -> int:
    import uvicorn

    from flightid.api.app import create_app
    from flightid.api.settings import Settings

    given = {"host": args.host, "port": args.port, "data_dir": args.data_dir, "workers": args.workers,
             "executor": args.executor, "scheduler": args.scheduler, "executor_workers": args.executor_workers}
    settings = Settings(**{k: v for k, v in given.items() if v is not None})
    app = create_app(settings)
    url = f"http://{settings.host}:{settings.port}"
    print(f"flightid serve: dashboard {url}/  API {url}/docs  data {settings.data_dir.resolve()}  "
          f"workers {settings.workers}", file=sys.stderr, flush=True)
    uvicorn.run(app, host=settings.host, port=settings.port, log_level="warning")
    return 0
