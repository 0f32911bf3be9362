"""The ``flightid`` command line: one entry point, one subcommand per job.

Each subcommand is a small function ``cmd_<name>(args) -> int`` that calls the library; the parser
is built in :func:`build_parser`. A :class:`flightid.errors.FlightIdError` is printed to stderr
(one line per problem, no traceback) and exits with status 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from typing import Any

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


def add_read_options(p: argparse.ArgumentParser) -> None:
    """``--mapping COLUMN=CHANNEL`` and ``--units NAME=UNIT`` (repeatable), as the upload takes
    them: for files whose column names or units are not the canonical ones."""
    p.add_argument("--mapping", action="append", default=[], metavar="COLUMN=CHANNEL",
                   help="read file column COLUMN as canonical channel CHANNEL (repeat)")
    p.add_argument("--units", action="append", default=[], metavar="NAME=UNIT",
                   help="unit of a column or channel whose header has none or a wrong one "
                   "(repeat)")


def add_executor_options(p: argparse.ArgumentParser) -> None:
    """``--executor inline|processes|dask``, ``--scheduler tcp://HOST:PORT``, ``--executor-workers N``:
    where the pipeline's per-point tasks run (:mod:`flightid.pipeline.fanout`)."""
    p.add_argument("--executor", choices=("inline", "processes", "dask"), default=None,
                   help="where the per-point tasks run (default inline: in this process)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="the Dask scheduler of --executor dask (default: a LocalCluster started for the run)")
    p.add_argument("--executor-workers", type=int, default=None, metavar="N",
                   help="worker processes of --executor processes, or of the LocalCluster (default: CPU count)")


def executor(args: argparse.Namespace) -> Any:
    """The executor :func:`add_executor_options`' flags name."""
    from flightid.pipeline.fanout import make_executor
    return make_executor(args.executor, workers=args.executor_workers, scheduler=args.scheduler)


def read_options(args: argparse.Namespace) -> dict[str, dict[str, str]]:
    """``{"mapping": ..., "units": ...}`` from :func:`add_read_options`' flags
    (``bad_option`` naming the flag on a pair without ``=``)."""
    out: dict[str, dict[str, str]] = {}
    for flag in ("mapping", "units"):
        pairs: dict[str, str] = {}
        for item in getattr(args, flag):
            key, sep, value = item.partition("=")
            if not sep or not key.strip() or not value.strip():
                raise FlightIdError("bad_option", f"--{flag} takes NAME=VALUE, got {item!r}",
                                    field=flag)
            pairs[key.strip()] = value.strip()
        out[flag] = pairs
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Run one subcommand; exit codes 0 success, 2 bad input (every problem on stderr), 130
    interrupted. A closed standard output (``flightid inspect ... | head``) ends quietly."""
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
    except BrokenPipeError:
        # the reader went away: point stdout at devnull so the interpreter's final flush is quiet
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


# Each area registers its subcommands in its own module (``@command``); the handlers import the
# library lazily so that ``flightid --help`` stays fast. Imported last: they need ``command``.
from flightid.cli import backup, campaign, demo, pipeline, records, serve, spectral, users  # noqa: E402,F401
