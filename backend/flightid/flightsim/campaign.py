"""The synthetic flight-test campaign: what is flown, simulated and written (part of issue #3).

Contents (Section II.A of the paper, AIAA 2018-0525):

* identification points TP1-TP5 at 20,000 ft (200, 250, 300, 360, 420 KIAS) heavy and TP3 light
  (``TP3L``); per point two piloted sweeps of each pilot input (dlon, dlat, dped), two automated
  injected sweeps of each injection (df_inj, dh_inj), doublets in pitch, roll and yaw, one LSS
  (stabilized points at -20, -10, 0, +10, +20 kt, throttle fixed) and one SHSS record;
* trim shots every 20 KIAS from 180 to 440 KIAS at 20,000 ft (heavy);
* validation doublets between the points and at the other loading (275 and 330 KIAS heavy, 330
  KIAS light), marked ``validation = true`` in the manifest with their kias/alt_ft/loading.

``quick=True`` keeps TP1, TP3 and TP3L with all their records (the same design), three trim
shots and the 330 KIAS validation doublets.

Sweeps: piloted (dlon, dlat, dped; ``maneuvers.piloted_sweep``, 0.3-16 rad/s) and automated
injections (df_inj, dh_inj; ``maneuvers.automated_sweep``, 0.3-16 rad/s). Their amplitude is sized
on the closed-loop linear model (``SWEEP_LIMITS``): the low-frequency amplitude keeps the attitude
excursions within limits, and above it the amplitude grows with frequency (at most
``SWEEP_GROWTH_MAX`` times) as far as the responses allow, with every surface rate below
``SWEEP_RATE_FRACTION`` of its actuator's rate limit (which tapers the amplitude at high
frequency). Every sweep flies its first half cycle at half amplitude, so the attitude swings
about trim rather than about half its swing above it: at 300-420 KIAS the pitch sweeps lost up
to 15-26 kt without it (the climb of the first cycle), at most 16 kt with it (seed 0; docs/method.md
§12.2 asks +-5-10 kt, and the pilot's +-15 % amplitude irregularity leaves the rest).
Off-axis pilot corrections are band-limited noise from their own random stream; in the roll and
yaw sweeps the pilot also holds the trim airspeed and pitch attitude with the stick (the LSS
loop, see ``_maneuver``). Record lengths: sweeps 150 s (the paper's Fig. 4 sweep is
about 160 s: 2 cycles at 0.3 rad/s take 42 s, and a sweep that then rises to 16 rad/s in under
30 s passes the Dutch roll in about two of its time constants, too fast for a usable response
there), doublets 20 s, trim shots 10 s.

Outputs in ``out_dir``: ``campaign.toml`` (``flightid.io.campaign``), the records (one CSV each,
or one HDF5 file ``records.h5``), and ``truth.json``::

    seed, quick, alt_ft
    fcs:        config (FcsConfig: frame_rate_hz, transport_delay_frames, tau_alpha_s, tau_beta_s,
                actuator bandwidths/rate limits/position limits per surface de df da dh dr,
                washout_tau_s, dh_share, ari_enabled), schedule (qbar_psf and each gain K_* at the
                design points, interpolated linearly in qbar)
    sensors:    SensorSpec (rate_hz, alpha_scale, beta_scale, noise, bias, skew_s per channel in
                record units, accel_location_ft, accel2_location_ft) plus tau_alpha_s, tau_beta_s
                (the Eq. 4 Pade time constants of the vane filters: the alpha/beta delay truth)
    turbulence: DrydenSpec (sigma_u/v/w_ftps, L_u/v/w_ft, span_ft) or null
    pilot:      PilotGains of the LSS/SHSS pilot loops
    conditions: {condition id: {id, role (identification | validation | trim), alt_ft, kias,
                loading,
                trim: AirframeTrim.to_dict() (alpha_deg, theta_deg, de_deg, throttle_deg, thrust_lbf,
                      u0_ftps, w0_ftps, vtas_ftps, mach, qbar_psf, residual_max, x0, controls0..),
                longitudinal: Eq. 7 derivatives Xu Xw Xq Zu Zw Zq Mu Mw Mq Xde Xdf Xdt Zde Zdf
                      Zdt Mde Mdf Mdt (u, w ft/s; q rad/s; theta rad; surfaces deg; dT lbf) and
                      U0, W0 (ft/s), Theta0 (rad), g (ft/s^2),
                lateral: Eq. 8 derivatives Yv Yp Yr Lv Lp Lr Nv Np Nr Yda Ydh Ydr Lda Ldh Ldr Nda
                      Ndh Ndr (L, N primed) and U0, W0, Theta0, g, Vtot,
                modes: [{name, eigenvalue_real, eigenvalue_imag, damping, frequency_radps}]
                      (flightid.linear.modes names), gains: the scheduled FCS gains,
                closed_loop_eigenvalues: [[re, im], ...] of control_laws.closed_loop}}
    lss:        {test point: [{offset_kt, kias, vtas_ftps, theta_deg, alpha_deg, de_deg, df_deg,
                gamma_deg, throttle_deg, dlon_in, t_start_s, t_end_s}, ...]} (fixed-throttle trims)
    records:    {record name: {condition, maneuver, axis, excited_input, duration_s, amplitude
                (input units, low-frequency value for sweeps), lss_windows_s / shss_windows_s ..,
                pilot_hold: "vtas_theta" on the roll and yaw sweeps}}

Condition ids: TP1..TP5, TP3L (identification), V275, V330, V330L (validation), T180..T440
(trim shots); every id has its own entry (T300 and TP3, for example, hold the same trim).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from flightid.aircraft import F16_GEOMETRY, HEAVY, LIGHT, Loading
from flightid.conventions import G_FTPS2
from flightid.errors import FlightIdError
from flightid.flightsim import maneuvers as mv
from flightid.flightsim.airframe import Airframe, AirframeTrim, LinearAirframe
from flightid.flightsim.control_laws import (
    SURFACES,
    ClosedLoop,
    FcsConfig,
    FcsGains,
    GainSchedule,
    closed_loop,
    design_gains,
    make_schedule,
)
from flightid.flightsim.sensors import RECORD_UNITS, SensorSpec
from flightid.flightsim.simulate import PilotGains, SimCase, SimResult, simulate_batch
from flightid.jsonutil import jsonable
from flightid.physics.turbulence import DrydenSpec, mil8785c_spec

ALT_FT: float = 20000.0
TEST_POINTS: tuple[tuple[str, float, str], ...] = (
    ("TP1", 200.0, "heavy"), ("TP2", 250.0, "heavy"), ("TP3", 300.0, "heavy"),
    ("TP4", 360.0, "heavy"), ("TP5", 420.0, "heavy"), ("TP3L", 300.0, "light"))
VALIDATION: tuple[tuple[str, float, str], ...] = (
    ("V275", 275.0, "heavy"), ("V330", 330.0, "heavy"), ("V330L", 330.0, "light"))
GRID_ALT_FT: tuple[float, float] = (10000.0, 20000.0)
GRID_KIAS: tuple[float, float] = (220.0, 380.0)
"""The envelope of a grid campaign (``points``): altitudes and calibrated airspeeds within the
FCS schedule (qbar 160-490 psf) and below Mach 0.85."""
MAX_GRID_POINTS: int = 400
TRIM_SHOTS_KIAS: tuple[float, ...] = tuple(float(k) for k in range(180, 441, 20))
SCHEDULE_KIAS: tuple[float, ...] = (180.0, 200.0, 225.0, 250.0, 275.0, 300.0, 330.0, 360.0,
                                    390.0, 420.0, 440.0)
"""Airspeeds (20,000 ft, heavy) where the FCS gains are designed; scheduled on qbar between."""
LSS_OFFSETS_KT: tuple[float, ...] = (0.0, 10.0, 20.0, -10.0, -20.0)
SHSS_PEDAL_IN: tuple[float, ...] = (1.5, 3.0, 0.0, -1.5, -3.0, 0.0)
LOADINGS: dict[str, Loading] = {"heavy": HEAVY, "light": LIGHT}
SWEEP_INPUTS: dict[str, str] = {"dlon": "pitch", "dlat": "roll", "dped": "yaw",
                                "df_inj": "flaperon", "dh_inj": "roll"}
DOUBLET_INPUTS: dict[str, str] = {"pitch": "dlon", "roll": "dlat", "yaw": "dped"}

# Peak responses the sweep amplitudes are sized for (record units), from the closed-loop model.
SWEEP_LIMITS: dict[str, dict[str, float]] = {
    "dlon": {"alpha": 2.0, "q": 8.0, "theta": 6.0},
    "dlat": {"phi": 20.0, "p": 30.0, "beta": 2.0},
    "dped": {"beta": 3.0, "phi": 15.0, "r": 8.0},
    "df_inj": {"alpha": 1.5, "df": 5.0},
    "dh_inj": {"phi": 12.0, "p": 20.0, "beta": 1.5, "dh": 4.0},
}
SWEEP_GROWTH_MAX: float = 6.0
"""Largest factor by which a sweep's amplitude grows above its low-frequency value (where the
attitude limits of ``SWEEP_LIMITS`` bind) as the frequency rises and the excursions shrink: the
pilot opens up the stick, the injection generator follows its amplitude table."""
SWEEP_RATE_FRACTION: float = 0.7
"""Sweeps keep every surface rate below this fraction of its actuator rate limit (model
estimate; the +-15 % pilot irregularity and the off-axis inputs come on top)."""
DOUBLET_LIMITS: dict[str, dict[str, float]] = {
    "dlon": {"alpha": 2.0}, "dlat": {"p": 15.0}, "dped": {"beta": 2.0}}
DOUBLET_WIDTH_S: dict[str, float] = {"dlon": 0.8, "dlat": 1.0, "dped": 1.0}
OFF_AXIS_SIGMA: dict[str, float] = {"dlon": 0.04, "dlat": 0.01, "dped": 0.04}
"""Off-axis pilot corrections (in, 1-sigma, band-limited to 1.5 rad/s)."""


@dataclass(frozen=True)
class CampaignOptions:
    """Record lengths (s), sweep bands (rad/s), turbulence level and the quick switch."""

    quick: bool = False
    sweep_s: float = 150.0
    lss_hold_s: float = 10.0
    shss_hold_s: float = 8.0
    doublet_s: float = 20.0
    trim_s: float = 10.0
    piloted_omega_radps: tuple[float, float] = (0.3, 16.0)
    automated_omega_radps: tuple[float, float] = (0.3, 16.0)
    turbulence: str | None = "light"

    @classmethod
    def for_quick(cls, quick: bool) -> CampaignOptions:
        return cls(quick=True, lss_hold_s=8.0) if quick else cls()


@dataclass(frozen=True)
class Condition:
    """A flown condition: id, altitude (ft), KIAS, loading name, role (``identification``,
    ``validation`` or ``trim``)."""

    id: str
    alt_ft: float
    kias: float
    loading: str
    role: str


@dataclass(frozen=True)
class PlannedRecord:
    """A record to fly: name, condition, maneuver kind, axis, excited input, repeat index."""

    name: str
    condition: Condition
    maneuver: str
    axis: str
    excited_input: str
    repeat: int = 1


@dataclass(frozen=True)
class CampaignSummary:
    """What :func:`generate_campaign` wrote and how long each stage took (s)."""

    out_dir: Path
    manifest_path: Path
    truth_path: Path
    record_files: tuple[str, ...]
    record_names: tuple[str, ...]
    test_points: tuple[str, ...]
    n_records: int
    timings_s: dict[str, float] = field(default_factory=dict)


def grid_points(n: int) -> list[tuple[str, float, float, str]]:
    """``n`` test points (id, alt_ft, kias, loading) on a grid of altitudes and airspeeds over
    :data:`GRID_ALT_FT` x :data:`GRID_KIAS`, half heavy (``G001``...) and half light
    (``G001L``...); the heavy one first at each grid node."""
    if not 1 <= n <= MAX_GRID_POINTS:
        raise FlightIdError("bad_argument", f"points must be between 1 and {MAX_GRID_POINTS}, got {n}",
                            field="points")
    nodes = (n + 1) // 2
    n_alt = max(1, round(math.sqrt(nodes / 2)))
    n_kias = -(-nodes // n_alt)
    alts = np.linspace(*GRID_ALT_FT, n_alt) if n_alt > 1 else np.array([GRID_ALT_FT[1]])
    speeds = np.linspace(*GRID_KIAS, n_kias) if n_kias > 1 else np.array([300.0])
    out: list[tuple[str, float, float, str]] = []
    for k, (alt, kias) in enumerate((a, v) for a in alts for v in speeds):
        if k >= nodes:
            break
        for loading, suffix in (("heavy", ""), ("light", "L")):
            if len(out) < n:
                out.append((f"G{k + 1:03d}{suffix}", float(round(alt)), float(round(kias)), loading))
    return out


def plan_campaign(quick: bool = False, points: int | None = None) -> list[PlannedRecord]:
    """The records of the campaign (see the module docstring), in a fixed order; with
    ``points``, the test points of :func:`grid_points` instead of TP1-TP5 and TP3L, each with
    one sweep per input (instead of two), and the quick campaign's trim shots and validation."""
    grid = points is not None
    quick = quick or grid
    chosen = grid_points(points) if points is not None else [(tp, ALT_FT, kias, loading) for tp, kias, loading in TEST_POINTS
                                               if not quick or tp in ("TP1", "TP3", "TP3L")]
    plan: list[PlannedRecord] = []
    for tp, alt_ft, kias, loading in chosen:
        cond = Condition(tp, alt_ft, kias, loading, "identification")
        low = tp.lower()
        for inp, axis in SWEEP_INPUTS.items():
            for k in (1,) if grid else (1, 2):
                plan.append(PlannedRecord(f"{low}_sweep_{inp}_{k}", cond, "sweep", axis, inp, k))
        for axis, inp in DOUBLET_INPUTS.items():
            plan.append(PlannedRecord(f"{low}_doublet_{axis}", cond, "doublet", axis, inp))
        plan.append(PlannedRecord(f"{low}_lss", cond, "lss", "pitch", "dlon"))
        plan.append(PlannedRecord(f"{low}_shss", cond, "shss", "yaw", "dped"))
    shots = (200.0, 300.0, 420.0) if quick else TRIM_SHOTS_KIAS
    for kias in shots:
        cond = Condition(f"T{kias:.0f}", ALT_FT, kias, "heavy", "trim")
        plan.append(PlannedRecord(f"trim_{kias:.0f}kias", cond, "trim", "none", "none"))
    for vid, kias, loading in VALIDATION:
        if quick and vid == "V275":
            continue
        cond = Condition(vid, ALT_FT, kias, loading, "validation")
        for axis, inp in DOUBLET_INPUTS.items():
            plan.append(PlannedRecord(f"{vid.lower()}_doublet_{axis}", cond, "doublet", axis, inp))
    return plan


