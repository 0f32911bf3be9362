"""The typed result tree of the campaign pipeline: what ``results.json`` holds (docs/formats.md
§9).

    result = run_pipeline("campaign.toml", "out/")      # a PipelineResult
    pm = result.point_models[0]                         # a PointModel
    pm.parameters["Mq"].value, pm.parameters["Mq"].unit, pm.parameters["Mq"].cr_percent
    result.to_json()                                    # the dict written to results.json
    PipelineResult.from_json("out/results.json")        # read back (any schema up to this one)

Every model is a frozen pydantic model (keyword-only construction). Where the structure is
fixed the models forbid unknown keys, so a renamed key fails where it is made, not three layers
later in the dashboard; deep figure and curve payloads (checks, LSS windows, frequency-response
figures, the stitched tables) are typed more loosely as JSON values. Units are in the field
names (``freq_radps``, ``alt_ft``) or in the field's description; the OpenAPI schema of the
service shows both. Adding an optional field is one line: ``name: type | None = None``.

Serialization: :meth:`PipelineResult.to_json` gives strict JSON (NaN and inf written null, as
:func:`flightid.jsonutil.jsonable` does) with exactly the keys that were set, so a model read from a
file writes the same file back. ``schema_version`` is :data:`SCHEMA_VERSION`;
:meth:`PipelineResult.from_json` reads every version up to it (:func:`upgrade`).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, JsonValue, ValidationError

from flightid.errors import FlightIdError

SCHEMA_VERSION: int = 1
"""The ``schema_version`` written; :func:`upgrade` reads this and every earlier version."""

Number = float | None
"""A float that JSON may carry as null (NaN, inf, or not computed)."""
Complex = tuple[Number, Number]
"""A complex number as [re, im] (1/s for eigenvalues)."""
Curve = list[Number]
Status = Literal["free", "fixed", "eliminated", "constrained"]


class _Model(BaseModel):
    """A frozen, keyword-only record whose keys are fixed (unknown keys are an error)."""

    model_config = ConfigDict(frozen=True, extra="forbid", protected_namespaces=(),
                              ser_json_inf_nan="null")

    def to_json(self) -> dict[str, Any]:
        """Strict-JSON dict of the fields that were set (NaN/inf as None)."""
        return json.loads(self.model_dump_json(exclude_unset=True, by_alias=True))


class _Open(_Model):
    """A frozen record with named fields that also keeps keys it does not name (payloads whose
    producers add entries over time, e.g. per-check figures)."""

    model_config = ConfigDict(frozen=True, extra="allow", protected_namespaces=(),
                              ser_json_inf_nan="null")


# --- point models ------------------------------------------------------------------------------

class Parameter(_Model):
    """One row of the parameter table (docs/method.md §8, Table 2). Bounds are in percent of
    |value| and None when the parameter is not free (constrained parameters carry the bounds
    propagated through their constraint)."""

    value: Number = Field(description="Estimate, in ``unit``")
    unit: str = Field(description="Unit of value, cr and insensitivity (Table 2 convention, e.g. "
                      "'1/s', 'ft/s^2/deg', 'rad/s^2/(ft/s)', 's')")
    status: Status = Field(description="free | fixed | eliminated | constrained")
    cr_percent: Number = Field(None, description="H-based (CIFER) Cramer-Rao bound, % of |value|")
    cr_scaled_percent: Number = Field(None, description="Residual-scaled Cramer-Rao bound, % of |value|")
    cr_colored_percent: Number = Field(None, description="Cramer-Rao bound corrected for colored residuals "
                                       "(predicts the scatter), % of |value|")
    insensitivity_percent: Number = Field(None, description="Insensitivity, % of |value|")
    cr: Number = Field(None, description="Cramer-Rao bound, in ``unit``")
    insensitivity: Number = Field(None, description="Insensitivity, in ``unit``")
    note: str | None = Field(None, description="Why the value is what it is, when not identified")


class TrimValues(_Model):
    """The reference condition of a point model: measured means over the trim window and the
    Eq. 7/8 reference velocities."""

    alpha_deg: Number = Field(None, description="Angle of attack, deg (vane scale corrected)")
    theta_deg: Number = Field(None, description="Pitch attitude, deg")
    phi_deg: Number = Field(None, description="Bank angle, deg")
    beta_deg: Number = Field(None, description="Sideslip, deg")
    vtas_ftps: Number = Field(None, description="True airspeed, ft/s")
    alt_ft: Number = Field(None, description="Pressure altitude, ft")
    mach: Number = Field(None, description="Mach number")
    qbar_psf: Number = Field(None, description="Dynamic pressure, lbf/ft^2")
    de_deg: Number = Field(None, description="Elevator, deg")
    df_deg: Number = Field(None, description="Flaperon (symmetric), deg")
    da_deg: Number = Field(None, description="Aileron, deg")
    dh_deg: Number = Field(None, description="Differential horizontal tail, deg")
    dr_deg: Number = Field(None, description="Rudder, deg")
    thrust_lbf: Number = Field(None, description="Thrust, lbf")
    kias: Number = Field(None, description="Indicated airspeed of the test point, kn")
    U0: Number = Field(None, description="Body-x trim velocity, ft/s")
    W0: Number = Field(None, description="Body-z trim velocity, ft/s")
    Theta0: Number = Field(None, description="Trim pitch attitude, rad")
    trim_source: str | None = Field(None, description="Record the trim was measured on")


class Correlation(_Model):
    """Parameter correlation matrix of the free parameters (dimensionless, -1..1)."""

    names: list[str] = Field(description="Row and column names (the free parameters)")
    matrix: list[list[Number]] = Field(description="Correlation coefficients, dimensionless")


class ConstraintRow(_Model):
    """A linear constraint ``parameter = c0 + sum(coef * other)`` (Eq. 11, LSS)."""

    parameter: str
    equation: dict[str, Number] = Field(description="``c0`` (in the parameter's unit) and the "
                                        "coefficient of each other parameter")


class ModeEntry(_Model):
    """A mode of the identified model (Table 3)."""

    name: str = Field(description="e.g. 'short period', 'phugoid', 'Dutch roll', 'roll', 'spiral'")
    damping: Number = Field(description="Damping ratio zeta, dimensionless (None for a real root)")
    frequency_radps: Number = Field(description="Natural frequency |lambda|, rad/s")
    eigenvalue: Complex = Field(description="The root with the largest imaginary part, [re, im] 1/s")
    roots: list[Complex] = Field(description="Every root of the mode, [re, im] 1/s")
    oscillatory: bool
    stable: bool


class Flags(_Model):
    """The guideline checks of the identification (docs/method.md §8.5)."""

    j_ave_ok: bool = Field(description="J_ave at most the guideline (100)")
    high_cost_responses: list[str] = Field(description="Responses with J above the guideline (200)")
    high_cr: list[str] = Field(description="Free parameters with a CR bound above 20 %")
    high_insensitivity: list[str] = Field(description="Free parameters with an insensitivity above 10 %")
    correlated_pairs: list[list[str | float]] = Field(description="Parameter pairs with |r| above 0.9 "
                                                      "[a, b] or [a, b, r]")
    all_ok: bool


class StructureLogRow(_Model):
    """One step of the structure determination (docs/method.md §8.6)."""

    step: int
    parameter: str | None = None
    action: str
    reason: str
    j_ave_before: Number = Field(None, description="J_ave before the step")
    j_ave_after: Number = Field(None, description="J_ave after the step")


class IdentificationConfig(_Model):
    """The parameter status the fit started from (defaults and manifest overrides)."""

    fixed: dict[str, Number] = Field(default_factory=dict, description="Fixed parameters and their values (own units)")
    constraints: list[ConstraintRow] = Field(default_factory=list)
    eliminated: list[str] = Field(default_factory=list)


class SensorCorrectionsOut(_Model):
    """Sensor corrections from the kinematic consistency checks (docs/method.md §5)."""

    lag_s: dict[str, Number] = Field(default_factory=dict, description="Time lag per channel, s")
    scale: dict[str, Number] = Field(default_factory=dict, description="Scale factor per channel, dimensionless")
    vane_lag_s: dict[str, Number] = Field(default_factory=dict, description="Vane lag (alpha, beta), s")


class FittedResponse(_Model):
    """One frequency response with its model fit, decimated to about 100 points (Fig. 16)."""

    name: str = Field(description="'output/input', e.g. 'q/de'")
    output: str
    input: str
    method: str = Field(description="Frequency-response method (conditioned | jio ...)")
    freq_radps: Curve = Field(description="Frequencies, rad/s")
    mag_db: Curve = Field(description="Measured magnitude, dB")
    phase_deg: Curve = Field(description="Measured phase (unwrapped), deg")
    coherence: Curve = Field(description="Coherence, dimensionless 0..1")
    fit_mag_db: Curve = Field(description="Model magnitude, dB")
    fit_phase_deg: Curve = Field(description="Model phase, deg (aligned to the data by whole turns)")
    band_radps: list[Number] = Field(description="Fit band [lo, hi], rad/s")
    cost: Number = Field(description="Cost J over the fit band, dimensionless")


class DroppedResponse(_Model):
    """A response left out of the fit, with why."""

    name: str
    reason: str


class VerificationDetail(_Open):
    """VERIFY of one record (docs/method.md §9); ``error`` instead when it could not run."""

    jrms: Number = Field(None, description="J_rms, dimensionless (guideline <= 1 to 2)")
    rms_per_output: dict[str, Number] | None = Field(None, description="RMS error per output, in the output's unit")
    input_bias: dict[str, Number] | None = Field(None, description="Fitted input bias per input, deg")
    output_shift: dict[str, Number] | None = Field(None, description="Fitted output shift per output, output's unit")
    error: str | None = None


class TimeHistory(_Model):
    """Measured and simulated time histories of a verification record (<= 1000 samples)."""

    time_s: Curve = Field(description="Time, s")
    measured: dict[str, Curve] = Field(description="Measured outputs, in their units")
    model: dict[str, Curve] = Field(description="Simulated outputs, in their units")
    inputs: dict[str, Curve] = Field(description="Inputs, deg (surfaces) or lbf (thrust)")


class Verification(_Model):
    """VERIFY of a point model on its test point's doublets."""

    jrms: dict[str, Number] = Field(default_factory=dict, description="J_rms per record, dimensionless")
    details: dict[str, VerificationDetail] = Field(default_factory=dict)
    time_histories: dict[str, TimeHistory] = Field(default_factory=dict)
    records: list[str] = Field(default_factory=list)


