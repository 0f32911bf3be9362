"""Fixtures of the API tests: a service on a temporary data directory (workers = 0, the test
drains the queue). The helpers live in ``apihelpers``."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from apihelpers import EXTRA, MAX_UPLOAD, Service
from flightid.api.app import create_app
from flightid.api.settings import Settings


@pytest.fixture
def service(tmp_path: Path) -> Iterator[Service]:
    settings = Settings(data_dir=tmp_path / "data", workers=0, extra_executors=EXTRA, max_upload_bytes=MAX_UPLOAD)
    app = create_app(settings)
    with TestClient(app) as client:
        yield Service(app, client, settings.data_dir)
    app.state.flightid.engine.dispose()
