"""The parameters of each built-in job kind, as pydantic models checked at ``POST /jobs``.

A job whose parameters do not fit its kind's model is refused with 422 before it is queued (it
could only fail later, in a worker): one problem per bad value, each naming the field as
``params.<name>[<index>].<key>`` and with the code of the field (``json_schema_extra["code"]``,
else ``bad_param``). Unknown parameter names are refused before the model sees them
(``unknown_param``, :func:`flightid.api.services.jobs.create_job`). The executor still receives
the parameters as sent (JSON), so a job's cache key does not change with the model.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, ValidationInfo, field_validator

from flightid.errors import FlightIdError, Problem

MAX_POINT_MODEL_ID = 2**63 - 1

Axis = Literal["longitudinal", "lateral"]


class JobParams(BaseModel):
    """Base of the kinds' parameter models: nothing else is accepted."""

    model_config = ConfigDict(extra="forbid", frozen=True)


def point_model_ids(ids: Any, field: str) -> list[int]:
    """``ids`` as a parameter naming point models to stitch: a non-empty list of distinct ids
    (whether they are accepted point models of the job's campaign is the service's check,
    :func:`flightid.api.services.point_models.check_accepted`); else FlightIdError
    ``invalid_point_model_ids`` naming ``field``."""
    if (not isinstance(ids, list) or not ids
            or not all(isinstance(i, int) and not isinstance(i, bool) and 0 < i <= MAX_POINT_MODEL_ID
                       for i in ids)):
        raise FlightIdError("invalid_point_model_ids", f"{field} must be a non-empty list of ids of accepted "
                            "point models (GET /api/point-models?status=accepted), not point-model documents",
                            field=field)
    if len(set(ids)) != len(ids):
        raise FlightIdError("invalid_point_model_ids", f"{field} names a point model twice", field=field)
    return ids


def _ids(value: Any, info: ValidationInfo) -> list[int]:
    return point_model_ids(value, f"params.{info.field_name}")


def _identification(value: Any) -> Any:
    """``[[identification]]``-like tables parse as the manifest's do; the problems (FlightIdError,
    not a pydantic error: it names every bad key) pass through pydantic unchanged."""
    if value is not None:
        from flightid.io.campaign import identification_specs

        identification_specs(value, None, prefix="params.")
    return value


class ValidateParams(JobParams):
    """``validate``: no parameters."""


class PipelineParams(JobParams):
    """``pipeline``: the whole campaign (:func:`flightid.pipeline.run_pipeline`)."""

    only_approved: list[int] | None = Field(
        None, description="ids of accepted point models of the campaign to stitch instead of identifying")
    identification: list[dict[str, Any]] | None = Field(
        None, description="[[identification]] tables replacing the manifest's of the same test point and axis")

    @field_validator("identification", mode="before")
    @classmethod
    def check_identification(cls, value: Any) -> Any:
        return _identification(value)

    @field_validator("only_approved", mode="before")
    @classmethod
    def check_ids(cls, value: Any, info: ValidationInfo) -> list[int]:
        return _ids(value, info)


class StageParams(PipelineParams):
    """``frequency_responses``, ``identify``, ``verify``, ``lss``, ``validate_stitched``: one
    stage of the pipeline (:func:`flightid.pipeline.run_identify` and its siblings)."""

    test_points: list[str] | None = Field(None, description="test point ids to run (default: all)")
    axes: list[Axis] | None = Field(None, description="axes to identify (default: both)")


class StitchParams(JobParams):
    """``stitch``: a stitched model from accepted point models."""

    point_model_ids: list[int] = Field(
        description="ids of accepted point models of the campaign", json_schema_extra={"code": "invalid_point_model_ids"})
    etags: list[str] | None = Field(None, description="their ETags when the client read them")

    @field_validator("point_model_ids", mode="before")
    @classmethod
    def check_ids(cls, value: Any, info: ValidationInfo) -> list[int]:
        return _ids(value, info)


def _field(loc: tuple[int | str, ...]) -> str:
    out = "params"
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else f".{part}"
    return out


def _code(model: type[BaseModel], loc: tuple[int | str, ...]) -> str:
    info = model.model_fields.get(str(loc[0])) if loc else None
    extra = info.json_schema_extra if info is not None else None
    code = extra.get("code") if isinstance(extra, dict) else None
    return code if isinstance(code, str) else "bad_param"


def check_params(model: type[BaseModel], params: Mapping[str, Any]) -> BaseModel:
    """``params`` validated by ``model``; FlightIdError with one problem per bad value otherwise.

    Examples
    --------
    >>> check_params(StageParams, {"axes": ["longitudinal"]}).axes
    ['longitudinal']
    >>> try:
    ...     check_params(StageParams, {"axes": ["pitch"]})
    ... except FlightIdError as err:
    ...     print(err.code, err.problem.field)
    bad_param params.axes[0]
    """
    try:
        return model.model_validate(dict(params))
    except ValidationError as err:
        problems = [Problem(_code(model, tuple(e["loc"])), f"{_field(tuple(e['loc']))}: {e['msg']}",
                            field=_field(tuple(e["loc"]))) for e in err.errors()]
        raise FlightIdError.from_problems(problems) from None