def _amplitude_at(cl: ClosedLoop, ref: str, limits: dict[str, float], omega_radps: np.ndarray,
                  envelope: np.ndarray, rate_limits_degps: dict[str, float] | None = None
                  ) -> np.ndarray:
    """Per frequency, the largest input amplitude whose responses (closed-loop model, times the
    sweep's amplitude ``envelope`` at each of ``omega_radps``) stay within ``limits`` and whose
    surface rates ``omega |surface/input|`` stay within ``rate_limits_degps`` (deg/s)."""
    amp = np.full(np.shape(omega_radps), np.inf)
    for out, lim in limits.items():
        gain = np.abs(cl.frequency_response(omega_radps, out, ref)) * envelope
        amp = np.minimum(amp, lim / np.maximum(gain, 1e-9))
    for surface, lim in (rate_limits_degps or {}).items():
        gain = omega_radps * np.abs(cl.frequency_response(omega_radps, surface, ref)) * envelope
        amp = np.minimum(amp, lim / np.maximum(gain, 1e-9))
    return amp


def _amplitude(cl: ClosedLoop, ref: str, limits: dict[str, float], omega_radps: np.ndarray,
               envelope: np.ndarray) -> float:
    """Largest input amplitude whose peak responses (closed-loop model, times the sweep's
    amplitude ``envelope`` over ``omega_radps``) stay within ``limits``."""
    return float(np.min(_amplitude_at(cl, ref, limits, omega_radps, envelope)))


