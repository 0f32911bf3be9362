"""Pipeline stage: the stitched model (docs/method.md §11) via
:func:`flightid.stitch.campaign.stitch_campaign`, and its exports.

Point models go in as :class:`flightid.results.PointModel` (or their JSON). Sensor delays (``tau_alpha``, ``tau_beta``) are
properties of the instrumentation, not of the airframe, so they are left out of what is stitched;
input delays stay. With ``only_approved`` the approved point models are stitched exactly as given and
their ``source`` provenance is carried into the export; an axis missing from them is bridged
or the build refused (:func:`flightid.stitch.tables.build_tables`). :func:`preflight` is the
refusal check alone, for a caller that wants it before the records are read.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from flightid.errors import FlightIdError
from flightid.io.campaign import Campaign
from flightid.pipeline.common import Run
from flightid.results import PointModel, Source, point_model

SENSOR_PARAMETERS = ("tau_alpha", "tau_beta")


def stored_id(pm: PointModel) -> int | str | None:
    """The database id of a stored point model, else its name (``TP1/heavy/lateral``)."""
    return pm.point_model_id if "point_model_id" in pm.model_fields_set else pm.id


def airframe_only(pm: PointModel | Mapping[str, Any]) -> PointModel:
    """A point model without the sensor parameters (Pade vane delays), with a ``source`` (its
    own, or "provisional (offline pipeline)")."""
    pm = point_model(pm)
    update: dict[str, Any] = {"parameters": {
        k: v for k, v in pm.parameters.items() if not any(k.startswith(s) for s in SENSOR_PARAMETERS)}}
    if "source" not in pm.model_fields_set:
        update["source"] = Source(model_id=stored_id(pm), version=pm.version, reviewer=None,
                                  approved_at=None, status="provisional (offline pipeline)")
    return pm.model_copy(update=update)


def reference_loading(campaign: Campaign) -> str:
    """The loading most test points were flown at: the stitched tables' reference."""
    return max(campaign.loadings.values(), key=lambda ld: sum(
        1 for tp in campaign.test_points.values() if tp.loading == ld.name)).name


def preflight(campaign_path: str | Path, point_models: Sequence[PointModel | Mapping[str, Any]]) -> None:
    """Raise FlightIdError ``stitch_refused`` (naming the point models) when these point models
    cannot give a stitched model: an axis without an accepted anchor, anchors that cannot trim
    (:func:`flightid.stitch.campaign.check_stitchable`). Reads the manifest only."""
    from flightid.io.campaign import load_campaign
    from flightid.stitch.campaign import check_stitchable

    campaign = load_campaign(campaign_path, check_files=False)
    check_stitchable([airframe_only(p) for p in point_models], campaign,
                     reference_loading(campaign))


def campaign_shape(run: Run) -> str | None:
    """Why this campaign cannot give a stitched model whatever is accepted (docs/method.md §11.1), or None:
    one axis flown (the stitched model needs anchors of both axes, the longitudinal ones for its
    trim), or one flight condition per axis (it needs at least two anchors per axis, at
    different airspeeds or altitudes, to interpolate between). Read from the manifest's
    identification records (not validation ones), so that a pipeline run and a later stitch of
    accepted models say the same."""
    from flightid.io.records import FREQUENCY_RESPONSE_MANEUVERS, TRANSIENT_MANEUVERS
    from flightid.pipeline.common import SWEEP_AXES

    tps = run.campaign.test_points
    maneuvers = (*FREQUENCY_RESPONSE_MANEUVERS, *TRANSIENT_MANEUVERS)
    flown: dict[str, list[str]] = {}
    for axis, axes in SWEEP_AXES.items():
        names = run.select(axes=axes, validation=False)
        flown[axis] = sorted({e.test_point for n in names if (e := run.entries[n]).maneuver in maneuvers
                              and e.test_point in tps})
    missing = [a for a, points in flown.items() if not points]
    if len(missing) == len(flown):
        return "no excitation maneuver at any test point: nothing to identify or stitch"
    if missing:
        present = [a for a in flown if a not in missing]
        return (f"one axis: the campaign flies {' and '.join(present)} maneuvers only (no "
                f"{'/'.join(x for a in missing for x in SWEEP_AXES[a])} excitation at any test point); "
                "the stitched model needs anchors of both axes, the longitudinal ones for its trim: "
                "the point models stand on their own")
    for axis, points in flown.items():
        conditions = {(tps[t].alt_ft, tps[t].kias) for t in points}
        if len(conditions) < 2:
            (alt, kias), = conditions
            what = "one test point" if len(points) == 1 else "one flight condition"
            return (f"{what}: the stitched model needs at least two anchors per axis (test points "
                    f"at different airspeeds) to interpolate between; {axis} has "
                    f"{', '.join(points)} at {alt:g} ft, {kias:g} KIAS only: the point models stand "
                    "on their own")
    return None


