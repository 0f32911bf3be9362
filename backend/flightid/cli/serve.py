"""`flightid serve`: the REST service and its job workers (issue 7)."""

from __future__ import annotations

import argparse
import sys

from flightid.cli import command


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
    p.set_defaults(handler=cmd_serve)


def cmd_serve(args: argparse.Namespace) -> int:
    import uvicorn

    from flightid.api.app import create_app
    from flightid.api.settings import Settings

    given = {"host": args.host, "port": args.port, "data_dir": args.data_dir, "workers": args.workers,
             "no_auth": args.no_auth}
    settings = Settings(**{k: v for k, v in given.items() if v is not None})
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