class Diagnostics(_Open):
    """Adequacy diagnostics of a fit, either path (docs/method.md §T6,
    :mod:`flightid.identify.diagnostics`)."""

    method: str | None = None
    correlated_pairs: list[list[str | float]] | None = Field(None, description="[a, b, r] with |r| > 0.9")
    condition_number: Number = Field(None, description="Condition number of the normalized information matrix")
    correction_factors: dict[str, Number] | None = Field(None, description="Corrected / ordinary bound per free parameter")
    whiteness: list[Number] | None = Field(None, description="Per residual channel, fraction of lags outside +-2/sqrt(N)")
    prediction: dict[str, dict[str, JsonValue]] | None = Field(None, description="Per held-out record: jrms, theil {output: coefficient} or a note")
    input_band_radps: dict[str, list[Number] | None] | None = Field(None, description="Per input, its excited band [lo, hi], rad/s")
    modes_outside_band: list[str] | None = None
    inadequate: list[str] | None = Field(None, description="The flags, each 'data inadequate for ...'")
    options: dict[str, JsonValue] | None = Field(None, description="Output-error options (x0, bias, ...)")


class Source(_Model):
    """Provenance of a point model that was reviewed (only_approved runs)."""

    model_id: int | str | None = None
    version: int | None = None
    reviewer: str | None = None
    approved_at: str | None = Field(None, description="ISO 8601 time of the accept decision")
    status: str | None = None