def stitch_status(results: dict[str, Any], status: str, reason: str | None) -> None:
    """Set ``results["stitch_status"]`` = ``{"status", "reason"}``: ``built``, ``not_stitched``
    (the campaign's shape cannot give a stitched model: :func:`campaign_shape`, or no point
    model), ``refused`` (the point models cannot give a correct one: ``stitch_refused``) or
    ``failed`` (an error; ``stitch_error`` has it too). The one place the key is written."""
    results["stitch_status"] = {"status": status, "reason": reason}


def stitch_stage(run: Run, results: dict[str, Any],
                 only_approved: Sequence[PointModel] | None,
                 baseline: Mapping[str, Any] | None = None) -> None:
    """Fill ``results["stitched"]`` (or ``stitch_error``, and ``stitch_refused`` when the point
    models cannot give a correct stitched model), ``results["stitch_status"]``
    (:func:`stitch_status`; a campaign of one axis or one flight condition is ``not_stitched``
    with the reason, not an error) and write the exports. ``baseline``:
    ``{"jrms": {record: J_rms}, "source": str}`` of the build with all anchors, for the
    regression flags (:func:`flightid.stitch.campaign.regression_check`)."""
    from flightid.stitch.campaign import export_all, stitch_campaign

    pms = [airframe_only(p) for p in (only_approved if only_approved is not None
                                      else results["point_models"])]
    if not pms:
        results["stitched"] = None
        results["stitch_error"] = "no point models to stitch"
        stitch_status(results, "not_stitched", "no point models to stitch")
        run.note("stitch: no point models")
        return
    shape = campaign_shape(run)
    if shape is not None:
        results["stitched"] = None
        stitch_status(results, "not_stitched", shape)
        run.note(f"stitch: not stitched: {shape}")
        return
    ref = reference_loading(run.campaign)
    base = baseline or {}
    try:
        res = stitch_campaign(pms, run.campaign, reference_loading=ref,
                              progress=lambda msg: run.log(msg) if run.log else None,
                              all_anchor_jrms=base.get("jrms"),
                              all_anchor_source=str(base.get("source") or "none was given"))
        paths = export_all(res, run.out_dir, run.input_hashes())
    except Exception as err:  # noqa: BLE001 - the point models stand without a stitched model
        msg = str(err) if isinstance(err, FlightIdError) else f"{type(err).__name__}: {err}"
        results["stitched"] = None
        results["stitch_error"] = msg
        if isinstance(err, FlightIdError) and err.code == "stitch_refused":
            results["stitch_refused"] = err.problem.message
            stitch_status(results, "refused", err.problem.message)
        else:
            stitch_status(results, "failed", msg)
        run.note(f"stitch failed: {msg}")
        return
    st = res.to_dict()
    st["exports"] = {k: str(p.relative_to(run.out_dir)) for k, p in paths.items()}
    st["point_models"] = [stored_id(p) for p in pms]
    results["stitched"] = st
    stitch_status(results, "built", None)
