"""Accounts on the service database: users with a role, hashed passwords (argon2 via pwdlib),
API tokens for scripts and browser sessions; used by the API and by ``flightid users``.

A token or session cookie is 32 random bytes (``secrets.token_urlsafe``); only its sha256 is
stored, so a copy of the database holds no usable credential. Checking a credential only reads.
"""

from __future__ import annotations

import hashlib
import re
import secrets
from dataclasses import dataclass, field
from datetime import UTC, datetime, timedelta
from functools import cache

from pwdlib import PasswordHash
from pwdlib.hashers.argon2 import Argon2Hasher
from sqlalchemy import delete, func, select, update
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session, sessionmaker

from flightid.api.problems import ApiError
from flightid.db import models

ROLES = ("viewer", "engineer", "reviewer", "admin")
"""Each role may do what the ones before it may: read; upload and run jobs; accept and reject
point models; manage users."""
TOKEN_PREFIX = "fid_"
NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9 ._@-]{0,99}$")
MIN_PASSWORD_CHARS = 8
_HASHER = PasswordHash((Argon2Hasher(),))


@cache
def _dummy_hash() -> str:
    """Verified against when the user is unknown, so that answer takes as long as a wrong password."""
    return _HASHER.hash("not a password of anyone")


@dataclass(frozen=True)
class Principal:
    """Who sends a request: a user (``id``), or the local user of ``--no-auth`` (``id`` None)."""

    name: str
    role: str
    id: int | None = None
    via: str = "token"  # "token", "session" or "none"
    session_id: int | None = None
    csrf_token: str | None = field(default=None, repr=False)

    def can(self, role: str) -> bool:
        return ROLES.index(self.role) >= ROLES.index(role)


def _now() -> datetime:
    return datetime.now(UTC)


def digest(secret: str) -> str:
    return hashlib.sha256(secret.encode()).hexdigest()


def principal(user: models.User, via: str, auth_session: models.AuthSession | None = None) -> Principal:
    return Principal(name=user.name, role=user.role, id=user.id, via=via,
                     session_id=auth_session.id if auth_session else None,
                     csrf_token=auth_session.csrf_token if auth_session else None)


def check_role(role: str) -> str:
    if role not in ROLES:
        raise ApiError(422, "unknown_role", f"unknown role {role!r} (one of {', '.join(ROLES)})", field="role")
    return role


def check_password(password: str) -> str:
    if len(password) < MIN_PASSWORD_CHARS:
        raise ApiError(422, "weak_password", f"a password needs at least {MIN_PASSWORD_CHARS} characters",
                       field="password")
    return password


def get_user(session: Session, name: str) -> models.User:
    user = session.scalar(select(models.User).where(models.User.name == name))
    if user is None:
        raise ApiError(404, "not_found", f"user {name!r} does not exist")
    return user


def list_users(session: Session) -> list[tuple[models.User, int]]:
    """Every user with its number of tokens not revoked."""
    live = (select(models.ApiToken.user_id, func.count().label("n")).where(models.ApiToken.revoked_at.is_(None))
            .group_by(models.ApiToken.user_id).subquery())
    rows = session.execute(select(models.User, func.coalesce(live.c.n, 0))
                           .outerjoin(live, live.c.user_id == models.User.id).order_by(models.User.id))
    return [(u, int(n)) for u, n in rows]


def add_user(session: Session, name: str, role: str, password: str | None = None) -> models.User:
    """A new active user (409 when the name is taken); no password = token-only account."""
    if not NAME_RE.match(name):
        raise ApiError(422, "invalid_user_name", "a user name is 1-100 letters, digits, spaces or . _ @ - "
                       "(starting with a letter or digit)", field="name")
    check_role(role)
    user = models.User(name=name, role=role, active=True,
                       password_hash=_HASHER.hash(check_password(password)) if password is not None else None)
    session.add(user)
    try:
        session.flush()
    except IntegrityError:
        session.rollback()
        raise ApiError(409, "user_exists", f"user {name!r} already exists") from None
    return user


def set_password(session: Session, user: models.User, password: str) -> None:
    user.password_hash = _HASHER.hash(check_password(password))
    session.execute(delete(models.AuthSession).where(models.AuthSession.user_id == user.id))