def _sweep_profile(cl: ClosedLoop, ref: str, limits: dict[str, float], omega_radps: np.ndarray,
                   envelope: np.ndarray, fcs: FcsConfig) -> tuple[float, np.ndarray]:
    """Low-frequency amplitude and the relative amplitude profile of a sweep: at every frequency
    the largest input the response limits allow, with every surface rate below
    ``SWEEP_RATE_FRACTION`` of its actuator's rate limit (the data stay linear), but no more
    than ``SWEEP_GROWTH_MAX`` times the low-frequency input. The profile is made non-decreasing
    up to its peak and non-increasing after (a pilot's smooth envelope)."""
    rates = {s: SWEEP_RATE_FRACTION * r for s, r in zip(SURFACES, fcs.rate_limit_degps)}
    amp = _amplitude_at(cl, ref, limits, omega_radps, envelope, rates)
    base = float(amp[0])
    factor = np.minimum(amp / base, SWEEP_GROWTH_MAX)
    k = int(np.argmax(factor))
    factor[:k + 1] = np.minimum.accumulate(factor[:k + 1][::-1])[::-1]
    factor[k:] = np.minimum.accumulate(factor[k:])
    return base, factor


def _schedule(airframe: Airframe, fcs: FcsConfig) -> GainSchedule:
    trims = [airframe.trim(ALT_FT, k) for k in SCHEDULE_KIAS]
    gains = []
    for tr in trims:
        lin = airframe.linearize(tr)
        gains.append(design_gains(lin.longitudinal, lin.lateral, fcs))
    return make_schedule([tr.qbar_psf for tr in trims], gains)


