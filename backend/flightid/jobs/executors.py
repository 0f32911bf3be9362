"""Job kinds: each one a thin call into the library, registered in :data:`REGISTRY`.

An executor receives a :class:`JobContext` and returns a JSON-able result dict; its optional
``persist`` step stores derived rows (point models, stitched models) in the same transaction that
marks the job succeeded. Each kind calls the engine by import, inside the executor so a worker
starts without loading the engine, and declares its parameters as a pydantic model
(:mod:`flightid.jobs.params`) that ``POST /jobs`` checks.

More kinds can be added without editing this file: the setting ``FLIGHTID_EXTRA_EXECUTORS``
(``module:attribute``, comma separated) names mappings ``{kind: callable or Executor}`` (or
callables returning one) that :func:`load_registry` merges in, in the API and in every worker.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel
from sqlalchemy import select
from sqlalchemy.orm import Session, sessionmaker

from flightid.db import models
from flightid.db.session import read_session
from flightid.db.store import BlobStore, store_point_models, store_stitched
from flightid.errors import FlightIdError
from flightid.jobs.params import PipelineParams, StageParams, StitchParams, ValidateParams

Progress = Callable[[float, str], None]


class JobCancelled(Exception):
    """Raised by an executor (or its library call) that saw ``ctx.cancel()`` return True."""


@dataclass(frozen=True)
class JobContext:
    """What an executor may use: its parameters, its inputs, a work folder and the callbacks."""

    job_id: int
    kind: str
    params: dict[str, Any]
    campaign_id: int | None
    input_files: dict[str, str]  # campaign-relative path -> sha256
    work_dir: Path
    store: BlobStore
    factory: sessionmaker[Session]
    progress: Progress
    cancel: Callable[[], bool]
    log: Callable[[str], None]
    fanout: Any = None  # where a pipeline's per-point tasks run (flightid.pipeline.fanout; None: in the job)

    def campaign_dir(self) -> Path:
        """The campaign laid out as files (manifest and records) under ``work_dir/campaign``."""
        if not self.input_files:
            raise FlightIdError("no_campaign_files", "this job needs a campaign uploaded with its manifest")
        return self.store.materialize(self.input_files, self.work_dir / "campaign")

    def manifest_path(self) -> Path:
        names = [rel for rel in self.input_files if rel.endswith(".toml")]
        if not names:
            raise FlightIdError("no_manifest", "the campaign has no manifest (campaign.toml)")
        return self.campaign_dir() / sorted(names, key=len)[0]

    def check_cancel(self) -> None:
        if self.cancel():
            raise JobCancelled()


@dataclass(frozen=True)
class Executor:
    """``check_params(params)`` (optional) raises FlightIdError for parameters the job could not
    use, so the service refuses the job (422) instead of queueing it to fail; ``params_model``
    (a :class:`flightid.jobs.params.JobParams`) types them, checked the same way; ``params`` names
    the parameters the kind takes (others are refused; None: not declared, any name passes).
    ``approved_param`` names the parameter that lists point models to stitch: the service
    accepts only ids of accepted point models of the job's campaign there, and the job stitches
    those rows (never point-model documents sent by a client)."""

    run: Callable[[JobContext], dict[str, Any]]
    persist: Callable[[Session, models.Job, dict[str, Any]], dict[str, Any] | None] | None = None
    needs_campaign: bool = True
    description: str = ""
    check_params: Callable[[Mapping[str, Any]], None] | None = None
    approved_param: str | None = "only_approved"
    params: frozenset[str] | None = None
    params_model: type[BaseModel] | None = None


# --- built-in kinds ----------------------------------------------------------------------------

def run_validate(ctx: JobContext) -> dict[str, Any]:
    from flightid.io.campaign import validate_campaign

    ctx.progress(0.1, "validating campaign")
    problems = validate_campaign(ctx.manifest_path())
    return {"ok": not problems, "problems": [p.as_dict() for p in problems]}


def approved_point_models(ctx: JobContext, ids: list[int]) -> list[dict[str, Any]]:
    """The point models ``ids`` as the pipeline's ``only_approved`` takes them, read from the
    database when the job runs; each must still be accepted and of the job's campaign."""
    with read_session(ctx.factory) as session:
        pms = session.scalars(select(models.PointModel).where(models.PointModel.id.in_(ids))).all()
        approved = [_approved(session, pm) for pm in sorted(pms, key=lambda p: p.id)
                    if pm.status == "accepted" and pm.campaign_id == ctx.campaign_id]
    if len(approved) != len(set(ids)):
        raise FlightIdError("not_accepted", "a point model named for stitching is not (or no longer) an accepted "
                            "point model of this campaign")
    return approved


