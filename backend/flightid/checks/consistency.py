"""Kinematic data-consistency checks (paper Section II.B, Eqs. 1-3; docs/method.md §6).

Each check forms the composite frequency response between two signals that kinematics relates and
fits ``K exp(-tau s)`` with the CIFER cost (:mod:`flightid.identify.tfit`) over the coherent band
(gamma^2 >= 0.6). Every ratio is written (sensor under test) / (reconstruction), so K is the scale
of the sensor under test and tau > 0 means it LAGS the reconstruction:

===========  =====================================  ==================================
check        response fitted                         expected
===========  =====================================  ==================================
``pitch``    q / (s theta)                           K = 1, tau = 0  (paper Eq. 2)
``roll``     p / (s (phi - psi sin Theta0))          K = 1, tau = 0
``yaw``      r / (s psi cos Theta0)                  K = 1, tau = 0
``alpha``    s (V0^2/U0) alpha / wdot_kin            alpha scale, alpha lag (paper Eq. 3)
``beta``     s V0 beta / vdot_kin                    beta scale, beta lag
===========  =====================================  ==================================

with ``wdot_kin = az + U0 q - g sin(Theta0) theta - (W0/U0) (ax - W0 q - g cos(Theta0) theta)``
and ``vdot_kin = ay - U0 r + W0 p + g cos(theta) sin(phi)`` (rad, ft/s, ft/s^2; theta and phi
the logged total attitudes), ``V0^2 = U0^2 + W0^2``. The textbook relations write w = U0 alpha and
v = U0 beta and has no u term; the vanes measure alpha = atan(w/u) and beta = asin(v/V), so
d(alpha) = (U0 dw - W0 du) / V0^2 and d(beta) = dv / V0, which is what the two checks compare.
On noise-free data of an earlier campaign the textbook form gave K_alpha 0.995 at 300 KIAS
and 0.990 at 200 KIAS (alpha0 4 and 11 deg), K_beta 0.996 and 0.973; this one K_alpha 0.999 at
both, K_beta 0.999 and 0.992. The gravity term of vdot is kept nonlinear because the yaw
sweeps bank the aircraft by up to 18-24 deg, where g cos(Theta0) phi overstates it: on the
noise-free TP1 yaw sweeps of quick seed 1 (200 KIAS) K_beta is 0.992 with it, 0.985 with the
linear term. The paper reports wdot/(s U0 alpha) = 1.05 e^(-0.0453 s), the opposite ratio:
invert K and negate tau to compare. Channels in record units: angles deg, rates deg/s,
accelerations ft/s^2 (specific force, body axes, at the cg).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import CubicSpline

from flightid.conventions import DEG, G_FTPS2
from flightid.errors import FlightIdError
from flightid.identify.cost import MIN_COHERENCE
from flightid.identify.tfit import TransferFunctionFit, fit_response
from flightid.spectral import BAND_RADPS, at_trim_ends, flowpath_spectra, records_dt_s
from flightid.spectral.composite import N_WINDOWS, composite_responses
from flightid.spectral.response import FrequencyResponse
from flightid.spectral.spectra import OVERLAP, WINDOW, channels_of, record_name

TAU_BOUNDS_S: tuple[float, float] = (-0.5, 0.5)
"""A time skew may have either sign."""
J_ACCEPTABLE: float = 100.0
"""CIFER cost up to which a check's K and tau are trusted (docs/method.md §7: J <= 100 acceptable)."""
CHECKS = ("pitch", "roll", "yaw", "alpha", "beta")
_RATE_CHECKS = {"pitch": "q", "roll": "p", "yaw": "r"}
CHECKS_BY_AXIS: dict[str, tuple[str, ...]] = {
    "pitch": ("pitch", "alpha"), "flaperon": ("pitch", "alpha"), "roll": ("roll",),
    "yaw": ("roll", "yaw", "beta"),
}
"""Which checks each sweep axis excites (record metadata ``axis``)."""
_NEEDS = {
    "pitch": ("q", "theta"),
    "roll": ("p", "phi", "psi"),
    "yaw": ("r", "psi"),
    "alpha": ("alpha", "az", "ax", "q", "theta"),
    "beta": ("beta", "ay", "r", "p", "phi", "theta"),
}
EXPECTED = {"pitch": "q gyro: K = 1, tau = q skew", "roll": "p gyro: K = 1, tau = p skew",
            "yaw": "r gyro: K = 1, tau = r skew",
            "alpha": "alpha vane: K = alpha scale, tau = vane filter delay - az skew "
                     "(q advanced by the pitch check's tau when it ran)",
            "beta": "beta vane: K = beta scale, tau = vane filter delay - ay skew "
                    "(p, r advanced by the roll and yaw checks' tau when they ran)"}