def _lss_maneuver(name: str, airframe: Airframe, trim: AirframeTrim, gains: FcsGains,
                  sensors: SensorSpec, opts: CampaignOptions, rng_off: np.random.Generator
                  ) -> tuple[mv.Maneuver, list[dict[str, Any]]]:
    """LSS: fixed-throttle trims at the offsets of ``LSS_OFFSETS_KT``, flown by the pilot loops
    with a stick feed-forward equal to each trim's stick (FCS equilibrium) and a pitch-attitude
    target that includes the climb/dive needed to change speed (``-dV/dt / g``)."""
    hold = opts.lss_hold_s
    segs: list[mv.LssSegment] = []
    moves: list[float] = []
    t0 = 0.0
    prev_kt = 0.0
    info = []
    for off in LSS_OFFSETS_KT:
        tr = trim if off == 0.0 else airframe.trim(trim.alt_ft, trim.kias + off,
                                                   throttle_deg=trim.throttle_deg,
                                                   df_deg=trim.df_deg)
        # FCS equilibrium (q = 0): de_i = de0 + K_alpha s (alpha_i - alpha0) + K_theta dtheta
        dlon = (trim.de_deg - tr.de_deg + gains.K_alpha * sensors.alpha_scale
                * (tr.alpha_deg - trim.alpha_deg) + gains.K_theta
                * (tr.theta_deg - trim.theta_deg)) / gains.K_lon
        if segs:
            move = 5.0 + 0.25 * abs(off - prev_kt)
            moves.append(move)
            t0 += move
        segs.append(mv.LssSegment(tr.vtas_ftps, tr.theta_deg, float(dlon), t0, t0 + hold))
        info.append({"offset_kt": off, "kias": tr.kias, "vtas_ftps": tr.vtas_ftps,
                     "theta_deg": tr.theta_deg, "alpha_deg": tr.alpha_deg, "de_deg": tr.de_deg,
                     "df_deg": tr.df_deg, "gamma_deg": tr.gamma_deg,
                     "throttle_deg": tr.throttle_deg, "dlon_in": float(dlon),
                     "t_start_s": t0, "t_end_s": t0 + hold})
        t0 += hold
        prev_kt = off
    t = mv.frame_time(t0 + 1.0)
    dlon, v_ref, th_ref = mv.lss_profile(t, segs, moves)
    th_ref = th_ref - np.gradient(v_ref, t) / G_FTPS2 / np.deg2rad(1.0)
    ins = mv.zero_inputs(t.size)
    ins["dlon"] = dlon
    ins["dlat"] = mv.off_axis(t.size, OFF_AXIS_SIGMA["dlat"], rng_off)
    ins["dped"] = mv.off_axis(t.size, OFF_AXIS_SIGMA["dped"], rng_off)
    # the stabilized windows start 2 s after each segment's start (transients settled)
    windows = [[s.t_start_s + 2.0, s.t_end_s] for s in segs]
    extra = {"lss_windows_s": windows, "lss_throttle_fixed": True}
    return (mv.Maneuver(name, "lss", "pitch", "dlon", t, ins,
                        mv.PilotTargets(vtas_ftps=v_ref, theta_deg=th_ref), extra), info)


