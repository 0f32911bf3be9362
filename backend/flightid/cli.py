"""The ``flightid`` command line: one entry point, one subcommand per job.

Each subcommand is a small function ``cmd_<name>(args) -> int`` that calls the library; the parser
is built in :func:`build_parser`. A :class:`flightid.errors.FlightIdError` is printed to stderr
(one line per problem, no traceback) and exits with status 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

from flightid import __version__
from flightid.errors import FlightIdError

Handler = Callable[[argparse.Namespace], int]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="flightid",
        description="Closed-loop flight-test identification: records, frequency responses, "
        "point models, stitched model.",
    )
    parser.add_argument("--version", action="version", version=f"flightid {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for register in _REGISTRY:
        register(sub)
    return parser


_REGISTRY: list[Callable[[argparse._SubParsersAction], None]] = []


def command(register: Callable[[argparse._SubParsersAction], None]) -> Callable[..., None]:
    """Decorator: add a subcommand registration function to the parser."""
    _REGISTRY.append(register)
    return register


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    handler: Handler = args.handler
    try:
        return handler(args)
    except FlightIdError as err:
        for problem in err.problems:
            print(f"flightid {args.command}: {problem}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


# --- subcommands -------------------------------------------------------------------------------
# Each registration adds its parser and sets ``handler``; the handler imports the library lazily
# so that ``flightid --help`` stays fast.


@command
def _register_inspect(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("inspect", help="describe flight-record files (CSV or HDF5)",
                       description="Read flight-record files (CSV or HDF5, told apart by content) "
                       "and print, per record: name, format, channels with engine units, duration, "
                       "sample rate, number of samples and metadata. Exit 2 on a bad file.")
    p.add_argument("files", nargs="+", metavar="FILE", help="record file (.csv, .h5)")
    p.add_argument("--json", action="store_true", help="machine-readable output (a JSON list)")
    p.set_defaults(handler=cmd_inspect)


def cmd_inspect(args: argparse.Namespace) -> int:
    import json

    from flightid.io.records import read_records, sniff_format

    out = []
    for file in args.files:
        fmt = sniff_format(file)
        for rec in read_records(file):
            out.append({
                "file": file, "format": fmt, "name": rec.name, "n_samples": rec.n_samples,
                "duration_s": rec.duration_s, "sample_rate_hz": rec.sample_rate_hz,
                "dt_s": rec.dt_s,
                "channels": [{"name": ch, "unit": rec.units[ch], "min": float(v.min()),
                              "max": float(v.max())} for ch, v in rec.channels.items()],
                "metadata": rec.metadata,
            })
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    for r in out:
        print(f"{r['name']}  ({r['format']}, {r['file']})")
        print(f"  {r['n_samples']} samples, {r['duration_s']:.6g} s at {r['sample_rate_hz']:.6g} Hz "
              f"(dt {r['dt_s']:.6g} s)")
        for c in r["channels"]:
            unit = f"[{c['unit']}]"
            print(f"  {c['name']:<10} {unit:<10} {c['min']:.6g} .. {c['max']:.6g}")
        for key, value in r["metadata"].items():
            print(f"  # {key}: {value}")
    return 0


@command
def _register_validate(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("validate", help="check a campaign manifest and all its records",
                       description="Check campaign.toml and every record it lists: manifest "
                       "fields, references, files, units, sampling, channels each maneuver needs. "
                       "Exit 0 with a one-line summary when valid, else exit 2 with every problem "
                       "on stderr.")
    p.add_argument("campaign", metavar="CAMPAIGN.toml", help="the campaign manifest")
    p.set_defaults(handler=cmd_validate)


def cmd_validate(args: argparse.Namespace) -> int:
    from flightid.io.campaign import load_campaign, validate_campaign

    problems = validate_campaign(args.campaign)
    if problems:
        for problem in problems:
            print(f"flightid validate: {problem}", file=sys.stderr)
        print(f"flightid validate: {args.campaign}: {len(problems)} problem(s)", file=sys.stderr)
        return 2
    c = load_campaign(args.campaign)
    print(f"{args.campaign}: valid: {len(c.records)} records, {len(c.test_points)} test points, "
          f"{len(c.loadings)} loadings, {len(c.identification)} identification specs")
    return 0


@command
def _register_serve(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("serve", help="run the REST service (FastAPI) and its job workers",
                       description="Serve the REST API under /api (OpenAPI at /docs) with N job worker "
                       "processes. Settings also come from FLIGHTID_* environment variables "
                       "(FLIGHTID_DATA_DIR, FLIGHTID_DATABASE_URL, FLIGHTID_WORKERS, ...).")
    p.add_argument("--host", default=None, help="interface to listen on (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=None, help="TCP port (default 8000)")
    p.add_argument("--data-dir", default=None, help="uploads, job outputs and SQLite database (default ./flightid-data)")
    p.add_argument("--workers", type=int, default=None, help="job worker processes (default 1; 0 = none)")
    p.set_defaults(handler=cmd_serve)


def cmd_serve(args: argparse.Namespace) -> int:
    import uvicorn

    from flightid.api.app import create_app
    from flightid.api.settings import Settings

    given = {"host": args.host, "port": args.port, "data_dir": args.data_dir, "workers": args.workers}
    settings = Settings(**{k: v for k, v in given.items() if v is not None})
    app = create_app(settings)
    print(f"flightid serve: http://{settings.host}:{settings.port}/docs  data {settings.data_dir.resolve()}  "
          f"workers {settings.workers}", file=sys.stderr, flush=True)
    uvicorn.run(app, host=settings.host, port=settings.port, log_level="warning")
    return 0
