"""Read models of the review dashboard (issue 8): the stored results reshaped for its plots.

Every number the browser draws comes from here; the browser never recomputes. The sources are
the database (campaign, records, jobs, point models and their reviews, stitched models) and the
``results.json`` of the campaign's newest succeeded ``pipeline`` job (its types:
:class:`flightid.results.PipelineResult`, docs/formats.md §9). Frequency responses are sent as magnitude in dB, phase in deg
(unwrapped) and coherence, on rad/s; time histories in engine units.
"""

from __future__ import annotations

import json
from collections import Counter
from functools import lru_cache
from pathlib import Path
from typing import Any, BinaryIO

from sqlalchemy import select
from sqlalchemy.orm import Session, defer

from flightid import units as U
from flightid.aircraft import Envelope
from flightid.api.deps import AppState
from flightid.api.problems import ApiError
from flightid.api.services.campaigns import get_campaign
from flightid.api.services.point_models import inadequate_flags
from flightid.api.services.records import load_stored
from flightid.api.services.stitched import accepted_point_models
from flightid.api.services.stitched import refusal as stitch_refusal
from flightid.api.services.uploads import receive, scratch, upload_name
from flightid.db import models
from flightid.errors import FlightIdError
from flightid.identify.derivid import (
    CR_MAX_PERCENT,
    INSENSITIVITY_MAX_PERCENT,
    J_AVE_MAX,
    J_RESPONSE_MAX,
)
from flightid.io.records import file_columns, read_records, sniff_format
from flightid.physics.atmosphere import kias_to_vtas, mach, vtas_to_kias
from flightid.stitch.campaign import VALIDATION_INPUTS

STATUS_ORDER = ("accepted", "provisional", "rejected", "none")
"""Review status of a test point, for the envelope map: all axes accepted, some still
provisional, some rejected, no point model yet."""
PREVIEW_ROWS = 5
JRMS_MAX = 2.0
"""Time-domain verification guideline (docs/method.md §9: J_rms <= 1-2 acceptable)."""
GUIDELINES = {"cr_percent": CR_MAX_PERCENT, "insensitivity_percent": INSENSITIVITY_MAX_PERCENT,
              "j_ave": J_AVE_MAX, "j_response": J_RESPONSE_MAX, "jrms": JRMS_MAX}
DATA, MODEL, STITCHED = "flight data", "identified model", "stitched model"
"""Legend names shared by every plot (the browser gives each its fixed colour)."""


# --- sources -----------------------------------------------------------------------------------

def latest_pipeline_job(session: Session, campaign_id: int) -> models.Job | None:
    return session.scalar(select(models.Job).where(models.Job.campaign_id == campaign_id,
                                                   models.Job.kind == "pipeline",
                                                   models.Job.status == "succeeded",
                                                   models.Job.result_path.is_not(None))
                          .order_by(models.Job.id.desc()).limit(1))


@lru_cache(maxsize=8)
def _read_json(path: str, mtime_ns: int) -> dict[str, Any]:
    """A results file, parsed once per (path, modification time)."""
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)


def campaign_results(session: Session, campaign_id: int) -> tuple[models.Job, dict[str, Any]]:
    """The newest pipeline job of the campaign and its results.json; 404 ``no_results`` before one."""
    get_campaign(session, campaign_id)
    job = latest_pipeline_job(session, campaign_id)
    if job is None or not job.result_path or not Path(job.result_path).is_file():
        raise ApiError(404, "no_results", f"campaign {campaign_id} has no finished pipeline job yet: "
                       "run one (Jobs view, or POST /api/jobs with kind 'pipeline')")
    path = Path(job.result_path)
    return job, _read_json(str(path), path.stat().st_mtime_ns)


# --- overview ----------------------------------------------------------------------------------

def point_status(statuses: list[str]) -> str:
    """One colour per test point: ``none`` without models, ``rejected`` when any axis is,
    ``provisional`` while any axis waits for review, ``accepted`` when all are."""
    if not statuses:
        return "none"
    for s in ("rejected", "provisional"):
        if s in statuses:
            return s
    return "accepted"


def mach_of(kias: float | None, alt_ft: float | None) -> float | None:
    """Mach of an indicated airspeed (kt) at a pressure altitude (ft), ISA."""
    if kias is None or alt_ft is None:
        return None
    return float(mach(kias_to_vtas(kias, alt_ft), alt_ft))


def overview(session: Session, campaign_id: int) -> dict[str, Any]:
    """Envelope map (altitude vs Mach, one trace per review status) and per test point its
    records, newest point model per axis and the jobs that produced them."""
    camp = get_campaign(session, campaign_id)
    summary = camp.summary or {}
    records = session.scalars(select(models.Record).where(models.Record.campaign_id == campaign_id)
                              .order_by(models.Record.id)).all()
    pms = session.scalars(select(models.PointModel).options(defer(models.PointModel.data))
                          .where(models.PointModel.campaign_id == campaign_id)
                          .order_by(models.PointModel.version)).all()
    newest = {(p.test_point, p.loading, p.axis): p for p in pms}
    points: dict[str, dict[str, Any]] = {}
    for tp in summary.get("test_points", []):
        points[tp["id"]] = {"id": tp["id"], "alt_ft": tp.get("alt_ft"), "kias": tp.get("kias"),
                            "loading": tp.get("loading"), "records": [], "point_models": [], "job_ids": []}
    for rec in records:
        if rec.test_point:
            points.setdefault(rec.test_point, {"id": rec.test_point, "alt_ft": None, "kias": None, "loading": None,
                                               "records": [], "point_models": [], "job_ids": []})
            points[rec.test_point]["records"].append({"id": rec.id, "name": rec.name, "maneuver": rec.maneuver,
                                                      "axis": rec.axis})
    for (tp_id, loading, axis), p in sorted(newest.items()):
        entry = points.setdefault(tp_id, {"id": tp_id, "alt_ft": None, "kias": None, "loading": loading,
                                          "records": [], "point_models": [], "job_ids": []})
        entry["point_models"].append({"id": p.id, "axis": axis, "loading": loading, "version": p.version,
                                      "status": p.status, "j_ave": p.j_ave})
        if p.job_id is not None and p.job_id not in entry["job_ids"]:
            entry["job_ids"].append(p.job_id)
    for entry in points.values():
        entry["mach"] = mach_of(entry["kias"], entry["alt_ft"])
        entry["status"] = point_status([m["status"] for m in entry["point_models"]])
    traces = []
    for status in STATUS_ORDER:
        members = [e for e in points.values() if e["status"] == status and e["mach"] is not None]
        if members:
            traces.append({"status": status, "mach": [e["mach"] for e in members],
                           "alt_ft": [e["alt_ft"] for e in members], "test_points": [e["id"] for e in members],
                           "kias": [e["kias"] for e in members]})
    counts = Counter(p.status for p in newest.values())
    results = _results_or_none(session, campaign_id)
    conditions = _flown_conditions(results)
    return {"campaign": {"id": camp.id, "name": camp.name, "n_records": len(records),
                         "aircraft": summary.get("aircraft", {}), "loadings": summary.get("loadings", [])},
            "test_points": list(points.values()), "envelope": traces, "conditions": conditions,
            "boundary": _covered_boundary([e for e in points.values() if e["kias"] is not None], conditions),
            "flight_envelope": _flight_envelope((summary.get("aircraft") or {}).get("envelope")),
            "review_counts": {s: counts.get(s, 0) for s in ("provisional", "accepted", "rejected")},
            "has_results": results is not None}


