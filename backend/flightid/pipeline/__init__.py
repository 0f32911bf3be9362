"""The offline campaign pipeline (issue 6): one call from manifest to point models, stitched
model and exports. The command line (``flightid pipeline``), the service jobs and the tests all
run this code.

    results = run_pipeline("campaign.toml", "out/")       # writes out/results.json + exports
    print(summary(results))

Stages, in order (progress callback ``progress(fraction, stage)`` once per stage)
    1. ``validate``      :func:`flightid.io.campaign.validate_campaign`; any problem stops the run
    2. ``load``          every record of the manifest
    3. ``checks``        kinematic consistency per pilot-input sweep record, surface
                         cross-correlation for the first sweep of each input; combined per
                         test point they give the sensor corrections (:mod:`.checks`)
    4. ``lss``           stabilized segments, trim gradients, Eq. 11 constraints (:mod:`.lss`)
    5. ``frequency_responses``  pooled sweeps per (test point, axis); conditioned, or JIO with
                         the pilot and injection references when the surfaces are correlated
                         above the guideline (:mod:`.responses`)
    6. ``identify``      point models with structure determination (:mod:`.identification`);
                         a failure is recorded in ``failures`` and the others go on
    7. ``verify``        VERIFY on the doublets of each point model (:mod:`.verification`)
    8. ``stitch``        :func:`flightid.stitch.campaign.stitch_campaign`: baselining, tables,
                         trim check, validation records, trends; exports JSON, HDF5, CSV
    9. ``write``         ``results.json`` (atomic: temporary file then rename)

``only_approved``: a list of point-model dicts (as written in ``point_models``, plus
``point_model_id``, ``version`` and ``source`` {model_id, version, reviewer, approved_at}). Then
stages 3-7 are skipped: the stitched model is built from exactly those models, their provenance
goes into the export, and ``point_models`` holds them unchanged.

results.json, ``schema_version`` 1 (units in key names or as stated; arrays are decimated: about
100 points per frequency curve, 60 in the ``frequency_responses`` overview, at most 1000 samples
per time history; NaN/inf are written null)
    ``schema_version`` int; ``software_version``; ``campaign_file``; ``created_utc``;
    ``campaign``: ``aircraft``, ``loadings`` {name: weight_lb, xcg_in, ...}, ``test_points``
        [{id, alt_ft, kias, loading, mach, vtas_ftps, qbar_psf}], ``records`` (count)
    ``validation``: ``problems`` [] (the run stops on any)
    ``identification_overrides`` (only when the run was given ``identification``): the tables
        that replaced the manifest's, [{test_point, axis, fixed, eliminated, free, constraints}]
    ``checks``: ``records`` {record: {test_point, axis, excited_input, consistency {check:
        {K, K_cr, tau_ms, tau_cr_ms, cost, band_radps, data {freq_radps, mag_db, phase_deg,
        coherence}, fit {freq_radps, mag_db, phase_deg}}}, correlation {surfaces, freq_radps,
        coherence {"a/b": [...]}, autospectrum_db {a: [...]}, average_coherence, primary,
        autospectrum_ratio_db, max_average_coherence, recommendation, reliable, reason}}} for
        every pilot-input sweep (consistency) and the first sweep of each excited input
        (correlation);
        ``test_points`` {tp: {consistency {check: {K, K_cr, tau_ms, tau_cr_ms, cost (worst),
        records}} (the record checks combined), corrections {lag_s, scale, vane_lag_s},
        records}}
    ``lss`` {tp: {record, segments_from, form, segments_s, points [{vtas_ftps, u_ftps, w_ftps,
        alpha_deg, theta_deg, de_deg, df_deg, dT_lbf}], gradients {theta|w|de|df|dT: {slope,
        slope_stderr, intercept, units}} (also ax, az, q, qdot in the specific-force form),
        constraints [{parameter, equation {c0, name: coef}}],
        thrust, speed_derivatives {Xu, Zu, Mu} (from the identified models)}}
    ``frequency_responses`` {tp: {axis: {method, reason, max_average_coherence (surfaces,
        pooled sweeps), surfaces, references, outputs, records,
        responses {"q/de": curve}, figures {pair, windows [{window_s, ...curve}],
        composite_direct, chosen_method, composite}}}}
    ``point_models`` [{id "TP3/heavy/longitudinal", test_point, loading, axis, alt_ft, kias,
        mach, trim {alt_ft, kias, vtas_ftps, mach, qbar_psf, alpha_deg, theta_deg, de_deg,
        df_deg, da_deg, dh_deg, dr_deg, thrust_lbf, U0, W0 (ft/s), Theta0 (rad)}, structure,
        inputs, outputs, parameters {name: {value, unit, status (free|fixed|eliminated|
        constrained), cr_percent, cr_scaled_percent, cr_colored_percent, insensitivity_percent,
        cr, insensitivity}},
        free,
        correlation {names, matrix}, constraints, costs {"q/de": J}, bands {"q/de": [lo, hi]},
        j_total, j_ave, modes [{name, damping, frequency_radps, eigenvalue [re, im], roots,
        oscillatory, stable}], eigenvalues, flags {j_ave_ok, high_cost_responses, high_cr,
        high_insensitivity, correlated_pairs, all_ok}, structure_log [{step, parameter, action,
        reason, j_ave_before, j_ave_after}], config, sensor_corrections,
        frequency_response_method, records, responses [{name, output, input, method,
        freq_radps, mag_db, phase_deg, coherence, fit_mag_db, fit_phase_deg, band_radps,
        cost}], dropped_responses, verification {jrms {record: J}, details {record:
        {jrms, rms_per_output, input_bias, output_shift}}, time_histories {record: {time_s,
        measured {output: []}, model {output: []}, inputs {input: []}}}, records},
        provisional}]
    ``failures`` [{id, test_point, loading, axis, stage, error}]
    ``stitched``: the dict of :meth:`flightid.stitch.campaign.StitchResult.to_dict` (tables,
        trim_fits, inertia_ratio, anchor_check, trim_check, ``validation`` {record: {jrms, ...}},
        trends, provenance) plus ``exports`` {json, hdf5, csv: paths relative to the out dir}
        and ``point_models`` (ids used); ``checks`` {anchor, bridged, regression,
        export_enabled}; or null with ``stitch_error`` (and ``stitch_refused``, the reason,
        when the point models given cannot make a correct stitched model)
    ``timings_s`` {stage: s}; ``messages`` [warnings]; ``cancelled`` bool

Parameter units: each parameter's ``unit`` (:func:`flightid.identify.structures.parameter_unit`,
Table 2 convention). Cramér-Rao bounds: ``cr_percent`` is the H-based (CIFER) bound,
``cr_scaled_percent`` the residual-scaled one, ``cr_colored_percent`` the one corrected for
colored residuals, which predicts the scatter (:mod:`flightid.identify.derivid` says why all
three and what each is for).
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

SCHEMA_VERSION: int = 1

__all__ = ["SCHEMA_VERSION", "run_pipeline", "summary", "run_frequency_responses",
           "run_identify", "run_verify", "run_lss", "run_validate_stitched"]


def _open(campaign_path: str | Path, out_dir: str | Path, progress: Progress | None,
          cancel: Cancel | None, log: Any = None,
          identification: Sequence[Mapping[str, Any]] | None = None,
          read_options: Mapping[str, Mapping[str, str]] | None = None) -> tuple[Run, dict[str, Any]]:
    from flightid.pipeline.stages import start_run
    return start_run(Path(campaign_path), Path(out_dir), progress, cancel, log, identification,
                     read_options)


def run_pipeline(campaign_path: str | Path, out_dir: str | Path, *,
                 only_approved: Sequence[Mapping[str, Any]] | None = None,
                 identification: Sequence[Mapping[str, Any]] | None = None,
                 progress: Progress | None = None, cancel: Cancel | None = None,
                 log: Any = None,
                 read_options: Mapping[str, Mapping[str, str]] | None = None,
                 stitch_baseline: Mapping[str, Any] | None = None,
                 executor: str | TaskExecutor | None = None) -> dict[str, Any]:
    """Run every stage (module docstring) and write ``out_dir/results.json``; returns the dict.

    ``executor``: where the per-point tasks (stages 5-7 of each test point and axis) run:
    ``"inline"`` (default, this process), ``"processes"``, ``"dask"`` (a LocalCluster) or an
    executor of :mod:`flightid.pipeline.fanout` (e.g. ``Dask("tcp://host:8786")``). The results
    are the same whichever runs them; ``timings_s`` of those stages add up the tasks' times.

    ``identification``: ``[[identification]]``-like tables (dicts with the manifest's keys:
    test_point, axis, fixed, eliminated, free, constraints) that replace the manifest's tables
    of the same test point and axis for this run. ``progress(fraction, stage)`` is called at
    each stage start, ``cancel()`` is polled between stages and point models (a cancelled run
    returns what it has, ``cancelled = True``, and writes nothing), ``log(message)`` receives
    warnings as they happen. ``read_options`` ``{"mapping": {column: channel}, "units": {column:
    unit}}`` apply to every record under the manifest's own. ``stitch_baseline`` ({"jrms": {record: J_rms}, "source": str}):
    the validation J_rms of the stitched model built from every point model, against which a
    stitch from ``only_approved`` flags a rise of more than 50 % (``stitched.checks``).
    """
    with one_blas_thread():
        return _run_pipeline(campaign_path, out_dir, only_approved, identification, progress, cancel, log,
                             read_options, stitch_baseline, executor)


def _run_pipeline(campaign_path: str | Path, out_dir: str | Path,
                  only_approved: Sequence[Mapping[str, Any]] | None,
                  identification: Sequence[Mapping[str, Any]] | None, progress: Progress | None,
                  cancel: Cancel | None, log: Any, read_options: Mapping[str, Mapping[str, str]] | None,
                  stitch_baseline: Mapping[str, Any] | None,
                  executor: str | TaskExecutor | None) -> dict[str, Any]:
    from flightid.pipeline import stages
    try:
        run, results = _open(campaign_path, out_dir, progress, cancel, log, identification,
                             read_options)
    except Cancelled:
        return {"schema_version": SCHEMA_VERSION, "cancelled": True, "point_models": [],
                "failures": [], "stitched": None}
    try:
        stages.run_all(run, results, only_approved, stitch_baseline, make_executor(executor))
    except Cancelled:
        results["cancelled"] = True
        results["timings_s"] = dict(run.timings_s)
        return jsonable(results)
    results["timings_s"] = dict(run.timings_s)
    results["messages"] = list(run.messages)
    results = jsonable(results)
    write_results(results, Path(out_dir))
    run.report(1.0, "done")
    return results


def write_results(results: Mapping[str, Any], out_dir: Path) -> Path:
    """``out_dir/results.json``, strict JSON, written atomically."""
    out_dir.mkdir(parents=True, exist_ok=True)
    text = json.dumps(results, allow_nan=False, separators=(",", ":"))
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
        return {"cancelled": True}
    keys = {"frequency_responses": ("frequency_responses", "checks"),
            "identify": ("point_models", "failures", "lss"),
            "verify": ("point_models", "failures"), "lss": ("lss",),
            "validate_stitched": ("stitched", "stitch_error", "stitch_refused")}[name]
    out = {k: results.get(k) for k in keys}
    out["timings_s"] = dict(run.timings_s)
    out["messages"] = list(run.messages)
    return jsonable(out)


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


def summary(results: Mapping[str, Any]) -> str:
    """A few lines a flight-test engineer reads first: per point model J_ave, worst CR, JRMS;
    stitched validation JRMS; failures; timings."""
    lines = [f"flightid pipeline results (schema {results.get('schema_version')}), "
             f"{len(results.get('point_models') or [])} point models"]
    for pm in results.get("point_models") or []:
        free = [p for p in (pm.get("parameters") or {}).values() if p.get("status") == "free"]
        worst = max((p.get("cr_percent") or 0.0 for p in free), default=0.0)
        jr = (pm.get("verification") or {}).get("jrms") or {}
        jr_txt = ", ".join(f"{k} {v:.2f}" for k, v in jr.items() if v is not None) or "-"
        j = pm.get("j_ave")
        modes = ", ".join(f"{m['name']} {m['frequency_radps']:.2f} rad/s z={m['damping']:.2f}"
                          for m in pm.get("modes") or [] if m.get("frequency_radps") is not None)
        lines.append(f"  {pm.get('test_point')}/{pm.get('loading')}/{pm.get('axis')}: "
                     f"J_ave {j:.1f}" if j is not None else f"  {pm.get('id')}: J_ave -")
        lines[-1] += (f", {len(free)} free (worst CR {worst:.1f} %), JRMS {jr_txt}"
                      + (f"; {modes}" if modes else ""))
    for f in results.get("failures") or []:
        lines.append(f"  FAILED {f.get('id')} at {f.get('stage')}: {f.get('error')}")
    st = results.get("stitched")
    if st:
        val = st.get("validation") or {}
        lines.append(f"  stitched: anchors {', '.join(st.get('anchors') or [])}; validation JRMS "
                     + (", ".join(f"{k} {v.get('jrms'):.2f}" for k, v in val.items()
                                  if v.get("jrms") is not None) or "-"))
        ex = st.get("exports") or {}
        if ex:
            lines.append("  exports: " + ", ".join(f"{k} {v}" for k, v in ex.items()))
    elif (results.get("stitch_status") or {}).get("status") == "not_stitched":
        lines.append(f"  stitched: not stitched: {results['stitch_status']['reason']}")
    elif results.get("stitch_error"):
        lines.append(f"  stitched: FAILED: {results['stitch_error']}")
    t = results.get("timings_s") or {}
    if t:
        lines.append("  time: " + ", ".join(f"{k} {v:.1f} s" for k, v in t.items())
                     + f" (total {sum(t.values()):.1f} s)")
    return "\n".join(lines)