class PointModel(_Model):
    """One point model per (test point, loading, axis): ``point_models`` of results.json, the
    ``data`` of a stored point model (docs/formats.md §point models).

    Frozen and keyword-only; every field carries its unit in its name or description (the
    OpenAPI schema of the service shows them).

    Parameters
    ----------
    id : str
        ``'<test point>/<loading>/<axis>'``.
    test_point, loading, axis : str
        Where the model belongs; ``axis`` longitudinal (Eq. 7) or lateral (Eq. 8).
    parameters : dict of str to Parameter
        The parameter table: value, unit, status and the Cramér-Rao bounds.
    costs, bands, modes, flags, verification, diagnostics, method, ...
        The fit's costs per response, fit bands (rad/s), modes, guideline flags, VERIFY result,
        adequacy diagnostics and the identification method (the fields below).

    Returns
    -------
    PointModel
        Validated: an unknown field or a wrong type is refused.

    Examples
    --------
    >>> import flightid as fid
    >>> pm = fid.PointModel(id="TP3/heavy/longitudinal", test_point="TP3", loading="heavy",
    ...                     axis="longitudinal",
    ...                     parameters={"Mq": {"value": -1.2, "unit": "1/s", "status": "free",
    ...                                        "cr_percent": 4.1}})
    >>> pm.parameters["Mq"].value, pm.parameters["Mq"].unit
    (-1.2, '1/s')
    >>> pm.to_json()["parameters"]["Mq"]["cr_percent"]
    4.1
    """

    id: str = Field(description="'<test point>/<loading>/<axis>', e.g. 'TP3/heavy/longitudinal'")
    test_point: str
    loading: str
    axis: str = Field(description="Model axis: longitudinal (Eq. 7) or lateral (Eq. 8)")
    alt_ft: Number = Field(None, description="Trim pressure altitude, ft")
    kias: Number = Field(None, description="Indicated airspeed, kn")
    mach: Number = Field(None, description="Mach number")
    trim: TrimValues = Field(default_factory=TrimValues)
    structure: str | None = Field(None, description="Model structure (Eq. 7 'longitudinal' or Eq. 8 'lateral')")
    inputs: list[str] = Field(default_factory=list, description="Surfaces, deg")
    outputs: list[str] = Field(default_factory=list)
    parameters: dict[str, Parameter] = Field(default_factory=dict, description="Parameter table by name")
    free: list[str] = Field(default_factory=list, description="Names of the free parameters")
    correlation: Correlation | None = None
    constraints: list[ConstraintRow] = Field(default_factory=list)
    costs: dict[str, Number] = Field(default_factory=dict, description="Cost J per response 'output/input', dimensionless")
    bands: dict[str, list[Number]] = Field(default_factory=dict, description="Fit band [lo, hi] per response, rad/s")
    j_total: Number = Field(None, description="Total cost, dimensionless")
    j_ave: Number = Field(None, description="Average cost per response, dimensionless (guideline <= 100)")
    modes: list[ModeEntry] = Field(default_factory=list)
    eigenvalues: list[Complex] = Field(default_factory=list, description="[re, im], 1/s")
    flags: Flags | None = None
    structure_log: list[StructureLogRow] = Field(default_factory=list)
    config: IdentificationConfig | None = None
    sensor_corrections: SensorCorrectionsOut | None = None
    method: str | None = Field(None, description="Identification method: frequency_response | "
                               "fourier_output_error | output_error")
    diagnostics: Diagnostics = Field(default_factory=Diagnostics)
    records: list[str] = Field(default_factory=list, description="Records fitted")
    optimizer_message: str | None = None
    verification: Verification = Field(default_factory=Verification)
    provisional: bool | None = Field(None, description="True until reviewed (offline pipeline)")
    # the frequency-response path
    frequency_response_method: str | None = None
    responses: list[FittedResponse] | None = None
    dropped_responses: list[DroppedResponse] | None = None
    # the transient path
    method_reason: str | None = Field(None, description="Why this method was chosen")
    held_out_records: list[str] | None = Field(None, description="Records predicted, not fitted")
    # stored and reviewed models (only_approved)
    point_model_id: int | str | None = Field(None, description="Database id of the stored point model")
    version: int | None = None
    source: Source | None = None