def with_approved(ctx: JobContext) -> dict[str, Any]:
    """The job's parameters with ``only_approved`` (ids) replaced by the stored point models."""
    params = dict(ctx.params)
    if params.get("only_approved") is not None:
        params["only_approved"] = approved_point_models(ctx, list(params["only_approved"]))
    return params


def run_pipeline_job(ctx: JobContext) -> dict[str, Any]:
    from flightid.pipeline import run_pipeline

    out_dir = ctx.work_dir / "out"
    results = run_pipeline(ctx.manifest_path(), out_dir, only_approved=with_approved(ctx).get("only_approved"),
                           identification=ctx.params.get("identification"),
                           progress=ctx.progress, cancel=ctx.cancel, log=ctx.log, executor=ctx.fanout)
    ctx.check_cancel()
    if results.cancelled:  # the library stopped without a cancel request of ours
        raise FlightIdError("cancelled", "the pipeline stopped before its end and wrote nothing")
    return results.to_json()  # flightid.results.PipelineResult, as results.json holds it


def persist_pipeline(session: Session, job: models.Job, results: dict[str, Any]) -> dict[str, Any]:
    """Store the point models of a pipeline result; the job keeps a summary and the file path.
    A run with ``only_approved`` identified nothing: its point models are the stored accepted
    rows it stitched, not new versions."""
    approved = job.params.get("only_approved")
    rows = store_point_models(session, job.campaign_id, job.id, results) if job.campaign_id and approved is None else []
    stitched = results.get("stitched") or {}
    return {"point_model_ids": [r.id for r in rows], "n_point_models": len(rows), "only_approved": approved,
            "failures": [{k: f.get(k) for k in ("id", "stage", "error")} for f in results.get("failures") or []],
            "stitched": bool(stitched), "stitch_error": results.get("stitch_error"),
            "stitch_status": results.get("stitch_status"),
            "stitched_exports": stitched.get("exports") or {},
            # the all-anchor baseline a later stitch from accepted models is compared with
            "stitched_jrms": {k: v.get("jrms") for k, v in (stitched.get("validation") or {}).items()},
            "timings_s": results.get("timings_s") or {}, "results_file": "out/results.json"}


def _approved(session: Session, pm: models.PointModel) -> dict[str, Any]:
    """A point model as the pipeline's ``only_approved`` takes it, with its provenance source."""
    accept = session.scalar(select(models.Review).where(models.Review.point_model_id == pm.id,
                                                        models.Review.decision == "accept")
                            .order_by(models.Review.id.desc()).limit(1))
    source = {"model_id": pm.id, "version": pm.version, "reviewer": accept.reviewer if accept else None,
              "approved_at": accept.created_at.isoformat() if accept else None}
    return pm.data | {"point_model_id": pm.id, "version": pm.version, "source": source}


def export_files(out_dir: Path, stitched: dict[str, Any]) -> dict[str, str]:
    """The stitched model's exports written by the pipeline (``stitched.exports``: json, hdf5,
    csv, relative to ``out_dir``) as paths relative to the job's work folder."""
    found = {}
    for fmt, rel in (stitched.get("exports") or {}).items():
        path = Path(rel) if Path(rel).is_absolute() else out_dir / rel
        if path.exists():
            found[fmt] = path.relative_to(out_dir.parent).as_posix()
    return found


def _all_anchor_baseline(session: Session, pms: list[models.PointModel]) -> dict[str, Any] | None:
    """Validation J_rms of the stitched model the newest pipeline job of these point models built
    from all of its point models (``stitched_jrms`` of its summary), or None."""
    job_ids = sorted({pm.job_id for pm in pms if pm.job_id is not None}, reverse=True)
    for job in (session.get(models.Job, j) for j in job_ids):
        jrms = (job.result or {}).get("stitched_jrms") if job is not None else None
        if jrms and job is not None:
            return {"jrms": jrms, "source": f"pipeline job {job.id}, stitched from all of its point models"}
    return None


