"""/api/auth (sign in, sign out, who am I) and /api/users (administration, admin role)."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Literal

from fastapi import APIRouter, Path, Request, Response
from pydantic import BaseModel, ConfigDict, Field

from flightid.api.auth import Admin, CurrentUser
from flightid.api.auth import accounts as acc
from flightid.api.auth.guard import CSRF_COOKIE, SESSION_COOKIE
from flightid.api.deps import ReadDb, State, WriteDb

Role = Literal["viewer", "engineer", "reviewer", "admin"]
UserName = Annotated[str, Path(min_length=1, max_length=100)]


class PasswordLogin(BaseModel):
    """A user's name and password."""

    model_config = ConfigDict(extra="forbid")
    name: str = Field(min_length=1, max_length=100)
    password: str = Field(min_length=1, max_length=1000)


class TokenLogin(BaseModel):
    """An API token (the first admin has only the token ``serve`` printed)."""

    model_config = ConfigDict(extra="forbid")
    token: str = Field(min_length=1, max_length=200)


LoginIn = PasswordLogin | TokenLogin
"""A name and password, or an API token: one of the two, as the OpenAPI's ``anyOf`` says."""


class WhoOut(BaseModel):
    name: str
    role: Role
    via: Literal["token", "session", "none"] = Field(description="token, session cookie, or none (--no-auth)")


class MeOut(BaseModel):
    user: WhoOut | None = Field(description="None when nobody is signed in")


class UserCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str = Field(min_length=1, max_length=100, pattern=acc.NAME_RE.pattern,
                      description="letters, digits, spaces or . _ @ -, starting with a letter or digit")
    role: Role
    password: str | None = Field(None, min_length=acc.MIN_PASSWORD_CHARS, max_length=1000,
                                 description="none: a token-only account")


class UserOut(BaseModel):
    name: str
    role: Role
    active: bool
    has_password: bool
    n_tokens: int = Field(description="tokens not revoked")
    created_at: datetime


class TokenCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")
    label: str = Field("", max_length=200)


class TokenOut(BaseModel):
    id: int
    label: str
    created_at: datetime
    token: str = Field(description="shown this once: only its hash is stored")


router = APIRouter(prefix="/api/auth", tags=["accounts"])
users = APIRouter(prefix="/api/users", tags=["accounts"])


def _who(user: acc.Principal | None) -> MeOut:
    return MeOut(user=WhoOut(name=user.name, role=user.role, via=user.via) if user else None)


@router.post("/login", response_model=MeOut)
def login(body: LoginIn, request: Request, response: Response, state: State, db: WriteDb) -> MeOut:
    """Open a browser session: an HttpOnly SameSite=Strict session cookie and the CSRF cookie whose
    value every changing request sends back as ``X-CSRF-Token`` (both Secure over https)."""
    if isinstance(body, PasswordLogin):
        user, row, cookie = acc.login(db, body.name, body.password, None, state.settings.session_ttl_s)
    else:
        user, row, cookie = acc.login(db, None, None, body.token, state.settings.session_ttl_s)
    db.commit()
    secure = state.settings.cookie_secure or request.url.scheme == "https"
    age = int(state.settings.session_ttl_s)
    response.set_cookie(SESSION_COOKIE, cookie, max_age=age, path="/", secure=secure, httponly=True, samesite="strict")
    response.set_cookie(CSRF_COOKIE, row.csrf_token, max_age=age, path="/", secure=secure, samesite="strict")
    return _who(acc.principal(user, "session", row))


@router.post("/logout", status_code=204)
def logout(user: CurrentUser, db: WriteDb) -> Response:
    """End the browser session (a token stays valid: revoke it instead)."""
    if user.session_id is not None:
        acc.logout(db, user.session_id)
        db.commit()
    response = Response(status_code=204)
    for name in (SESSION_COOKIE, CSRF_COOKIE):
        response.delete_cookie(name, path="/")
    return response


@router.get("/me", response_model=MeOut)
def me(request: Request) -> MeOut:
    """Who is signed in (``user`` null when nobody: the dashboard then shows its login view)."""
    return _who(getattr(request.state, "user", None))


def _user_out(user, n_tokens: int) -> UserOut:
    return UserOut(name=user.name, role=user.role, active=user.active, has_password=user.password_hash is not None,
                   n_tokens=n_tokens, created_at=user.created_at)


@users.get("", response_model=list[UserOut])
def list_users(_admin: Admin, db: ReadDb) -> list[UserOut]:
    return [_user_out(u, n) for u, n in acc.list_users(db)]


@users.post("", status_code=201, response_model=UserOut)
def add_user(body: UserCreate, _admin: Admin, db: WriteDb) -> UserOut:
    user = acc.add_user(db, body.name, body.role, body.password)
    db.commit()
    return _user_out(user, 0)


@users.delete("/{name}", status_code=204)
def revoke_user(name: UserName, _admin: Admin, db: WriteDb) -> Response:
    """Disable the account: its tokens and sessions stop working; the audit trail keeps its name."""
    acc.revoke_user(db, acc.get_user(db, name))
    db.commit()
    return Response(status_code=204)


@users.post("/{name}/tokens", status_code=201, response_model=TokenOut)
def issue_token(name: UserName, body: TokenCreate, _admin: Admin, db: WriteDb) -> TokenOut:
    row, token = acc.issue_token(db, acc.get_user(db, name), body.label)
    db.commit()
    return TokenOut(id=row.id, label=row.label, created_at=row.created_at, token=token)


@users.delete("/{name}/tokens/{token_id}", status_code=204)
def revoke_token(name: UserName, token_id: Annotated[int, Path(ge=1, le=2**63 - 1)], _admin: Admin,
                 db: WriteDb) -> Response:
    acc.revoke_token(db, acc.get_user(db, name), token_id)
    db.commit()
    return Response(status_code=204)
