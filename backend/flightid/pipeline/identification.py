"""Pipeline stage: point models per (test point, loading, axis) (docs/method.md §7-8, paper Sec. III).

For each axis the structure is Eq. 7 or Eq. 8 with the surfaces the sweeps moved and the outputs of
:data:`flightid.pipeline.common.LON_OUTPUTS` / ``LAT_OUTPUTS`` the records hold (a duplicate
sensor such as ``az2`` only when the manifest's ``[sensors]`` table gives its location). The
responses are corrected for the sensor errors the consistency checks found
(:class:`flightid.checks.corrections.SensorCorrections`) and fitted over the band of
:func:`flightid.identify.band.fit_band`. Start values are the a priori estimates of
:func:`flightid.identify.structures.a_priori_start`.
The default parameter status is :func:`flightid.identify.defaults.default_parameters` (a
manifest ``[[identification]]`` table overrides it). Then the structure determination of docs/method.md §8.6 (:func:`flightid.identify.derivid.
determine_structure`) removes what the data do not support, with its log.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from flightid.checks.corrections import SensorCorrections
from flightid.errors import FlightIdError
from flightid.identify import cost as cifer
from flightid.identify.band import band_coherence, band_problem, fit_band
from flightid.identify.defaults import default_parameters
from flightid.identify.derivid import ParameterEstimate, PointModelResult, ResponseData, determine_structure
from flightid.identify.diagnostics import VERIFY_JRMS_MAX, frequency_response_adequacy, predictions
from flightid.identify.structures import Sensor, a_priori_start, lateral_structure, longitudinal_structure
from flightid.jsonutil import jsonable
from flightid.pipeline.common import LAT_OUTPUTS, LON_OUTPUTS, Run, curve
from flightid.pipeline.responses import AxisResponses
from flightid.pipeline.verification import doublets_for, perturbations
from flightid.results import PointModel, point_model


def sensors_from_campaign(run: Run) -> dict[str, Sensor]:
    """Duplicate sensors declared in the manifest: ``[sensors] az2 = {kind = "az", x_ft = 6.0,
    y_ft = 0.0, z_ft = 0.5}`` (ft from the cg, body axes)."""
    table = run.campaign.extra.get("sensors") or {}
    out = {}
    for name, spec in dict(table).items():
        try:
            out[str(name)] = Sensor(str(spec["kind"]), float(spec.get("x_ft", 0.0)),
                                    float(spec.get("y_ft", 0.0)), float(spec.get("z_ft", 0.0)))
        except (KeyError, TypeError, ValueError):
            raise FlightIdError("bad_sensor", "a [sensors] entry needs kind and x_ft, y_ft, z_ft",
                                field=f"sensors.{name}") from None
    return out


def default_outputs(axis: str, available: Sequence[str], sensors: Mapping[str, Sensor]
                    ) -> list[str]:
    base = LON_OUTPUTS if axis == "longitudinal" else LAT_OUTPUTS
    extra = [n for n, s in sensors.items() if s.kind in base]
    return [o for o in (*base, *extra) if o in available]


def prepared_responses(ar: AxisResponses, outputs: Sequence[str], corr: SensorCorrections,
                       min_coherence: float = cifer.MIN_COHERENCE
                       ) -> tuple[list[ResponseData], list[dict[str, Any]]]:
    """Corrected responses with their fit bands and masked coherence, and the ones left out
    (with why)."""
    keep, dropped = [], []
    for (o, i), r in ar.responses.items():
        if o not in outputs:
            continue
        name = f"{o}/{i}"
        w = np.asarray(r.freq_radps)
        g2 = np.nan_to_num(np.asarray(r.coherence, dtype=float), nan=0.0)
        h = np.asarray(r.response) * corr.response_factor(o, w)
        ok = np.isfinite(h) & np.isfinite(w)
        w, h, g2 = w[ok], h[ok], g2[ok]
        band = fit_band(w, g2, min_coherence) if w.size > 2 else None
        problem = band_problem(band)
        if problem is not None:
            dropped.append({"name": name, "reason": problem})
            continue
        keep.append(ResponseData(o, i, w, h, band_coherence(g2, min_coherence), band))
    return keep, dropped


def fit_axis(run: Run, ar: AxisResponses, loading_name: str, trim: Mapping[str, float],
             corr: SensorCorrections, lss: Mapping[str, Any] | None
             ) -> tuple[PointModelResult, list[ResponseData], list[dict[str, Any]],
                        dict[str, Any]]:
    """Structure, parameter status, start values, responses; then structure determination."""
    camp = run.campaign
    loading = camp.loadings[loading_name]
    geo = camp.aircraft.geometry
    sensors = sensors_from_campaign(run)
    outputs = default_outputs(ar.axis, ar.outputs, sensors)
    data, dropped = prepared_responses(ar, outputs, corr)
    if not data:
        raise FlightIdError("no_responses", f"{ar.test_point} {ar.axis}: no response has a "
                            "coherent band", field=ar.test_point)
    used_out = tuple(dict.fromkeys(d.output for d in data))
    used_in = tuple(s for s in ar.surfaces if any(d.input == s for d in data))
    sens = {o: s for o, s in sensors.items() if o in used_out}
    build = longitudinal_structure if ar.axis == "longitudinal" else lateral_structure
    structure = build(trim, inputs=used_in, outputs=used_out, sensors=sens)
    start = a_priori_start(ar.axis, trim, trim["qbar_psf"], loading.mass_slug,
                           (loading.ixx_slugft2, loading.iyy_slugft2, loading.izz_slugft2),
                           geo.wing_area_ft2, geo.span_ft, geo.chord_ft, used_in)
    vane = "alpha" if ar.axis == "longitudinal" else "beta"
    spec = next((s for s in camp.identification if s.test_point == ar.test_point
                 and s.axis == ar.axis), None)
    d = default_parameters(structure, start, trim=trim, lss=lss,
                           vane_lag_s=corr.vane_lag_s.get(vane), spec=spec)
    result = determine_structure(structure, data, d.parameters, n_starts=3,
                                 fix_instead=d.fix_instead, keep=d.keep)
    result = replace(result, diagnostics=sweep_diagnostics(run, ar.test_point, ar.axis,
                                                           loading_name, result, corr))
    return result, data, dropped, d.config


def sweep_diagnostics(run: Run, test_point: str, axis: str, loading: str,
                      result: PointModelResult, corr: SensorCorrections) -> dict[str, Any]:
    """The adequacy diagnostics of a frequency-response point model (docs/method.md §T6,
    :func:`flightid.identify.diagnostics.frequency_response_adequacy`): its correlations,
    information-matrix condition number, colored-residual bound ratios, the fit bands of each
    input against the fitted modes, and the prediction of the doublets VERIFY uses (sweeps only
    are fitted here, so the doublets are records not used in the fit), sensor-corrected and as
    perturbations from their first :data:`flightid.pipeline.verification.SETTLE_S` s like
    VERIFY's: flagged when J_rms exceeds the VERIFY guideline or Theil's coefficient exceeds
    :data:`flightid.identify.diagnostics.THEIL_MAX` on a rate or angle."""
    model = result.model
    factors: dict[str, float | None] = {}
    for p in result.parameters:
        if p.status == "free":
            col, ordinary = p.cr_colored_percent, p.cr_scaled_percent
            factors[p.name] = col / ordinary if col is not None and ordinary else None
    bands: dict[str, list[list[float]]] = {i: [] for i in model.inputs}
    for c in result.costs:
        bands.setdefault(c.input, []).append([float(c.band_radps[0]), float(c.band_radps[1])])
    records = []
    for n in doublets_for(run, test_point, loading, axis):
        rec = run.records[n]
        if any(i not in rec.channels for i in model.inputs):
            continue
        outs = perturbations(rec, [o for o in model.outputs if o in rec.channels], corr)
        records.append((n, rec.time_s, perturbations(rec, model.inputs), outs))
    # the accelerometers' perturbations in a doublet are small against their noise, so their
    # Theil coefficient measures the noise, not the model: they count in J_rms only
    accel = {"ax", "ay", "az"} | {n for n, s in sensors_from_campaign(run).items()
                                  if s.kind in ("ax", "ay", "az")}
    pred, pred_flags = predictions(model, records, judged=[o for o in model.outputs if o not in accel],
                                   jrms_max=VERIFY_JRMS_MAX)
    return frequency_response_adequacy(
        free=result.free, correlation=result.correlation, information=result.information,
        correction_factors=factors, fit_bands=bands, modes=result.modes, prediction=pred,
        prediction_flags=pred_flags, method=result.method)


def modes_list(result: PointModelResult) -> list[dict[str, Any]]:
    """Modes as the service and dashboard take them (Table 3)."""
    out = []
    for m in result.modes:
        lam = max(m.roots, key=lambda z: z.imag) if m.roots else complex("nan")
        out.append({"name": m.name, "damping": m.zeta, "frequency_radps": m.omega_radps,
                    "eigenvalue": [lam.real, lam.imag],
                    "roots": [[r.real, r.imag] for r in m.roots],
                    "oscillatory": m.oscillatory, "stable": m.stable})
    return out


def model_dict(run: Run, test_point: str, axis: str, loading: str, trim: Mapping[str, float],
               result: PointModelResult, cfg: Mapping[str, Any], corr: SensorCorrections, *,
               records: Sequence[str]) -> dict[str, Any]:
    """The fields of a ``point_models`` entry that both paths share (as JSON; the type is
    :class:`flightid.results.PointModel`): parameters, costs, modes, flags, the method and its
    diagnostics."""
    def row(p: ParameterEstimate) -> dict[str, Any]:
        return {k: v for k, v in p.to_dict().items() if k != "name"}

    params = {p.name: row(p) for p in result.parameters}
    if axis == "longitudinal":
        # thrust is not an identified input (sweeps at fixed throttle): along body x through
        # the cg, Xdt = 1/m, Zdt = Mdt = 0 (flightid.conventions), as the LSS equations use,
        # unless the manifest fixes them
        m = run.campaign.loadings[loading].mass_slug
        for k, v in (("Xdt", 1.0 / m), ("Zdt", 0.0), ("Mdt", 0.0)):
            params.setdefault(k, row(ParameterEstimate(k, v, "fixed",
                                                       note="thrust along body x through the cg")))
    flags = result.flags
    return {
        "id": f"{test_point}/{loading}/{axis}",
        "test_point": test_point, "loading": loading, "axis": axis,
        "alt_ft": trim.get("alt_ft"), "kias": trim.get("kias"), "mach": trim.get("mach"),
        "trim": dict(trim),
        "structure": result.structure.name, "inputs": list(result.structure.inputs),
        "outputs": list(result.structure.outputs),
        "parameters": params, "free": list(result.free),
        "correlation": {"names": list(result.free), "matrix": result.correlation},
        "constraints": [c.to_dict() for c in result.parameter_set.constraints.values()],
        "costs": {f"{c.output}/{c.input}": c.cost for c in result.costs},
        "bands": {f"{c.output}/{c.input}": list(c.band_radps) for c in result.costs},
        "j_total": result.j_total, "j_ave": result.j_ave,
        "modes": modes_list(result),
        "eigenvalues": [[z.real, z.imag] for z in result.eigenvalues],
        "flags": {"j_ave_ok": flags.j_ave_ok, "high_cost_responses": list(flags.high_cost_responses),
                  "high_cr": list(flags.high_cr),
                  "high_insensitivity": list(flags.high_insensitivity),
                  "correlated_pairs": [list(p) for p in flags.correlated_pairs],
                  "all_ok": flags.all_ok},
        "structure_log": [s.__dict__ for s in result.log],
        "config": cfg, "sensor_corrections": corr.to_dict(),
        "method": result.method, "diagnostics": dict(result.diagnostics),
        "records": list(records),
        "optimizer_message": result.optimizer_message,
        "verification": {"jrms": {}},
        "provisional": True,
    }


def point_model_dict(run: Run, ar: AxisResponses, loading: str, trim: Mapping[str, float],
                     result: PointModelResult, data: Sequence[ResponseData],
                     dropped: Sequence[dict[str, Any]], cfg: Mapping[str, Any],
                     corr: SensorCorrections) -> dict[str, Any]:
    """One ``point_models`` entry of the frequency-response path as a dict: :func:`model_dict`
    with the fitted responses (Fig. 16) and the responses left out (typed:
    :func:`sweep_point_model`)."""
    out = model_dict(run, ar.test_point, ar.axis, loading, trim, result, cfg, corr,
                     records=ar.records)
    costs, bands = out["costs"], out["bands"]
    responses = []
    for d in data:
        name = f"{d.output}/{d.input}"
        lo, hi = bands[name]
        sel = (d.freq_radps >= lo / 1.5) & (d.freq_radps <= hi * 1.5)
        w = d.freq_radps[sel]
        fit = result.model.frequency_response(w, d.output, d.input)
        raw = ar.responses[(d.output, d.input)]  # unmasked coherence for display
        g2 = np.interp(w, raw.freq_radps, np.nan_to_num(raw.coherence))
        dc = curve(w, d.response[sel], g2)
        k = np.searchsorted(w, dc["freq_radps"])
        fc = curve(w, fit, max_points=w.size)
        responses.append({"name": name, "output": d.output, "input": d.input,
                          "method": ar.method, **dc,
                          "fit_mag_db": np.asarray(fc["mag_db"])[k],
                          "fit_phase_deg": _align_phase(np.asarray(fc["phase_deg"])[k],
                                                        np.asarray(dc["phase_deg"])),
                          "band_radps": [lo, hi], "cost": costs[name]})
    return out | {"frequency_response_method": ar.method, "responses": responses,
                  "dropped_responses": list(dropped)}


def sweep_point_model(run: Run, ar: AxisResponses, loading: str, trim: Mapping[str, float],
                      result: PointModelResult, data: Sequence[ResponseData],
                      dropped: Sequence[dict[str, Any]], cfg: Mapping[str, Any],
                      corr: SensorCorrections) -> PointModel:
    """The :class:`flightid.results.PointModel` of the frequency-response path (the fields of
    :func:`point_model_dict`)."""
    pm = point_model_dict(run, ar, loading, trim, result, data, dropped, cfg, corr)
    return point_model(jsonable(pm), where=str(pm["id"]))


def _align_phase(fit_deg: np.ndarray, data_deg: np.ndarray) -> np.ndarray:
    """Shift the fit's unwrapped phase by whole turns to sit next to the data's (plotting)."""
    if fit_deg.size == 0:
        return fit_deg
    turns = np.round(np.median(data_deg - fit_deg) / 360.0)
    return fit_deg + 360.0 * turns
