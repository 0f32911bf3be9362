"""The stage sequence of :mod:`flightid.pipeline` (see its docstring for what each stage does):
:data:`STAGES`, a list of :class:`Stage` objects that :func:`run_until` walks in order. The
stages write into one results dict whose point models are :class:`flightid.results.PointModel`;
:func:`flightid.pipeline.run.typed` makes it a :class:`flightid.results.PipelineResult`."""

from __future__ import annotations

import datetime as _dt
import time
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from flightid import __version__
from flightid.checks.corrections import SensorCorrections
from flightid.errors import FlightIdError
from flightid.identify.method import MethodChoice
from flightid.io.campaign import check_records, identification_specs, read_manifest
from flightid.jsonutil import jsonable
from flightid.physics.atmosphere import isa, kias_to_vtas
from flightid.pipeline.checks import checks_stage
from flightid.pipeline.common import Progress, Run, trim_dict, window_mean
from flightid.pipeline.fanout import Inline, TaskExecutor, one_blas_thread
from flightid.pipeline.identification import fit_axis, sweep_point_model
from flightid.pipeline.lss import lss_for_point
from flightid.pipeline.responses import AxisResponses, axis_responses, responses_dict
from flightid.pipeline.transient import TRANSIENT_PATH, axis_method, fit_transient_axis
from flightid.pipeline.verification import doublets_for, verification_dict
from flightid.results import SCHEMA_VERSION, PointModel, Verification, point_model

ORDER = ("validate", "load", "checks", "lss", "frequency_responses", "identify", "verify",
         "stitch", "write")
FRACTION = {"validate": 0.0, "load": 0.02, "checks": 0.08, "lss": 0.2,
            "frequency_responses": 0.22, "identify": 0.32, "verify": 0.7, "stitch": 0.75,
            "write": 0.98}
AXES = ("longitudinal", "lateral")
POINT_STAGES = ("frequency_responses", "identify", "verify")
"""The stages run per test point and axis, as one task each (:func:`run_point`)."""


def start_run(campaign_path: Path, out_dir: Path, progress: Progress | None, cancel: Any,
              log: Any = None, identification: Sequence[Mapping[str, Any]] | None = None,
              read_options: Mapping[str, Mapping[str, str]] | None = None
              ) -> tuple[Run, dict[str, Any]]:
    """Validate and load the campaign; the results skeleton. ``identification``: tables with
    the keys of the manifest's ``[[identification]]`` that replace its tables of the same test
    point and axis for this run (checked as the manifest's are; recorded in
    ``results["identification_overrides"]``). ``read_options``: ``{"mapping": ..., "units": ...}``
    for every record, under the manifest's own (:func:`flightid.io.campaign.read_manifest`)."""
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
    # one read of every record: the validation's records are the run's
    campaign, problems = read_manifest(campaign_path, **opts)
    loaded, record_problems = check_records(campaign) if campaign is not None else ({}, [])
    problems += record_problems
    results["validation"] = {"problems": [p.as_dict() for p in problems]}
    if problems or campaign is None:
        raise FlightIdError.from_problems(problems)
    if identification is not None:
        specs = identification_specs(identification, campaign.test_points)
        campaign = campaign.with_identification(specs)
        results["identification_overrides"] = [sp.to_dict() for sp in specs]
    run = Run(campaign, out_dir, progress, cancel, log=log)
    with run.stage("load", FRACTION["load"]):
        run.load_all(loaded)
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


@dataclass(frozen=True)
class PointTask:
    """The inputs of the per-point stages of one test point and model axis, up to ``last``:
    a run holding that test point's records only (no callbacks), its trim (None: none
    measured), sensor corrections (None: no checks ran), LSS result (None: none) and the
    outputs to fit."""

    run: Run
    test_point: str
    axis: str
    outputs: tuple[str, ...]
    trim: dict[str, float] | None
    corrections: SensorCorrections | None
    lss: dict[str, Any] | None
    last: str


@dataclass
class PointOutcome:
    """What :func:`run_point` made: the ``frequency_responses`` entry, the point model (with its
    verification), the speed derivatives for the LSS result, and per stage the failures, notes
    and seconds, which the caller merges stage by stage in task order (as a run in one process
    would have written them)."""

    responses: dict[str, Any] | None = None
    point_model: PointModel | None = None
    speed_derivatives: dict[str, float] | None = None
    failures: dict[str, list[dict[str, Any]]] = field(default_factory=dict)
    notes: dict[str, list[str]] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)


