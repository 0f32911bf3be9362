"""Read endpoints shaped for the dashboard's plots (issue 8); the logic lives in
``flightid.api.services.dashboard``."""

from __future__ import annotations

from fastapi import APIRouter

router = APIRouter(prefix="/api", tags=["dashboard"])