@dataclass(frozen=True)
class ConsistencyResult:
    """One check: K and tau (ms) with Cramer-Rao bounds, cost J, fit band (rad/s), the measured
    response (sensor / reconstruction, already divided or multiplied by s) and the fit."""

    check: str
    K: float
    K_cr: float
    tau_ms: float
    tau_cr_ms: float
    cost: float
    band_radps: tuple[float, float]
    response: FrequencyResponse
    fit: TransferFunctionFit

    @property
    def scale_error_percent(self) -> float:
        return 100.0 * (self.K - 1.0)

    @property
    def acceptable(self) -> bool:
        """J <= ``J_ACCEPTABLE``: the fit describes the data."""
        return bool(self.cost <= J_ACCEPTABLE)

    def to_dict(self, response: bool = True) -> dict[str, Any]:
        """JSON-ready: K, tau_ms, bounds, J, band, meaning; with ``response`` the measured response
        and the fitted K e^(-tau s) on the same grid (``fit_response``: re/im lists)."""
        out: dict[str, Any] = {
            "check": self.check, "K": self.K, "K_cr": self.K_cr, "tau_ms": self.tau_ms,
            "tau_cr_ms": self.tau_cr_ms, "cost": self.cost,
            "scale_error_percent": self.scale_error_percent, "acceptable": self.acceptable,
            "band_radps": list(self.band_radps), "expected": EXPECTED[self.check],
        }
        if response:
            out["response"] = self.response.to_dict()
            fit = self.fit.response(self.response.freq_radps)
            out["fit_response"] = {"re": fit.real.tolist(), "im": fit.imag.tolist()}
        return out


@dataclass(frozen=True)
class ConsistencyReport:
    """All checks run on a set of records, with the trim used (``U0_ftps``, ``W0_ftps``,
    ``Theta0_deg``), the record names and the rate shifts (ms) applied before the vane checks.
    ``report["alpha"]`` is one :class:`ConsistencyResult`."""

    checks: dict[str, ConsistencyResult]
    U0_ftps: float
    W0_ftps: float
    Theta0_deg: float
    records: tuple[str, ...] = ()
    rate_shifts_ms: dict[str, float] = field(default_factory=dict)

    def __getitem__(self, check: str) -> ConsistencyResult:
        return self.checks[check]

    def __contains__(self, check: object) -> bool:
        return check in self.checks

    def to_dict(self, response: bool = True) -> dict[str, Any]:
        return {"checks": {k: v.to_dict(response) for k, v in self.checks.items()},
                "U0_ftps": self.U0_ftps, "W0_ftps": self.W0_ftps, "Theta0_deg": self.Theta0_deg,
                "records": list(self.records), "rate_shifts_ms": dict(self.rate_shifts_ms)}


def trim_from_records(records: Sequence[object]) -> tuple[float, float, float]:
    """(U0_ftps, W0_ftps, Theta0_deg): record means of u, w (else vtas cos/sin alpha) and theta."""
    chans = [channels_of(r) for r in records]

    def mean(name: str) -> float | None:
        vals = [np.asarray(c[name], float) for c in chans if isinstance(c, Mapping) and name in c]
        return float(np.mean(np.concatenate(vals))) if len(vals) == len(chans) else None

    u, w, vt, al, th = (mean(n) for n in ("u", "w", "vtas", "alpha", "theta"))
    if u is None or w is None:
        if vt is None or al is None:
            raise FlightIdError("missing_channel", "give U0_ftps: the records have neither u, w nor "
                                "vtas, alpha", channel="u")
        u, w = vt * np.cos(al * DEG), vt * np.sin(al * DEG)
    if th is None:
        raise FlightIdError("missing_channel", "give Theta0_deg: the records have no theta",
                            channel="theta")
    return float(u), float(w), float(th)


def _ddt(x: np.ndarray, dt_s: float) -> np.ndarray:
    """Central-difference derivative (one-sided at the ends), frequency response
    D(w) = j sin(w dt) / dt with no phase lag: :func:`_ddt_correction` undoes it exactly."""
    return np.gradient(x, dt_s)


def _ddt_correction(freq_radps: np.ndarray, dt_s: float) -> np.ndarray:
    """j w / D(w) = w dt / sin(w dt): multiply a response whose INPUT was differentiated by
    :func:`_ddt` by 1 / this, one whose OUTPUT was, by this."""
    x = freq_radps * dt_s
    return x / np.sin(x)