def run_stitch(ctx: JobContext) -> dict[str, Any]:
    """Stitch from the accepted point models named in ``params.point_model_ids``; refused
    (``stitch_refused``, before any record is read) when they cannot make a correct model."""
    from flightid.pipeline import run_pipeline
    from flightid.pipeline.stitching import preflight

    ids = list(ctx.params.get("point_model_ids", []))
    approved = approved_point_models(ctx, ids)
    with read_session(ctx.factory) as session:
        pms = session.scalars(select(models.PointModel).where(models.PointModel.id.in_(ids))).all()
        baseline = _all_anchor_baseline(session, list(pms))
    ctx.progress(0.02, "stitch preflight")
    try:
        preflight(ctx.manifest_path(), approved)
    except FlightIdError as err:
        if err.code == "stitch_refused":
            raise
        raise FlightIdError("stitch_failed", f"no stitched model: {err}") from None
    out_dir = ctx.work_dir / "out"
    results = run_pipeline(ctx.manifest_path(), out_dir, only_approved=approved,
                           progress=ctx.progress, cancel=ctx.cancel, log=ctx.log, stitch_baseline=baseline)
    ctx.check_cancel()
    if results.stitch_refused:
        raise FlightIdError("stitch_refused", results.stitch_refused, field="point_models")
    status = results.stitch_status
    if status is not None and status.status == "not_stitched":  # the campaign's shape (one test point, one axis)
        raise FlightIdError("stitch_refused", f"cannot stitch: {status.reason}", field="point_models")
    if results.stitched is None:
        raise FlightIdError("stitch_failed", f"no stitched model: {results.stitch_error or 'no reason given'}")
    stitched = results.stitched.to_json()
    return {"stitched": stitched, "point_model_ids": ids, "exports": export_files(out_dir, stitched)}


def persist_stitch(session: Session, job: models.Job, result: dict[str, Any]) -> dict[str, Any]:
    if job.campaign_id is None:  # the kind needs a campaign: the service refuses one without
        raise FlightIdError("missing_campaign", "a stitch job belongs to a campaign", field="campaign_id")
    row = store_stitched(session, job.campaign_id, job.id, result["stitched"], result["point_model_ids"])
    return {"stitched_model_id": row.id, "point_model_ids": result["point_model_ids"],
            "exports": result.get("exports") or {}}


def stage_function(kind: str) -> Callable[..., dict[str, Any]]:
    """The pipeline function of a single-stage kind: ``flightid.pipeline.run_<kind>``."""
    from flightid import pipeline

    functions: dict[str, Callable[..., dict[str, Any]]] = {
        "frequency_responses": pipeline.run_frequency_responses, "identify": pipeline.run_identify,
        "verify": pipeline.run_verify, "lss": pipeline.run_lss,
        "validate_stitched": pipeline.run_validate_stitched}
    return functions[kind]


STAGE_KINDS = ("frequency_responses", "identify", "verify", "lss", "validate_stitched")


def stage_executor(kind: str) -> Callable[[JobContext], dict[str, Any]]:
    """A single pipeline stage called as ``flightid.pipeline.run_<kind>(manifest_path, out_dir,
    progress=, cancel=, **params) -> dict``."""
    def run(ctx: JobContext) -> dict[str, Any]:
        fn = stage_function(kind)
        result = fn(ctx.manifest_path(), ctx.work_dir / "out", progress=ctx.progress, cancel=ctx.cancel,
                    **with_approved(ctx))
        ctx.check_cancel()
        return dict(result)
    return run


REGISTRY: dict[str, Executor] = {
    "validate": Executor(run_validate, description="validate_campaign on the stored campaign",
                         params=frozenset(ValidateParams.model_fields), params_model=ValidateParams),
    "pipeline": Executor(run_pipeline_job, persist_pipeline,
                         description="the whole campaign pipeline; stores point models (provisional)",
                         params=frozenset(PipelineParams.model_fields), params_model=PipelineParams),
    "stitch": Executor(run_stitch, persist_stitch, description="stitched model from accepted point models",
                       approved_param="point_model_ids", params=frozenset(StitchParams.model_fields),
                       params_model=StitchParams),
}
for _kind in STAGE_KINDS:
    REGISTRY[_kind] = Executor(stage_executor(_kind), description=f"flightid.pipeline.run_{_kind}",
                               params=frozenset(StageParams.model_fields), params_model=StageParams)


def _as_executor(value: Any) -> Executor:
    if isinstance(value, Executor):
        return value
    if callable(value):
        return Executor(value, needs_campaign=False)
    raise TypeError(f"not an executor: {value!r}")


def load_registry(extra: str = "") -> dict[str, Executor]:
    """The built-in kinds plus those named by ``extra`` (``module:attr,module:attr``)."""
    registry = dict(REGISTRY)
    for target in filter(None, (t.strip() for t in extra.split(","))):
        module_name, _, attr = target.partition(":")
        value = getattr(importlib.import_module(module_name), attr)
        mapping = value() if callable(value) and not isinstance(value, dict) else value
        registry.update({kind: _as_executor(v) for kind, v in dict(mapping).items()})
    return registry