def _shss_maneuver(name: str, opts: CampaignOptions, rng_off: np.random.Generator) -> mv.Maneuver:
    """SHSS: pedal steps to ``SHSS_PEDAL_IN``, the lateral stick flown by the heading-hold loop."""
    hold, move = opts.shss_hold_s, 2.0
    duration = 2.0 + len(SHSS_PEDAL_IN) * (hold + move)
    t = mv.frame_time(duration)
    ins = mv.zero_inputs(t.size)
    ins["dped"] = mv.steps_profile(t, list(SHSS_PEDAL_IN), hold, move, 2.0)
    ins["dlon"] = mv.off_axis(t.size, OFF_AXIS_SIGMA["dlon"], rng_off)
    windows = [[2.0 + k * (hold + move) + move + 2.0, 2.0 + (k + 1) * (hold + move)]
               for k in range(len(SHSS_PEDAL_IN))]
    return mv.Maneuver(name, "shss", "yaw", "dped", t, ins, mv.PilotTargets(heading_hold=True),
                       {"shss_windows_s": windows, "shss_pedal_in": list(SHSS_PEDAL_IN)})


def _maneuver(rec: PlannedRecord, cl: ClosedLoop, trim: AirframeTrim, opts: CampaignOptions,
              rng_sweep: np.random.Generator, rng_off: np.random.Generator,
              fcs: FcsConfig = FcsConfig()) -> mv.Maneuver:
    """Sweep, doublet or trim shot of ``rec``, amplitudes sized on the closed loop ``cl``.

    In the lateral-directional sweeps (roll and yaw axes) the pilot also holds the trim airspeed
    and pitch attitude with the longitudinal stick (the LSS loop of ``PilotGains``), as sweep
    pilots do: left alone, the banks of a roll sweep (up to 20-30 deg) lose lift on average, and at
    300 KIAS the aircraft sank 640 ft, gained 18 ft/s and dropped its nose 1.9 deg over the
    record; that drift is the second-order part of the response the sweep then measured. With
    the hold (noise-free TP3) r/da comes within 0.87 dB / 6.0 deg of the small-signal truth,
    against 1.50 dB / 11.3 deg without, and p/da within 0.27 dB / 2.0 deg against 0.78 / 4.9."""
    inp = rec.excited_input
    if rec.maneuver == "sweep":
        piloted = inp in ("dlon", "dlat", "dped")
        lo, hi = opts.piloted_omega_radps if piloted else opts.automated_omega_radps
        w = np.geomspace(lo, hi, 60)
        # the actuator-rate bound of _sweep_profile is what tapers the amplitude at high
        # frequency, for the pilot as for the injection
        amp, factor = _sweep_profile(cl, inp, SWEEP_LIMITS[inp], w, np.ones_like(w), fcs)
        if piloted:
            sig = mv.piloted_sweep(opts.sweep_s, amp, rng_sweep, omega_min_radps=lo,
                                   omega_max_radps=hi, taper_from_radps=hi,
                                   amplitude_profile=(w, factor))
        else:
            sig = mv.automated_sweep(opts.sweep_s, amp, omega_min_radps=lo, omega_max_radps=hi,
                                     amplitude_profile=(w, factor))
        t = mv.frame_time(opts.sweep_s)
    elif rec.maneuver == "doublet":
        width = DOUBLET_WIDTH_S[inp]
        w = np.geomspace(0.3, 2.0 * np.pi / width, 30)
        amp = _amplitude(cl, inp, DOUBLET_LIMITS[inp], w, np.ones_like(w))
        sig = mv.doublet(opts.doublet_s, amp, width)
        t = mv.frame_time(opts.doublet_s)
    else:  # trim shot
        amp = 0.0
        t = mv.frame_time(opts.trim_s)
        sig = np.zeros(t.size)
    ins = mv.zero_inputs(t.size)
    for name, sigma in OFF_AXIS_SIGMA.items():
        if name != inp:
            ins[name] = mv.off_axis(t.size, sigma * (0.5 if rec.maneuver == "trim" else 1.0),
                                    rng_off)
    if inp in ins:
        ins[inp] = sig
    pilot = mv.PilotTargets()
    extra: dict[str, Any] = {"amplitude": amp}
    if rec.maneuver == "sweep" and rec.axis in ("roll", "yaw"):
        pilot = mv.PilotTargets(vtas_ftps=np.full(t.size, trim.vtas_ftps),
                                theta_deg=np.full(t.size, trim.theta_deg))
        extra["pilot_hold"] = "vtas_theta"
    return mv.Maneuver(rec.name, rec.maneuver, rec.axis, inp, t, ins, pilot, extra)


