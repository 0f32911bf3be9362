"""Every point-model field the frontend reads is declared in the service's OpenAPI schema
(issue 18): the fields are collected from frontend/js by a regex over the property accesses on
point-model objects (``pm.<field>``, ``plots.<field>``) plus an explicit list of the fields read
through rows and nested objects; each must be a property of the schema the endpoint declares,
and every number of the point model there says its unit (in its name or its description)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest

from flightid.api.app import create_app
from flightid.api.settings import Settings

ROOT = Path(__file__).resolve().parents[2]
JS = sorted((ROOT / "frontend" / "js").rglob("*.js"))

# object in the frontend -> (schema it is an instance of, regex of its property accesses)
ACCESSES = {
    "PointModelDetail": re.compile(r"\bpm\.([A-Za-z_]\w*)"),        # GET /api/point-models/{id}
    "PointModelPlots": re.compile(r"\bplots\.([A-Za-z_]\w*)"),      # GET /api/dashboard/point-models/{id}/plots
}
EXPLICIT = {
    # rows of the review view's tables (frontend/js/views/review.js), read as p.x, m.x, c.x, v.x
    "ParameterRow": {"name", "value", "unit", "cr_percent", "cr_colored_percent",
                     "insensitivity_percent", "status", "flags"},
    "ModeRow": {"name", "damping", "frequency_radps", "eigenvalue"},
    "CostRow": {"response", "j"},
    "VerificationRow": {"record", "jrms", "time_s", "outputs", "inputs"},
    # the stored point model (include=data, the results.json point_models entry)
    "PointModel": {"id", "test_point", "loading", "axis", "trim", "parameters", "costs", "bands",
                   "j_ave", "j_total", "modes", "flags", "structure_log", "verification",
                   "responses", "method", "diagnostics", "records", "sensor_corrections"},
    "Parameter": {"value", "unit", "status", "cr_percent", "cr_scaled_percent",
                  "cr_colored_percent", "insensitivity_percent"},
    "ModeEntry": {"name", "damping", "frequency_radps", "eigenvalue", "roots"},
    "Verification": {"jrms", "details", "time_histories", "records"},
    "FittedResponse": {"name", "output", "input", "freq_radps", "mag_db", "phase_deg", "coherence",
                       "fit_mag_db", "fit_phase_deg", "band_radps", "cost"},
}
UNIT_SUFFIXES = ("_ft", "_deg", "_radps", "_s", "_percent", "_psf", "_ftps", "_lbf", "_db", "_ms")


@pytest.fixture(scope="module")
def schema(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    app = create_app(Settings(data_dir=tmp_path_factory.mktemp("openapi") / "data", workers=0))
    try:
        return app.openapi()
    finally:
        app.state.flightid.engine.dispose()


def _components(schema: dict[str, Any]) -> dict[str, Any]:
    return schema["components"]["schemas"]


def _frontend_reads() -> dict[str, set[str]]:
    found: dict[str, set[str]] = {name: set() for name in ACCESSES}
    for path in JS:
        # module paths ("../plots.js") are not property accesses
        text = re.sub(r"^\s*import .*$", "", path.read_text(encoding="utf-8"), flags=re.MULTILINE)
        for name, rx in ACCESSES.items():
            found[name] |= set(rx.findall(text))
    return found


def test_the_regex_finds_what_the_review_view_reads() -> None:
    reads = _frontend_reads()
    assert {"test_point", "axis", "loading", "j_ave", "status", "version"} <= reads["PointModelDetail"]
    assert {"parameters", "costs", "modes", "fits", "verification", "guidelines"} <= reads["PointModelPlots"]


def test_every_point_model_field_the_frontend_reads_is_declared(schema: dict[str, Any]) -> None:
    comps = _components(schema)
    wanted = {k: set(v) for k, v in EXPLICIT.items()}
    for name, fields in _frontend_reads().items():
        wanted.setdefault(name, set()).update(fields)
    missing = {name: sorted(f for f in fields if f not in comps.get(name, {}).get("properties", {}))
               for name, fields in wanted.items()}
    assert not {k: v for k, v in missing.items() if v}, missing


def test_the_endpoints_declare_these_schemas(schema: dict[str, Any]) -> None:
    def ref(path: str) -> str:
        body = schema["paths"][path]["get"]["responses"]["200"]["content"]["application/json"]["schema"]
        return body["$ref"].rsplit("/", 1)[-1]

    assert ref("/api/point-models/{pm_id}") == "PointModelDetail"
    assert ref("/api/dashboard/point-models/{pm_id}/plots") == "PointModelPlots"
    detail = _components(schema)["PointModelDetail"]["properties"]
    assert "Parameter" in str(detail["parameters"]) and "ModeEntry" in str(detail["modes"])


def test_point_model_numbers_state_their_unit(schema: dict[str, Any]) -> None:
    """Every number field of the point-model schemas names its unit or describes it."""
    comps = _components(schema)
    bare = []
    for name in ("PointModel", "Parameter", "TrimValues", "ModeEntry", "PointModelDetail", "ParameterRow",
                 "ModeRow", "FittedResponse", "Verification", "StructureLogRow"):
        for field, spec in comps[name]["properties"].items():
            numeric = "number" in str(spec) and "$ref" not in str(spec)
            if numeric and not spec.get("description") and not field.endswith(UNIT_SUFFIXES) \
                    and field not in ("mach",):
                bare.append(f"{name}.{field}")
    assert not bare, bare


def test_answers_are_instances_of_the_declared_schemas(service) -> None:  # noqa: ANN001
    """The point-model detail and the review plots of a stored point model validate against the
    models the OpenAPI schema declares for them (what is declared is what is sent)."""
    from apihelpers import upload_campaign
    from test_point_models import results, seed

    from flightid.api.schemas import PointModelDetail, PointModelPlots
    from flightid.results import PointModel

    campaign = upload_campaign(service.client)
    ids = seed(service, results(), campaign["id"])
    detail = service.client.get(f"/api/point-models/{ids[0]}", params={"include": ["data"]})
    assert detail.status_code == 200, detail.text
    got = PointModelDetail.model_validate(detail.json())
    assert got.parameters["Mq"].unit == "1/s" and isinstance(got.data, PointModel)
    plots = service.client.get(f"/api/dashboard/point-models/{ids[0]}/plots")
    assert plots.status_code == 200, plots.text
    rows = PointModelPlots.model_validate(plots.json())
    assert {p.name for p in rows.parameters} == {"Mq", "Mde"} and rows.modes[0].frequency_radps == 3.2