def point_run(run: Run, test_point: str) -> Run:
    """A run with the campaign and the records of ``test_point`` only: a task's input."""
    names = [n for n, e in run.entries.items() if e.test_point == test_point]
    return Run(run.campaign, run.out_dir, records={n: run.records[n] for n in names},
               entries={n: run.entries[n] for n in names})


def run_point(task: PointTask) -> PointOutcome:
    """Frequency responses, identification and verification of one test point and axis (up to
    ``task.last``). A failure ends the task with the failure recorded, as in a whole run."""
    with one_blas_thread():
        return _run_point(task)


def _run_point(task: PointTask) -> PointOutcome:
    run, tp, axis = task.run, task.test_point, task.axis
    out = PointOutcome()
    loading = run.campaign.test_points[tp].loading
    pm_id = f"{tp}/{loading}/{axis}"
    sink: dict[str, Any] = {"failures": []}

    @contextmanager
    def stage(name: str) -> Iterator[None]:
        n_notes, t0 = len(run.messages), time.perf_counter()
        try:
            yield
        finally:
            out.notes[name] = run.messages[n_notes:]
            out.failures[name], sink["failures"] = sink["failures"], []
            out.seconds[name] = time.perf_counter() - t0

    corr = task.corrections or SensorCorrections()
    spec = next((s for s in run.campaign.identification if s.test_point == tp and s.axis == axis), None)
    try:
        choice = axis_method(run, tp, axis, spec.method if spec else "auto")
    except FlightIdError as err:
        run.note(f"{tp} {axis}: {err}")
        choice = None
    if choice is not None:
        for warning in choice.warnings:
            run.note(f"{tp} {axis}: {warning}")
    if choice is not None and choice.method in TRANSIENT_PATH:
        return _transient_point(task, out, stage, sink, choice, pm_id, loading, corr)
    with stage("frequency_responses"):
        try:
            ar = axis_responses(run, tp, axis, task.outputs)
        except FlightIdError as err:
            _failure(sink, run, pm_id, tp, loading, axis, "frequency_responses", err)
            return out
        if ar is None:
            why = run.why_no_sweeps(tp, axis)
            if why:
                run.note(why)
            return out
        out.responses = responses_dict(run, ar)
    if task.last == "frequency_responses":
        return out
    with stage("identify"):
        try:
            if task.trim is None:
                raise KeyError(tp)
            result, data, dropped, cfg = fit_axis(run, ar, loading, task.trim, corr,
                                                  task.lss if axis == "longitudinal" else None)
        except Exception as err:  # noqa: BLE001 - one model's failure must not stop the others
            _failure(sink, run, pm_id, tp, loading, axis, "identify", err)
            return out
        out.point_model = sweep_point_model(run, ar, loading, task.trim, result, data, dropped,
                                            cfg, corr)
        if axis == "longitudinal" and task.lss is not None:
            # Eq. 11 evaluated with the identified derivatives (the constrained values)
            out.speed_derivatives = {k: result.values[k] for k in ("Xu", "Zu", "Mu") if k in result.values}
    if task.last != "identify":
        _verify_point(task, out, stage, sink, result, pm_id, loading)
    return out


def _verify_point(task: PointTask, out: PointOutcome, stage: Any, sink: dict[str, Any], result: Any,
                  pm_id: str, loading: str) -> None:
    """VERIFY of ``out.point_model`` on its test point's doublets (either path)."""
    run, tp, axis, pm = task.run, task.test_point, task.axis, out.point_model
    if pm is None:
        return
    with stage("verify"):
        try:
            names = doublets_for(run, tp, loading, axis)
            ver = Verification.model_validate(jsonable(verification_dict(result.model, run, names,
                                                                         task.corrections)))
            out.point_model = pm.model_copy(update={"verification": ver})
        except Exception as err:  # noqa: BLE001
            _failure(sink, run, pm_id, tp, loading, axis, "verify", err)