def _flown_conditions(results: dict[str, Any] | None) -> list[dict[str, Any]]:
    """The trim shots and the validation doublets of the campaign at their flight condition
    (Fig. 5's other markers), from the pipeline's stitched model (provisional or not, the
    records are the same): one group per kind with Mach, altitude and the record names."""
    st = (results or {}).get("stitched") or {}
    groups = {"trim shot": [(p.get("record"), p.get("kias"), p.get("alt_ft"))
                            for p in (st.get("tables") or {}).get("trim_points") or [] if p.get("source") == "trim_shot"],
              "validation doublet": [(name, v.get("kias"), v.get("alt_ft")) for name, v in (st.get("validation") or {}).items()]}
    out = []
    for kind, rows in groups.items():
        rows = [(n, k, a) for n, k, a in rows if k is not None and a is not None]
        if rows:
            out.append({"kind": kind, "records": [n for n, _, _ in rows], "kias": [k for _, k, _ in rows],
                        "alt_ft": [a for _, _, a in rows], "mach": [mach_of(k, a) for _, k, a in rows]})
    return out


BOUNDARY_ALT_FT = (0.0, 50000.0)
"""Altitudes the covered-airspeed boundary is drawn over."""


def _covered_boundary(points: list[dict[str, Any]], conditions: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The lines of constant indicated airspeed at the slowest and the fastest condition flown
    (test points, trim shots, validation doublets), in Mach over altitude: the airspeed range
    the stitched tables cover (outside it their end values are held): the boundary of the
    data, not of the aircraft (that is :func:`_flight_envelope`, when the manifest gives it)."""
    kias = [p["kias"] for p in points] + [k for c in conditions for k in c["kias"]]
    if not kias:
        return None
    alts = [BOUNDARY_ALT_FT[0] + i * (BOUNDARY_ALT_FT[1] - BOUNDARY_ALT_FT[0]) / 20 for i in range(21)]
    lo, hi = min(kias), max(kias)
    return {"kias": [lo, hi], "alt_ft": alts, "mach_low": [mach_of(lo, a) for a in alts],
            "mach_high": [mach_of(hi, a) for a in alts]}


def _flight_envelope(given: dict[str, Any] | None) -> dict[str, Any] | None:
    """The aircraft's envelope of the manifest (``[aircraft.envelope]``) as Mach over altitude,
    its limits named; None when the manifest gives none."""
    if not given:
        return None
    env = Envelope(**{k: v for k, v in given.items() if k in Envelope.__dataclass_fields__})
    alt_ft, low, high = env.boundary()
    return {"alt_ft": alt_ft.tolist(), "mach_low": low.tolist(), "mach_high": high.tolist(),
            "limits": {k: getattr(env, k) for k in Envelope.__dataclass_fields__}}


# --- upload preview ----------------------------------------------------------------------------

def channel_catalogue() -> dict[str, Any]:
    """Canonical channel names and their engine units, for the mapping editor."""
    return {"channels": {name: list(units) for name, units in U.CHANNEL_UNITS.items()}}


def preview_upload(state: AppState, stream: BinaryIO, filename: str | None, mapping: dict[str, str] | None,
                   units: dict[str, str] | None) -> dict[str, Any]:
    """What an upload would give, without storing anything: the file's columns with their units
    and the canonical name each maps to, the first rows, and the reader's verdict (the records
    it would create, or every problem with file, row and column)."""
    with scratch(state.store) as tmp:
        path = receive(stream, tmp / upload_name(filename, "record.csv"), state.settings.max_upload_bytes)
        fmt = sniff_format(path)
        try:
            found = file_columns(path, PREVIEW_ROWS, state.settings.hdf5_limits)
            cols, meta, rows = found.columns, found.metadata, found.rows
        except (FlightIdError, OSError):
            cols, meta, rows = [], {}, []
        mapping = mapping or {}
        for c in cols:
            canon = mapping.get(c["column"], c["column"])
            c["canonical"] = canon
            c["known"] = canon in U.CHANNEL_UNITS or U.base_channel(canon) is not None
        try:
            recs = read_records(path, mapping=mapping or None, units=units or None,
                                max_bytes=state.settings.max_upload_bytes, limits=state.settings.hdf5_limits)
            verdict: dict[str, Any] = {"ok": True, "problems": [],
                                       "records": [{"name": r.name, "n_samples": r.n_samples,
                                                    "sample_rate_hz": r.sample_rate_hz, "duration_s": r.duration_s,
                                                    "channels": dict(r.units), "metadata": dict(r.metadata)}
                                                   for r in recs]}
        except FlightIdError as err:
            verdict = {"ok": False, "records": [], "problems": [p.as_dict() for p in err.problems]}
    return {"file": path.name, "format": fmt, "columns": cols, "metadata": meta, "rows": rows, **verdict}


# --- curves ------------------------------------------------------------------------------------

def bode(name: str, kind: str, c: dict[str, Any] | None, *, coherence: bool = True) -> dict[str, Any] | None:
    """A results.json curve (freq_radps, mag_db, phase_deg[, coherence]) as a plot curve."""
    if not c or not c.get("freq_radps"):
        return None
    out = {"name": name, "kind": kind, "freq_radps": c["freq_radps"], "mag_db": c.get("mag_db"),
           "phase_deg": c.get("phase_deg")}
    if coherence and c.get("coherence") is not None:
        out["coherence"] = c["coherence"]
    return out


def channel_unit(channel: str) -> str:
    """The engine unit of a channel (``"az2"`` -> ``"ft/s^2"``), ``"-"`` when unknown."""
    return U.CHANNEL_UNITS.get(U.base_channel(channel) or "", ("-",))[0]


def pair_unit(pair: str | None) -> str | None:
    """The unit of a frequency response ``"q/de"`` in engine units: ``"(deg/s)/deg"``."""
    if not pair or "/" not in pair:
        return None
    out, inp = pair.split("/", 1)
    a, b = channel_unit(out), channel_unit(inp)
    return f"{f'({a})' if '/' in a else a}/{f'({b})' if '/' in b else b}"


def _fit_curves(r: dict[str, Any]) -> dict[str, Any]:
    """One fitted response of a point model: flight data vs the model, with the fit band."""
    model = {"freq_radps": r.get("freq_radps"), "mag_db": r.get("fit_mag_db"), "phase_deg": r.get("fit_phase_deg")}
    curves = [bode(DATA, "data", r), bode(MODEL, "model", model, coherence=False)]
    label = r.get("name") or f"{r.get('output')}/{r.get('input')}"
    return {"label": label, "unit": pair_unit(label), "output": r.get("output"),
            "input": r.get("input"), "cost": r.get("cost"), "band_radps": r.get("band_radps"),
            "curves": [c for c in curves if c]}


def _eigen_text(ev: Any) -> str | None:
    if isinstance(ev, (list, tuple)) and len(ev) == 2 and all(isinstance(x, (int, float)) for x in ev):
        re_, im = ev
        return f"{re_:.4g}" if abs(im) < 1e-12 else f"{re_:.4g} ± {abs(im):.4g}j"
    return None if ev is None else str(ev)


# --- point-model review --------------------------------------------------------------------------

def point_model_plots(session: Session, pm_id: int) -> dict[str, Any]:
    """Table 1-3 rows, the fitted responses (Fig. 16) and the verification time histories
    (Fig. 17) of one stored point model."""
    pm = session.get(models.PointModel, pm_id)
    if pm is None:
        raise ApiError(404, "not_found", f"point model {pm_id} does not exist")
    d = pm.data or {}
    flags = d.get("flags") or {}
    high_cr, high_ins = set(flags.get("high_cr", [])), set(flags.get("high_insensitivity", []))
    params = []
    for name, p in (d.get("parameters") or {}).items():
        p = p if isinstance(p, dict) else {"value": p}
        f = [k for k, bad in (("cr", name in high_cr), ("insensitivity", name in high_ins)) if bad]
        params.append({"name": name, "value": p.get("value"), "unit": p.get("unit"), "status": p.get("status"),
                       "cr_percent": p.get("cr_percent"), "cr_colored_percent": p.get("cr_colored_percent"),
                       "insensitivity_percent": p.get("insensitivity_percent"),
                       "flags": f})
    costs = [{"response": k, "j": v} for k, v in (d.get("costs") or {}).items()]
    modes = [{"name": m.get("name"), "damping": m.get("damping"), "frequency_radps": m.get("frequency_radps"),
              "eigenvalue": _eigen_text(m.get("eigenvalue"))} for m in d.get("modes") or []]
    ver = d.get("verification") or {}
    histories = ver.get("time_histories") or {}
    verification = []
    for rec, jrms in (ver.get("jrms") or {}).items():
        hist = histories.get(rec) or {}
        measured, model = hist.get("measured") or {}, hist.get("model") or {}
        outputs = [{"channel": ch, "unit": channel_unit(ch), "measured": measured[ch], "model": model[ch]}
                   for ch in model if ch in measured]
        inputs = [{"channel": ch, "unit": channel_unit(ch), "values": v} for ch, v in (hist.get("inputs") or {}).items()]
        verification.append({"record": rec, "jrms": jrms, "time_s": hist.get("time_s", []), "outputs": outputs,
                             "inputs": inputs})
    return {"id": pm.id, "test_point": pm.test_point, "loading": pm.loading, "axis": pm.axis,
            "guidelines": GUIDELINES, "parameters": params, "costs": costs, "modes": modes,
            "fits": [_fit_curves(r) for r in d.get("responses") or []], "verification": verification,
            "flags": flags, "structure": d.get("structure"), "inadequate": inadequate_flags(d),
            "diagnostics": _diagnostics_summary(d)}


def _diagnostics_summary(d: dict[str, Any]) -> dict[str, Any] | None:
    """What the review shows of a point model's adequacy diagnostics (docs/method.md §T6): the method,
    the condition number, the correlated pairs, the input bands against the modes outside them,
    and the prediction of each record not used in the fit (J_rms, worst Theil coefficient)."""
    diag = d.get("diagnostics")
    if not isinstance(diag, dict) or not diag:
        return None
    pred = {}
    for name, p in (diag.get("prediction") or {}).items():
        theil = [v for v in ((p or {}).get("theil") or {}).values() if isinstance(v, (int, float))]
        pred[name] = {"jrms": (p or {}).get("jrms"), "worst_theil": max(theil) if theil else None,
                      "note": (p or {}).get("note")}
    return {"method": diag.get("method"), "condition_number": diag.get("condition_number"),
            "correlated_pairs": diag.get("correlated_pairs") or [],
            "input_band_radps": diag.get("input_band_radps") or {},
            "modes_outside_band": diag.get("modes_outside_band") or [], "prediction": pred}


def _anchor_test_point(summary: dict[str, Any]) -> str | None:
    """The anchor of the campaign (the paper's TP3): the test point of the first loading whose
    condition was also flown in another loading (it anchors both the identification and the
    baselining); without one, the test point nearest the middle of the airspeeds flown."""
    tps = summary.get("test_points", [])
    if not tps:
        return None
    first = tps[0].get("loading")
    for t in tps:
        if t.get("loading") == first and any(o.get("loading") != first and o.get("alt_ft") == t.get("alt_ft")
                                             and o.get("kias") == t.get("kias") for o in tps):
            return t["id"]
    kias = sorted(t.get("kias") or 0 for t in tps)
    mid = kias[len(kias) // 2]
    return min(tps, key=lambda t: abs((t.get("kias") or 0) - mid))["id"]


AXIS_ORDER = ("longitudinal", "lateral")


def review_queue(session: Session, campaign_id: int) -> dict[str, Any]:
    """The newest point model of each (test point, loading, axis) in review order: the anchor's
    first, then by loading as the campaign lists them and airspeed; per row J_ave, the worst
    Cramér-Rao bound of a free parameter, every flag (parameters and responses outside the
    guidelines, correlated pairs, the data-adequacy flags when the model has them) and the status."""
    camp = get_campaign(session, campaign_id)
    summary = camp.summary or {}
    anchor = _anchor_test_point(summary)
    order = {t["id"]: i for i, t in enumerate(summary.get("test_points", []))}
    loadings = [ld.get("name") for ld in summary.get("loadings", [])]
    rows = []
    for p in _newest_point_models(session, campaign_id):
        d = p.data or {}
        flags = d.get("flags") or {}
        params = {k: v for k, v in (d.get("parameters") or {}).items() if isinstance(v, dict)}
        free = [(k, v["cr_percent"]) for k, v in params.items() if v.get("status") == "free" and v.get("cr_percent") is not None]
        worst = max(free, key=lambda kv: kv[1]) if free else (None, None)
        outside = ([f"{k} CR {params[k].get('cr_percent', 0):.1f} % (> {CR_MAX_PERCENT:g})" for k in flags.get("high_cr", [])]
                   + [f"{k} insensitivity {params[k].get('insensitivity_percent', 0):.1f} % (> {INSENSITIVITY_MAX_PERCENT:g})"
                      for k in flags.get("high_insensitivity", [])]
                   + [f"J {r}" for r in flags.get("high_cost_responses", [])]
                   + ([f"J_ave {p.j_ave:.1f}"] if flags.get("j_ave_ok") is False and p.j_ave is not None else [])
                   + [f"correlated {'/'.join(pair)}" for pair in flags.get("correlated_pairs", [])]
                   + inadequate_flags(d))
        rows.append({"id": p.id, "test_point": p.test_point, "loading": p.loading, "axis": p.axis, "version": p.version,
                     "status": p.status, "j_ave": p.j_ave, "kias": d.get("kias"), "anchor": p.test_point == anchor,
                     "worst_cr_parameter": worst[0], "worst_cr_percent": worst[1], "outside_guidelines": outside,
                     "inadequate": inadequate_flags(d)})
    rows.sort(key=lambda r: (not r["anchor"], loadings.index(r["loading"]) if r["loading"] in loadings else 99,
                             r["kias"] if r["kias"] is not None else 1e9, order.get(r["test_point"], 99),
                             AXIS_ORDER.index(r["axis"]) if r["axis"] in AXIS_ORDER else 9, r["axis"]))
    return {"anchor": anchor, "guidelines": GUIDELINES, "rows": rows}


# --- data checks ---------------------------------------------------------------------------------

def _choose(options: list[str], wanted: str | None, what: str) -> str | None:
    if wanted is None:
        return options[0] if options else None
    if wanted not in options:
        raise ApiError(404, "not_found", f"no {what} {wanted!r} (have: {', '.join(options)})", field=what)
    return wanted


METHOD_NAMES = {"jio": "joint input-output (JIO)", "conditioned": "conditioned (MISO)", "direct": "direct (SISO)"}


def method_statement(axis: str, entry: dict[str, Any]) -> dict[str, Any]:
    """The one sentence the dashboard says about how an axis' frequency responses were estimated:
    the method the pipeline used, and why (its ``reason``: the decision first, then, after
    ``"; rule: "``, what the input-coherence rule alone would have chosen on the pooled sweeps).
    Single sweeps' coherence is shown as evidence only: the decision is per axis."""
    method = entry.get("method")
    decided, _, rule = (entry.get("reason") or "").partition("; rule: ")
    rule_method = rule.split(":", 1)[0].strip() if rule else None
    text = f"{axis}: {METHOD_NAMES.get(method or '', method or 'unknown')} was used, because {decided or 'no reason recorded'}"
    if rule and rule_method != method:
        text += (f". The input-coherence rule alone would choose {rule_method} ({rule.split(':', 1)[-1].strip()})"
                 + ("; with a reference for every surface in closed loop JIO is used whatever that rule says, "
                    "since only JIO is unbiased by what the loop feeds back" if method == "jio" else ""))
    elif rule:
        text += f" ({rule})"
    return {"method": method, "reason": entry.get("reason"), "statement": text + ".",
            "max_average_coherence": entry.get("max_average_coherence"), "surfaces": entry.get("surfaces", [])}


def checks(session: Session, campaign_id: int, test_point: str | None) -> dict[str, Any]:
    """Kinematic consistency (Figs. 6-7: measured vs reconstructed with the fitted K, tau model)
    and input cross-correlation (Figs. 9-11: coherence between surfaces, autospectra, the
    recommendation) of one test point: the combined numbers per check, and the curves of the
    records the pipeline keeps them for (every pilot-input sweep for consistency, the first
    sweep of each excited input for correlation)."""
    _, res = campaign_results(session, campaign_id)
    ck = res.get("checks") or {}
    pooled, per_record = ck.get("test_points") or {}, ck.get("records") or {}
    tps = sorted(set(pooled) | {r.get("test_point") for r in per_record.values() if r.get("test_point")})
    tp = _choose(tps, test_point, "test_point")
    entry = pooled.get(tp, {}) if tp else {}
    summary = [{"name": name, "records": c.get("records", []),
                "numbers": {k: c.get(k) for k in ("K", "K_cr", "scale_error_percent", "tau_ms", "tau_cr_ms", "cost")}}
               for name, c in (entry.get("consistency") or {}).items()]
    consistency, correlation = [], []
    for rec, r in per_record.items():
        if r.get("test_point") != tp:
            continue
        for name, c in (r.get("consistency") or {}).items():
            curves = [x for x in (bode(DATA, "data", c.get("data")),
                                  bode("fitted K, tau model", "model", c.get("fit"), coherence=False)) if x]
            if curves:
                consistency.append({"name": name, "record": rec, "band_radps": c.get("band_radps"),
                                    "unit": "measured/reconstructed",
                                    "numbers": {k: c.get(k) for k in ("K", "K_cr", "scale_error_percent", "tau_ms",
                                                                      "tau_cr_ms", "cost")}, "curves": curves})
        c = r.get("correlation")
        if c:
            freq = c.get("freq_radps") or []
            correlation.append({"record": rec, "axis": r.get("axis"), "excited_input": r.get("excited_input"),
                                "surfaces": c.get("surfaces", []), "recommendation": c.get("recommendation"),
                                "reason": c.get("reason"), "reliable": c.get("reliable"), "band_radps": c.get("band_radps"),
                                "primary": c.get("primary"), "max_average_coherence": c.get("max_average_coherence"),
                                "average_coherence": c.get("average_coherence") or {},
                                "autospectrum_ratio_db": c.get("autospectrum_ratio_db") or {},
                                "coherence": [{"name": f"γ² {pair}", "freq_radps": freq, "y": y}
                                              for pair, y in (c.get("coherence") or {}).items()],
                                "autospectra": [{"name": f"G {a}", "freq_radps": freq, "y": y}
                                                for a, y in (c.get("autospectrum_db") or {}).items()]})
    axes = {a: method_statement(a, e) for a, e in ((res.get("frequency_responses") or {}).get(tp) or {}).items()} if tp else {}
    return {"test_points": tps, "test_point": tp, "summary": summary, "consistency": consistency,
            "corrections": entry.get("corrections") or {}, "correlation": correlation,
            "methods": axes, "records": entry.get("records", [])}


# --- frequency responses -------------------------------------------------------------------------

def frequency_responses(session: Session, campaign_id: int, test_point: str | None, axis: str | None) -> dict[str, Any]:
    """One test point and axis: windows vs composite and direct vs the chosen (JIO) estimate for
    the axis' figure pair (Figs. 12-13), and every response with the point model's fit and its
    fit band (Fig. 16)."""
    job, res = campaign_results(session, campaign_id)
    frs = res.get("frequency_responses") or {}
    tp = _choose(sorted(frs), test_point, "test_point")
    axes = sorted((frs.get(tp) or {}) if tp else [])
    ax = _choose(axes, axis, "axis")
    entry = (frs.get(tp) or {}).get(ax) or {} if tp and ax else {}
    fig = entry.get("figures") or {}
    method = entry.get("method")
    windows = [bode(f"window {w.get('window_s'):.3g} s", "window", w) for w in fig.get("windows", [])]
    composite_name = f"composite ({fig.get('chosen_method') or method})"
    windows_vs = [c for c in windows + [bode(composite_name, "data", fig.get("composite"))] if c]
    direct_vs = [c for c in (bode("composite, direct (SISO)", "direct", fig.get("composite_direct")),
                             bode(composite_name, "data", fig.get("composite"))) if c]
    fits: dict[str, dict[str, Any]] = {}
    pm = session.scalar(select(models.PointModel).where(models.PointModel.campaign_id == campaign_id,
                                                        models.PointModel.test_point == tp,
                                                        models.PointModel.axis == ax)
                        .order_by(models.PointModel.version.desc()).limit(1)) if tp and ax else None
    if pm is not None:
        fits = {f["label"]: f for f in (_fit_curves(r) for r in pm.data.get("responses") or [])}
    responses = []
    for pair, c in (entry.get("responses") or {}).items():
        f = fits.get(pair)
        responses.append(f if f else {"label": pair, "unit": pair_unit(pair), "band_radps": None, "cost": None,
                                      "curves": [x for x in [bode(DATA, "data", c)] if x]})
    return {"test_points": sorted(frs), "test_point": tp, "axes": axes, "axis": ax, "method": method,
            "reason": entry.get("reason"), "surfaces": entry.get("surfaces", []),
            "references": entry.get("references", []), "records": entry.get("records", []),
            "statement": method_statement(ax, entry)["statement"] if entry and ax else None,
            "figure_pair": fig.get("pair"), "figure_unit": pair_unit(fig.get("pair")), "figure_error": fig.get("error"),
            "windows_vs_composite": windows_vs, "direct_vs_chosen": direct_vs, "responses": responses,
            "point_model": {"id": pm.id, "status": pm.status, "version": pm.version} if pm is not None else None}


# --- stitched model: source, trends, tables, validation ------------------------------------------

DEFAULT_DERIVATIVES = ("Zw", "Mw", "Mq", "Mde", "Lp", "Nr", "Yv", "Lv", "Nv", "Lda", "Ndr")
"""Derivatives the trends view shows until the engineer picks others (Figs. 22-23)."""


def stitched_source(session: Session, campaign_id: int) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """The stitched model to show: the newest one built from accepted point models (a
    ``stitch`` job), else the pipeline's provisional one (built from every point model before
    review). Returns (source description, stitched dict or None)."""
    row = session.scalar(select(models.StitchedModel).where(models.StitchedModel.campaign_id == campaign_id)
                         .order_by(models.StitchedModel.id.desc()).limit(1))
    if row is not None:
        return ({"kind": "approved", "stitched_model_id": row.id, "job_id": row.job_id,
                 "point_model_ids": row.point_model_ids,
                 "note": f"stitched model {row.id}, built from {len(row.point_model_ids)} accepted point models"},
                row.data)
    job, res = campaign_results(session, campaign_id)
    status = pipeline_stitch_status(res)
    note = ("provisional: the pipeline's stitched model, built from every point model before review"
            if status["status"] == "built" else f"no stitched model: {status['reason']}")
    return ({"kind": "provisional", "stitched_model_id": None, "job_id": job.id, "point_model_ids": [],
             "note": note, "error": res.get("stitch_error"), "stitch_status": status}, res.get("stitched"))


def pipeline_stitch_status(res: dict[str, Any]) -> dict[str, Any]:
    """The pipeline's ``stitch_status`` (docs/method.md §11.1: ``built``, ``not_stitched`` with the reason
    for a campaign of one test point or one axis, ``refused``, ``failed``); for results written
    before it, derived from ``stitched`` / ``stitch_refused`` / ``stitch_error``."""
    st = res.get("stitch_status")
    if isinstance(st, dict) and st.get("status"):
        return {"status": st["status"], "reason": st.get("reason")}
    if res.get("stitched"):
        return {"status": "built", "reason": None}
    if res.get("stitch_refused"):
        return {"status": "refused", "reason": res["stitch_refused"]}
    return {"status": "failed", "reason": res.get("stitch_error") or "the pipeline did not build one"}


def _trends_without_stitched(session: Session, campaign_id: int, source: dict[str, Any],
                             derivatives: list[str] | None) -> dict[str, Any]:
    """The trends view of a campaign without a stitched model (one test point, one axis, or a
    build that failed): the point models' values over airspeed, no stitched curves, and the
    reason (``stitch_status``) instead of a 404."""
    newest = _newest_point_models(session, campaign_id)
    all_names = list(dict.fromkeys(k for p in newest for k, v in ((p.data or {}).get("parameters") or {}).items()
                                   if isinstance(v, dict) and v.get("status") in ("free", "constrained", "fixed")
                                   and not k.startswith(("tau_alpha", "tau_beta"))))
    unknown = [d for d in derivatives or () if d not in all_names]
    if unknown:
        raise ApiError(422, "unknown_derivative", f"the point models have no derivative {unknown[0]!r} "
                       f"(they have {', '.join(all_names) or 'none'})", field="derivatives")
    shown = [d for d in (derivatives or DEFAULT_DERIVATIVES) if d in all_names]
    summary = get_campaign(session, campaign_id).summary or {}
    ref = (summary.get("loadings") or [{}])[0].get("name")
    panels: list[dict[str, Any]] = [{"name": name, "unit": next((p.data["parameters"][name].get("unit") for p in newest
                                           if name in (p.data.get("parameters") or {})), None),
               "curve": {"kias": [], "values": []}, "anchors": {"kias": [], "values": [], "names": []},
               "point_models": _trend_points(newest, name, ref)} for name in shown]
    status = source.get("stitch_status") or {"status": "failed", "reason": source.get("error")}
    return {"source": source, "stitch_status": status, "reference_loading": ref, "ref_alt_ft": None,
            "interpolation": None, "derivative_names": all_names, "derivatives": panels,
            "eigenvalues": {"longitudinal": [], "lateral": []}, "responses_over_airspeed": [],
            "nondimensional": {k: [] for k in ("kias", "mach", "Cm_alpha", "Cm_u", "Cm_q", "Cm_de")}}


def _pairs(arrays: dict[str, Any], labels: list[str], freq: list[float], phases: dict[str, Any]) -> list[dict[str, Any]]:
    return [{"pair": pair, "unit": pair_unit(pair), "curves": [{"name": lab, "kind": "trend", "freq_radps": freq, "mag_db": mags[i],
                                       "phase_deg": (phases.get(pair) or [[]] * len(labels))[i]}
                                      for i, lab in enumerate(labels)]}
            for pair, mags in arrays.items()]


TREND_CATEGORIES = (
    ("identified", "point models ± CR bound"),
    ("fixed", "point models, fixed or constrained (no CR bound)"),
    ("other_loading", "point models, other loading"),
    ("rejected", "rejected point models"),
)
"""How a point model's value is drawn in a derivative trend, in legend order: identified at the
reference loading (with its Cramér-Rao bound), fixed or constrained there (no bound of its own),
identified at another loading (not baselined), or rejected in review (whatever its loading)."""


def _trend_points(pms: Any, name: str, ref: str | None) -> list[dict[str, Any]]:
    """The newest point models' values of derivative ``name``, one group per TREND_CATEGORIES
    entry that has any (an eliminated parameter is not drawn: it is zero by construction)."""
    groups: dict[str, dict[str, Any]] = {}
    for p in pms:
        v = (p.data.get("parameters") or {}).get(name)
        kias = p.data.get("kias")
        if not isinstance(v, dict) or kias is None or v.get("value") is None or v.get("status") == "eliminated":
            continue
        key = ("rejected" if p.status == "rejected" else "other_loading" if p.loading != ref
               else "fixed" if v.get("status") in ("fixed", "constrained") else "identified")
        g = groups.setdefault(key, {"kias": [], "values": [], "cr": [], "test_points": [], "status": [], "loading": []})
        g["kias"].append(kias)
        g["values"].append(v["value"])
        g["cr"].append((v.get("cr") or 0.0) if key in ("identified", "other_loading") else 0.0)
        g["test_points"].append(p.test_point)
        g["status"].append(p.status)
        g["loading"].append(p.loading)
    return [{"key": key, "name": label.replace("other loading", ", ".join(sorted(set(groups[key]["loading"]))) + " loading")
             if key == "other_loading" else label, **groups[key]}
            for key, label in TREND_CATEGORIES if key in groups]


def _modes_over_airspeed(eig: dict[str, Any], axis: str) -> list[dict[str, Any]]:
    """The eigenvalues of one axis grouped by mode (Figs. 29-30): per mode its roots over
    airspeed, each with the airspeed as its label. The roots of two real short-period poles
    ("short period 1", "short period 2") belong to one mode."""
    modes: dict[str, dict[str, Any]] = {}
    for kias, roots, named in zip(eig.get("kias", []), eig.get(axis, []), eig.get("modes", [])):
        have = [tuple(z) for z in roots]
        for m in named or []:
            mine = [tuple(z) for z in m.get("roots") or [] if any(abs(z[0] - a) + abs(z[1] - b) < 1e-9 for a, b in have)]
            if not mine:
                continue
            label = m.get("name", "mode").rstrip("0123456789 ") or "mode"
            e = modes.setdefault(label, {"mode": label, "re": [], "im": [], "kias": [], "text": []})
            for re_, im in mine:
                e["re"].append(re_)
                e["im"].append(im)
                e["kias"].append(kias)
                e["text"].append(f"{kias:.0f}")
    return list(modes.values())


def trends(session: Session, campaign_id: int, derivatives: list[str] | None) -> dict[str, Any]:
    """Figs. 22-23 (derivatives over airspeed: stitched curve, anchors, the point models with
    their Cramér-Rao bounds as error bars), 26-28 (responses over airspeed), 29-30 (eigenvalues
    over airspeed) and 31 (Cm_alpha, Cm_u over Mach)."""
    source, st = stitched_source(session, campaign_id)
    if not st:
        return _trends_without_stitched(session, campaign_id, source, derivatives)
    tab, tr = st.get("tables") or {}, st.get("trends") or {}
    ref = tab.get("reference_loading")
    all_names = list((tab.get("derivatives") or {}).keys())
    unknown = [d for d in derivatives or () if d not in all_names]
    if unknown:
        raise ApiError(422, "unknown_derivative", f"the stitched model has no derivative {unknown[0]!r} "
                       f"(it has {', '.join(all_names) or 'none'})", field="derivatives")
    shown = [d for d in (derivatives or DEFAULT_DERIVATIVES) if d in all_names]
    # data deferred: only the newest version of each point model is loaded below
    pms = session.scalars(select(models.PointModel).options(defer(models.PointModel.data))
                          .where(models.PointModel.campaign_id == campaign_id)
                          .order_by(models.PointModel.version)).all()
    newest = {(p.test_point, p.loading, p.axis): p for p in pms}
    panels = []
    for name in shown:
        d = tab["derivatives"][name]
        panels.append({"name": name, "unit": d.get("unit"),
                       "curve": {"kias": tab.get("kias"), "values": d.get("curve")},
                       "anchors": {"kias": tab.get("anchor_kias"), "values": d.get("anchors"),
                                   "names": tab.get("anchor_names")},
                       "point_models": _trend_points(newest.values(), name, ref)})
    eig = tr.get("eigenvalues_over_airspeed") or {}
    eigen = {axis: _modes_over_airspeed(eig, axis) for axis in ("longitudinal", "lateral")}
    roa = tr.get("responses_over_airspeed") or {}
    labels = [f"{k:g} KIAS" for k in tr.get("kias", [])] or list(roa.get("labels", []))
    labels = labels if len(labels) == len(roa.get("labels", [])) else list(roa.get("labels", []))
    nd = tr.get("nondimensional_over_mach") or {}
    return {"source": source, "stitch_status": {"status": "built", "reason": None},
            "reference_loading": ref, "ref_alt_ft": tab.get("ref_alt_ft"),
            "interpolation": tab.get("interpolation"), "derivative_names": all_names, "derivatives": panels,
            "eigenvalues": eigen,
            "responses_over_airspeed": _pairs(roa.get("magnitude_db") or {}, labels, roa.get("freq_radps") or [],
                                              roa.get("phase_deg") or {}),
            "nondimensional": {k: nd.get(k, []) for k in ("kias", "mach", "Cm_alpha", "Cm_u", "Cm_q", "Cm_de")}}


def _review_counts(session: Session, campaign_id: int) -> dict[str, int]:
    pms = session.scalars(select(models.PointModel).options(defer(models.PointModel.data))
                          .where(models.PointModel.campaign_id == campaign_id)
                          .order_by(models.PointModel.version)).all()
    newest = {(p.test_point, p.loading, p.axis): p for p in pms}
    c = Counter(p.status for p in newest.values())
    return {"total": len(newest), **{s: c.get(s, 0) for s in ("accepted", "provisional", "rejected")}}


LSS_TRIM_KEYS = {"alpha_deg": "alpha_deg", "theta_deg": "theta_deg", "de_deg": "de_deg", "df_deg": "df_deg",
                 "thrust_lbf": "dT_lbf"}
"""Trim-table quantity -> the LSS window average of results.json ``lss[tp].points`` (Fig. 19)."""
LSS_GRADIENTS = ("theta", "w", "de", "df", "dT")
"""The trim gradients of Fig. 15, in its order."""
LSS_CHANNELS = ("vtas", "theta", "alpha", "de", "dT", "h")
"""The time history of Fig. 14 (the browser reads it from ``/api/records/{id}/channels``)."""
PRIMARY_PAIRS = ("q/de", "p/da")
"""The responses heavy and light loading are compared on (Fig. 20: p/da; q/de for the pitch axis)."""


def _results_or_none(session: Session, campaign_id: int) -> dict[str, Any] | None:
    try:
        return campaign_results(session, campaign_id)[1]
    except ApiError:
        return None


def _newest_point_models(session: Session, campaign_id: int) -> list[models.PointModel]:
    """The newest version of each point model (test point, loading, axis), with its data."""
    pms = session.scalars(select(models.PointModel).where(models.PointModel.campaign_id == campaign_id)
                          .order_by(models.PointModel.version)).all()
    return list({(p.test_point, p.loading, p.axis): p for p in pms}.values())


def _lss_windows(session: Session, campaign_id: int, summary: dict[str, Any],
                 results: dict[str, Any] | None) -> list[dict[str, Any]]:
    """Per test point with a level-speed sweep (Figs. 14-15): its record (id, for the time
    history), the stabilised windows, the window averages with their KIAS, and the trim
    gradients (slope, intercept, units) of Fig. 15's quantities."""
    if not results:
        return []
    tps = {t["id"]: t for t in summary.get("test_points", [])}
    rows = {r.name: r for r in session.execute(select(models.Record.name, models.Record.id, models.Record.channels)
                                               .where(models.Record.campaign_id == campaign_id)).all()}
    out = []
    for tp, lss_tp in (results.get("lss") or {}).items():
        alt = (tps.get(tp) or {}).get("alt_ft")
        points = [{**pt, "kias": float(vtas_to_kias(pt["vtas_ftps"], alt)) if alt is not None else None}
                  for pt in lss_tp.get("points") or [] if pt.get("vtas_ftps") is not None]
        grads = lss_tp.get("gradients") or {}
        row = rows.get(lss_tp.get("record"))
        out.append({"test_point": tp, "loading": (tps.get(tp) or {}).get("loading"), "alt_ft": alt,
                    "record": lss_tp.get("record"), "record_id": row.id if row else None,
                    "channels": [c for c in LSS_CHANNELS if row and c in (row.channels or {})],
                    "segments_s": lss_tp.get("segments_s") or [], "form": lss_tp.get("form"),
                    "points": [p for p in points if p["kias"] is not None],
                    "gradients": {k: grads[k] for k in LSS_GRADIENTS if k in grads}})
    return out


VALIDATION_PANEL_INPUTS = {"pitch": ("de", "df"), "flaperon": ("df", "de"), "roll": ("da", "dh", "dr"),
                           "yaw": ("dr", "da", "dh"), "throttle": ("dT", "de")}
"""The surfaces drawn under a validation doublet's outputs (Fig. 25): the one the maneuver moves
first, then those the flight control system moves with it on that axis."""


def _validation_inputs(state: AppState, session: Session, campaign_id: int, name: str, axis: str | None,
                       time_s: list[float]) -> list[dict[str, Any]]:
    """The measured surfaces of a validation record on the samples of its stored outputs (the
    stitch keeps every k-th sample from the first; Fig. 25 draws the inputs under them)."""
    row = session.scalar(select(models.Record).where(models.Record.campaign_id == campaign_id,
                                                     models.Record.name == name).limit(1))
    if row is None or not time_s:
        return []
    rec = load_stored(state, row)
    step = max(1, round((time_s[-1] - time_s[0]) / (len(time_s) - 1) / rec.dt_s)) if len(time_s) > 1 else 1
    idx = slice(0, step * len(time_s), step)
    return [{"channel": ch, "unit": rec.units.get(ch) or channel_unit(ch), "values": rec[ch][idx].tolist()}
            for ch in VALIDATION_PANEL_INPUTS.get(axis or "", VALIDATION_INPUTS) if ch in rec and len(rec[ch][idx]) == len(time_s)]


def _loading_table(summary: dict[str, Any], st: dict[str, Any]) -> dict[str, Any]:
    """Table 4: every loading of the campaign (weight, cg, inertias, fuel) and the inertia-ratio
    check of the baselining (Lda light / heavy against Ixx heavy / light)."""
    keys = ("fuel_lb", "weight_lb", "xcg_in", "zcg_in", "ixx_slugft2", "iyy_slugft2", "izz_slugft2", "ixz_slugft2")
    return {"rows": [{"name": ld.get("name"), **{k: ld.get(k) for k in keys}} for ld in summary.get("loadings", [])],
            "inertia_ratio": st.get("inertia_ratio")}


def _baselining(st: dict[str, Any], results: dict[str, Any] | None, newest: list[models.PointModel],
                summary: dict[str, Any], rol: dict[str, Any], loading: dict[str, Any]) -> dict[str, Any]:
    """Heavy vs light at the repeated test point (Fig. 20: flight data of both loadings), the
    stitched model scaled to the light loading vs the light point model and its flight data
    (Fig. 21), and the identified point models added to the responses over loading (Figs. 32-33,
    in place in ``loading["pairs"]``)."""
    ratios = st.get("inertia_ratio") or []
    ir = (ratios[0] if ratios else {}) if isinstance(ratios, list) else ratios  # the first repeated test point
    heavy_tp, light_tp = ir.get("heavy"), ir.get("light")
    if not heavy_tp or not light_tp:
        return {"heavy": None, "light": None, "heavy_vs_light": [], "scaled_vs_light": []}
    frs = (results or {}).get("frequency_responses") or {}

    def flight(tp: str, pair: str) -> dict[str, Any] | None:
        for entry in (frs.get(tp) or {}).values():
            if pair in (entry.get("responses") or {}):
                return entry["responses"][pair]
        return None

    def fit(tp: str, pair: str) -> dict[str, Any] | None:
        for pm in newest:
            if pm.test_point == tp:
                for r in (pm.data or {}).get("responses") or []:
                    if r.get("name") == pair:
                        return {"freq_radps": r.get("freq_radps"), "mag_db": r.get("fit_mag_db"),
                                "phase_deg": r.get("fit_phase_deg")}
        return None

    names = {ld.get("name"): ld for ld in summary.get("loadings", [])}
    hl, ll = ir.get("heavy_loading"), ir.get("light_loading")
    heavy_vs_light = []
    for pair in PRIMARY_PAIRS:
        curves = [c for c in (bode(f"{heavy_tp} ({hl}) flight data", "data", flight(heavy_tp, pair), coherence=False),
                              bode(f"{light_tp} ({ll}) flight data", "light", flight(light_tp, pair), coherence=False)) if c]
        if len(curves) == 2:
            heavy_vs_light.append({"pair": pair, "unit": pair_unit(pair), "curves": curves})
    weights = rol.get("weights_lb") or []
    light_w = (names.get(ll) or {}).get("weight_lb")
    at_light = min(range(len(weights)), key=lambda i: abs(weights[i] - light_w)) if weights and light_w else None
    scaled = []
    for pair, mags in (rol.get("magnitude_db") or {}).items():
        phases = (rol.get("phase_deg") or {}).get(pair) or []
        curves = [c for c in (bode(f"{light_tp} flight data", "data", flight(light_tp, pair), coherence=False),
                              bode(f"{light_tp} identified model", "model", fit(light_tp, pair), coherence=False))
                  if c is not None]
        if at_light is not None:
            curves.append({"name": f"stitched model scaled to {ll} ({weights[at_light]:.0f} lb)", "kind": "stitched",
                           "freq_radps": rol.get("freq_radps"), "mag_db": mags[at_light],
                           "phase_deg": phases[at_light] if at_light < len(phases) else None})
        scaled.append({"pair": pair, "unit": pair_unit(pair), "curves": [c for c in curves if c]})
    for p in loading["pairs"]:  # Figs. 32-33: the identified models at both loadings over the stitched ones
        for tp, ld, kind in ((heavy_tp, hl, "model"), (light_tp, ll, "light_model")):
            c = bode(f"{tp} identified model ({ld})", kind, fit(tp, p["pair"]), coherence=False)
            if c:
                p["curves"].append(c)
    return {"heavy": heavy_tp, "light": light_tp, "heavy_loading": hl, "light_loading": ll, "kias": ir.get("kias"),
            "alt_ft": ir.get("alt_ft"), "heavy_vs_light": heavy_vs_light, "scaled_vs_light": scaled}


def stitched_view(state: AppState, session: Session, campaign_id: int) -> dict[str, Any]:
    """Trim tables over airspeed with the trim data, the LSS data and the repurposed LSS grid
    (Figs. 19, 24), the LSS windows and trim gradients (Figs. 14-15), the loading table
    (Table 4), heavy vs light (Fig. 20), the scaled stitched model vs the light point model and
    flight (Fig. 21), responses over loading with the point models (Figs. 32-33), validation
    doublets with their inputs (Fig. 25), and whether export is possible (only a stitched
    model built from accepted point models is exported)."""
    source, st = stitched_source(session, campaign_id)
    counts = _review_counts(session, campaign_id)
    accepted = accepted_point_models(session, campaign_id)
    status = source.get("stitch_status") or {"status": "built", "reason": None}
    refusal = ({"code": "stitch_not_applicable", "detail": status["reason"], "job_id": None}
               if status["status"] == "not_stitched"  # the campaign's shape: no build can help
               else _stitch_refusal(session, campaign_id, accepted,
                                    source.get("job_id") if source["kind"] == "approved" else None))
    stale = sorted(set(source["point_model_ids"]) - {p.id for p in accepted})
    export: dict[str, Any]
    if source["kind"] == "approved" and stale:
        export = {"enabled": False, "stitched_model_id": None,
                  "reason": f"stitched model {source['stitched_model_id']} was built from point models that are no longer "
                            f"accepted (ids {', '.join(map(str, stale))}): rebuild it from the accepted ones"}
    elif source["kind"] == "approved":
        export = {"enabled": True, "reason": None, "stitched_model_id": source["stitched_model_id"]}
    elif status["status"] == "not_stitched":
        export = {"enabled": False, "stitched_model_id": None, "reason": f"nothing to export: {status['reason']}"}
    elif not accepted:
        export = {"enabled": False, "stitched_model_id": None,
                  "reason": f"no point model is accepted yet ({counts['provisional']} provisional, "
                            f"{counts['rejected']} rejected of {counts['total']}): review them first"}
    else:
        export = {"enabled": False, "stitched_model_id": None,
                  "reason": f"{counts['accepted']} of {counts['total']} point models are accepted but no stitched "
                            "model has been built from them yet: build it"}
    export["formats"] = ["csv", "json", "hdf5"]
    st = st or {}
    tab = st.get("tables") or {}
    trim_pts = tab.get("trim_points") or []
    level = tab.get("level_reference") or []
    camp = get_campaign(session, campaign_id)
    results = _results_or_none(session, campaign_id)
    lss = _lss_windows(session, campaign_id, camp.summary or {}, results)
    trim_panels = []
    for key, t in (tab.get("trim") or {}).items():
        pts = [p for p in trim_pts if p.get(key) is not None]
        lev = [p for p in level if p.get(key) is not None]
        lss_key = LSS_TRIM_KEYS.get(key)
        lss_pts = [(w, pt) for w in lss for pt in w["points"] if lss_key and pt.get(lss_key) is not None]
        trim_panels.append({"name": key, "unit": t.get("unit"), "curve": {"kias": tab.get("kias"), "values": t.get("curve")},
                            "points": {"kias": [p["kias"] for p in pts], "values": [p[key] for p in pts],
                                       "labels": [f"{p.get('record')} ({p.get('source')}, {p.get('loading')})" for p in pts]},
                            "lss": {"kias": [pt["kias"] for _, pt in lss_pts], "values": [pt[lss_key] for _, pt in lss_pts],
                                    "labels": [f"{w['record']} ({w['loading']})" for w, _ in lss_pts]},
                            "level_reference": {"kias": [p["kias"] for p in lev], "values": [p[key] for p in lev]}})
    rol = (st.get("trends") or {}).get("responses_over_loading") or {}
    weights = rol.get("weights_lb") or []
    wlabels = [f"{w:.0f} lb" for w in weights] if len(weights) == len(rol.get("labels", [])) else list(rol.get("labels", []))
    loading = {"kias": rol.get("kias"), "light": rol.get("light"), "heavy": rol.get("heavy"),
               "pairs": _pairs(rol.get("magnitude_db") or {}, wlabels, rol.get("freq_radps") or [], rol.get("phase_deg") or {})}
    validation = []
    for name, v in (st.get("validation") or {}).items():
        units = v.get("units") or {}
        outs = [{"channel": o, "unit": units.get(o) or "-", "measured": v["measured"][o], "model": v["simulated"][o]}
                for o in (v.get("simulated") or {}) if o in (v.get("measured") or {})]
        validation.append({"record": name, "axis": v.get("axis"), "loading": v.get("loading"), "kias": v.get("kias"),
                           "alt_ft": v.get("alt_ft"), "jrms": v.get("jrms"), "time_s": v.get("time_s", []), "outputs": outs,
                           "inputs": _validation_inputs(state, session, campaign_id, name, v.get("axis"), v.get("time_s") or [])})
    newest = _newest_point_models(session, campaign_id)
    baselining = _baselining(st, results, newest, camp.summary or {}, rol, loading)
    return {"source": source, "stitch_status": status, "review_counts": counts,
            "accepted_point_model_ids": [p.id for p in accepted],
            "export": export, "reference_loading": tab.get("reference_loading"), "ref_alt_ft": tab.get("ref_alt_ft"),
            "interpolation": tab.get("interpolation"), "trim": trim_panels, "loading": loading,
            "validation": validation, "trim_check": st.get("trim_check") or [], "anchor_check": st.get("anchor_check") or [],
            "refusal": refusal, "checks": st.get("checks") or {},
            "bridged_cells": [c for c in (st.get("provenance") or {}).get("cells") or []
                              if any((c.get(a) or {}).get("status") != "anchor" for a in ("longitudinal", "lateral"))],
            "lss": lss, "loadings": _loading_table(camp.summary or {}, st),
            "baselining": baselining, "guidelines": GUIDELINES}


def _stitch_refusal(session: Session, campaign_id: int, accepted: list[models.PointModel],
                    built_by_job: int | None) -> dict[str, Any] | None:
    """Why the accepted point models give no stitched model: the axis check (recomputed, so it
    holds after a reload), else the reason stored on the newest stitch job when it failed after
    the stitched model shown was built."""
    why = stitch_refusal(session, campaign_id, accepted) if accepted else None
    if why:
        return {"code": "stitch_refused", "detail": why, "job_id": None}
    job = session.scalar(select(models.Job).options(defer(models.Job.log))
                         .where(models.Job.campaign_id == campaign_id, models.Job.kind == "stitch")
                         .order_by(models.Job.id.desc()).limit(1))
    if job is None or job.status != "failed" or (built_by_job is not None and job.id < built_by_job):
        return None
    err = job.error or {}
    detail = ((err.get("problems") or [{}])[0].get("message")) or err.get("detail") or "no reason given"
    return {"code": err.get("code"), "detail": detail, "job_id": job.id}
