"""Test inputs of the synthetic flight test (``docs/method.md`` §12): piloted and
automated frequency sweeps, doublets, the longitudinal static stability (LSS) and steady heading
sideslip (SHSS) profiles, trim shots.

Every generator returns signals on the 64 Hz frame grid ``t = k / rate_hz`` as perturbations from
trim, in record units (stick and pedal in, injections and throttle in deg). A
:class:`Maneuver` bundles the reference signals of one record (:data:`INPUT_NAMES`) with its
metadata and, for LSS, SHSS and the lateral-directional sweeps, the targets of the pilot loops
that fly them (:class:`PilotTargets`, used by ``flightsim/simulate.py``).

Randomness (pilot irregularity, off-axis corrections) comes from the ``rng`` passed in, so a
record is reproducible from its seed; the off-axis corrections use their own generator so they
are independent of the sweep.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.signal
from numpy.typing import NDArray

from flightid.errors import FlightIdError

INPUT_NAMES: tuple[str, ...] = ("dlon", "dlat", "dped", "dthrt", "de_inj", "df_inj", "dh_inj")
"""Reference channels of every record: pilot stick/pedal (in), throttle (deg, from trim),
injections (deg)."""

C1_SWEEP: float = 4.0
C2_SWEEP: float = 0.0187
"""Exponential-sweep constants of docs/method.md §12.1 (T&R Eq. 5.16)."""


@dataclass(frozen=True)
class PilotTargets:
    """Targets of the pilot loops (per frame, shape (n,)); ``None`` = loop off.

    ``vtas_ftps``, ``theta_deg``: the speed-and-attitude loop on the stick (LSS, and the roll and
    yaw sweeps at constant targets); ``heading``: SHSS heading hold on the lateral stick (hold
    the heading at the start of the record).
    """

    vtas_ftps: NDArray[np.float64] | None = None
    theta_deg: NDArray[np.float64] | None = None
    heading_hold: bool = False


@dataclass(frozen=True)
class Maneuver:
    """One record's inputs: ``inputs`` maps every name of :data:`INPUT_NAMES` to an (n,) array
    (perturbation from trim, record units) on ``time_s`` (s, frame grid). ``maneuver`` and
    ``axis`` follow docs/formats.md §6; ``excited_input`` names the swept/stepped reference;
    ``extra`` carries manifest extras (e.g. LSS segments)."""

    name: str
    maneuver: str
    axis: str
    excited_input: str
    time_s: NDArray[np.float64]
    inputs: dict[str, NDArray[np.float64]]
    pilot: PilotTargets = field(default_factory=PilotTargets)
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def n_frames(self) -> int:
        return int(self.time_s.size)


def frame_time(duration_s: float, rate_hz: float = 64.0) -> NDArray[np.float64]:
    """Frame grid 0, 1/rate, ... up to ``duration_s`` inclusive (s)."""
    if not duration_s > 0.0:
        raise FlightIdError("maneuver_duration", "maneuver duration must be > 0 s",
                            field="duration_s")
    return np.arange(int(round(duration_s * rate_hz)) + 1) / rate_hz


def smooth_noise(n: int, rate_hz: float, corner_radps: float, rng: np.random.Generator
                 ) -> NDArray[np.float64]:
    """Zero-mean Gaussian noise of unit standard deviation, low-passed by a second-order
    Butterworth filter at ``corner_radps`` (band-limited pilot activity)."""
    b, a = scipy.signal.butter(2, corner_radps / (np.pi * rate_hz))
    warm = int(5 * rate_hz * 2 * np.pi / corner_radps)
    x = scipy.signal.lfilter(b, a, rng.standard_normal(n + warm))[warm:]
    return x / max(float(np.std(x)), 1e-12)


def _ramp(t: NDArray[np.float64], t0: float, t1: float) -> NDArray[np.float64]:
    """Smooth 0 -> 1 (raised cosine) between t0 and t1."""
    x = np.clip((t - t0) / max(t1 - t0, 1e-9), 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * x)


def _centering(phase_rad: NDArray[np.float64]) -> NDArray[np.float64]:
    """Amplitude factor 1/2 over a sweep's first half cycle (phase below pi), 1 after it.

    The rate-command loops make attitude the integral of the input: a sine started at full
    amplitude swings the attitude between 0 and twice its amplitude during the first cycle, and
    the flight path and airspeed follow that offset (a climb and a speed loss). With the first
    half cycle at half amplitude the attitude swings symmetrically about trim from the start
    (docs/method.md §12.2: symmetric about trim, within +-5-10 kt)."""
    return np.where(phase_rad < np.pi, 0.5, 1.0)


def piloted_sweep(duration_s: float, amplitude: float, rng: np.random.Generator, *,
                  omega_min_radps: float = 0.3, omega_max_radps: float = 16.0,
                  trim_s: float = 3.0, low_cycles: float = 2.0, taper_from_radps: float = 3.0,
                  amplitude_profile: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
                  rate_hz: float = 64.0) -> NDArray[np.float64]:
    """A piloted frequency sweep (docs/method.md §12.2): ``trim_s`` of trim, ``low_cycles`` long
    cycles near ``omega_min_radps`` (the first half cycle at half amplitude, :func:`_centering`),
    then a smooth (exponential in time) rise to
    ``omega_max_radps`` with pilot-like irregularity (+-15 % random frequency and +-15 % random
    amplitude variation), amplitude tapering as ``sqrt(taper_from/omega)`` above
    ``taper_from_radps``, a fade to trim and ``trim_s`` of trim at the end. ``amplitude`` is the
    peak input at low frequency (record units). ``amplitude_profile`` = (omega_radps, factor):
    the amplitude is also multiplied by ``factor`` interpolated (in log omega) at the
    instantaneous frequency, so a pilot can open up the stick where the attitude excursions
    allow it (:func:`flightid.flightsim.campaign` sizes it from the closed-loop responses)."""
    t = frame_time(duration_s, rate_hz)
    dt = 1.0 / rate_hz
    t_low = low_cycles * 2.0 * np.pi / omega_min_radps
    t_end = duration_s - trim_s
    t_rise = t_end - trim_s - t_low - 1.0
    if t_rise < 10.0:
        raise FlightIdError("maneuver_duration", f"a {duration_s:.0f} s record is too short for "
                            f"{low_cycles} cycles at {omega_min_radps} rad/s", field="duration_s")
    tau = np.clip((t - trim_s - t_low) / t_rise, 0.0, 1.0)
    omega = omega_min_radps * (omega_max_radps / omega_min_radps) ** (tau ** 1.3)
    omega = omega * (1.0 + 0.15 * smooth_noise(t.size, rate_hz, 0.5, rng) * (tau > 0))
    phase = np.cumsum(omega) * dt
    phase -= phase[np.searchsorted(t, trim_s)]
    envelope = amplitude * (1.0 + 0.15 * smooth_noise(t.size, rate_hz, 0.3, rng))
    envelope *= np.minimum(1.0, np.sqrt(taper_from_radps / omega))
    if amplitude_profile is not None:
        w_prof, factor = amplitude_profile
        envelope *= np.interp(np.log(omega), np.log(np.asarray(w_prof)), np.asarray(factor))
    envelope *= (t >= trim_s) * (1.0 - _ramp(t, t_end - 1.0, t_end)) * _centering(phase)
    return envelope * np.sin(np.maximum(phase, 0.0))


def automated_sweep(duration_s: float, amplitude: float, *, omega_min_radps: float = 0.3,
                    omega_max_radps: float = 16.0, trim_s: float = 3.0, dwell_cycles: float = 2.0,
                    fade_s: float = 2.0,
                    amplitude_profile: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
                    rate_hz: float = 64.0) -> NDArray[np.float64]:
    """Computer-generated sweep of docs/method.md §12.1: trim, ``dwell_cycles`` periods at
    ``omega_min_radps``, the exponential sweep ``w = w_min + K(t) (w_max - w_min)``,
    ``K = C2 (exp(C1 t/T_rec) - 1)`` over the rest of the record, amplitude fade in/out of
    ``fade_s``, the first half cycle at half amplitude (:func:`_centering`) and ``trim_s`` of trim
    at the end (deg). ``amplitude`` is the amplitude at
    ``omega_min_radps``; ``amplitude_profile`` = (omega_radps, factor) optionally schedules it with
    the instantaneous frequency (an amplitude table of the sweep generator, interpolated in
    log omega; constant when ``None``)."""
    t = frame_time(duration_s, rate_hz)
    dt = 1.0 / rate_hz
    t_dwell = dwell_cycles * 2.0 * np.pi / omega_min_radps
    t_rec = duration_s - 2.0 * trim_s - t_dwell
    if t_rec < 10.0:
        raise FlightIdError("maneuver_duration", f"a {duration_s:.0f} s record is too short for "
                            f"the automated sweep", field="duration_s")
    ts = np.clip(t - trim_s - t_dwell, 0.0, t_rec)
    K = C2_SWEEP * (np.exp(C1_SWEEP * ts / t_rec) - 1.0)
    omega = omega_min_radps + K * (omega_max_radps - omega_min_radps)
    phase = np.cumsum(omega) * dt
    phase -= phase[np.searchsorted(t, trim_s)]
    t_end = duration_s - trim_s
    env = amplitude * _ramp(t, trim_s, trim_s + fade_s) * (1.0 - _ramp(t, t_end - fade_s, t_end))
    if amplitude_profile is not None:
        w_prof, factor = amplitude_profile
        env = env * np.interp(np.log(omega), np.log(np.asarray(w_prof)), np.asarray(factor))
    return env * _centering(phase) * np.sin(np.maximum(phase, 0.0))


def doublet(duration_s: float, amplitude: float, width_s: float, *, start_s: float = 2.0,
            rise_s: float = 0.1, rate_hz: float = 64.0) -> NDArray[np.float64]:
    """Doublet (docs/method.md §12.3): +amplitude for ``width_s`` then -amplitude for ``width_s``
    from ``start_s``, with raised-cosine edges of ``rise_s`` (a pilot's finite rate); the
    1-1 :func:`multistep`."""
    return multistep(duration_s, amplitude, width_s, (1, 1), start_s=start_s, rise_s=rise_s,
                     rate_hz=rate_hz)


def steps_profile(t: NDArray[np.float64], levels: list[float], hold_s: float, move_s: float,
                  start_s: float) -> NDArray[np.float64]:
    """Piecewise-constant ``levels`` held ``hold_s`` each, joined by raised-cosine moves of
    ``move_s``, starting at 0 until ``start_s``."""
    out = np.zeros_like(t)
    prev, t0 = 0.0, start_s
    for level in levels:
        out += (level - prev) * _ramp(t, t0, t0 + move_s)
        prev, t0 = level, t0 + move_s + hold_s
    return out


def off_axis(n: int, sigma: float, rng: np.random.Generator, rate_hz: float = 64.0,
             corner_radps: float = 1.5) -> NDArray[np.float64]:
    """Small off-axis pilot corrections: band-limited noise of standard deviation ``sigma``,
    from an independent generator (uncorrelated with the sweep, docs/method.md §12.2)."""
    return sigma * smooth_noise(n, rate_hz, corner_radps, rng)


def zero_inputs(n: int) -> dict[str, NDArray[np.float64]]:
    return {name: np.zeros(n) for name in INPUT_NAMES}


@dataclass(frozen=True)
class LssSegment:
    """One stabilized LSS point: target true airspeed (ft/s), its fixed-throttle trim pitch
    attitude (deg) and stick (in, from trim), and the time window to average (s)."""

    vtas_ftps: float
    theta_deg: float
    dlon_in: float
    t_start_s: float
    t_end_s: float


def lss_profile(t: NDArray[np.float64], segments: list[LssSegment], move_s: list[float]
                ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Stick feed-forward (in), airspeed target (ft/s) and pitch-attitude target (deg) that move
    between the stabilized points with raised-cosine transitions of ``move_s`` (s) ending at
    each segment's start."""
    dlon = np.full_like(t, segments[0].dlon_in)
    vt = np.full_like(t, segments[0].vtas_ftps)
    th = np.full_like(t, segments[0].theta_deg)
    for prev, seg, mv in zip(segments[:-1], segments[1:], move_s):
        r = _ramp(t, seg.t_start_s - mv, seg.t_start_s)
        dlon += (seg.dlon_in - prev.dlon_in) * r
        vt += (seg.vtas_ftps - prev.vtas_ftps) * r
        th += (seg.theta_deg - prev.theta_deg) * r
    return dlon, vt, th


def multistep(duration_s: float, amplitude: float, unit_s: float,
              pattern: tuple[int, ...] = (3, 2, 1, 1), *, start_s: float = 2.0,
              rise_s: float = 0.1, rate_hz: float = 64.0) -> NDArray[np.float64]:
    """Multistep of alternating sign from ``start_s`` (docs/method.md §T4; the 3-2-1-1 of
    Klein & Morelli ch. 9 by default): step k lasts ``pattern[k] * unit_s`` at
    ``+-amplitude``, the first positive, with raised-cosine edges of ``rise_s``; trim after.
    ``pattern=(1, 1)`` is :func:`doublet` of width ``unit_s``."""
    t = frame_time(duration_s, rate_hz)
    if start_s + sum(pattern) * unit_s + rise_s > duration_s:
        raise FlightIdError("maneuver_duration", f"a {duration_s:g} s record is too short for "
                            f"the {'-'.join(map(str, pattern))} of {unit_s:g} s units",
                            field="duration_s")
    out = np.zeros_like(t)
    level, t0 = 0.0, start_s
    for k, n in enumerate(pattern):
        new = amplitude * (1.0 if k % 2 == 0 else -1.0)
        out += (new - level) * _ramp(t, t0, t0 + rise_s)
        level, t0 = new, t0 + n * unit_s
    return out - level * _ramp(t, t0, t0 + rise_s)
