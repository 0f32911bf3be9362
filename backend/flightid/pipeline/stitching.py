"""Pipeline stage: the stitched model (docs/method.md §11) via
:func:`flightid.stitch.campaign.stitch_campaign`, and its exports.

Point models go in as results.json dicts. Sensor delays (``tau_alpha``, ``tau_beta``) are
properties of the instrumentation, not of the airframe, so they are left out of what is stitched;
input delays stay. With ``only_approved`` the approved dicts are stitched exactly as given and
their ``source`` provenance is carried into the export.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from flightid.errors import FlightIdError
from flightid.pipeline.common import Run

SENSOR_PARAMETERS = ("tau_alpha", "tau_beta")


def airframe_only(pm: Mapping[str, Any]) -> dict[str, Any]:
    """A point-model dict without the sensor parameters (Pade vane delays)."""
    out = dict(pm)
    out["parameters"] = {k: v for k, v in (pm.get("parameters") or {}).items()
                         if not any(k.startswith(s) for s in SENSOR_PARAMETERS)}
    if "source" not in out:
        out["source"] = {"model_id": pm.get("point_model_id", pm.get("id")),
                         "version": pm.get("version"), "reviewer": None, "approved_at": None,
                         "status": "provisional (offline pipeline)"}
    return out


def stitch_stage(run: Run, results: dict[str, Any],
                 only_approved: Sequence[Mapping[str, Any]] | None) -> None:
    """Fill ``results["stitched"]`` (or ``stitch_error``) and write the exports."""
    from flightid.stitch.campaign import export_all, stitch_campaign

    pms = [airframe_only(p) for p in (only_approved if only_approved is not None
                                      else results["point_models"])]
    if not pms:
        results["stitched"] = None
        results["stitch_error"] = "no point models to stitch"
        run.note("stitch: no point models")
        return
    ref = max(run.campaign.loadings.values(), key=lambda ld: sum(
        1 for tp in run.campaign.test_points.values() if tp.loading == ld.name)).name
    try:
        res = stitch_campaign(pms, run.campaign, reference_loading=ref,
                              progress=lambda msg: run.log(msg) if run.log else None)
        paths = export_all(res, run.out_dir, run.input_hashes())
    except Exception as err:  # noqa: BLE001 - the point models stand without a stitched model
        msg = str(err) if isinstance(err, FlightIdError) else f"{type(err).__name__}: {err}"
        results["stitched"] = None
        results["stitch_error"] = msg
        run.note(f"stitch failed: {msg}")
        return
    st = res.to_dict()
    st["exports"] = {k: str(p.relative_to(run.out_dir)) for k, p in paths.items()}
    st["point_models"] = [p.get("point_model_id", p.get("id")) for p in pms]
    results["stitched"] = st