class Failure(_Model):
    """A point model that could not be made, and at which stage."""

    id: str
    test_point: str
    loading: str
    axis: str
    stage: str = Field(description="frequency_responses | identify | verify")
    error: str
    trace: str | None = Field(None, description="Traceback of an unexpected error (None for a FlightIdError)")


# --- the campaign, checks, LSS, frequency responses ---------------------------------------------

class ProblemRow(_Open):
    """A manifest problem (:class:`flightid.errors.Problem`)."""

    code: str | None = None
    message: str | None = None


class Validation(_Model):
    problems: list[ProblemRow] = Field(default_factory=list, description="Manifest problems (the run stops on any)")


class TestPointOut(_Model):
    """A test point of the manifest with its air data."""

    __test__ = False  # not a pytest class

    id: str
    alt_ft: Number = Field(description="Pressure altitude, ft")
    kias: Number = Field(description="Indicated airspeed, kn")
    loading: str
    vtas_ftps: Number = Field(description="True airspeed, ft/s")
    mach: Number
    qbar_psf: Number = Field(description="Dynamic pressure, lbf/ft^2")


class CampaignOut(_Model):
    """The campaign as run."""

    aircraft: dict[str, JsonValue] = Field(description="name, wing_area_ft2, span_ft, chord_ft, xref_in, zref_in")
    loadings: dict[str, dict[str, JsonValue]] = Field(description="name -> weight_lb, xcg_in, zcg_in, "
                                                      "i*_slugft2, fuel_lb")
    test_points: list[TestPointOut]
    records: int = Field(description="Number of records in the manifest")
    validation_records: list[str] = Field(default_factory=list)


