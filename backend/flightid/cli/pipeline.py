"""`flightid pipeline`: the offline campaign pipeline (issue 6).

``flightid pipeline CAMPAIGN.toml --out DIR [--only-approved FILE] [--identification FILE]``
runs :func:`flightid.pipeline.run_pipeline`, prints one progress line per stage and every warning
on stderr, and the summary of the results on stdout. ``--only-approved FILE``: a JSON list of
approved point models (or ``{"point_models": [...]}``, e.g. a results.json) to stitch instead of
identifying. ``--identification FILE``: a TOML file of ``[[identification]]`` tables (the
manifest's keys) that replace the manifest's tables of the same test point and axis for this
run, as a job's ``params.identification`` does. Exit 0 with point models and no failure, 1
when a point model failed or none could be made (the reasons on stderr), 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from flightid.cli import add_executor_options, add_read_options, command, executor, read_options


def _read(path: str, loads: Callable[[str], Any], bad: type[Exception], code: str,
          kind: str) -> Any:
    """``loads`` of the file's text; a missing or unparsable file is a FlightIdError naming it."""
    from flightid.errors import FlightIdError

    try:
        return loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise FlightIdError("missing_file", "file not found", file=path) from None
    except (OSError, UnicodeDecodeError, bad) as err:
        raise FlightIdError(code, f"not a {kind} file: {err}", file=path) from None


def _approved(path: str) -> list[dict]:
    from flightid.errors import FlightIdError

    doc = _read(path, json.loads, json.JSONDecodeError, "bad_approved", "JSON")
    items = doc.get("point_models") if isinstance(doc, dict) else doc
    if not isinstance(items, list) or not all(isinstance(x, dict) for x in items) or not items:
        raise FlightIdError("bad_approved", "expected a non-empty JSON list of point models (or "
                            "an object with 'point_models')", file=path)
    return items


def _identification(path: str) -> list:
    import tomllib

    from flightid.errors import FlightIdError

    doc = _read(path, tomllib.loads, tomllib.TOMLDecodeError, "bad_toml", "TOML")
    if not doc.get("identification"):
        raise FlightIdError("missing_field", "no [[identification]] table", file=path,
                            field="identification")
    return doc["identification"]


def cmd_pipeline(args: argparse.Namespace) -> int:
    from flightid.pipeline import run_pipeline, summary

    approved = _approved(args.only_approved) if args.only_approved else None
    overrides = _identification(args.identification) if args.identification else None
    t0 = time.perf_counter()

    def progress(fraction: float, stage: str) -> None:
        print(f"[{time.perf_counter() - t0:6.1f} s] {100 * fraction:3.0f} % {stage}",
              file=sys.stderr, flush=True)

    def log(message: str) -> None:
        print(f"  {message}", file=sys.stderr, flush=True)

    results = run_pipeline(args.campaign, args.out, only_approved=approved,
                           identification=overrides, progress=progress, log=log,
                           read_options=read_options(args), executor=executor(args))
    print(summary(results))
    print(f"results: {Path(args.out) / 'results.json'}")
    return 1 if results.failures or not results.point_models else 0


@command
def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("pipeline", help="run the whole campaign pipeline: checks, frequency "
                       "responses, point models, verification, stitched model, exports")
    p.add_argument("campaign", help="campaign manifest (campaign.toml)")
    p.add_argument("--out", required=True, help="output folder (results.json and the exports)")
    p.add_argument("--only-approved", metavar="FILE",
                   help="JSON list of approved point models to stitch (skips identification)")
    p.add_argument("--identification", metavar="FILE",
                   help="TOML file of [[identification]] tables replacing the manifest's for "
                   "this run")
    add_read_options(p)
    add_executor_options(p)
    p.set_defaults(handler=cmd_pipeline)
