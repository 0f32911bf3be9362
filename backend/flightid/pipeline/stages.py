"""The stage sequence of :mod:`flightid.pipeline` (see its docstring for what each stage does)."""

from __future__ import annotations

import datetime as _dt
import traceback
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from flightid import __version__
from flightid.checks.corrections import SensorCorrections
from flightid.errors import FlightIdError
from flightid.identify.method import MethodChoice
from flightid.io.campaign import identification_specs, load_campaign, validate_campaign
from flightid.physics.atmosphere import isa, kias_to_vtas
from flightid.pipeline.checks import checks_stage
from flightid.pipeline.common import Progress, Run, trim_dict, window_mean
from flightid.pipeline.identification import fit_axis, point_model_dict
from flightid.pipeline.lss import lss_for_point
from flightid.pipeline.responses import AxisResponses, axis_responses, responses_dict
from flightid.pipeline.transient import TRANSIENT_PATH, axis_method, fit_transient_axis
from flightid.pipeline.verification import doublets_for, verification_dict

SCHEMA_VERSION = 1
ORDER = ("validate", "load", "checks", "lss", "frequency_responses", "identify", "verify",
         "stitch", "write")
FRACTION = {"validate": 0.0, "load": 0.02, "checks": 0.08, "lss": 0.2,
            "frequency_responses": 0.22, "identify": 0.32, "verify": 0.7, "stitch": 0.75,
            "write": 0.98}
AXES = ("longitudinal", "lateral")


def start_run(campaign_path: Path, out_dir: Path, progress: Progress | None, cancel: Any,
              log: Any = None, identification: Sequence[Mapping[str, Any]] | None = None,
              read_options: Mapping[str, Mapping[str, str]] | None = None
              ) -> tuple[Run, dict[str, Any]]:
    """Validate and load the campaign; the results skeleton. ``identification``: tables with
    the keys of the manifest's ``[[identification]]`` that replace its tables of the same test
    point and axis for this run (checked as the manifest's are; recorded in
    ``results["identification_overrides"]``). ``read_options``: ``{"mapping": ..., "units": ...}``
    for every record, under the manifest's own (:func:`flightid.io.campaign.load_campaign`)."""
    opts: dict[str, Any] = {k: dict(v) for k, v in (read_options or {}).items()
                            if k in ("mapping", "units")}
    results: dict[str, Any] = {
        "schema_version": SCHEMA_VERSION, "software_version": __version__,
        "campaign_file": str(campaign_path),
        "created_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "cancelled": False, "failures": [], "point_models": [], "stitched": None,
    }
    if progress is not None:
        progress(0.0, "validate")
    problems = validate_campaign(campaign_path, **opts)
    results["validation"] = {"problems": [p.as_dict() for p in problems]}
    if problems:
        raise FlightIdError.from_problems(problems)
    campaign = load_campaign(campaign_path, **opts)
    if identification is not None:
        specs = identification_specs(identification, campaign.test_points)
        campaign = campaign.with_identification(specs)
        results["identification_overrides"] = [sp.to_dict() for sp in specs]
    run = Run(campaign, out_dir, progress, cancel, log=log)
    with run.stage("load", FRACTION["load"]):
        run.load_all()
    results["campaign"] = campaign_dict(run)
    return run, results


def point_trims(run: Run) -> dict[str, dict[str, float]]:
    """Measured trim of each test point: the first stabilized LSS window (offset 0) if there is
    one, else the first second of its first sweep; vane alpha is corrected later."""
    out = {}
    for tp_id, tp in run.campaign.test_points.items():
        lss = run.select(test_point=tp_id, maneuver="lss")
        src = None
        if lss and run.entries[lss[0]].extra.get("lss_windows_s"):
            a, b = run.entries[lss[0]].extra["lss_windows_s"][0]
            means, src = window_mean(run.records[lss[0]], float(a), float(b)), lss[0]
        else:
            names = run.sweeps(tp_id) or run.select(test_point=tp_id)
            if not names:
                continue
            rec = run.records[names[0]]
            means, src = window_mean(rec, rec.time_s[0], rec.time_s[0] + 1.0), names[0]
        means.setdefault("alt_ft", tp.alt_ft)
        if "vtas_ftps" not in means:
            means["vtas_ftps"] = float(kias_to_vtas(tp.kias, tp.alt_ft))
        atm = isa(means["alt_ft"])
        means.setdefault("mach", means["vtas_ftps"] / float(atm.speed_of_sound_ftps))
        means.setdefault("qbar_psf", 0.5 * float(atm.density_slugft3) * means["vtas_ftps"] ** 2)
        means["trim_source"] = src  # type: ignore[assignment]
        out[tp_id] = means
    return out