def _transient_point(task: PointTask, out: PointOutcome, stage: Any, sink: dict[str, Any], choice: MethodChoice,
                     pm_id: str, loading: str, corr: SensorCorrections) -> PointOutcome:
    """The transient path of one test point and axis (docs/method.md §T8): output error on its
    doublets, multisteps, pulses and short sweeps (:mod:`flightid.pipeline.transient`), then
    VERIFY on its doublets as for the sweep path."""
    run, tp, axis = task.run, task.test_point, task.axis
    with stage("frequency_responses"):
        why = run.why_no_sweeps(tp, axis)
        if why:
            run.note(why)
    if task.last == "frequency_responses":
        return out
    with stage("identify"):
        run.note(f"{tp} {axis}: {choice.method} ({choice.reason})")
        try:
            if task.trim is None:
                raise FlightIdError("no_trim", f"{tp}: no record gives this point's trim", field=tp)
            result, pm = fit_transient_axis(run, tp, axis, loading, task.trim,
                                            task.lss if axis == "longitudinal" else None, choice)
        except Exception as err:  # noqa: BLE001 - one model's failure must not stop the others
            _failure(sink, run, pm_id, tp, loading, axis, "identify", err)
            return out
        out.point_model = pm
    if task.last != "identify":
        _verify_point(task, out, stage, sink, result, pm_id, loading)
    return out


def point_stages(run: Run, results: dict[str, Any], st: _State, tps: Sequence[str], axes: Sequence[str],
                 last: str, executor: TaskExecutor | None) -> None:
    """Stages 5 to ``last`` (at most 7) as one task per test point and axis on ``executor``;
    the outcomes merged into ``results`` in task order. Progress: "k of n point models".
    Timings: each stage's seconds summed over the tasks, and ``point_tasks_wall`` (s) from the
    first task submitted to the last result back."""
    from flightid.pipeline.common import LAT_OUTPUTS, LON_OUTPUTS
    from flightid.pipeline.identification import sensors_from_campaign
    extra = tuple(sensors_from_campaign(run))
    tasks = [PointTask(point_run(run, tp), tp, axis,
                       (LON_OUTPUTS if axis == "longitudinal" else LAT_OUTPUTS) + extra
                       + (("theta",) if axis == "longitudinal" else ("phi",)),
                       st.trims.get(tp), st.corrections.get(tp), st.lss.get(tp), last)
             for tp in tps for axis in axes]
    what = "point models identified" if last != "frequency_responses" else "frequency responses"
    first, end = FRACTION["frequency_responses"], FRACTION[ORDER[ORDER.index(last) + 1]]

    def done(k: int, n: int) -> None:
        run.report(first + (end - first) * k / n, f"{'identify' if last != 'frequency_responses' else last} "
                   f"({k} of {n} {what})")
        run.check_cancel()

    run.check_cancel()
    run.report(first, "frequency_responses")
    t0 = time.perf_counter()
    outcomes = (executor or Inline()).run(run_point, tasks, done) if tasks else []
    run.timings_s["point_tasks_wall"] = time.perf_counter() - t0
    fr: dict[str, Any] = {}
    for task, o in zip(tasks, outcomes):
        if o.responses is not None:
            fr.setdefault(task.test_point, {})[task.axis] = o.responses
        if o.point_model is not None:
            results["point_models"].append(o.point_model)
        if o.speed_derivatives is not None:
            st.lss[task.test_point]["speed_derivatives"] = o.speed_derivatives
    for name in POINT_STAGES[:POINT_STAGES.index(last) + 1]:
        for o in outcomes:
            for message in o.notes.get(name, []):
                run.note(message)
            results["failures"].extend(o.failures.get(name, []))
        run.timings_s[name] = sum(o.seconds.get(name, 0.0) for o in outcomes)
    results["frequency_responses"] = fr


def _failure(results: dict[str, Any], run: Run, pm_id: str, tp: str, loading: str, axis: str,
             stage: str, err: BaseException) -> None:
    msg = str(err) if isinstance(err, FlightIdError) else f"{type(err).__name__}: {err}"
    results["failures"].append({"id": pm_id, "test_point": tp, "loading": loading, "axis": axis,
                                "stage": stage, "error": msg,
                                "trace": None if isinstance(err, FlightIdError)
                                else traceback.format_exc(limit=6)})
    run.note(f"{pm_id}: {stage} failed: {msg}")


def _selected(params: Mapping[str, Any], run: Run) -> tuple[list[str], tuple[str, ...]]:
    tps = list(params.get("test_points") or run.campaign.test_points)
    unknown = [t for t in tps if t not in run.campaign.test_points]
    if unknown:
        raise FlightIdError("unknown_test_point", f"test points {unknown} are not in the manifest",
                            field="test_points")
    axes = tuple(params.get("axes") or AXES)
    return tps, axes


