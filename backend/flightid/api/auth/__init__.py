"""Accounts and roles of the service: users, API tokens, browser sessions, CSRF.

The routes use ONE dependency, :func:`require` (aliases :data:`CurrentUser`, :data:`Reviewer`,
:data:`Admin`), which hands them the authenticated :class:`Principal`. The checks themselves run
in :class:`~flightid.api.auth.guard.Guard` before any body is read (credentials, Origin, CSRF,
body type, least role by method); :func:`install` adds it, the login/logout/me routes and the
user administration routes to the app.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Annotated, Any

from fastapi import Depends, Request
from fastapi.security import APIKeyCookie, HTTPBearer

from flightid.api.auth.accounts import ROLES, Principal, bootstrap
from flightid.api.auth.guard import SESSION_COOKIE, Guard, is_loopback
from flightid.api.problems import ApiError
from flightid.errors import FlightIdError

if TYPE_CHECKING:
    from fastapi import FastAPI

    from flightid.api.settings import Settings

__all__ = ["ROLES", "Admin", "CurrentUser", "Guard", "Principal", "Reviewer", "bootstrap", "check_settings",
           "install", "require"]

# Declared for the OpenAPI document only (the guard has checked the credentials already).
_bearer = HTTPBearer(auto_error=False, description="an API token (flightid users token NAME)")
_cookie = APIKeyCookie(name=SESSION_COOKIE, auto_error=False, description="the browser session (POST /api/auth/login)")

RESPONSES: dict[int | str, dict[str, Any]] = {
    401: {"description": "no, unknown or revoked credentials (problem document)"},
    403: {"description": "the role does not allow it, or a browser request without a valid CSRF token or "
               "from another origin (problem document)"},
    415: {"description": "a request body that is neither JSON nor multipart (problem document)"},
}


def current_user(request: Request, _t: Annotated[Any, Depends(_bearer)] = None,
                 _c: Annotated[Any, Depends(_cookie)] = None) -> Principal:
    user = getattr(request.state, "user", None)
    if user is None:
        raise ApiError(401, "not_authenticated", "sign in (session cookie) or send 'Authorization: Bearer <token>'")
    return user


def require(role: str) -> Callable[..., Principal]:
    """The dependency: the authenticated principal, 403 unless its role is ``role`` or above."""
    if role not in ROLES:
        raise ValueError(role)

    def dependency(user: Annotated[Principal, Depends(current_user)]) -> Principal:
        if not user.can(role):
            raise ApiError(403, "forbidden", f"{user.name} is a {user.role}: this needs the {role} role", role=user.role)
        return user

    return dependency


CurrentUser = Annotated[Principal, Depends(require("viewer"))]
Engineer = Annotated[Principal, Depends(require("engineer"))]
Reviewer = Annotated[Principal, Depends(require("reviewer"))]
Admin = Annotated[Principal, Depends(require("admin"))]


def check_settings(settings: Settings) -> None:
    """``no_auth`` only on a loopback host (exit 2 / refusal to start otherwise)."""
    if settings.no_auth and not is_loopback(settings.host):
        raise FlightIdError("no_auth_not_loopback", f"--no-auth serves without accounts and is allowed on a "
                            f"loopback host only, not {settings.host!r}", field="host")


def install(app: FastAPI) -> None:
    """The account routes. The :class:`Guard` middleware is added by the app, where it belongs
    in the middleware order."""
    from flightid.api.auth import routes
    from flightid.api.problems import COMMON_RESPONSES, responses

    app.include_router(routes.router, responses={**COMMON_RESPONSES, **RESPONSES})
    # users: an unknown name is 404, a name taken or revoked 409
    app.include_router(routes.users, responses={**COMMON_RESPONSES, **RESPONSES, **responses(409)})
