"""`flightid users add/list/revoke/token/password`: the service's accounts, on its database (the
service may be running: each command is one short transaction)."""

from __future__ import annotations

import argparse
import getpass
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from flightid.cli import command


@command
def _register_users(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("users", help="manage the service's users and API tokens",
                       description="Users of `flightid serve` with roles viewer (read), engineer (upload, run jobs), "
                       "reviewer (accept/reject point models) and admin (everything, users). Tokens are shown once.")
    p.add_argument("--data-dir", default=None, help="the service's data directory (default ./flightid-data)")
    users = p.add_subparsers(dest="users_command", metavar="ACTION", required=True)
    add = users.add_parser("add", help="add a user (asks for a password; --token also prints an API token)")
    add.add_argument("name")
    add.add_argument("--role", required=True, choices=("viewer", "engineer", "reviewer", "admin"))
    add.add_argument("--password-stdin", action="store_true", help="read the password from the first line of stdin")
    add.add_argument("--no-password", action="store_true", help="a token-only account (scripts)")
    add.add_argument("--token", action="store_true", help="also create an API token and print it")
    add.set_defaults(handler=cmd_users_add)
    users.add_parser("list", help="users, roles and token counts").set_defaults(handler=cmd_users_list)
    rev = users.add_parser("revoke", help="disable a user (tokens and sessions end), or revoke one token")
    rev.add_argument("name")
    rev.add_argument("--token-id", type=int, default=None, help="revoke only this token of the user")
    rev.set_defaults(handler=cmd_users_revoke)
    tok = users.add_parser("token", help="create an API token for a user and print it (shown once)")
    tok.add_argument("name")
    tok.add_argument("--label", default="", help="what the token is for")
    tok.set_defaults(handler=cmd_users_token)
    pw = users.add_parser("password", help="set a user's password (ends their browser sessions)")
    pw.add_argument("name")
    pw.add_argument("--password-stdin", action="store_true", help="read the password from the first line of stdin")
    pw.set_defaults(handler=cmd_users_password)


@contextmanager
def _accounts(args: argparse.Namespace) -> Iterator[tuple[Any, Any]]:
    """(accounts module, session) on the migrated database; ApiError -> exit 2."""
    from flightid.api.auth import accounts
    from flightid.api.problems import ApiError
    from flightid.api.settings import Settings
    from flightid.db.session import make_engine, make_sessionmaker, upgrade
    from flightid.errors import FlightIdError

    settings = Settings(**({"data_dir": args.data_dir} if args.data_dir else {}))
    settings.data_dir.mkdir(parents=True, exist_ok=True)
    engine = make_engine(settings.db_url)
    try:
        upgrade(engine)
        with make_sessionmaker(engine)() as session:
            try:
                yield accounts, session
                session.commit()
            except ApiError as err:
                raise FlightIdError(err.code, err.detail, field=err.extra.get("field")) from None
    finally:
        engine.dispose()


def _password(args: argparse.Namespace, ask: Callable[[str], str] = getpass.getpass) -> str:
    if args.password_stdin:
        return sys.stdin.readline().rstrip("\n")
    first = ask(f"password for {args.name}: ")
    if first != ask("again: "):
        from flightid.errors import FlightIdError
        raise FlightIdError("password_mismatch", "the two passwords differ")
    return first


def cmd_users_add(args: argparse.Namespace) -> int:
    password = None if args.no_password else _password(args)
    with _accounts(args) as (acc, session):
        user = acc.add_user(session, args.name, args.role, password)
        token = acc.issue_token(session, user, "flightid users add")[1] if args.token else None
    print(f"added {args.name} ({args.role}{', token only' if password is None else ''})")
    if token:
        print(f"API token (shown once): {token}")
    return 0


def cmd_users_list(args: argparse.Namespace) -> int:
    with _accounts(args) as (acc, session):
        rows = acc.list_users(session)
    print(f"{'name':<24} {'role':<9} {'active':<6} {'password':<8} tokens  created")
    for user, n_tokens in rows:
        print(f"{user.name:<24} {user.role:<9} {'yes' if user.active else 'no':<6} "
              f"{'yes' if user.password_hash else 'no':<8} {n_tokens:>6}  {user.created_at:%Y-%m-%d %H:%M}")
    return 0


def cmd_users_revoke(args: argparse.Namespace) -> int:
    with _accounts(args) as (acc, session):
        user = acc.get_user(session, args.name)
        if args.token_id is None:
            acc.revoke_user(session, user)
        else:
            acc.revoke_token(session, user, args.token_id)
    print(f"revoked {'token ' + str(args.token_id) + ' of ' if args.token_id is not None else ''}{args.name}")
    return 0


def cmd_users_token(args: argparse.Namespace) -> int:
    with _accounts(args) as (acc, session):
        row, token = acc.issue_token(session, acc.get_user(session, args.name), args.label)
    print(f"token {row.id} of {args.name} (shown once): {token}")
    return 0


def cmd_users_password(args: argparse.Namespace) -> int:
    password = _password(args)
    with _accounts(args) as (acc, session):
        acc.set_password(session, acc.get_user(session, args.name), password)
    print(f"password of {args.name} set")
    return 0