class Checks(_Model):
    """Kinematic consistency and input cross-correlation (docs/method.md §5): per record and
    combined per test point with the sensor corrections. The per-check figures are JSON."""

    records: dict[str, dict[str, JsonValue]] = Field(default_factory=dict, description="record -> test_point, axis, "
                                                     "excited_input, consistency {check: {K, K_cr, tau_ms, ...}}, correlation")
    test_points: dict[str, dict[str, JsonValue]] = Field(default_factory=dict, description="test point -> consistency, "
                                                         "corrections {lag_s, scale, vane_lag_s}, records")


class LssPoint(_Open):
    """The result of the level-speed segments of one test point (docs/method.md §6)."""

    record: str | None = None
    segments_from: str | None = None
    form: str | None = None
    segments_s: list[JsonValue] | None = Field(None, description="[start, end] per segment, s")
    points: list[dict[str, Number]] | None = Field(None, description="Per segment vtas_ftps, u_ftps, w_ftps, alpha_deg, "
                                                   "theta_deg, de_deg, df_deg, dT_lbf")
    gradients: dict[str, dict[str, JsonValue]] | None = Field(None, description="slope, slope_stderr, intercept, units")
    constraints: list[ConstraintRow] | None = None
    thrust: dict[str, JsonValue] | None = None
    speed_derivatives: dict[str, Number] | None = Field(None, description="Xu, Zu, Mu of the identified model")


class AxisFrequencyResponses(_Open):
    """The frequency responses of one test point and axis (overview curves: 60 points)."""

    method: str | None = None
    reason: str | None = None
    max_average_coherence: Number = None
    surfaces: list[str] | None = None
    references: list[str] | None = None
    outputs: list[str] | None = None
    records: list[str] | None = None
    responses: dict[str, dict[str, Curve]] | None = Field(None, description="'output/input' -> freq_radps, mag_db, "
                                                          "phase_deg, coherence")
    figures: dict[str, JsonValue] | None = None


# --- the stitched model -------------------------------------------------------------------------

class RegressionRecord(_Model):
    jrms: Number = None
    baseline_jrms: Number = None
    rise_percent: Number = Field(None, description="Rise of J_rms over the all-anchor build, %")
    flag: bool = False