def _seed_streams(seed: int, index: int) -> tuple[np.random.Generator, np.random.Generator]:
    """Sweep-irregularity and off-axis generators of record ``index`` (independent streams)."""
    return (np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index, 0))),
            np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index, 1))))


def build_cases(seed: int = 0, quick: bool = False, fcs: FcsConfig = FcsConfig(),
                sensors: SensorSpec = SensorSpec(), opts: CampaignOptions | None = None,
                points: int | None = None) -> tuple[list[SimCase], list[PlannedRecord], dict[str, Any]]:
    """Trims, linearizations, gains and inputs of every record; returns the simulation cases,
    the plan and the truth document (without the simulated data). ``points``: a grid campaign
    (:func:`plan_campaign`)."""
    opts = opts or CampaignOptions.for_quick(quick or points is not None)
    plan = plan_campaign(quick, points)
    airframes = {name: Airframe(ld) for name, ld in LOADINGS.items()}
    schedule = _schedule(airframes["heavy"], fcs)
    turb: DrydenSpec | None = None if opts.turbulence is None else mil8785c_spec(
        ALT_FT, opts.turbulence, F16_GEOMETRY.span_ft)
    conditions: dict[str, dict[str, Any]] = {}
    cases: list[SimCase] = []
    truth_records: dict[str, Any] = {}
    lss_truth: dict[str, Any] = {}
    for index, rec in enumerate(plan):
        c = rec.condition
        af = airframes[c.loading]
        if c.id not in conditions:
            trim = af.trim(c.alt_ft, c.kias)
            lin: LinearAirframe = af.linearize(trim)
            gains = schedule.at(trim.qbar_psf)
            cl = closed_loop(lin.longitudinal, lin.lateral, gains, fcs, sensors.alpha_scale)
            lam = cl.eigenvalues()
            if np.max(lam.real) >= 0.0:
                raise FlightIdError("fcs_unstable", f"closed loop unstable at {c.id} "
                                    f"({c.kias:.0f} KIAS, {c.loading})", field="gains")
            conditions[c.id] = {"condition": c, "trim": trim, "lin": lin, "gains": gains,
                                "cl": cl}
        cd = conditions[c.id]
        rng_sweep, rng_off = _seed_streams(seed, index)
        if rec.maneuver == "lss":
            m, info = _lss_maneuver(rec.name, af, cd["trim"], cd["gains"], sensors, opts, rng_off)
            lss_truth[c.id] = info
        elif rec.maneuver == "shss":
            m = _shss_maneuver(rec.name, opts, rng_off)
        else:
            m = _maneuver(rec, cd["cl"], cd["trim"], opts, rng_sweep, rng_off, fcs)
        cases.append(SimCase(rec.name, af, cd["trim"], cd["gains"], m, turb, (seed, index)))
        truth_records[rec.name] = {"condition": c.id, "maneuver": rec.maneuver, "axis": rec.axis,
                                   "excited_input": rec.excited_input,
                                   "duration_s": float(m.time_s[-1]), **jsonable(m.extra)}
    truth = {
        "seed": seed, "quick": quick, "points": points, "alt_ft": ALT_FT,
        "fcs": {"config": asdict(fcs), "schedule": schedule.to_dict()},
        "sensors": {**sensors.to_dict(), "tau_alpha_s": fcs.tau_alpha_s,
                    "tau_beta_s": fcs.tau_beta_s},
        "turbulence": None if turb is None else asdict(turb),
        "pilot": asdict(PilotGains()),
        "conditions": {
            cid: {"id": cid, "role": d["condition"].role, "alt_ft": d["condition"].alt_ft,
                  "kias": d["condition"].kias, "loading": d["condition"].loading,
                  **d["lin"].to_dict(), "gains": d["gains"].as_dict(),
                  "closed_loop_eigenvalues": [[float(z.real), float(z.imag)]
                                              for z in np.sort_complex(d["cl"].eigenvalues())]}
            for cid, d in conditions.items()},
        "lss": lss_truth,
        "records": truth_records,
    }
    return cases, plan, truth


