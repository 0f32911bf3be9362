"""Stitch a whole campaign: point models + the campaign's trim data -> stitched model, its
validation against the campaign's validation records, trends and exports (issue 6, docs/method.md §11).

The one entry point the offline pipeline (:mod:`flightid.pipeline`) calls::

    res = stitch_campaign(results["point_models"], load_campaign("campaign.toml"), root)
    res.model                       # StitchedModel (reference loading, reference altitude)
    res.to_dict()                   # JSON-strict: tables, trim_fits, inertia_ratio, validation,
                                    # trends, anchor_check, scaling_check (Fig. 21), trim_check,
                                    # provenance
    export_all(res, out_dir)        # {"json": .../stitched.json, "hdf5": .../stitched.h5,
                                    #  "csv": .../stitched_csv/}

Inputs and choices
    * point models: the ``results.json`` dicts (``test_point``, ``loading``, ``axis``,
      ``parameters{name: {value, ...}}``, ``trim{alt_ft, kias, vtas_ftps, alpha_deg, ...}``,
      optional ``source``), via :func:`flightid.stitch.baseline.point_models_from_results`;
      baselined to ``reference_loading`` (default ``"heavy"``) at the anchors' altitude.
    * trim shots: records with maneuver ``trim``. Each gives one trim point: the record means of
      the surfaces, thrust ``dT`` and ``vtas``; pitch attitude ``theta`` and flight-path angle
      ``gamma = asin(hdot / V)`` (``hdot`` the least-squares slope of ``h``) give
      ``alpha = theta - gamma``. Why not the vane: its scale and bias errors (a calibration
      the trim table must not carry) enter alpha directly, the attitude only by its small bias.
    * LSS: each anchor's constant-altitude trim grid at -20, -10, 0, +10, +20 kt (the paper's
      Fig. 19 repurposing) is solved from the baselined point model, whose Xu, Zu, Mu the
      pipeline identified with the LSS gradients as constraints
      (:func:`flightid.stitch.tables.repurpose_lss`). ``use_measured_lss=True`` adds one
      measured point per stabilized LSS window (records with maneuver ``lss`` and
      ``lss_windows_s`` in the manifest): alpha from attitude and flight path, the force
      balance from the mean accelerometer readings (the windows are not steady: fixed
      throttle, near-neutral phugoid), moved to level flight with the anchor derivatives.
      Off by default. Quick synthetic campaign, 330 KIAS alpha error against the truth: exact
      point models -0.04 deg with or without the windows (balance from gravity at the
      attitude instead of the accelerometers: 0.69 deg); the pipeline's point models carry
      vane-based trim alphas (+0.2-0.3 deg) which the windows contradict, bending the fit by up
      to 0.45 deg at 250 KIAS (0.07 deg without).
    * every trim point is moved to level flight at the reference loading and altitude by
      :func:`flightid.stitch.tables.build_tables` before the fits.
    * validation records: ``validation = true`` in the manifest. Each is flown with
      :func:`flightid.stitch.model.validate_record` (trim at its ``kias``/``alt_ft``/loading,
      measured surfaces and thrust as perturbations, one shift per output and the bias of the
      maneuver's own surface estimated, :data:`BIAS_INPUTS_BY_AXIS`) against the outputs of its
      axis (:data:`VALIDATION_OUTPUTS_BY_AXIS`).
    * trends over the trim-table airspeed range (:func:`trend_airspeeds_kias`) and over the
      campaign's loadings (weights between the lightest and heaviest, on their fuel line).

Everything in :meth:`StitchResult.to_dict` is plain lists/dicts of finite floats (``null`` where
a value does not exist), so ``json.dumps(..., allow_nan=False)`` succeeds.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flightid.aircraft import Loading
from flightid.conventions import DEG
from flightid.errors import FlightIdError
from flightid.io.campaign import Campaign, RecordEntry
from flightid.io.records import Record
from flightid.jsonutil import jsonable
from flightid.physics.atmosphere import vtas_to_kias
from flightid.results import PointModel as ResultPointModel
from flightid.stitch import trends as T
from flightid.stitch.baseline import (
    AXES,
    LAT_DERIVATIVES,
    LON_DERIVATIVES,
    TRIM_KEYS,
    StitchPointModel,
    baseline,
    inertia_ratio_estimate,
    point_models_from_results,
)
from flightid.stitch.export import export_stitched
from flightid.stitch.model import StitchedModel, validate_record
from flightid.stitch.tables import TABLE_NAMES, StitchTables, build_tables, refused, unit_of

Progress = Callable[[str], None]

VALIDATION_OUTPUTS_BY_AXIS: dict[str, tuple[str, ...]] = {
    "pitch": ("q", "alpha", "theta", "az", "ax"),
    "flaperon": ("q", "alpha", "theta", "az", "ax"),
    "throttle": ("q", "alpha", "theta", "az", "ax"),
    "roll": ("p", "r", "phi", "beta", "ay"),
    "yaw": ("p", "r", "phi", "beta", "ay"),
}
"""Outputs compared in a validation record, by its axis (record units: deg, deg/s, ft/s^2)."""
VALIDATION_INPUTS: tuple[str, ...] = ("de", "df", "da", "dh", "dr", "dT")
BIAS_INPUTS_BY_AXIS: dict[str, tuple[str, ...]] = {
    "pitch": ("de",), "flaperon": ("df",), "throttle": ("dT",), "roll": ("da",), "yaw": ("dr",),
}
"""Inputs whose constant bias is estimated in a validation record (with one shift per output,
docs/method.md §9): the surface the maneuver moves. Why not every input: the surfaces the FCS moves
together (da with dh, de with df) and the quiet ones have near-collinear or null bias
sensitivities, and the least-squares solve then trades huge opposite biases for a few percent
of JRMS (seen: 17,000 lbf of thrust and 50 deg of dh in a yaw doublet)."""
FIG25_MAX_SAMPLES = 400
"""Time histories in ``validation`` are decimated to at most this many samples per record."""
_TRIM_CHANNELS = {"de_deg": "de", "df_deg": "df", "da_deg": "da", "dh_deg": "dh",
                  "dr_deg": "dr", "thrust_lbf": "dT"}


# --- trim data from records ---------------------------------------------------------------------

def _entry_loading(campaign: Campaign, entry: RecordEntry, where: str) -> Loading:
    name = entry.loading
    if name is None and entry.test_point in campaign.test_points:
        name = campaign.test_points[entry.test_point].loading
    if name not in campaign.loadings:
        raise FlightIdError("stitch.unknown_loading", f"record {entry.file}: loading {name!r} is "
                            "not in the manifest", field=f"{where}.loading")
    return campaign.loadings[name]


def _entry_condition(campaign: Campaign, entry: RecordEntry, record: Record
                     ) -> tuple[float, float | None]:
    """(alt_ft, kias or None) of a record: manifest extras, then its test point, then means."""
    tp = campaign.test_points.get(entry.test_point or "")
    alt = entry.extra.get("alt_ft", tp.alt_ft if tp else None)
    kias = entry.extra.get("kias", tp.kias if tp else None)
    if alt is None:
        if "h" not in record:
            raise FlightIdError("stitch.no_condition", f"record {entry.file} has no alt_ft and "
                                "no h channel", file=entry.file, field="alt_ft")
        alt = float(np.mean(record["h"]))
    return float(alt), (None if kias is None else float(kias))


def steady_point(record: Record, t0_s: float | None = None, t1_s: float | None = None
                 ) -> dict[str, float]:
    """One trim point from a stabilized stretch of a record (``[t0_s, t1_s]``, default all).

    Means of the surfaces (deg), thrust ``dT`` (lbf), ``vtas`` (ft/s) and ``h`` (ft);
    ``gamma_deg = asin(hdot/V)`` with ``hdot`` the least-squares slope of ``h``;
    ``alpha_deg = theta - gamma`` (wings level; the vane mean is kept as ``alpha_vane_deg``).
    """
    t = record.time_s
    sel = np.ones(t.size, bool)
    if t0_s is not None:
        sel &= t >= t0_s
    if t1_s is not None:
        sel &= t <= t1_s
    if sel.sum() < 8:
        raise FlightIdError("stitch.short_window", f"window {t0_s}-{t1_s} s of {record.name} "
                            "holds fewer than 8 samples", file=record.name, field="lss_windows_s")
    need = ("vtas", "theta", "h", "de")
    missing = [c for c in need if c not in record]
    if missing:
        raise FlightIdError("stitch.missing_channel", f"{record.name} lacks {missing} for a trim "
                            "point", file=record.name, channel=missing[0])
    ts = t[sel]
    v = float(np.mean(record["vtas"][sel]))
    hdot = float(np.polyfit(ts - ts.mean(), record["h"][sel], 1)[0])
    gamma = math.asin(max(-1.0, min(1.0, hdot / v))) / DEG
    theta = float(np.mean(record["theta"][sel]))
    out = {"vtas_ftps": v, "alt_ft": float(np.mean(record["h"][sel])), "theta_deg": theta,
           "gamma_deg": gamma, "alpha_deg": theta - gamma,
           "t0_s": float(ts[0]), "t1_s": float(ts[-1])}
    for key, ch in _TRIM_CHANNELS.items():
        out[key] = float(np.mean(record[ch][sel])) if ch in record else 0.0
    if "alpha" in record:
        out["alpha_vane_deg"] = float(np.mean(record["alpha"][sel]))
    for ch in ("ax", "ay", "az"):
        if ch in record:
            out[f"{ch}_ftps2"] = float(np.mean(record[ch][sel]))
    return out


@dataclass(frozen=True)
class TrimDatum:
    """One measured trim point (a trim shot or one LSS window) with where it came from."""

    source: str  # "trim_shot" or "lss"
    record: str
    loading: Loading
    kias: float
    values: Mapping[str, float]

    def shot(self) -> dict[str, Any]:
        """The dict :func:`build_tables` takes as a trim shot. LSS windows (not steady: fixed
        throttle, the speed still settling) carry their mean specific force, so the force
        balance comes from the accelerometers rather than from gravity at the attitude."""
        out = {**{k: self.values[k] for k in (*TRIM_KEYS, "vtas_ftps", "alt_ft")},
               "loading": self.loading}
        if self.source == "lss" and all(f"{c}_ftps2" in self.values for c in ("ax", "ay", "az")):
            out["specific_force_ftps2"] = [self.values[f"{c}_ftps2"] for c in ("ax", "ay", "az")]
        return out

    def to_dict(self) -> dict[str, Any]:
        return {"source": self.source, "record": self.record, "loading": self.loading.name,
                "kias": self.kias, **{k: float(v) for k, v in self.values.items()}}


def campaign_trim_data(campaign: Campaign, use_measured_lss: bool = False,
                       progress: Progress | None = None) -> list[TrimDatum]:
    """Trim shots (maneuver ``trim``) and, with ``use_measured_lss``, one point per LSS window."""
    out: list[TrimDatum] = []
    for i, entry in enumerate(campaign.records):
        if entry.maneuver not in ("trim", "lss") or (entry.maneuver == "lss"
                                                    and not use_measured_lss):
            continue
        where = f"record[{i + 1}]"
        loading = _entry_loading(campaign, entry, where)
        record = campaign.load_record(entry)
        if entry.maneuver == "trim":
            windows: list[tuple[float | None, float | None]] = [(None, None)]
        else:
            raw = entry.extra.get("lss_windows_s")
            if not raw:
                if progress:
                    progress(f"stitch: {entry.file}: no lss_windows_s, LSS record not used")
                continue
            try:
                windows = [(float(a), float(b)) for a, b in raw]
            except (TypeError, ValueError):
                raise FlightIdError("stitch.bad_lss_windows", "lss_windows_s must be a list of "
                                    "[start, end] pairs (s)", file=entry.file,
                                    field=f"{where}.lss_windows_s") from None
        for a, b in windows:
            pt = steady_point(record, a, b)
            out.append(TrimDatum(
                source="trim_shot" if entry.maneuver == "trim" else "lss", record=record.name,
                loading=loading, kias=float(vtas_to_kias(pt["vtas_ftps"], pt["alt_ft"])),
                values=pt))
    return out


# --- checks -------------------------------------------------------------------------------------

ANCHOR_TOLERANCE = 0.01
"""Largest relative error of an anchor's derivatives in the stitched linearization at that
anchor (the stitch tests' 1 %); a stitched model outside it is refused, never exported."""
JRMS_RISE_LIMIT = 0.5
"""A validation J_rms more than 50 % above the build with all anchors is flagged."""


def anchored_axes(tables: StitchTables) -> dict[str, tuple[int, list[str]]]:
    """{test point/loading: (breakpoint index, axes it anchors)} from the tables' cells."""
    out: dict[str, tuple[int, list[str]]] = {}
    for i, cell in enumerate(tables.provenance.get("cells") or []):
        for axis in AXES:
            if cell[axis]["status"] == "anchor":
                key = cell[axis]["point_model"].rsplit("/", 1)[0]
                out.setdefault(key, (i, []))[1].append(axis)
    return out


def anchor_check(model: StitchedModel, point_models: Sequence[StitchPointModel],
                 reference: Loading, ref_alt_ft: float,
                 floor: Mapping[str, float] | None = None) -> list[dict[str, Any]]:
    """Per anchor: the stitched linearization at the anchor's breakpoint airspeed, reference
    altitude and loading against the baselined point model (Eq. 7/8 derivatives of the axes it
    anchors, ``axes``), relative errors.

    Derivatives below ``floor`` (per-mass units by row letter; default X/Y/Z 1e-5, L/N 1e-6,
    M 1e-7) are compared absolutely instead and not counted in ``max_rel_error``."""
    fl = dict(floor or {"X": 1e-5, "Y": 1e-5, "Z": 1e-5, "L": 1e-6, "M": 1e-7, "N": 1e-6})
    anchored = anchored_axes(model.tables)
    out = []
    for pm in point_models:
        where = anchored.get(f"{pm.test_point}/{pm.loading.name}")
        if where is None:
            continue
        i, axes = where
        a = baseline(pm, reference, ref_alt_ft)
        lon, lat = a.derivatives()
        want = {**(lon if "longitudinal" in axes else {}), **(lat if "lateral" in axes else {})}
        v = float(model.tables.anchor_vtas_ftps[i])
        lin = model.linearize(model.trim(v, alt_ft=ref_alt_ft, loading=reference))
        got = {**lin.longitudinal, **lin.lateral}
        rel: dict[str, float] = {}
        small: dict[str, float] = {}
        for n in want:
            if abs(want[n]) < fl[n[0]]:
                small[n] = abs(got[n] - want[n])
            else:
                rel[n] = abs(got[n] / want[n] - 1.0)
        worst = max(rel, key=rel.__getitem__) if rel else None
        out.append({"test_point": pm.test_point, "identified_loading": pm.loading.name,
                    "axes": axes, "kias": float(vtas_to_kias(v, ref_alt_ft)),
                    "max_rel_error": rel[worst] if worst else 0.0, "worst": worst,
                    "max_abs_error_small": max(small.values()) if small else 0.0,
                    "rel_error": rel, "stitched": {n: got[n] for n in want},
                    "point_model": want})
    return out


def scaling_check(model: StitchedModel, point_models: Sequence[StitchPointModel],
                  freq_radps: NDArray[np.float64] | None = None) -> list[dict[str, Any]]:
    """The paper's Fig. 21 check for every point model that is not an anchor (a condition
    identified at another loading): the stitched model retrimmed and linearized at that
    model's condition and loading against the model itself, as frequency responses
    (:data:`flightid.stitch.trends.DEFAULT_PAIRS`, max |error| over 0.5-10 rad/s, dB and deg)
    and as relative derivative errors."""
    w = np.logspace(np.log10(0.5), 1.0, 40) if freq_radps is None else freq_radps
    anchored = anchored_axes(model.tables)
    out = []
    for pm in point_models:
        skip = anchored.get(f"{pm.test_point}/{pm.loading.name}", (0, []))[1]
        axes = [a for a in pm.axes if a not in skip]
        if not axes:  # the axes it anchors are checked by anchor_check
            continue
        lin = model.linearize(model.trim(pm.vtas_ftps, alt_ft=pm.alt_ft, loading=pm.loading))
        kin_lon = {k: lin.longitudinal[k] for k in ("U0", "W0", "Theta0", "g")}
        kin_lat = {**kin_lon, "Vtot": lin.lateral["Vtot"]}
        delays = {k[4:]: v for k, v in pm.delays.items()}
        pairs = [pr for pr in T.DEFAULT_PAIRS if T.axis_of(*pr) in axes]
        got = T.bode(lin.longitudinal, lin.lateral, pairs, w, lin.delays)
        want = T.bode({**lin.longitudinal, **pm.longitudinal, **kin_lon},
                      {**lin.lateral, **pm.lateral, **kin_lat}, pairs, w, delays)
        resp = {}
        for key in got:
            dm = np.abs(got[key][0] - want[key][0])
            dp = np.abs((got[key][1] - want[key][1] + 180.0) % 360.0 - 180.0)
            resp[key] = {"max_db": float(np.max(dm)) if np.all(np.isfinite(dm)) else None,
                         "max_deg": float(np.max(dp)) if np.all(np.isfinite(dp)) else None}
        rel = {n: abs(lin.longitudinal.get(n, lin.lateral.get(n, 0.0)) / v - 1.0)
               for n, v in {**(pm.longitudinal if "longitudinal" in axes else {}),
                            **(pm.lateral if "lateral" in axes else {})}.items() if abs(v) > 1e-6}
        out.append({"test_point": pm.test_point, "loading": pm.loading.name, "axes": axes,
                    "kias": pm.kias, "responses": resp, "rel_error": rel})
    return out


def inertia_ratios(point_models: Sequence[StitchPointModel]) -> list[dict[str, Any]]:
    """Eq. 12 for every condition (altitude, KIAS) identified at two loadings."""
    groups: dict[tuple[float, float], list[StitchPointModel]] = {}
    for pm in point_models:
        groups.setdefault((round(pm.alt_ft, -1), round(pm.kias, 1)), []).append(pm)
    out = []
    for (alt, kias), pms in sorted(groups.items()):
        if len({p.loading.name for p in pms}) < 2:
            continue
        pms = sorted(pms, key=lambda p: p.loading.weight_lb)
        light, heavy = pms[0], pms[-1]
        if light.lateral.get("Lda", 0.0) == 0.0 or heavy.lateral.get("Lda", 0.0) == 0.0:
            continue
        r = inertia_ratio_estimate(light.lateral["Lda"], heavy.lateral["Lda"], light.loading,
                                   heavy.loading)
        out.append({"alt_ft": alt, "kias": kias, "light": light.test_point,
                    "heavy": heavy.test_point, "light_loading": light.loading.name,
                    "heavy_loading": heavy.loading.name, "Lda_light": light.lateral["Lda"],
                    "Lda_heavy": heavy.lateral["Lda"],
                    "derivative_ratio": r.derivative_ratio, "inertia_ratio": r.inertia_ratio,
                    "error_percent": 100.0 * r.error})
    return out


# --- tables for Figs. 22-24 ---------------------------------------------------------------------

def table_figures(tables: StitchTables, trim_data: Sequence[TrimDatum],
                  model_lss: Sequence[Mapping[str, float]], n_fine: int = 121) -> dict[str, Any]:
    """Figs. 22-24 data: anchors and the tabulated curves on a fine airspeed grid.

    ``derivatives``: Eq. 7/8 names (per mass / primed, at the reference loading and altitude):
    ``{name: {unit, anchors: [...], curve: [...]}}``; ``force_form``: the table columns (nonzero
    ones) the same way; ``trim``: ``{name: {unit, curve}}`` with the data points in
    ``trim_points`` (measured trim shots and LSS windows at their own condition and loading,
    ``level_reference`` the model-based repurposed LSS grid). Airspeeds: ``vtas_ftps`` and
    ``kias`` at the reference altitude."""
    from flightid.stitch.baseline import from_force_form
    from flightid.stitch.tables import DERIVATIVE_NAMES

    h = tables.ref_alt_ft
    lo = min(tables.trim_vtas_ftps[0], tables.anchor_vtas_ftps[0])
    hi = max(tables.trim_vtas_ftps[-1], tables.anchor_vtas_ftps[-1])
    v = np.linspace(lo, hi, n_fine)
    rows_fine = tables.derivatives_at(v)
    rows_anchor = tables.derivatives
    nd = len(DERIVATIVE_NAMES)

    def per_mass(rows: NDArray[np.float64]) -> list[dict[str, float]]:
        out = []
        for r in rows:
            AB = r[:nd].reshape(6, 12)
            lon, lat = from_force_form(AB[:, :6], AB[:, 6:], tables.reference)
            out.append({**lon, **lat})
        return out

    pm_a, pm_f = per_mass(rows_anchor), per_mass(rows_fine)
    units_pm = _per_mass_units()
    derivs = {n: {"unit": units_pm[n], "anchors": [d[n] for d in pm_a],
                  "curve": [d[n] for d in pm_f]}
              for n in (*LON_DERIVATIVES, *LAT_DERIVATIVES)}
    force = {}
    for j, n in enumerate(TABLE_NAMES):
        if np.any(rows_anchor[:, j] != 0.0):
            force[n] = {"unit": unit_of(n), "anchors": rows_anchor[:, j].tolist(),
                        "curve": rows_fine[:, j].tolist()}
    trim_fine = tables.trim_at(v)
    return {
        "reference_loading": tables.reference.name, "ref_alt_ft": h,
        "anchor_names": list(tables.anchor_names),
        "anchor_vtas_ftps": tables.anchor_vtas_ftps.tolist(),
        "anchor_kias": np.asarray(vtas_to_kias(tables.anchor_vtas_ftps, h)).tolist(),
        "vtas_ftps": v.tolist(), "kias": np.asarray(vtas_to_kias(v, h)).tolist(),
        "interpolation": "linear between anchors, end values held (derivatives); least-squares "
                         "cubic spline over airspeed, tabulated every 2 kt (trim)",
        "derivatives": derivs, "force_form": force,
        "trim": {k: {"unit": unit_of(k), "curve": trim_fine[:, i].tolist()}
                 for i, k in enumerate(TRIM_KEYS)},
        "trim_points": [d.to_dict() for d in trim_data],
        "level_reference": [{**{k: float(p[k]) for k in (*TRIM_KEYS, "vtas_ftps")},
                             "kias": float(vtas_to_kias(p["vtas_ftps"], h))} for p in model_lss],
    }


def _per_mass_units() -> dict[str, str]:
    col = {"u": "ft/s", "w": "ft/s", "v": "ft/s", "q": "rad/s", "p": "rad/s", "r": "rad/s",
           "de": "deg", "df": "deg", "da": "deg", "dh": "deg", "dr": "deg", "dt": "lbf"}
    out = {}
    for n in (*LON_DERIVATIVES, *LAT_DERIVATIVES):
        num = "ft/s^2" if n[0] in "XYZ" else "rad/s^2"
        out[n] = f"{num}/({col[n[1:]]})"
    return out


# --- validation (Fig. 25) -----------------------------------------------------------------------

def fly_validation_records(model: StitchedModel, campaign: Campaign,
                           progress: Progress | None = None) -> dict[str, Any]:
    """Every ``validation = true`` record of the manifest flown through the stitched model."""
    out: dict[str, Any] = {}
    for i, entry in enumerate(campaign.records):
        flag = entry.extra.get("validation")
        if not (flag is True or str(flag).lower() == "true"):
            continue
        where = f"record[{i + 1}]"
        loading = _entry_loading(campaign, entry, where)
        rec = campaign.load_record(entry)
        alt, kias = _entry_condition(campaign, entry, rec)
        names = [o for o in VALIDATION_OUTPUTS_BY_AXIS.get(entry.axis,
                                                             ("q", "alpha", "theta", "az", "p",
                                                              "r", "phi", "beta", "ay"))
                 if o in rec]
        inputs = {k: rec[k] for k in VALIDATION_INPUTS if k in rec}
        if not names or not inputs:
            raise FlightIdError("stitch.missing_channel", f"validation record {entry.file} "
                                "lacks outputs or surface channels", file=entry.file)
        vt = None
        if kias is None:
            vt = float(np.mean(rec["vtas"][:max(8, int(0.5 / rec.dt_s))]))
        res = validate_record(model, rec.time_s, inputs, {o: rec[o] for o in names}, loading,
                              alt, vtas_ftps=vt, kias=kias,
                              bias_inputs=[b for b in BIAS_INPUTS_BY_AXIS.get(entry.axis, ())
                                           if b in inputs])
        step = max(1, int(math.ceil(rec.n_samples / FIG25_MAX_SAMPLES)))
        out[rec.name] = {
            "record": entry.file, "axis": entry.axis, "loading": loading.name,
            "alt_ft": alt, "kias": res.trim.kias, "jrms": res.jrms,
            "rms_per_output": res.rms_per_output, "input_bias": res.input_bias,
            "output_shift": res.output_shift, "trim": res.trim.to_dict(),
            "units": {o: _OUTPUT_UNITS.get(o, "") for o in names},
            "time_s": rec.time_s[::step].tolist(),
            "measured": {o: rec[o][::step].tolist() for o in names},
            "simulated": {o: res.simulated[o][::step].tolist() for o in names},
        }
        if progress:
            progress(f"stitch: validation {rec.name} ({loading.name}, {res.trim.kias:.0f} KIAS): "
                     f"JRMS {res.jrms:.3f}")
    return out


_OUTPUT_UNITS = {"q": "deg/s", "p": "deg/s", "r": "deg/s", "alpha": "deg", "beta": "deg",
                 "theta": "deg", "phi": "deg", "az": "ft/s^2", "ax": "ft/s^2", "ay": "ft/s^2",
                 "u": "ft/s", "w": "ft/s", "vtas": "ft/s"}


# --- trends (Figs. 26-33) -----------------------------------------------------------------------

def trend_airspeeds_kias(tables: StitchTables, n: int = 6) -> list[float]:
    """``n`` indicated airspeeds over the trim-table range (rounded to 5 kt) plus the anchors."""
    h = tables.ref_alt_ft
    lo = float(vtas_to_kias(tables.trim_vtas_ftps[0], h))
    hi = float(vtas_to_kias(tables.trim_vtas_ftps[-1], h))
    grid = 5.0 * np.round(np.linspace(math.ceil(lo / 5.0) * 5.0, math.floor(hi / 5.0) * 5.0, n)
                          / 5.0)
    anchors = np.round(np.asarray(vtas_to_kias(tables.anchor_vtas_ftps, h)), 1)
    return sorted({float(x) for x in (*grid, *anchors)})


def loading_weights(loadings: Sequence[Loading], n: int = 5) -> tuple[Loading, Loading,
                                                                      list[float]]:
    """(lightest, heaviest, ``n`` weights between them, lb) for Figs. 32-33."""
    ls = sorted(loadings, key=lambda x: x.weight_lb)
    return ls[0], ls[-1], np.linspace(ls[0].weight_lb, ls[-1].weight_lb, n).tolist()


def campaign_trends(model: StitchedModel, loadings: Sequence[Loading],
                    kias: Sequence[float] | None = None,
                    freq_radps: NDArray[np.float64] | None = None) -> dict[str, Any]:
    """Figs. 26-33 at the reference loading (airspeed trends) and over the loadings."""
    t = model.tables
    ks = list(kias) if kias is not None else trend_airspeeds_kias(t)
    w = T.default_frequencies(60) if freq_radps is None else freq_radps
    out: dict[str, Any] = {
        "kias": ks, "alt_ft": t.ref_alt_ft, "reference_loading": t.reference.name,
        "responses_over_airspeed": T.frequency_responses_over_airspeed(
            model, ks, pairs=(("q", "de"), ("p", "da"), ("r", "dr"), ("w", "df")),
            freq_radps=w).to_dict(),
        "eigenvalues_over_airspeed": T.eigenvalues_over_airspeed(model, ks).to_dict(),
        "nondimensional_over_mach": T.nondimensional_over_mach(model, ks).to_dict(),
    }
    distinct = {lo.name: lo for lo in loadings}
    if len(distinct) >= 2:
        light, heavy, weights = loading_weights(list(distinct.values()))
        k_mid = float(np.median(vtas_to_kias(t.anchor_vtas_ftps, t.ref_alt_ft)))
        out["responses_over_loading"] = {
            "kias": k_mid, "light": light.name, "heavy": heavy.name, "weights_lb": weights,
            **T.frequency_responses_over_loading(model, weights, kias=k_mid, light=light,
                                                 heavy=heavy, freq_radps=w).to_dict()}
    return out


# --- the entry point ----------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class StitchResult:
    """Everything :func:`stitch_campaign` produced; :meth:`to_dict` is the ``stitched`` part of
    ``results.json``."""

    model: StitchedModel
    point_models: tuple[StitchPointModel, ...]
    trim_data: tuple[TrimDatum, ...]
    tables: dict[str, Any]
    inertia_ratio: list[dict[str, Any]]
    anchor_check: list[dict[str, Any]]
    scaling_check: list[dict[str, Any]]
    trim_check: list[dict[str, Any]]
    validation: dict[str, Any]
    trends: dict[str, Any]
    input_hashes: dict[str, str] = field(default_factory=dict)
    checks: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        prov = jsonable(self.model.tables.provenance)
        return jsonable({
            "reference_loading": self.model.tables.reference.name,
            "ref_alt_ft": self.model.tables.ref_alt_ft, "tau_f_s": self.model.tau_f_s,
            "anchors": list(self.model.tables.anchor_names),
            "tables": self.tables, "trim_fits": prov.get("trim_fits", {}),
            "inertia_ratio": self.inertia_ratio, "anchor_check": self.anchor_check,
            "scaling_check": self.scaling_check,
            "trim_check": self.trim_check, "validation": self.validation,
            "trends": self.trends, "provenance": prov, "input_hashes": self.input_hashes,
            "checks": self.checks,
        })


def _file_hashes(campaign: Campaign, entries: Sequence[RecordEntry]) -> dict[str, str]:
    out = {}
    for p in [campaign.path, *(campaign.record_path(e) for e in entries)]:
        try:
            out[Path(p).name] = "sha256:" + hashlib.sha256(Path(p).read_bytes()).hexdigest()
        except OSError:
            continue
    return out


def _reference_altitude(pms: Sequence[StitchPointModel]) -> float:
    alts = sorted({p.alt_ft for p in pms})
    return alts[len(alts) // 2]


def campaign_points(campaign: Campaign) -> list[str]:
    """The campaign's points as ``"TP/loading"`` (how refusals name what is missing)."""
    return [f"{tp}/{t.loading}" for tp, t in campaign.test_points.items()]


def check_stitchable(point_models: Sequence[ResultPointModel | Mapping[str, Any]], campaign: Campaign,
                     reference_loading: str = "heavy") -> StitchTables:
    """The fast part of :func:`stitch_campaign`, before any record is read: every axis has an
    accepted anchor, the longitudinal anchors trim, and the stitched model trims at every
    breakpoint (tables from the point models' own LSS grids, without the trim shots). Returns
    those tables; raises FlightIdError ``stitch_refused`` naming the point models, or the
    ``stitch.*`` error of a malformed point model."""
    if reference_loading not in campaign.loadings:
        raise FlightIdError("stitch.unknown_loading", f"reference loading {reference_loading!r} "
                            f"not in the manifest ({', '.join(campaign.loadings)})",
                            field="reference_loading")
    reference = campaign.loadings[reference_loading]
    pms = point_models_from_results({"point_models": list(point_models)}, campaign.loadings)
    h_ref = _reference_altitude(pms)
    tables = build_tables(pms, reference, ref_alt_ft=h_ref,
                          expected_points=campaign_points(campaign))
    model = StitchedModel(tables)
    for name, v, cell in zip(tables.anchor_names, tables.anchor_vtas_ftps,
                             tables.provenance["cells"]):
        try:
            model.trim(float(v), alt_ft=h_ref, loading=reference)
        except FlightIdError as err:
            lon = cell["longitudinal"]
            src = lon.get("point_model") or f"{lon['status']} longitudinal cells"
            raise refused(f"cannot stitch: the stitched model does not trim at {name} "
                          f"({src}): {err.problem.message}") from None
    return tables


def regression_check(validation: Mapping[str, Mapping[str, Any]],
                     baseline_jrms: Mapping[str, float] | None, source: str) -> dict[str, Any]:
    """Validation J_rms against the build with all anchors (``baseline_jrms`` {record: J_rms},
    ``source`` saying where it comes from): a record is flagged when its J_rms rises by more
    than :data:`JRMS_RISE_LIMIT`. Without a baseline the check says so and flags nothing."""
    if baseline_jrms is None:
        return {"available": False, "source": None, "limit_percent": 100.0 * JRMS_RISE_LIMIT,
                "records": {}, "flagged": [],
                "note": "no regression check: the J_rms of the build with all anchors is not "
                        f"available ({source})"}
    records = {}
    for name, v in validation.items():
        j, b = v.get("jrms"), baseline_jrms.get(name)
        rise = (j / b - 1.0) if (j is not None and b) else None
        records[name] = {"jrms": j, "baseline_jrms": b,
                         "rise_percent": None if rise is None else 100.0 * rise,
                         "flag": rise is not None and rise > JRMS_RISE_LIMIT}
    flagged = [n for n, r in records.items() if r["flag"]]
    note = (f"J_rms rose by more than {100 * JRMS_RISE_LIMIT:.0f} % over the build with all "
            f"anchors in {', '.join(flagged)}" if flagged
            else f"no validation J_rms rose by more than {100 * JRMS_RISE_LIMIT:.0f} % over the "
                 "build with all anchors")
    missing = [n for n, r in records.items() if r["baseline_jrms"] is None]
    if missing:
        note += f"; no baseline for {', '.join(missing)}"
    return {"available": True, "source": source, "limit_percent": 100.0 * JRMS_RISE_LIMIT,
            "records": records, "flagged": flagged, "note": note}


def stitch_campaign(point_models: Sequence[ResultPointModel | Mapping[str, Any]], campaign: Campaign,
                    campaign_dir: str | Path | None = None, *, reference_loading: str = "heavy",
                    tau_f_s: float = 1.0, use_measured_lss: bool = False,
                    trend_kias: Sequence[float] | None = None,
                    progress: Progress | None = None,
                    all_anchor_jrms: Mapping[str, float] | None = None,
                    all_anchor_source: str = "not given") -> StitchResult:
    """Build, check, validate and trend the stitched model of a campaign (module docstring).

    ``point_models``: :class:`flightid.results.PointModel` or their results.json dicts (both axes of a point merge; a missing
    axis is bridged, :func:`flightid.stitch.tables.build_tables`). ``campaign``: the loaded
    manifest (record paths relative to ``campaign.root``; ``campaign_dir`` is kept for the call
    signature of the pipeline and must, if given, be that folder). ``reference_loading`` names a
    manifest loading. ``all_anchor_jrms`` ({validation record: J_rms} of the build with every
    point model, ``all_anchor_source`` saying which) is the baseline of the regression flags
    (:func:`regression_check`); when every campaign point gives both axes this build is that
    baseline. Checks before anything is exported (``checks``): :func:`check_stitchable` before
    any record is read, then every anchor's linearization within :data:`ANCHOR_TOLERANCE` of
    its point model. Raises FlightIdError ``stitch_refused`` naming the point models when a
    check fails, ``stitch.*`` with the field at fault for bad input.
    """
    if campaign_dir is not None and Path(campaign_dir).resolve() != Path(campaign.root).resolve():
        raise FlightIdError("stitch.bad_campaign_dir", f"campaign_dir {campaign_dir} is not the "
                            f"manifest folder {campaign.root}", field="campaign_dir")
    say = progress or (lambda _msg: None)
    check_stitchable(point_models, campaign, reference_loading)
    reference = campaign.loadings[reference_loading]
    pms = point_models_from_results({"point_models": list(point_models)}, campaign.loadings)
    say(f"stitch: {len(pms)} point models "
        f"({', '.join(f'{p.test_point}/{p.loading.name}' for p in pms)})")
    data = campaign_trim_data(campaign, use_measured_lss, progress)
    say(f"stitch: {sum(d.source == 'trim_shot' for d in data)} trim shots, "
        f"{sum(d.source == 'lss' for d in data)} LSS windows")
    h_ref = _reference_altitude(pms)
    tables = build_tables(pms, reference, ref_alt_ft=h_ref,
                          trim_shots=[d.shot() for d in data],
                          expected_points=campaign_points(campaign))
    model = StitchedModel(tables, tau_f_s=tau_f_s)
    say(f"stitch: tables at {reference.name}, {h_ref:.0f} ft: anchors "
        f"{', '.join(tables.anchor_names)}; trim grid {tables.trim_vtas_ftps.size} speeds")
    if tables.provenance["bridged"]:
        say("stitch: cells bridged from the accepted anchors: "
            + ", ".join(tables.provenance["bridged"]))
    from flightid.stitch.tables import repurpose_lss
    lon_anchors = {c["longitudinal"]["point_model"] for c in tables.provenance["cells"]
                   if c["longitudinal"]["status"] == "anchor"}
    model_lss = [p for pm in pms if pm.axis_id("longitudinal") in lon_anchors
                 for p in repurpose_lss(baseline(pm, reference, h_ref))]
    figs = table_figures(tables, data, model_lss)
    checks = anchor_check(model, pms, reference, h_ref)
    say("stitch: anchor linearizations vs baselined point models, worst "
        + ", ".join(f"{c['test_point']} {100 * c['max_rel_error']:.3f} %" for c in checks))
    bad = [c for c in checks if not c["max_rel_error"] <= ANCHOR_TOLERANCE]
    if bad:
        raise refused("the stitched model does not reproduce "
                      + ", ".join(f"{c['test_point']}/{c['identified_loading']} ({c['worst']} "
                                  f"{100 * c['max_rel_error']:.2f} %)" for c in bad)
                      + f" within {100 * ANCHOR_TOLERANCE:g} % at its anchor")
    trim_check = []
    for d in data:
        if abs(d.values["alt_ft"] - h_ref) > 1000.0:
            continue
        st = model.trim(d.values["vtas_ftps"], alt_ft=d.values["alt_ft"], loading=d.loading,
                        gamma_deg=d.values["gamma_deg"])
        trim_check.append({"record": d.record, "source": d.source, "loading": d.loading.name,
                           "kias": d.kias, "alt_ft": d.values["alt_ft"],
                           "gamma_deg": d.values["gamma_deg"],
                           "alpha_measured_deg": d.values["alpha_deg"],
                           "alpha_stitched_deg": st.alpha_deg,
                           "de_measured_deg": d.values["de_deg"], "de_stitched_deg": st.de_deg})
    validation = fly_validation_records(model, campaign, progress)
    bad_j = [n for n, v in validation.items() if not math.isfinite(v["jrms"])]
    if bad_j:
        raise refused(f"the stitched model diverges in the validation records {', '.join(bad_j)}")
    complete = not tables.provenance["bridged"] and all(
        pm.axes == AXES for pm in pms) and {f"{p.test_point}/{p.loading.name}" for p in pms} >= set(
        campaign_points(campaign))
    if complete:
        all_anchor_jrms = {n: v["jrms"] for n, v in validation.items()}
        all_anchor_source = "this build: every point model of the campaign is an anchor"
    regression = regression_check(validation, all_anchor_jrms, all_anchor_source)
    if regression["flagged"]:
        say(f"stitch: regression flag: {regression['note']}")
    result_checks = {
        "anchor": {"tolerance_percent": 100.0 * ANCHOR_TOLERANCE, "ok": True,
                   "worst_percent": max((100.0 * c["max_rel_error"] for c in checks), default=0.0)},
        "bridged": list(tables.provenance["bridged"]),
        "regression": regression, "export_enabled": True,
    }
    tables.provenance["checks"] = result_checks  # travels with the export
    trends = campaign_trends(model, list(campaign.loadings.values()), trend_kias)
    say(f"stitch: trends at {len(trends['kias'])} airspeeds")
    used = [e for e in campaign.records
            if e.maneuver in ("trim", "lss") or str(e.extra.get("validation")).lower() == "true"]
    return StitchResult(model=model, point_models=tuple(pms), trim_data=tuple(data),
                        tables=figs, inertia_ratio=inertia_ratios(pms), anchor_check=checks,
                        scaling_check=scaling_check(model, pms),
                        trim_check=trim_check, validation=validation, trends=trends,
                        input_hashes=_file_hashes(campaign, used), checks=result_checks)


def export_all(result: StitchResult, out_dir: str | Path,
               input_hashes: Mapping[str, str] | None = None) -> dict[str, Path]:
    """Write ``stitched.json``, ``stitched.h5`` and the CSV folder ``stitched_csv/`` into
    ``out_dir`` (atomic writes). ``input_hashes`` (name -> hash) are recorded in the
    provenance, merged over the campaign files hashed by :func:`stitch_campaign`."""
    d = Path(out_dir)
    d.mkdir(parents=True, exist_ok=True)
    hashes = {**result.input_hashes, **dict(input_hashes or {})}
    return {"json": export_stitched(result.model, d / "stitched.json", input_hashes=hashes),
            "hdf5": export_stitched(result.model, d / "stitched.h5", input_hashes=hashes),
            "csv": export_stitched(result.model, d / "stitched_csv", fmt="csv",
                                   input_hashes=hashes)}


def truth_point_models(truth: Mapping[str, Any]) -> list[dict[str, Any]]:
    """results.json-style point-model dicts from a synthetic campaign's ``truth.json`` (the
    exact linearizations of its identification conditions): for tests and demonstrations."""
    out = []
    for cid, c in truth.get("conditions", {}).items():
        if c.get("role") != "identification":
            continue
        for axis in ("longitudinal", "lateral"):
            names = LON_DERIVATIVES if axis == "longitudinal" else LAT_DERIVATIVES
            out.append({"test_point": cid, "loading": c["loading"], "axis": axis,
                        "parameters": {k: {"value": float(c[axis][k])} for k in names
                                       if k in c[axis]},
                        "trim": {k: v for k, v in c["trim"].items()
                                 if isinstance(v, (int, float)) and not isinstance(v, bool)},
                        "source": {"model_id": f"truth-{cid}-{axis}", "reviewer": "truth.json",
                                   "approved_at": None}})
    return out


__all__ = ["ANCHOR_TOLERANCE", "JRMS_RISE_LIMIT", "StitchResult", "TrimDatum",
           "VALIDATION_OUTPUTS_BY_AXIS", "anchor_check", "anchored_axes", "campaign_points",
           "check_stitchable", "regression_check", "scaling_check",
           "campaign_trends", "campaign_trim_data", "export_all", "inertia_ratios",
           "stitch_campaign", "steady_point", "table_figures", "truth_point_models",
           "fly_validation_records"]
