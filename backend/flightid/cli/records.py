"""`flightid inspect` and `flightid validate` (issue 2: records and the campaign manifest)."""

from __future__ import annotations

import argparse
import sys

from flightid.cli import add_read_options, command, read_options


@command
def _register_inspect(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("inspect", help="describe flight-record files (CSV or HDF5)",
                       description="Read flight-record files (CSV or HDF5, told apart by content) "
                       "and print, per record: name, format, channels with engine units, duration, "
                       "sample rate, number of samples, metadata and warnings (e.g. a record "
                       "short for its maneuver's method). Every readable file is shown; exit 2 "
                       "when any file is unreadable (its problems on stderr), else 0.")
    p.add_argument("files", nargs="+", metavar="FILE", help="record file (.csv, .h5)")
    p.add_argument("--json", action="store_true", help="machine-readable output (a JSON list)")
    add_read_options(p)
    p.set_defaults(handler=cmd_inspect)


def cmd_inspect(args: argparse.Namespace) -> int:
    import json

    from flightid.errors import FlightIdError
    from flightid.io.records import read_records, record_warnings, sniff_format

    opts = read_options(args)
    out, failed = [], 0
    for file in args.files:
        try:
            fmt = sniff_format(file)
            records = read_records(file, mapping=opts["mapping"], units=opts["units"])
        except FlightIdError as err:
            failed += 1
            for problem in err.problems:
                print(f"flightid inspect: {problem}", file=sys.stderr)
            continue
        for rec in records:
            out.append({
                "file": file, "format": fmt, "name": rec.name, "n_samples": rec.n_samples,
                "duration_s": rec.duration_s, "sample_rate_hz": rec.sample_rate_hz,
                "dt_s": rec.dt_s,
                "channels": [{"name": ch, "unit": rec.units[ch], "min": float(v.min()),
                              "max": float(v.max())} for ch, v in rec.channels.items()],
                "metadata": rec.metadata, "warnings": record_warnings(rec),
            })
    if args.json:
        print(json.dumps(out, indent=2))
        return 2 if failed else 0
    for r in out:
        print(f"{r['name']}  ({r['format']}, {r['file']})")
        print(f"  {r['n_samples']} samples, {r['duration_s']:.6g} s at {r['sample_rate_hz']:.6g} Hz "
              f"(dt {r['dt_s']:.6g} s)")
        for c in r["channels"]:
            unit = f"[{c['unit']}]"
            print(f"  {c['name']:<10} {unit:<10} {c['min']:.6g} .. {c['max']:.6g}")
        for key, value in r["metadata"].items():
            print(f"  # {key}: {value}")
        for warning in r["warnings"]:
            print(f"  warning: {warning}")
    return 2 if failed else 0


@command
def _register_validate(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("validate", help="check a campaign manifest and all its records",
                       description="Check campaign.toml and every record it lists: manifest "
                       "fields, references, files, units, sampling, channels each maneuver needs. "
                       "Exit 0 with a one-line summary when valid (warnings, such as records "
                       "short for their method, on stderr), else exit 2 with every problem on "
                       "stderr.")
    p.add_argument("campaign", metavar="CAMPAIGN.toml", help="the campaign manifest")
    add_read_options(p)
    p.set_defaults(handler=cmd_validate)


def cmd_validate(args: argparse.Namespace) -> int:
    from flightid.io.campaign import check_records, read_manifest
    from flightid.io.records import record_warnings

    opts = read_options(args)
    c, problems = read_manifest(args.campaign, mapping=opts["mapping"], units=opts["units"])
    records, record_problems = check_records(c) if c is not None else ({}, [])
    problems += record_problems  # every record is read once, for its problems and its warnings
    if problems or c is None:
        for problem in problems:
            print(f"flightid validate: {problem}", file=sys.stderr)
        print(f"flightid validate: {args.campaign}: {len(problems)} problem(s)", file=sys.stderr)
        return 2
    for record in records.values():
        for warning in record_warnings(record):
            print(f"flightid validate: warning: {warning}", file=sys.stderr)
    print(f"{args.campaign}: valid: {len(c.records)} records, {len(c.test_points)} test points, "
          f"{len(c.loadings)} loadings, {len(c.identification)} identification specs")
    return 0