class Regression(_Model):
    """Validation J_rms against the build with every anchor (docs/method.md §11)."""

    available: bool
    source: str | None = None
    limit_percent: Number = Field(None, description="Largest allowed rise, %")
    records: dict[str, RegressionRecord] = Field(default_factory=dict)
    flagged: list[str] = Field(default_factory=list)
    note: str | None = None


class StitchChecks(_Open):
    """Whether the stitched model may be exported."""

    anchor: dict[str, JsonValue] | None = Field(None, description="tolerance_percent, ok, worst_percent")
    bridged: list[JsonValue] = Field(default_factory=list)
    regression: Regression | None = None
    export_enabled: bool | None = None


class StitchedResult(_Open):
    """The stitched model (:meth:`flightid.stitch.campaign.StitchResult.to_dict`) with its exports;
    the tables and trends are JSON payloads (docs/formats.md §stitched)."""

    reference_loading: str | None = None
    ref_alt_ft: Number = Field(None, description="Reference altitude, ft")
    tau_f_s: Number = Field(None, description="Filter time constant, s")
    anchors: list[str] = Field(default_factory=list)
    tables: dict[str, JsonValue] | None = None
    trim_fits: dict[str, JsonValue] | None = None
    inertia_ratio: list[dict[str, JsonValue]] | None = None
    anchor_check: list[dict[str, JsonValue]] | None = None
    scaling_check: list[dict[str, JsonValue]] | None = None
    trim_check: list[dict[str, JsonValue]] | None = None
    validation: dict[str, dict[str, JsonValue]] = Field(default_factory=dict, description="Validation record -> "
                                                        "jrms (dimensionless), time histories ...")
    trends: dict[str, JsonValue] | None = None
    provenance: dict[str, JsonValue] | None = None
    input_hashes: dict[str, str] | None = None
    checks: StitchChecks | None = None
    exports: dict[str, str] = Field(default_factory=dict, description="json, hdf5, csv: paths relative to the out dir")
    point_models: list[int | str | None] = Field(default_factory=list, description="Point models stitched")


class StitchStatus(_Model):
    """Whether the run built a stitched model, and if not, why (docs/method.md §11.1)."""

    status: Literal["built", "not_stitched", "refused", "failed"] = Field(
        description="built; not_stitched (the campaign's shape: one test point, one axis); refused "
                    "(the point models given cannot make a correct model); failed")
    reason: str | None = None


# --- the whole run ------------------------------------------------------------------------------

