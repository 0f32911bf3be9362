"""Pipeline stages: kinematic consistency checks and input cross-correlation (docs/method.md §3, 6).

Per sweep record, the checks of :mod:`flightid.checks.consistency` (K, tau, J with the data and
fit curves) and the surface cross-correlation report of :mod:`flightid.checks.correlation`. Per
test point, the record checks combined give the **sensor corrections** the identification uses
(the rule lives in :mod:`flightid.checks.corrections`). Every sweep of a pilot input (:data:`CHECK_INPUTS`) gets the checks its
excitation informs (:data:`AXIS_CHECKS`), so the corrections average all of them; the surface
correlation report, display only, is made for the first sweep of each excited input.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from flightid.checks.consistency import CHECKS_BY_AXIS, kinematic_checks
from flightid.checks.corrections import CombinedCheck, SensorCorrections, combine_checks, corrections_from
from flightid.checks.correlation import input_correlation
from flightid.errors import FlightIdError
from flightid.pipeline.common import LAT_REFERENCES, LAT_SURFACES, LON_REFERENCES, LON_SURFACES, Run, curve

CHECK_INPUTS: tuple[str, ...] = ("dlon", "dlat", "dped")
"""Excited inputs whose sweeps get the kinematic checks (the pilot inputs move every axis the
checks need; the injected sweeps would double the stage's cost and, for alpha, inform nothing:
J 18-420 on the df_inj sweeps)."""
PER_RECORD_N_FREQ: int = 150
"""Frequency points of the per-record correlation reports (display only; half the default)."""


def check_dict(c: Any) -> dict[str, Any]:
    """One consistency result for results.json: numbers, the data curve and the fit curve."""
    r = c.response
    fit = c.fit.response(r.freq_radps)
    data = curve(r.freq_radps, r.response, r.coherence)
    fit_c = curve(r.freq_radps, fit)
    return {"check": c.check, "K": c.K, "K_cr": c.K_cr, "tau_ms": c.tau_ms,
            "tau_cr_ms": c.tau_cr_ms, "cost": c.cost, "band_radps": list(c.band_radps),
            "scale_error_percent": 100.0 * (c.K - 1.0),
            "data": data, "fit": {"freq_radps": fit_c["freq_radps"], "mag_db": fit_c["mag_db"],
                                  "phase_deg": fit_c["phase_deg"]}}


AXIS_CHECKS: Mapping[str, tuple[str, ...]] = {**CHECKS_BY_AXIS,
                                              "throttle": CHECKS_BY_AXIS["pitch"]}
"""Checks run on a single record, by its axis (the ones its excitation makes informative). The
roll sweeps leave beta out: the FCS keeps beta small there, and the turbulence on the vane (air
relative, where the kinematics are inertial) biased K_beta to 0.90-0.94 at 300-420 KIAS."""


def run_checks(records: Sequence[Any], dt_s: float | None, trim: Mapping[str, float],
               checks: Sequence[str] | None = None) -> dict[str, Any]:
    """Kinematic checks over ``records`` (Records or channel dicts) at a trim (U0, W0 ft/s,
    theta_deg); ``checks`` None runs every check the channels allow."""
    rep = kinematic_checks(list(records), dt_s, U0_ftps=trim["U0"],
                           Theta0_deg=trim["theta_deg"], W0_ftps=trim["W0"],
                           checks=None if checks is None else list(checks))
    return dict(rep.checks)


def references_present(records: Sequence[Any], candidates: Sequence[str]) -> list[str]:
    """The candidate reference channels that are excited (nonzero variance) in some record."""
    out = []
    for ref in candidates:
        if any(ref in getattr(r, "channels", r)
               and float(np.std(getattr(r, "channels", r)[ref])) > 1e-9 for r in records):
            out.append(ref)
    return out


def surfaces_present(records: Sequence[Any], candidates: Sequence[str]) -> list[str]:
    return [s for s in candidates if all(s in getattr(r, "channels", r) for r in records)
            and any(float(np.std(getattr(r, "channels", r)[s])) > 1e-9 for r in records)]


def axis_channels(axis: str) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(surfaces, reference candidates) of a model axis."""
    if axis == "longitudinal":
        return LON_SURFACES, LON_REFERENCES
    if axis == "lateral":
        return LAT_SURFACES, LAT_REFERENCES
    raise FlightIdError("bad_axis", f"axis {axis!r}", field="axis")