def _metadata(rec: PlannedRecord, seed: int, index: int) -> dict[str, str]:
    c = rec.condition
    meta = {"maneuver": rec.maneuver, "axis": rec.axis, "excited_input": rec.excited_input,
            "loading": c.loading, "kias": f"{c.kias:g}", "alt_ft": f"{c.alt_ft:g}",
            "seed": f"{seed}:{index}", "condition": c.id}
    if rec.excited_input == "none":
        # a trim shot excites nothing: no excited_input (docs/formats.md §7), not a channel "none"
        del meta["excited_input"]
    if c.role == "identification":
        meta["test_point"] = c.id
    if c.role == "validation":
        meta["validation"] = "true"
    return meta


def _output_dir(out_dir: str | Path) -> Path:
    """``out_dir``, created with its parents when missing (FlightIdError naming it if it cannot
    be)."""
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise FlightIdError("write_failed", f"cannot create {out}: {err}", file=str(out)) from None
    return out


def write_outputs(out_dir: str | Path, results: list[SimResult], plan: list[PlannedRecord],
                  cases: list[SimCase], truth: dict[str, Any], seed: int, fmt: str
                  ) -> tuple[Path, Path, list[str]]:
    """Records, manifest and truth.json into ``out_dir`` (created when missing)."""
    from flightid.aircraft import F16_VSS_ENVELOPE
    from flightid.io.campaign import Aircraft, RecordEntry, TestPoint, write_campaign
    from flightid.io.records import Record, atomic_write, write_csv, write_hdf5

    out_dir = _output_dir(out_dir)
    records: list[Record] = []
    entries: list[RecordEntry] = []
    files: list[str] = []
    for index, (res, rec, case) in enumerate(zip(results, plan, cases)):
        meta = _metadata(rec, seed, index)
        records.append(Record(res.name, res.time_s, res.channels,
                              {k: RECORD_UNITS[k] for k in res.channels}, meta))
        c = rec.condition
        extra: dict[str, Any] = {"kias": c.kias, "alt_ft": c.alt_ft, "condition": c.id,
                                 "seed": meta["seed"]}
        if c.role == "validation":
            extra["validation"] = True
        for key in ("lss_windows_s", "shss_windows_s"):
            if key in case.maneuver.extra:
                extra[key] = case.maneuver.extra[key]
        file = "records.h5" if fmt == "hdf5" else f"{res.name}.csv"
        entries.append(RecordEntry(
            file=file, test_point=c.id if c.role == "identification" else None,
            maneuver=rec.maneuver, axis=rec.axis,
            excited_input=None if rec.excited_input == "none" else rec.excited_input,
            loading=c.loading, name=res.name if fmt == "hdf5" else None, extra=extra))
    if fmt == "hdf5":
        write_hdf5(records, out_dir / "records.h5")
        files.append("records.h5")
    else:
        for r in records:
            write_csv(r, out_dir / f"{r.name}.csv")
            files.append(f"{r.name}.csv")
    points = {rec.condition.id: TestPoint(rec.condition.id, rec.condition.alt_ft,
                                          rec.condition.kias, rec.condition.loading)
              for rec in plan if rec.condition.role == "identification"}
    used = sorted({rec.condition.loading for rec in plan})
    manifest = write_campaign(out_dir / "campaign.toml",
                              aircraft=Aircraft(F16_GEOMETRY.name, F16_GEOMETRY, F16_VSS_ENVELOPE),
                              loadings=[LOADINGS[n] for n in used],
                              test_points=list(points.values()), records=entries)
    truth_path = out_dir / "truth.json"
    text = json.dumps(jsonable(truth), indent=1)
    atomic_write(truth_path, lambda tmp: tmp.write_text(text, encoding="utf-8"))
    return manifest, truth_path, files


