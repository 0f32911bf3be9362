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


# Each area registers its subcommands in its own module (``@command``); the handlers import the
# library lazily so that ``flightid --help`` stays fast. Imported last: they need ``command``.
from flightid.cli import campaign, demo, pipeline, records, serve, spectral, users  # noqa: E402,F401