def campaign_dict(run: Run) -> dict[str, Any]:
    c = run.campaign
    tps = []
    for tp in c.test_points.values():
        v = float(kias_to_vtas(tp.kias, tp.alt_ft))
        atm = isa(tp.alt_ft)
        tps.append({"id": tp.id, "alt_ft": tp.alt_ft, "kias": tp.kias, "loading": tp.loading,
                    "vtas_ftps": v, "mach": v / float(atm.speed_of_sound_ftps),
                    "qbar_psf": 0.5 * float(atm.density_slugft3) * v * v})
    return {"aircraft": {"name": c.aircraft.name, **c.aircraft.geometry.__dict__},
            "loadings": {k: {f: getattr(ld, f) for f in ld.__dataclass_fields__}
                         for k, ld in c.loadings.items()},
            "test_points": tps, "records": len(c.records),
            "validation_records": run.select(validation=True)}


class _State:
    """What the stages hand each other."""

    def __init__(self) -> None:
        self.means: dict[str, dict[str, float]] = {}
        self.trims: dict[str, dict[str, float]] = {}
        self.corrections: dict[str, SensorCorrections] = {}
        self.reports: dict[str, Any] = {}
        self.lss: dict[str, Any] = {}
        self.responses: dict[tuple[str, str], AxisResponses] = {}
        self.models: dict[str, Any] = {}  # point model id -> PointModelResult


def _failure(results: dict[str, Any], run: Run, pm_id: str, tp: str, loading: str, axis: str,
             stage: str, err: BaseException) -> None:
    msg = str(err) if isinstance(err, FlightIdError) else f"{type(err).__name__}: {err}"
    results["failures"].append({"id": pm_id, "test_point": tp, "loading": loading, "axis": axis,
                                "stage": stage, "error": msg,
                                "trace": None if isinstance(err, FlightIdError)
                                else traceback.format_exc(limit=6)})
    run.note(f"{pm_id}: {stage} failed: {msg}")


def _methods(run: Run, tps: Sequence[str], axes: Sequence[str]
             ) -> dict[tuple[str, str], MethodChoice | None]:
    """The identification method of every selected test point and axis (docs/method.md §T8),
    its reason and warnings noted when it is not the frequency-response path."""
    out: dict[tuple[str, str], MethodChoice | None] = {}
    for tp in tps:
        for axis in axes:
            spec = next((s for s in run.campaign.identification if s.test_point == tp
                         and s.axis == axis), None)
            try:
                choice = axis_method(run, tp, axis, spec.method if spec else "auto")
            except FlightIdError as err:
                run.note(f"{tp} {axis}: {err}")
                choice = None
            out[(tp, axis)] = choice
            if choice is not None:
                for warning in choice.warnings:
                    run.note(f"{tp} {axis}: {warning}")
                if choice.method in TRANSIENT_PATH:
                    run.note(f"{tp} {axis}: {choice.method} ({choice.reason})")
    return out


def _selected(params: Mapping[str, Any], run: Run) -> tuple[list[str], tuple[str, ...]]:
    tps = list(params.get("test_points") or run.campaign.test_points)
    unknown = [t for t in tps if t not in run.campaign.test_points]
    if unknown:
        raise FlightIdError("unknown_test_point", f"test points {unknown} are not in the manifest",
                            field="test_points")
    axes = tuple(params.get("axes") or AXES)
    return tps, axes


