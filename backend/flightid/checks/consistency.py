"""Kinematic data-consistency checks (paper Section II.B, Eqs. 1-3; methods.md 6).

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
``alpha``    s U0 alpha / wdot_kin                   alpha scale, alpha lag (paper Eq. 3)
``beta``     s U0 beta / vdot_kin                    beta scale, beta lag
===========  =====================================  ==================================

with ``wdot_kin = az + U0 q - g sin(Theta0) theta`` and ``vdot_kin = ay - U0 r + W0 p + g cos(Theta0)
phi`` (rad, ft/s, ft/s^2; methods.md 6). The paper reports wdot/(s U0 alpha) = 1.05 e^(-0.0453 s) with
the opposite ratio; invert K and negate tau to compare. Channels in record units: angles deg, rates
deg/s, accelerations ft/s^2 (specific force, body axes, at the cg).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from flightid.conventions import DEG, G_FTPS2
from flightid.errors import FlightIdError
from flightid.identify.cost import MIN_COHERENCE
from flightid.identify.tfit import TransferFunctionFit, fit_response
from flightid.spectral.composite import N_WINDOWS, composite_responses, window_lengths
from flightid.spectral.response import FrequencyResponse
from flightid.spectral.spectra import OVERLAP, WINDOW, spectral_matrices

TAU_BOUNDS_S: tuple[float, float] = (-0.5, 0.5)
"""A time skew may have either sign."""
CHECKS = ("pitch", "roll", "yaw", "alpha", "beta")
_NEEDS = {
    "pitch": ("q", "theta"),
    "roll": ("p", "phi", "psi"),
    "yaw": ("r", "psi"),
    "alpha": ("alpha", "az", "q", "theta"),
    "beta": ("beta", "ay", "r", "p", "phi"),
}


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


def _derived(rec: Mapping[str, ArrayLike], U0: float, th0: float, W0: float) -> dict[str, np.ndarray]:
    c = {k: np.asarray(v, dtype=float) for k, v in rec.items()}
    out: dict[str, np.ndarray] = {}
    if {"q", "theta"} <= c.keys():
        out["q"], out["theta"] = c["q"], c["theta"]
    if {"p", "phi", "psi"} <= c.keys():
        out["p"], out["phi_kin"] = c["p"], c["phi"] - c["psi"] * np.sin(th0)
    if {"r", "psi"} <= c.keys():
        out["r"], out["psi_kin"] = c["r"], c["psi"] * np.cos(th0)
    if set(_NEEDS["alpha"]) <= c.keys():
        out["w_alpha"] = U0 * c["alpha"] * DEG
        out["wdot_kin"] = c["az"] + U0 * c["q"] * DEG - G_FTPS2 * np.sin(th0) * c["theta"] * DEG
    if set(_NEEDS["beta"]) <= c.keys():
        out["v_beta"] = U0 * c["beta"] * DEG
        out["vdot_kin"] = (c["ay"] - U0 * c["r"] * DEG + W0 * c["p"] * DEG
                           + G_FTPS2 * np.cos(th0) * c["phi"] * DEG)
    return out


# check -> (input channel, output channel, power of s multiplying the measured output/input ratio)
_PAIRS = {
    "pitch": ("theta", "q", -1),
    "roll": ("phi_kin", "p", -1),
    "yaw": ("psi_kin", "r", -1),
    "alpha": ("wdot_kin", "w_alpha", 1),
    "beta": ("vdot_kin", "v_beta", 1),
}


def kinematic_checks(
    records: Sequence[Mapping[str, ArrayLike]],
    dt_s: float,
    *,
    U0_ftps: float,
    Theta0_deg: float,
    W0_ftps: float = 0.0,
    checks: Sequence[str] | None = None,
    band_radps: tuple[float, float] = (0.3, 20.0),
    min_coherence: float = MIN_COHERENCE,
    n_windows: int = N_WINDOWS,
    window: str = WINDOW,
    overlap: float = OVERLAP,
) -> dict[str, ConsistencyResult]:
    """Run the checks of ``checks`` (default: every check whose channels all records hold)."""
    th0 = Theta0_deg * DEG
    derived = [_derived(r, U0_ftps, th0, W0_ftps) for r in records]
    if not derived:
        raise FlightIdError("no_records", "no records given")
    have = set.intersection(*(set(d) for d in derived))
    todo = [c for c in CHECKS if {_PAIRS[c][0], _PAIRS[c][1]} <= have] if checks is None else list(checks)
    for c in todo:
        if c not in _PAIRS:
            raise FlightIdError("bad_check", f"unknown check {c!r}; known: {CHECKS}", field="checks")
        if not {_PAIRS[c][0], _PAIRS[c][1]} <= have:
            raise FlightIdError("missing_channel", f"check {c!r} needs channels {_NEEDS[c]}",
                                channel=next(n for n in _NEEDS[c] if not all(n in r for r in records)))
    if not todo:
        raise FlightIdError("no_checks", "the records hold the channels of no kinematic check")
    names = sorted(have)
    wins = window_lengths([len(d[names[0]]) * dt_s for d in derived], band_radps, n_windows)
    spectra = spectral_matrices(derived, dt_s, wins, channels=names, band_radps=band_radps,
                                window=window, overlap=overlap)
    out = {}
    for c in todo:
        x, y, power = _PAIRS[c]
        r = composite_responses(spectra, [x], [y])[(y, x)]
        s_pow = (1j * r.freq_radps) ** power
        resp = FrequencyResponse(r.freq_radps, r.response * s_pow, r.coherence, r.random_error,
                                 f"s*{x}" if power < 0 else x,
                                 y if power < 0 else f"s*{y}", "direct", r.windows_s, "", "",
                                 "ordinary", (), r.flagged)
        fit = fit_response(resp.freq_radps, resp.response, resp.coherence, 0, 0,
                           min_coherence=min_coherence, tau_bounds_s=TAU_BOUNDS_S)
        out[c] = ConsistencyResult(
            c, fit.K, float(fit.cr[0]), 1e3 * fit.tau_s, 1e3 * float(fit.cr[-1]), fit.cost,
            (float(fit.points.freq_radps[0]), float(fit.points.freq_radps[-1])), resp, fit,
        )
    return out