def _derived(rec: Mapping[str, ArrayLike], U0: float, th0: float, W0: float,
             dt_s: float) -> dict[str, np.ndarray]:
    """The signals each check compares, both sides with nearly flat spectra.

    The integrated side (attitude, U0 alpha, U0 beta) is differentiated in the time domain rather
    than multiplying its response by s afterwards: an H1 estimate of q/theta ~ s is biased low by
    several dB at each window's lowest frequencies (the Hann main lobe reaches down where theta's
    power, ~ 1/w^2 of q's, dominates), while q/(d theta/dt) ~ 1 is flat across the lobe.
    """
    c = {k: np.asarray(v, dtype=float) for k, v in rec.items()}
    out: dict[str, np.ndarray] = {}
    if {"q", "theta"} <= c.keys():
        out["q"], out["s_theta"] = c["q"], _ddt(c["theta"], dt_s)
    if {"p", "phi", "psi"} <= c.keys():
        out["p"], out["s_phi_kin"] = c["p"], _ddt(c["phi"] - c["psi"] * np.sin(th0), dt_s)
    if {"r", "psi"} <= c.keys():
        out["r"], out["s_psi_kin"] = c["r"], _ddt(c["psi"] * np.cos(th0), dt_s)
    V0sq = U0 * U0 + W0 * W0
    if set(_NEEDS["alpha"]) <= c.keys():
        out["s_w_alpha"] = _ddt(V0sq / U0 * c["alpha"] * DEG, dt_s)
        udot = c["ax"] - W0 * c["q"] * DEG - G_FTPS2 * np.cos(th0) * c["theta"] * DEG
        out["wdot_kin"] = (c["az"] + U0 * c["q"] * DEG - G_FTPS2 * np.sin(th0) * c["theta"] * DEG
                           - W0 / U0 * udot)
    if set(_NEEDS["beta"]) <= c.keys():
        out["s_v_beta"] = _ddt(np.sqrt(V0sq) * c["beta"] * DEG, dt_s)
        out["vdot_kin"] = (c["ay"] - U0 * c["r"] * DEG + W0 * c["p"] * DEG
                           + G_FTPS2 * np.cos(c["theta"] * DEG) * np.sin(c["phi"] * DEG))
    return out


# check -> (sensor under test, reconstruction). The H1 estimate is biased low by noise on its
# INPUT, so the spectral input is always the less noisy side at the high end of the band, the
# other side being the output: the differentiated signal (noise ~ w) is the output, H1 = (diff'd)
# / (other), then turned into sensor / reconstruction.
_PAIRS = {
    "pitch": ("q", "s_theta"),
    "roll": ("p", "s_phi_kin"),
    "yaw": ("r", "s_psi_kin"),
    "alpha": ("s_w_alpha", "wdot_kin"),
    "beta": ("s_v_beta", "vdot_kin"),
}


def advance(x: np.ndarray, dt_s: float, shift_s: float) -> np.ndarray:
    """``x`` advanced by ``shift_s`` (s): value at t is x(t + shift), cubic interpolation, the
    ends held (undoes a skew of ``shift_s``; docs/method.md §6: shift the channel by tau)."""
    if shift_s == 0.0:
        return x
    t = np.arange(x.size) * dt_s
    return CubicSpline(t, x)(np.clip(t + shift_s, 0.0, t[-1]))


def _check(c: str, derived: Sequence[dict[str, np.ndarray]], dt: float,
           band_radps: tuple[float, float], min_coherence: float, n_windows: int, window: str,
           overlap: float, pad_ends: bool) -> ConsistencyResult:
    sensor, recon = _PAIRS[c]
    # spectral input: the undifferentiated side; output: the differentiated one
    x, y = (recon, sensor) if sensor.startswith("s_") else (sensor, recon)
    spectra = flowpath_spectra(derived, dt, [x, y], band_radps=band_radps, n_windows=n_windows,
                               window=window, overlap=overlap, pad_ends=pad_ends)
    r = composite_responses(spectra, [x], [y])[(y, x)]
    h = r.response * _ddt_correction(r.freq_radps, dt)  # undo the central difference
    ratio = h if y == sensor else 1.0 / h  # sensor / reconstruction
    resp = FrequencyResponse(r.freq_radps, ratio, r.coherence, r.random_error,
                             recon.replace("s_", "s*"), sensor.replace("s_", "s*"), "direct",
                             r.windows_s, "", "", "ordinary", (), r.flagged)
    fit = fit_response(resp.freq_radps, resp.response, resp.coherence, 0, 0,
                       min_coherence=min_coherence, tau_bounds_s=TAU_BOUNDS_S)
    return ConsistencyResult(
        c, fit.K, float(fit.cr[0]), 1e3 * fit.tau_s, 1e3 * float(fit.cr[-1]), fit.cost,
        (float(fit.points.freq_radps[0]), float(fit.points.freq_radps[-1])), resp, fit,
    )