def generate_campaign(out_dir: str | Path, *, seed: int = 0, quick: bool = False,
                      fmt: str = "csv", points: int | None = None) -> CampaignSummary:
    """Design, fly and write the synthetic campaign (see the module docstring) into ``out_dir``;
    deterministic for ``seed``. ``fmt`` is ``csv`` (one file per record) or ``hdf5`` (one file).
    ``points``: ``points`` test points on an altitude-airspeed grid, both loadings
    (:func:`grid_points`), instead of the campaign's own."""
    if fmt not in ("csv", "hdf5"):
        raise FlightIdError("bad_format", f"format {fmt!r} is not csv or hdf5", field="format")
    if points is not None:
        grid_points(points)  # a bad count fails before anything is written
    out = _output_dir(out_dir)  # before the simulation, so that a bad folder fails at once
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    cases, plan, truth = build_cases(seed, quick, points=points)
    timings["design"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    results = simulate_batch(cases)
    timings["simulate"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    manifest, truth_path, files = write_outputs(out, results, plan, cases, truth, seed, fmt)
    timings["write"] = time.perf_counter() - t0
    return CampaignSummary(out, manifest, truth_path, tuple(files), tuple(r.name for r in results),
                           tuple(sorted({p.condition.id for p in plan
                                         if p.condition.role == "identification"})),
                           len(results), timings)
