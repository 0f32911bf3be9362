"""Schemathesis against the app (issue 17): every operation of the OpenAPI with generated valid
and invalid requests, and the stateful phase (links between operations), all checks, a fixed
seed and bounded examples: no server error, every answer (status, content type, body,
headers) as the OpenAPI documents it, schema-valid requests accepted, invalid ones refused."""

from __future__ import annotations

import atexit
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest
import schemathesis
from apihelpers import EXTRA, bearer, upload_campaign
from hypothesis import HealthCheck, seed, settings

from flightid.api.app import create_app
from flightid.api.settings import Settings

SEED = 17
EXAMPLES = 12
STATEFUL_EXAMPLES = 10


def build_app():
    """A service on a temporary data directory with no rate limit (the run sends hundreds of
    requests) and one campaign, so that generated ids sometimes exist. Built when the module
    is collected: the operations to test come from its OpenAPI."""
    from fastapi.testclient import TestClient

    root = Path(tempfile.mkdtemp(prefix="flightid-schemathesis-"))
    atexit.register(shutil.rmtree, root, ignore_errors=True)
    data_dir = root / "data"
    settings = Settings(data_dir=data_dir, workers=0, extra_executors=EXTRA, rate_limit_per_s=0,
                        max_active_jobs_per_client=0, max_upload_bytes=2_000_000)
    app = create_app(settings)
    with TestClient(app, headers=bearer(app.state.flightid.initial_admin_token)) as client:
        upload_campaign(client)
    return app


APP = build_app()
CONFIG = f"""
seed = {SEED}
# every call as the first admin: the accounts have their own tests (test_auth.py)
headers = {{ Authorization = "Bearer {APP.state.flightid.initial_admin_token}" }}

# The schema cannot say what a valid record file, campaign archive, JSON form field or job
# parameter of a kind is: a schema-valid request there may be refused with a named 422.
[[operations]]
include-name = ["POST /api/records", "POST /api/campaigns/upload", "POST /api/dashboard/records/preview",
                "POST /api/jobs"]
checks.positive_data_acceptance.expected-statuses = ["2xx", "3xx", "401", "403", "404", "409", "413", "422", "429"]

# A review needs the ETag just read (If-Match): without it 428, with an old one 412.
[[operations]]
include-name = ["POST /api/point-models/{{pm_id}}/review"]
checks.positive_data_acceptance.expected-statuses = ["2xx", "401", "403", "404", "409", "412", "428", "429"]
"""
schema = schemathesis.openapi.from_asgi("/openapi.json", APP, config=schemathesis.config.SchemathesisConfig.from_str(CONFIG))


@pytest.fixture(scope="module", autouse=True)
def _dispose_engine() -> Iterator[None]:
    yield
    APP.state.flightid.engine.dispose()


@schema.parametrize()
@seed(SEED)
@settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None,
          suppress_health_check=list(HealthCheck))
def test_every_operation_answers_as_documented(case):
    case.call_and_validate()


def test_stateful_links_answer_as_documented():
    machine = schema.as_state_machine()
    machine.run(settings=settings(max_examples=STATEFUL_EXAMPLES, stateful_step_count=8, deadline=None,
                                  derandomize=True, database=None, suppress_health_check=list(HealthCheck)))