def run_until(run: Run, results: dict[str, Any], last: str, params: Mapping[str, Any],
              only_approved: Sequence[Mapping[str, Any]] | None = None) -> None:
    """Run the stages up to and including ``last`` (one of :data:`ORDER` or a stage function's
    name: ``frequency_responses``, ``identify``, ``verify``, ``lss``, ``validate_stitched``)."""
    last = "stitch" if last == "validate_stitched" else last
    stop = ORDER.index(last)
    approved = only_approved if only_approved is not None else params.get("only_approved")
    st = _State()
    tps, axes = _selected(params, run)
    st.means = point_trims(run)
    if approved is None and stop >= ORDER.index("checks"):
        with run.stage("checks", FRACTION["checks"]):
            # trims first with the raw vane; corrected below once the checks know the scale
            raw = {tp: trim_dict(m, run.campaign.test_points[tp].kias) for tp, m in st.means.items()}
            checks, st.corrections = checks_stage(run, tps, raw)
            results["checks"] = checks
        st.trims = {tp: trim_dict(m, run.campaign.test_points[tp].kias,
                                  st.corrections.get(tp, SensorCorrections()).scale.get("alpha", 1.0))
                    for tp, m in st.means.items()}
    if approved is None and stop >= ORDER.index("lss"):
        with run.stage("lss", FRACTION["lss"]):
            for tp in tps:
                loading = run.campaign.loadings[run.campaign.test_points[tp].loading]
                if tp not in st.trims:
                    run.note(f"{tp}: LSS not used: no record gives this point's trim")
                    continue
                try:
                    r = lss_for_point(run, tp, st.trims[tp], loading.mass_slug,
                                      st.corrections.get(tp, SensorCorrections()).scale.get("alpha", 1.0))
                except FlightIdError as err:
                    run.note(f"{tp}: LSS not used: {err}")
                    r = None
                if r is not None:
                    st.lss[tp] = r
            results["lss"] = st.lss
    if approved is None and stop >= ORDER.index("frequency_responses"):
        with run.stage("frequency_responses", FRACTION["frequency_responses"]):
            fr: dict[str, Any] = {}
            from flightid.pipeline.common import LAT_OUTPUTS, LON_OUTPUTS
            from flightid.pipeline.identification import sensors_from_campaign
            extra = list(sensors_from_campaign(run))
            for tp in tps:
                for axis in axes:
                    run.check_cancel()
                    outs = (LON_OUTPUTS if axis == "longitudinal" else LAT_OUTPUTS) + tuple(
                        extra) + (("theta",) if axis == "longitudinal" else ("phi",))
                    try:
                        ar = axis_responses(run, tp, axis, outs)
                    except FlightIdError as err:
                        loading_name = run.campaign.test_points[tp].loading
                        _failure(results, run, f"{tp}/{loading_name}/{axis}", tp, loading_name, axis,
                                 "frequency_responses", err)
                        continue
                    if ar is None:
                        why = run.why_no_sweeps(tp, axis)
                        if why:
                            run.note(why)
                        continue
                    st.responses[(tp, axis)] = ar
                    fr.setdefault(tp, {})[axis] = responses_dict(run, ar)
            results["frequency_responses"] = fr
    if approved is None and stop >= ORDER.index("identify"):
        with run.stage("identify", FRACTION["identify"]):
            choices = _methods(run, tps, axes)
            n = max(1, len(st.responses))
            for k, ((tp, axis), ar) in enumerate(st.responses.items()):
                run.check_cancel()
                choice = choices.get((tp, axis))
                if choice is not None and choice.method in TRANSIENT_PATH:
                    continue
                run.report(FRACTION["identify"] + (FRACTION["verify"] - FRACTION["identify"])
                           * k / n, f"identify {tp} {axis}")
                loading_name = run.campaign.test_points[tp].loading
                pm_id = f"{tp}/{loading_name}/{axis}"
                try:
                    result, data, dropped, cfg = fit_axis(
                        run, ar, loading_name, st.trims[tp], st.corrections.get(tp, SensorCorrections()),
                        st.lss.get(tp) if axis == "longitudinal" else None)
                except Exception as err:  # noqa: BLE001 - one model's failure must not stop the others
                    _failure(results, run, pm_id, tp, loading_name, axis, "identify", err)
                    continue
                st.models[pm_id] = result
                results["point_models"].append(point_model_dict(
                    run, ar, loading_name, st.trims[tp], result, data, dropped, cfg,
                    st.corrections.get(tp, SensorCorrections())))
                if axis == "longitudinal" and tp in st.lss:
                    # Eq. 11 evaluated with the identified derivatives (the constrained values)
                    st.lss[tp]["speed_derivatives"] = {
                        k2: result.values[k2] for k2 in ("Xu", "Zu", "Mu")
                        if k2 in result.values}
            for (tp, axis), choice in choices.items():
                if choice is None or choice.method not in TRANSIENT_PATH:
                    continue
                run.check_cancel()
                run.report(FRACTION["identify"], f"identify {tp} {axis} ({choice.method})")
                loading_name = run.campaign.test_points[tp].loading
                pm_id = f"{tp}/{loading_name}/{axis}"
                if tp not in st.trims:
                    _failure(results, run, pm_id, tp, loading_name, axis, "identify", FlightIdError(
                        "no_trim", f"{tp}: no record gives this point's trim", field=tp))
                    continue
                try:
                    result, pm = fit_transient_axis(
                        run, tp, axis, loading_name, st.trims[tp],
                        st.lss.get(tp) if axis == "longitudinal" else None, choice)
                except Exception as err:  # noqa: BLE001 - one model's failure must not stop the others
                    _failure(results, run, pm_id, tp, loading_name, axis, "identify", err)
                    continue
                st.models[pm_id] = result
                results["point_models"].append(pm)
    if approved is None and stop >= ORDER.index("verify"):
        with run.stage("verify", FRACTION["verify"]):
            for pm in results["point_models"]:
                run.check_cancel()
                fitted = st.models.get(pm["id"])
                if fitted is None:
                    continue
                try:
                    names = doublets_for(run, pm["test_point"], pm["loading"], pm["axis"])
                    pm["verification"] = verification_dict(fitted.model, run, names,
                                                           st.corrections.get(pm["test_point"]))
                except Exception as err:  # noqa: BLE001
                    _failure(results, run, pm["id"], pm["test_point"], pm["loading"], pm["axis"],
                             "verify", err)
    if approved is not None:
        results["point_models"] = [dict(p) for p in approved]
    if stop >= ORDER.index("stitch"):
        with run.stage("stitch", FRACTION["stitch"]):
            from flightid.pipeline.stitching import stitch_stage
            stitch_stage(run, results, approved, params.get("stitch_baseline"))


def run_all(run: Run, results: dict[str, Any],
            only_approved: Sequence[Mapping[str, Any]] | None,
            stitch_baseline: Mapping[str, Any] | None = None) -> None:
    run_until(run, results, "stitch", {"stitch_baseline": stitch_baseline}, only_approved)
    run.report(FRACTION["write"], "write")

