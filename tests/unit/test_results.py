"""The typed result tree (flightid.results): a stored schema-1 results.json reads and writes back
unchanged, the types refuse unknown keys where the layout is fixed, NaN is written null."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from pydantic import ValidationError

from flightid.errors import FlightIdError
from flightid.results import (
    SCHEMA_VERSION,
    Diagnostics,
    Parameter,
    PipelineResult,
    PointModel,
    point_model,
)

SCHEMA1 = Path(__file__).resolve().parents[1] / "data" / "results_schema1.json"
"""The quick campaign's results.json (schema 1) cut to TP3's two point models, curves
decimated to about 12 points."""


def test_schema1_file_reads_and_writes_back_unchanged() -> None:
    raw = json.loads(SCHEMA1.read_text(encoding="utf-8"))
    assert raw["schema_version"] == 1
    result = PipelineResult.from_json(SCHEMA1)
    assert result.to_json() == raw
    assert PipelineResult.from_json(raw) == result
    lon = next(pm for pm in result.point_models if pm.axis == "longitudinal")
    assert lon.id == "TP3/heavy/longitudinal" and lon.trim.vtas_ftps is not None
    mq = lon.parameters["Mq"]
    assert mq.unit == "1/s" and mq.status == "free" and mq.value is not None and mq.value < 0
    assert mq.cr_percent is not None and mq.cr_percent > 0
    assert lon.modes and lon.modes[0].frequency_radps is not None
    assert lon.costs and math.isclose(lon.j_ave or 0.0, sum(v or 0.0 for v in lon.costs.values())
                                      / len(lon.costs), rel_tol=1e-9)
    assert lon.verification.jrms and lon.responses and lon.responses[0].freq_radps
    assert result.stitched is not None and result.stitched.anchors == ["TP1", "TP3"]
    assert result.stitched.checks is not None and result.stitched.checks.export_enabled is True


def test_schema_version_newer_than_this_version_is_refused() -> None:
    raw = json.loads(SCHEMA1.read_text(encoding="utf-8"))
    raw["schema_version"] = SCHEMA_VERSION + 1
    with pytest.raises(FlightIdError) as err:
        PipelineResult.from_json(raw)
    assert err.value.code == "unknown_schema"


def test_types_are_frozen_keyword_only_and_closed() -> None:
    p = Parameter(value=-1.5, unit="1/s", status="free", cr_percent=3.0)
    with pytest.raises(ValidationError):
        p.value = 2.0  # type: ignore[misc]
    with pytest.raises(TypeError):
        Parameter(-1.5, "1/s", "free")  # type: ignore[misc]
    with pytest.raises(ValidationError, match="bogus"):
        PointModel(id="TP1/heavy/lateral", test_point="TP1", loading="heavy", axis="lateral",
                   bogus=1)  # type: ignore[call-arg]
    with pytest.raises(ValidationError):
        Parameter(value=1.0, unit="1/s", status="unknown")  # type: ignore[arg-type]


def test_nan_is_written_null_and_unset_fields_are_left_out() -> None:
    p = Parameter(value=float("nan"), unit="s", status="free", cr=float("inf"))
    assert p.to_json() == {"value": None, "unit": "s", "status": "free", "cr": None}
    json.dumps(p.to_json(), allow_nan=False)


def test_transient_path_fields_and_diagnostics() -> None:
    """The fields the transient path adds (method, method_reason, held_out_records, the
    adequacy diagnostics of flightid.identify.diagnostics) are typed."""
    diag = {"method": "output_error", "correlated_pairs": [["Zw", "Mw", 0.93]],
            "condition_number": 1.2e3, "correction_factors": {"Mq": 1.4, "Zw": None},
            "whiteness": [0.1, 0.3], "prediction": {"d3": {"jrms": 0.5, "theil": {"q": 0.2}}},
            "input_band_radps": {"de": [0.5, 12.0], "df": None}, "modes_outside_band": [],
            "inadequate": ["data inadequate for Zw and Mw separately: correlation +0.930"],
            "options": {"x0": True, "bias": False}}
    pm = point_model({"id": "TP3/heavy/longitudinal", "test_point": "TP3", "loading": "heavy",
                      "axis": "longitudinal", "method": "output_error", "diagnostics": diag,
                      "method_reason": "no sweep of 20 s", "held_out_records": ["d3"]})
    assert isinstance(pm.diagnostics, Diagnostics)
    assert pm.diagnostics.condition_number == 1.2e3 and pm.diagnostics.inadequate
    assert pm.to_json()["diagnostics"] == diag
    with pytest.raises(FlightIdError) as err:
        point_model({"id": "x", "test_point": "TP3", "loading": "heavy", "axis": "lateral",
                     "parameters": {"Lp": {"value": 1.0}}})
    assert err.value.code == "bad_point_model" and "parameters.Lp.unit" in str(err.value)


def test_every_field_has_a_description_or_says_its_unit_in_its_name() -> None:
    """OpenAPI shows what each number is: a number field either names its unit (``_ft``,
    ``_deg``, ``_radps`` ...) or describes it."""
    from flightid.results import ModeEntry, Parameter, PointModel, TrimValues

    unit_suffixes = ("_ft", "_deg", "_radps", "_s", "_percent", "_psf", "_ftps", "_lbf", "_db")
    for model in (Parameter, TrimValues, ModeEntry, PointModel):
        for name, f in model.model_fields.items():
            text = str(f.annotation)
            if "float" not in text or "list" in text or "dict" in text:
                continue
            assert f.description or name.endswith(unit_suffixes) or name in ("mach",), \
                (model.__name__, name)