def kinematic_checks(
    records: Sequence[object],
    dt_s: float | None = None,
    *,
    U0_ftps: float | None = None,
    Theta0_deg: float | None = None,
    W0_ftps: float | None = None,
    checks: Sequence[str] | None = None,
    correct_rate_skews: bool = True,
    band_radps: tuple[float, float] = BAND_RADPS,
    min_coherence: float = MIN_COHERENCE,
    n_windows: int = N_WINDOWS,
    window: str = WINDOW,
    overlap: float = OVERLAP,
) -> ConsistencyReport:
    """Run the checks of ``checks`` (default: every check whose channels all records hold) on the
    records analysed together (``Record`` objects or dicts of channels in record units).

    ``dt_s`` None takes the Records' sample time; trim values not given come from
    :func:`trim_from_records`. Each check's response is composited over ``n_windows`` windows and
    fitted as K e^(-tau s) (CIFER cost, tau in ``TAU_BOUNDS_S``) over its longest band with
    coherence >= ``min_coherence``.

    ``correct_rate_skews`` (default; docs/method.md §6, "shift the channel by tau"): the rate checks
    of ``checks`` run first; each rate whose check is acceptable (J <= ``J_ACCEPTABLE``) is
    advanced by its tau before the alpha/beta checks, so their tau is the vane lag relative to the
    accelerometers alone (``rate_shifts_ms`` in the report). It matters: in wdot_kin az and U0 q
    nearly cancel, so a 15 ms gyro skew left in q takes about 15 ms off the alpha vane delay the
    check finds (synthetic campaign, 45 ms filter: 26-30 ms as is, 39-50 ms corrected). With
    False, or without the rate checks in ``checks``, the vane checks use the rates as logged.

    Choose the records per axis: pitch sweeps for pitch and alpha, roll sweeps for roll, yaw
    sweeps for yaw and beta (:data:`CHECKS_BY_AXIS`); a check on an axis that was not excited fits
    noise (large J, ``acceptable`` False).
    """
    if not records:
        raise FlightIdError("no_records", "no records given")
    dt = records_dt_s(records, dt_s)
    if U0_ftps is None or Theta0_deg is None or W0_ftps is None:
        u0, w0, th = trim_from_records(records)
        U0_ftps = u0 if U0_ftps is None else U0_ftps
        W0_ftps = w0 if W0_ftps is None else W0_ftps
        Theta0_deg = th if Theta0_deg is None else Theta0_deg
    th0 = Theta0_deg * DEG
    chans = [c for c in (channels_of(r) for r in records) if isinstance(c, Mapping)]
    if len(chans) != len(records):
        raise FlightIdError("bad_record", "consistency checks need records with named channels")
    derived = [_derived(c, U0_ftps, th0, W0_ftps, dt) for c in chans]
    have = set.intersection(*(set(d) for d in derived))
    todo = [c for c in CHECKS if set(_PAIRS[c]) <= have] if checks is None else list(checks)
    for c in todo:
        if c not in _PAIRS:
            raise FlightIdError("bad_check", f"unknown check {c!r}; known: {CHECKS}", field="checks")
        if not set(_PAIRS[c]) <= have:
            missing = next(n for n in _NEEDS[c] if not all(n in ch for ch in chans))
            raise FlightIdError("missing_channel", f"check {c!r} needs channels {_NEEDS[c]}",
                                channel=missing)
    if not todo:
        raise FlightIdError("no_checks", "the records hold the channels of no kinematic check")
    # the derived signals are plain dicts: sweeps keep their padded ends through them
    args = (dt, band_radps, min_coherence, n_windows, window, overlap, at_trim_ends(records))
    out = {c: _check(c, derived, *args) for c in todo if c in _RATE_CHECKS}
    shifts = {}
    if correct_rate_skews:
        shifts = {_RATE_CHECKS[c]: 1e-3 * r.tau_ms for c, r in out.items() if r.acceptable}
    vane = [c for c in todo if c not in _RATE_CHECKS]
    if vane:
        if shifts:
            fixed = [{**c, **{k: advance(np.asarray(c[k], float), dt, v) for k, v in shifts.items()
                              if k in c}} for c in chans]
            derived = [_derived(c, U0_ftps, th0, W0_ftps, dt) for c in fixed]
        out.update({c: _check(c, derived, *args) for c in vane})
    return ConsistencyReport({c: out[c] for c in todo}, float(U0_ftps), float(W0_ftps),
                             float(Theta0_deg),
                             tuple(record_name(r, i) for i, r in enumerate(records)),
                             {k: 1e3 * v for k, v in shifts.items()})