def correlation(records: Sequence[Any], dt_s: float, surfaces: Sequence[str],
                references: Sequence[str], n_freq: int | None = None) -> Any:
    if n_freq is None:
        return input_correlation(list(records), dt_s, list(surfaces),
                                 references=list(references) or None)
    return input_correlation(list(records), dt_s, list(surfaces),
                             references=list(references) or None, n_freq=n_freq)


def correlation_dict(rep: Any) -> dict[str, Any]:
    """A correlation report for results.json (coherence curves, autospectra, recommendation)."""
    from flightid.pipeline.common import decimate_index
    k = decimate_index(len(rep.freq_radps), 120)
    return {"surfaces": list(rep.surfaces), "freq_radps": np.asarray(rep.freq_radps)[k],
            "coherence": {f"{a}/{b}": np.asarray(v)[k] for (a, b), v in rep.coherence.items()
                          if a < b},
            "autospectrum_db": {a: np.asarray(v)[k] for a, v in rep.autospectrum_db.items()},
            "average_coherence": {f"{a}/{b}": v for (a, b), v in rep.average_coherence.items()
                                  if a < b},
            "band_radps": list(rep.band_radps), "primary": rep.primary,
            "autospectrum_ratio_db": dict(rep.autospectrum_ratio_db),
            "max_average_coherence": rep.max_average_coherence,
            "recommendation": rep.recommendation, "reliable": rep.reliable,
            "reason": rep.reason}


def combined_dict(c: CombinedCheck) -> dict[str, Any]:
    return {"check": c.check, "K": c.K, "K_cr": c.K_cr, "tau_ms": c.tau_ms,
            "tau_cr_ms": c.tau_cr_ms, "cost": c.cost, "records": list(c.records),
            "scale_error_percent": 100.0 * (c.K - 1.0)}


def checks_stage(run: Run, test_points: Sequence[str], trims: Mapping[str, Mapping[str, float]]
                 ) -> tuple[dict[str, Any], dict[str, SensorCorrections]]:
    """Per-record consistency and correlation; per test point the weighted combination of the
    record checks and the sensor corrections it implies.

    Returns (the ``checks`` section of results.json, corrections by test point).
    """
    per_record: dict[str, Any] = {}
    pooled: dict[str, Any] = {}
    corrections: dict[str, SensorCorrections] = {}
    for tp in test_points:
        run.check_cancel()
        names = run.sweeps(tp)
        recs = [run.records[n] for n in names]
        if not recs or tp not in trims:
            continue
        trim = trims[tp]
        dt = recs[0].dt_s
        seen: set[str | None] = set()
        for n, r in zip(names, recs):
            run.check_cancel()
            e = run.entries[n]
            entry: dict[str, Any] = {"test_point": tp, "axis": e.axis,
                                     "excited_input": e.excited_input}
            repeat = e.excited_input in seen
            seen.add(e.excited_input)
            if repeat and e.excited_input not in CHECK_INPUTS:
                continue  # repeats of an injection add little to the per-record view
            if e.excited_input in CHECK_INPUTS or e.excited_input is None:
                try:
                    res = run_checks([r], dt, trim, AXIS_CHECKS.get(e.axis))
                    entry["consistency"] = {k: check_dict(c) for k, c in res.items()}
                    entry["_results"] = {k: (n, c) for k, c in res.items()}
                except FlightIdError as err:
                    entry["consistency_error"] = str(err)
            axis = "longitudinal" if e.axis in ("pitch", "flaperon", "throttle") else "lateral"
            surf_all, refs = axis_channels(axis)
            surf = surfaces_present([r], surf_all)
            if len(surf) >= 2 and not repeat:
                try:
                    entry["correlation"] = correlation_dict(correlation(
                        [r], dt, surf, references_present([r], refs), n_freq=PER_RECORD_N_FREQ))
                except FlightIdError as err:
                    entry["correlation_error"] = str(err)
            per_record[n] = entry
        combined = combine_checks([per_record[n].get("_results", {}) for n in per_record
                                   if per_record[n]["test_point"] == tp])
        corr = corrections_from(combined)
        corrections[tp] = corr
        pooled[tp] = {"consistency": {k: combined_dict(c) for k, c in combined.items()},
                      "corrections": corr.to_dict(), "records": names}
    for entry in per_record.values():
        entry.pop("_results", None)
    return {"records": per_record, "test_points": pooled}, corrections