class PipelineResult(_Model):
    """What :func:`flightid.pipeline.run_pipeline` returns and writes as ``results.json``
    (docs/formats.md): the campaign, the checks, the LSS results, the frequency responses, the
    point models, the failures, the stitched model (or why there is none), timings, warnings.

    Parameters
    ----------
    schema_version : int
        Version of the layout; :meth:`from_json` reads every version up to
        :data:`SCHEMA_VERSION` and refuses newer ones (``unknown_schema``).
    point_models : list of PointModel
        The identified models.
    failures : list of Failure
        Point models that could not be made, with the stage and the reason.
    stitched : StitchedResult or None
        The stitched model; None with ``stitch_status`` saying why.
    campaign, checks, lss, frequency_responses, timings_s, messages, ...
        The other sections (the fields below).

    Returns
    -------
    PipelineResult
        Frozen; ``to_json()`` gives back exactly the dict it was read from.

    Examples
    --------
    >>> import flightid as fid
    >>> data = {"schema_version": 1, "point_models": [{"id": "TP3/heavy/lateral",
    ...         "test_point": "TP3", "loading": "heavy", "axis": "lateral"}], "failures": []}
    >>> result = fid.PipelineResult.from_json(data)
    >>> [pm.id for pm in result.point_models], result.to_json() == data
    (['TP3/heavy/lateral'], True)
    >>> try:
    ...     fid.PipelineResult.from_json({"schema_version": 99})
    ... except fid.FlightIdError as err:
    ...     print(err.code)
    unknown_schema
    """

    schema_version: int = SCHEMA_VERSION
    software_version: str | None = None
    campaign_file: str | None = None
    created_utc: str | None = Field(None, description="ISO 8601, UTC")
    cancelled: bool = False
    failures: list[Failure] = Field(default_factory=list)
    point_models: list[PointModel] = Field(default_factory=list)
    stitched: StitchedResult | None = None
    stitch_error: str | None = None
    stitch_refused: str | None = Field(None, description="Why these point models cannot make a correct stitched model")
    stitch_status: StitchStatus | None = None
    validation: Validation | None = None
    identification_overrides: list[dict[str, JsonValue]] | None = None
    campaign: CampaignOut | None = None
    checks: Checks | None = None
    lss: dict[str, LssPoint] | None = None
    frequency_responses: dict[str, dict[str, AxisFrequencyResponses]] | None = None
    timings_s: dict[str, Number] = Field(default_factory=dict, description="Seconds per stage")
    messages: list[str] = Field(default_factory=list, description="Warnings of the run")

    @classmethod
    def from_json(cls, data: Mapping[str, Any] | str | Path) -> PipelineResult:
        """Read a results dict or file of any schema version up to :data:`SCHEMA_VERSION`."""
        if isinstance(data, (str, Path)):
            data = json.loads(Path(data).read_text(encoding="utf-8"))
        return cls.model_validate(upgrade(data))

    def write(self, path: str | Path) -> Path:
        """Strict JSON to ``path`` (not atomic; :func:`flightid.pipeline.write_results` is)."""
        path = Path(path)
        path.write_text(json.dumps(self.to_json(), allow_nan=False, separators=(",", ":")), encoding="utf-8")
        return path


class StageResult(_Model):
    """What a single-stage call (``run_identify``, ``run_verify`` ...) returns: the keys of
    :class:`PipelineResult` that stage makes."""

    cancelled: bool | None = None
    frequency_responses: dict[str, dict[str, AxisFrequencyResponses]] | None = None
    checks: Checks | None = None
    point_models: list[PointModel] | None = None
    failures: list[Failure] | None = None
    lss: dict[str, LssPoint] | None = None
    stitched: StitchedResult | None = None
    stitch_error: str | None = None
    stitch_refused: str | None = None
    stitch_status: StitchStatus | None = None
    timings_s: dict[str, Number] | None = None
    messages: list[str] | None = None


def upgrade(data: Mapping[str, Any]) -> dict[str, Any]:
    """A results dict of an older ``schema_version`` in today's layout (version 1 is today's)."""
    version = int(data.get("schema_version", 1) or 1)
    if version > SCHEMA_VERSION:
        raise FlightIdError("unknown_schema", f"results schema {version} is newer than this version "
                            f"reads ({SCHEMA_VERSION})", field="schema_version")
    return dict(data)


def point_model(data: PointModel | Mapping[str, Any], where: str = "point_model") -> PointModel:
    """A :class:`PointModel` from itself or its JSON dict (a stored point model's ``data``);
    FlightIdError ``bad_point_model`` naming the first bad field otherwise."""
    if isinstance(data, PointModel):
        return data
    try:
        return PointModel.model_validate(data)
    except ValidationError as err:
        first = err.errors()[0]
        loc = ".".join(str(x) for x in first["loc"])
        raise FlightIdError("bad_point_model", f"{where}.{loc}: {first['msg']}",
                            field=f"{where}.{loc}") from None


__all__ = ["SCHEMA_VERSION", "AxisFrequencyResponses", "CampaignOut", "Checks", "ConstraintRow",
           "Correlation", "Diagnostics", "DroppedResponse", "Failure", "FittedResponse", "Flags",
           "IdentificationConfig", "LssPoint", "ModeEntry", "Parameter", "PipelineResult", "PointModel",
           "Regression", "SensorCorrectionsOut", "Source", "StageResult", "StitchChecks",
           "StitchedResult", "StructureLogRow", "TimeHistory", "TrimValues", "Verification",
           "VerificationDetail", "point_model", "upgrade"]