def issue_token(session: Session, user: models.User, label: str = "") -> tuple[models.ApiToken, str]:
    """A new API token of ``user``: the row and the token itself (shown once, never stored)."""
    if not user.active:
        raise ApiError(409, "user_revoked", f"user {user.name!r} is revoked")
    token = TOKEN_PREFIX + secrets.token_urlsafe(32)
    row = models.ApiToken(user_id=user.id, token_sha256=digest(token), label=label[:200])
    session.add(row)
    session.flush()
    return row, token


def revoke_token(session: Session, user: models.User, token_id: int) -> None:
    row = session.get(models.ApiToken, token_id)
    if row is None or row.user_id != user.id:
        raise ApiError(404, "not_found", f"user {user.name!r} has no token {token_id}")
    row.revoked_at = row.revoked_at or _now()


def revoke_user(session: Session, user: models.User) -> None:
    """Disable an account: its tokens are revoked and its sessions end; its row stays, so the
    audit trail keeps naming it."""
    user.active = False
    session.execute(update(models.ApiToken).where(models.ApiToken.user_id == user.id,
                                                  models.ApiToken.revoked_at.is_(None)).values(revoked_at=_now()))
    session.execute(delete(models.AuthSession).where(models.AuthSession.user_id == user.id))


def user_of_token(session: Session, token: str) -> models.User | None:
    return session.scalar(select(models.User).join(models.ApiToken, models.ApiToken.user_id == models.User.id)
                          .where(models.ApiToken.token_sha256 == digest(token), models.ApiToken.revoked_at.is_(None),
                                 models.User.active.is_(True)))


def session_of_cookie(session: Session, cookie: str) -> tuple[models.User, models.AuthSession] | None:
    row = session.execute(select(models.User, models.AuthSession)
                          .join(models.AuthSession, models.AuthSession.user_id == models.User.id)
                          .where(models.AuthSession.token_sha256 == digest(cookie), models.User.active.is_(True))).first()
    if row is None or row[1].expires_at <= _now():
        return None
    return row[0], row[1]


def login(session: Session, name: str | None, password: str | None, token: str | None,
          ttl_s: float) -> tuple[models.User, models.AuthSession, str]:
    """Check a name and password (or an API token, e.g. the first admin's) and open a session:
    (user, session row, cookie value). One answer (401) for an unknown name, a token-only
    account and a wrong password, in about the same time."""
    if token is not None:
        user = user_of_token(session, token)
    else:
        user = session.scalar(select(models.User).where(models.User.name == name, models.User.active.is_(True)))
        ok = _HASHER.verify(password or "", user.password_hash if user and user.password_hash else _dummy_hash())
        user = user if user is not None and user.password_hash is not None and ok else None
    if user is None:
        raise ApiError(401, "invalid_credentials", "unknown user name or wrong password" if token is None
                       else "the token is unknown or revoked")
    cookie = secrets.token_urlsafe(32)
    now = _now()
    row = models.AuthSession(user_id=user.id, token_sha256=digest(cookie), csrf_token=secrets.token_urlsafe(32),
                             created_at=now, expires_at=now + timedelta(seconds=ttl_s))
    session.add(row)
    session.execute(delete(models.AuthSession).where(models.AuthSession.expires_at <= now))
    session.flush()
    return user, row, cookie


def logout(session: Session, session_id: int) -> None:
    session.execute(delete(models.AuthSession).where(models.AuthSession.id == session_id))


FIRST_ADMIN = "admin"


def bootstrap(factory: sessionmaker[Session]) -> str | None:
    """On a database without users: create the user ``admin`` (role admin, no password) and
    return its first API token (to be shown once); None when there are users already."""
    with factory() as session:
        if session.scalar(select(models.User.id).limit(1)) is not None:
            return None
        try:
            user = add_user(session, FIRST_ADMIN, "admin")
            _, token = issue_token(session, user, "created at first start")
            session.commit()
        except ApiError:  # another process on the same database created it first
            return None
        return token


def ensure_user_token(factory: sessionmaker[Session], name: str, role: str, password: str | None = None,
                      label: str = "") -> str:
    """A new API token of user ``name``, created with ``role`` (and ``password``) if missing:
    how tests, benchmarks and demos act as a given person on a service they started."""
    with factory() as session:
        user = session.scalar(select(models.User).where(models.User.name == name))
        if user is None:
            user = add_user(session, name, role, password)
        _, token = issue_token(session, user, label)
        session.commit()
        return token