@dataclass(frozen=True)
class Plan:
    """What one call runs: up to which stage, on which test points and axes, from which
    approved point models (None: identify them), with which regression baseline."""

    stop: int
    tps: list[str]
    axes: tuple[str, ...]
    approved: list[PointModel] | None
    baseline: Mapping[str, Any] | None
    executor: TaskExecutor | None


@dataclass(frozen=True)
class Stage:
    """One step of :data:`STAGES`: ``run(run, results, state, plan)`` when the call goes at
    least as far as ``reach`` (a name of :data:`ORDER`); ``identifies``: skipped when the point
    models are given (``only_approved``), ``approved_only``: run only then."""

    name: str
    reach: str
    run: Callable[[Run, dict[str, Any], _State, Plan], None]
    identifies: bool = True
    approved_only: bool = False

    def applies(self, plan: Plan) -> bool:
        given = plan.approved is not None
        return (plan.stop >= ORDER.index(self.reach) and not (self.identifies and given)
                and not (self.approved_only and not given))


def _checks(run: Run, results: dict[str, Any], st: _State, plan: Plan) -> None:
    with run.stage("checks", FRACTION["checks"]):
        # trims first with the raw vane; corrected below once the checks know the scale
        raw = {tp: trim_dict(m, run.campaign.test_points[tp].kias) for tp, m in st.means.items()}
        checks, st.corrections = checks_stage(run, plan.tps, raw)
        results["checks"] = checks
    st.trims = {tp: trim_dict(m, run.campaign.test_points[tp].kias,
                              st.corrections.get(tp, SensorCorrections()).scale.get("alpha", 1.0))
                for tp, m in st.means.items()}


def _lss(run: Run, results: dict[str, Any], st: _State, plan: Plan) -> None:
    with run.stage("lss", FRACTION["lss"]):
        for tp in plan.tps:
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


def _per_point(run: Run, results: dict[str, Any], st: _State, plan: Plan) -> None:
    last = ORDER[min(plan.stop, ORDER.index("verify"))]
    point_stages(run, results, st, plan.tps, plan.axes, last, plan.executor)


def _given(run: Run, results: dict[str, Any], st: _State, plan: Plan) -> None:
    results["point_models"] = list(plan.approved or [])


def _stitch(run: Run, results: dict[str, Any], st: _State, plan: Plan) -> None:
    with run.stage("stitch", FRACTION["stitch"]):
        from flightid.pipeline.stitching import stitch_stage
        stitch_stage(run, results, plan.approved, plan.baseline)


STAGES: tuple[Stage, ...] = (
    Stage("checks", "checks", _checks),
    Stage("lss", "lss", _lss),
    Stage("point models", "frequency_responses", _per_point),  # stages 5-7, one task per point
    Stage("given point models", "validate", _given, identifies=False, approved_only=True),
    Stage("stitch", "stitch", _stitch, identifies=False),
)
"""The stages after validate and load (:func:`start_run`), in order; write is the caller's."""


def run_until(run: Run, results: dict[str, Any], last: str, params: Mapping[str, Any],
              only_approved: Sequence[PointModel | Mapping[str, Any]] | None = None,
              executor: TaskExecutor | None = None) -> None:
    """Run the stages up to and including ``last`` (one of :data:`ORDER` or a stage function's
    name: ``frequency_responses``, ``identify``, ``verify``, ``lss``, ``validate_stitched``);
    the per-point stages as tasks on ``executor`` (default: in this process)."""
    last = "stitch" if last == "validate_stitched" else last
    approved = only_approved if only_approved is not None else params.get("only_approved")
    tps, axes = _selected(params, run)
    plan = Plan(ORDER.index(last), tps, axes,
                None if approved is None else [point_model(p, f"only_approved[{i}]")
                                               for i, p in enumerate(approved)],
                params.get("stitch_baseline"), executor)
    st = _State()
    st.means = point_trims(run)
    for stage in STAGES:
        if stage.applies(plan):
            stage.run(run, results, st, plan)


def run_all(run: Run, results: dict[str, Any],
            only_approved: Sequence[PointModel | Mapping[str, Any]] | None,
            stitch_baseline: Mapping[str, Any] | None = None, executor: TaskExecutor | None = None) -> None:
    run_until(run, results, "stitch", {"stitch_baseline": stitch_baseline}, only_approved, executor)
    run.report(FRACTION["write"], "write")
