"""The calls of :mod:`flightid.pipeline`: :func:`run_pipeline` (every stage, writes results.json)
and the single-stage calls the service's job kinds use; :func:`summary`.

What they return is typed (:mod:`flightid.results`): :func:`run_pipeline` a
:class:`~flightid.results.PipelineResult`; the single-stage calls the JSON of a
:class:`~flightid.results.StageResult` (the keys of the results that stage makes).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from flightid.io.records import atomic_write
from flightid.jsonutil import jsonable
from flightid.pipeline.common import Cancel, Cancelled, Progress, Run
from flightid.pipeline.fanout import TaskExecutor, make_executor, one_blas_thread
from flightid.results import SCHEMA_VERSION, PipelineResult, PointModel, StageResult

__all__ = ["SCHEMA_VERSION", "run_pipeline", "summary", "run_frequency_responses",
           "run_identify", "run_verify", "run_lss", "run_validate_stitched", "write_results"]


def _open(campaign_path: str | Path, out_dir: str | Path, progress: Progress | None,
          cancel: Cancel | None, log: Any = None,
          identification: Sequence[Mapping[str, Any]] | None = None,
          read_options: Mapping[str, Mapping[str, str]] | None = None) -> tuple[Run, dict[str, Any]]:
    from flightid.pipeline.stages import start_run
    return start_run(Path(campaign_path), Path(out_dir), progress, cancel, log, identification,
                     read_options)


def typed(results: Mapping[str, Any], cls: type[Any] = PipelineResult) -> Any:
    """The stages' results dict as ``cls``: point models are already typed, the rest is made
    strict JSON first (numpy arrays, NaN)."""
    pms = results.get("point_models")
    data = jsonable({k: v for k, v in results.items() if k != "point_models"})
    if pms is not None:
        data["point_models"] = list(pms)
    return cls.model_validate(data)


def run_pipeline(campaign_path: str | Path, out_dir: str | Path, *,
                 only_approved: Sequence[PointModel | Mapping[str, Any]] | None = None,
                 identification: Sequence[Mapping[str, Any]] | None = None,
                 progress: Progress | None = None, cancel: Cancel | None = None,
                 log: Any = None,
                 read_options: Mapping[str, Mapping[str, str]] | None = None,
                 stitch_baseline: Mapping[str, Any] | None = None,
                 executor: str | TaskExecutor | None = None) -> PipelineResult:
    r"""Run every stage of the campaign pipeline (:mod:`flightid.pipeline`: validate, load,
    checks, LSS, frequency responses, identify, verify, stitch) and write
    ``out_dir/results.json`` (:meth:`~flightid.results.PipelineResult.to_json`) and the stitched
    model's exports; the command line, the service's jobs and the tests all run this.

    Parameters
    ----------
    campaign_path : str or Path
        The campaign manifest (docs/formats.md).
    out_dir : str or Path
        Where results.json and the exports go (created if missing).
    only_approved : sequence of PointModel or dict, optional
        Skip identification and stitch exactly these (reviewed) point models; their provenance
        goes into the export.
    identification : sequence of dict, optional
        ``[[identification]]``-like tables (test_point, axis, fixed, eliminated, free,
        constraints, method) that replace the manifest's tables of the same test point and
        axis for this run.
    progress : callable, optional
        ``progress(fraction, stage)`` at each stage start and per point model.
    cancel : callable, optional
        Polled between stages and point models; a cancelled run returns what it has with
        ``cancelled`` true and writes nothing.
    log : callable, optional
        ``log(message)`` receives warnings as they happen.
    read_options : dict, optional
        ``{"mapping": {column: channel}, "units": {column: unit}}`` for every record, under the
        manifest's own.
    stitch_baseline : dict, optional
        ``{"jrms": {record: J_rms}, "source": str}``: the validation J_rms of the stitched model
        built from every point model, against which a stitch from ``only_approved`` flags a rise
        of more than 50 % (``stitched.checks``).
    executor : str or TaskExecutor, optional
        Where the per-point tasks (stages 5-7 of each test point and axis) run: ``"inline"``
        (default), ``"processes"``, ``"dask"`` (a LocalCluster) or an executor of
        :mod:`flightid.pipeline.fanout`; the results are the same whichever runs them.

    Returns
    -------
    PipelineResult
        The typed result (:mod:`flightid.results`): point models, failures, stitched model or
        the reason there is none (``stitch_status``), timings and warnings.

    Raises
    ------
    FlightIdError
        The manifest or a record is invalid (every problem at once); nothing is written.

    Examples
    --------
    A campaign with one trim record identifies nothing and says why it does not stitch:

    >>> import tempfile, pathlib
    >>> import flightid as fid
    >>> from flightid.aircraft import HEAVY, Geometry
    >>> from flightid.io.campaign import RecordEntry, TestPoint, write_campaign
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> rows = "".join(f"{0.1 * i:.1f},600.0\n" for i in range(20))
    >>> _ = (d / "tp1_trim.csv").write_text("time [s],vtas [ft/s]\n" + rows)
    >>> manifest = write_campaign(d / "campaign.toml", aircraft=Geometry(), loadings=[HEAVY],
    ...     test_points=[TestPoint("TP1", 20000.0, 300.0, "heavy")],
    ...     records=[RecordEntry("tp1_trim.csv", "TP1", "trim")])
    >>> result = fid.run_pipeline(manifest, d / "out")
    >>> len(result.point_models), result.stitch_status.status, (d / "out" / "results.json").is_file()
    (0, 'not_stitched', True)
    """
    with one_blas_thread():
        return _run_pipeline(campaign_path, out_dir, only_approved, identification, progress, cancel, log,
                             read_options, stitch_baseline, executor)


def _run_pipeline(campaign_path: str | Path, out_dir: str | Path,
                  only_approved: Sequence[PointModel | Mapping[str, Any]] | None,
                  identification: Sequence[Mapping[str, Any]] | None, progress: Progress | None,
                  cancel: Cancel | None, log: Any, read_options: Mapping[str, Mapping[str, str]] | None,
                  stitch_baseline: Mapping[str, Any] | None,
                  executor: str | TaskExecutor | None) -> PipelineResult:
    from flightid.pipeline import stages
    try:
        run, results = _open(campaign_path, out_dir, progress, cancel, log, identification,
                             read_options)
    except Cancelled:
        return PipelineResult(schema_version=SCHEMA_VERSION, cancelled=True, point_models=[],
                              failures=[], stitched=None)
    try:
        stages.run_all(run, results, only_approved, stitch_baseline, make_executor(executor))
    except Cancelled:
        results["cancelled"] = True
        results["timings_s"] = dict(run.timings_s)
        return typed(results)
    results["timings_s"] = dict(run.timings_s)
    results["messages"] = list(run.messages)
    result = typed(results)
    write_results(result, Path(out_dir))
    run.report(1.0, "done")
    return result


def write_results(result: PipelineResult | Mapping[str, Any], out_dir: Path) -> Path:
    """``out_dir/results.json``, strict JSON, written atomically."""
    out_dir.mkdir(parents=True, exist_ok=True)
    data = result.to_json() if isinstance(result, PipelineResult) else result
    text = json.dumps(data, allow_nan=False, separators=(",", ":"))
    path = out_dir / "results.json"
    atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))
    return path


def _stage(name: str, campaign_path: str | Path, out_dir: str | Path, progress: Progress | None,
           cancel: Cancel | None, params: Mapping[str, Any]) -> dict[str, Any]:
    from flightid.pipeline import stages
    try:
        with one_blas_thread():
            run, results = _open(campaign_path, out_dir, progress, cancel,
                                 identification=params.get("identification"))
            stages.run_until(run, results, name, params, executor=make_executor(params.get("executor")))
    except Cancelled:
        return StageResult(cancelled=True).to_json()
    keys = {"frequency_responses": ("frequency_responses", "checks"),
            "identify": ("point_models", "failures", "lss"),
            "verify": ("point_models", "failures"), "lss": ("lss",),
            "validate_stitched": ("stitched", "stitch_error", "stitch_refused", "stitch_status")}[name]
    out = {k: results.get(k) for k in keys}
    out["timings_s"] = dict(run.timings_s)
    out["messages"] = list(run.messages)
    return typed(out, StageResult).to_json()


def run_frequency_responses(manifest_path: str | Path, out_dir: str | Path, *,
                            progress: Progress | None = None, cancel: Cancel | None = None,
                            **params: Any) -> dict[str, Any]:
    """Stages 1-5; returns ``frequency_responses`` and ``checks`` (no file written)."""
    return _stage("frequency_responses", manifest_path, out_dir, progress, cancel, params)


def run_lss(manifest_path: str | Path, out_dir: str | Path, *, progress: Progress | None = None,
            cancel: Cancel | None = None, **params: Any) -> dict[str, Any]:
    """Stages 1-4 (LSS gradients and Eq. 11 constraints); returns ``lss``."""
    return _stage("lss", manifest_path, out_dir, progress, cancel, params)


def run_identify(manifest_path: str | Path, out_dir: str | Path, *,
                 progress: Progress | None = None, cancel: Cancel | None = None,
                 **params: Any) -> dict[str, Any]:
    """Stages 1-6; returns ``point_models`` (without verification), ``failures``, ``lss``.
    ``params``: ``test_points`` (list) and ``axes`` (list) restrict what is identified;
    ``identification`` replaces manifest tables as in :func:`run_pipeline`, ``executor`` as
    there too."""
    return _stage("identify", manifest_path, out_dir, progress, cancel, params)


def run_verify(manifest_path: str | Path, out_dir: str | Path, *,
               progress: Progress | None = None, cancel: Cancel | None = None,
               **params: Any) -> dict[str, Any]:
    """Stages 1-7; returns ``point_models`` with ``verification``, ``failures``."""
    return _stage("verify", manifest_path, out_dir, progress, cancel, params)


def run_validate_stitched(manifest_path: str | Path, out_dir: str | Path, *,
                          progress: Progress | None = None, cancel: Cancel | None = None,
                          **params: Any) -> dict[str, Any]:
    """Stages 1-8 (``params.only_approved`` as in :func:`run_pipeline`); returns ``stitched``
    (its ``validation`` holds the JRMS per validation record) and writes the exports."""
    return _stage("validate_stitched", manifest_path, out_dir, progress, cancel, params)


def summary(result: PipelineResult | Mapping[str, Any]) -> str:
    """A few lines a flight-test engineer reads first: per point model J_ave, worst CR, JRMS;
    stitched validation JRMS; failures; timings. ``result`` may also be a results.json dict."""
    r = result if isinstance(result, PipelineResult) else PipelineResult.from_json(result)
    lines = [f"flightid pipeline results (schema {r.schema_version}), "
             f"{len(r.point_models)} point models"]
    for pm in r.point_models:
        free = [p for p in pm.parameters.values() if p.status == "free"]
        worst = max((p.cr_percent or 0.0 for p in free), default=0.0)
        jr = pm.verification.jrms
        jr_txt = ", ".join(f"{k} {v:.2f}" for k, v in jr.items() if v is not None) or "-"
        j = pm.j_ave
        modes = ", ".join(f"{m.name} {m.frequency_radps:.2f} rad/s z={m.damping:.2f}"
                          for m in pm.modes if m.frequency_radps is not None)
        lines.append(f"  {pm.test_point}/{pm.loading}/{pm.axis}: "
                     f"J_ave {j:.1f}" if j is not None else f"  {pm.id}: J_ave -")
        lines[-1] += (f", {len(free)} free (worst CR {worst:.1f} %), JRMS {jr_txt}"
                      + (f"; {modes}" if modes else ""))
    for f in r.failures:
        lines.append(f"  FAILED {f.id} at {f.stage}: {f.error}")
    st = r.stitched
    if st:
        lines.append(f"  stitched: anchors {', '.join(st.anchors)}; validation JRMS "
                     + (", ".join(f"{k} {v.get('jrms'):.2f}" for k, v in st.validation.items()
                                  if v.get("jrms") is not None) or "-"))
        if st.exports:
            lines.append("  exports: " + ", ".join(f"{k} {v}" for k, v in st.exports.items()))
    elif r.stitch_status is not None and r.stitch_status.status == "not_stitched":
        lines.append(f"  stitched: not stitched: {r.stitch_status.reason}")
    elif r.stitch_error:
        lines.append(f"  stitched: FAILED: {r.stitch_error}")
    t = {k: v for k, v in r.timings_s.items() if v is not None}
    if t:
        lines.append("  time: " + ", ".join(f"{k} {v:.1f} s" for k, v in t.items())
                     + f" (total {sum(t.values()):.1f} s)")
    return "\n".join(lines)
