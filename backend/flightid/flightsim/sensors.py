"""Instrumentation of the synthetic flight test (``docs/method.md`` §14.2, values
UNCONFIRMED typical ones): what the 64 Hz data system logs, given the truth signals at the frame
instants (sample and hold of the faster simulation).

* alpha, beta vanes: scale factor (upwash), bias, noise, and the FCS filter of Eq. 4 (first-order
  Pade ``(-s + 2/tau)/(s + 2/tau)``, tau ~ 45 ms). The filter runs inside the simulation because
  the FCS feeds the filtered angles back; :func:`vane_reading` is the one place that forms the
  reading the FCS uses and the record logs.
* rate gyros, attitudes, accelerometers, airspeed, surfaces: noise, constant bias and a pure time
  skew per channel (``skew_s``; logged value at ``t`` = truth at ``t - skew``, cubic
  interpolation), so the kinematic consistency checks (docs/method.md §6) have something to
  find. The main accelerometer package sits at ``accel_location_ft`` (body axes from the cg, ft),
  a second normal accelerometer ``az2`` (and ``ax2``) at ``accel2_location_ft``.
* body velocities u, v, w from the measured airspeed and vane angles; udot, vdot, wdot
  reconstructed from the measured accelerations, rates and attitudes as the paper did,
  ``udot = ax - q w + r v - g sin(theta)``, ``vdot = ay - r u + p w + g cos(theta) sin(phi)``,
  ``wdot = az + q u - p v + g cos(theta) cos(phi)``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import scipy.interpolate
from numpy.typing import NDArray

from flightid.conventions import DEG, G_FTPS2, KT_TO_FTPS
from flightid.physics.atmosphere import isa

RECORD_UNITS: dict[str, str] = {
    "dlon": "in", "dlat": "in", "dped": "in", "dthrt": "deg",
    "de_inj": "deg", "df_inj": "deg", "dh_inj": "deg",
    "de": "deg", "df": "deg", "da": "deg", "dh": "deg", "dr": "deg", "dT": "lbf",
    "alpha": "deg", "beta": "deg", "vtas": "ft/s", "h": "ft", "mach": "-", "qbar": "lbf/ft^2",
    "phi": "deg", "theta": "deg", "psi": "deg", "p": "deg/s", "q": "deg/s", "r": "deg/s",
    "ax": "ft/s^2", "ay": "ft/s^2", "az": "ft/s^2", "ax2": "ft/s^2", "az2": "ft/s^2",
    "u": "ft/s", "v": "ft/s", "w": "ft/s", "udot": "ft/s^2", "vdot": "ft/s^2", "wdot": "ft/s^2",
}
"""Every logged channel and its unit (docs/formats.md §2), in the column order of the records."""


def _default_noise() -> dict[str, float]:
    g = G_FTPS2
    return {"p": 0.15, "q": 0.15, "r": 0.15, "phi": 0.08, "theta": 0.08, "psi": 0.08,
            "ax": 0.007 * g, "ay": 0.007 * g, "az": 0.007 * g, "ax2": 0.007 * g, "az2": 0.007 * g,
            "alpha": 0.1, "beta": 0.1, "vtas": 0.5 * KT_TO_FTPS, "h": 3.0,
            "de": 0.05, "df": 0.05, "da": 0.05, "dh": 0.05, "dr": 0.05, "dT": 10.0,
            "dlon": 0.002, "dlat": 0.002, "dped": 0.002, "dthrt": 0.01}


def _default_bias() -> dict[str, float]:
    return {"p": 0.1, "q": -0.12, "r": 0.08, "ax": 0.05, "ay": -0.04, "az": 0.08, "az2": -0.06,
            "ax2": 0.03, "alpha": 0.15, "beta": -0.1, "phi": 0.05, "theta": -0.05}


def _default_skew() -> dict[str, float]:
    return {"p": 0.015, "q": 0.015, "r": 0.015, "ax": 0.005, "ay": 0.005, "az": 0.005,
            "ax2": 0.005, "az2": 0.005, "vtas": 0.02}


@dataclass(frozen=True)
class SensorSpec:
    """Sensor truth. Noise: 1-sigma (record units); bias: constant offset (record units); skew:
    pure delay (s) of a logged channel relative to the attitudes; ``alpha_scale``/``beta_scale``:
    vane scale factors; accelerometer locations in body axes from the cg (ft, x fwd, y right,
    z down)."""

    rate_hz: float = 64.0
    alpha_scale: float = 1.02
    beta_scale: float = 1.0
    noise: dict[str, float] = field(default_factory=_default_noise)
    bias: dict[str, float] = field(default_factory=_default_bias)
    skew_s: dict[str, float] = field(default_factory=_default_skew)
    accel_location_ft: tuple[float, float, float] = (0.0, 0.0, 0.0)
    accel2_location_ft: tuple[float, float, float] = (6.0, 0.0, 0.5)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def quiet(self) -> SensorSpec:
        """The same sensors without noise (biases, skews, scale factors kept)."""
        return SensorSpec(self.rate_hz, self.alpha_scale, self.beta_scale, {}, dict(self.bias),
                          dict(self.skew_s), self.accel_location_ft, self.accel2_location_ft)


def vane_reading(filtered_scaled_deg: NDArray[np.float64], channel: str, spec: SensorSpec,
                 noise: NDArray[np.float64]) -> NDArray[np.float64]:
    """Vane reading (deg) the FCS uses and the record logs: the Pade-filtered scaled angle plus
    bias and ``noise`` (unit-variance samples, scaled here by the channel's sigma)."""
    return filtered_scaled_deg + spec.bias.get(channel, 0.0) + spec.noise.get(channel, 0.0) * noise


def skewed(values: NDArray[np.float64], rate_hz: float, skew_s: float) -> NDArray[np.float64]:
    """``values`` (..., n) delayed by ``skew_s`` (s) along the last axis, cubic interpolation;
    the first samples hold the initial value."""
    if skew_s == 0.0:
        return values
    t = np.arange(values.shape[-1]) / rate_hz
    spline = scipy.interpolate.CubicSpline(t, values, axis=-1)
    return spline(np.maximum(t - skew_s, 0.0))


def log_channels(truth: dict[str, NDArray[np.float64]], vanes: dict[str, NDArray[np.float64]],
                 refs: dict[str, NDArray[np.float64]], surfaces: dict[str, NDArray[np.float64]],
                 accel2: NDArray[np.float64], spec: SensorSpec, rng: np.random.Generator
                 ) -> dict[str, NDArray[np.float64]]:
    """The logged channels of one record (``RECORD_UNITS``), shape (n,) each.

    ``truth``: airframe outputs at the frame instants (record units, the accelerations at
    ``accel_location_ft``); ``vanes``: the alpha/beta readings used by the FCS (deg); ``refs``:
    pilot and injection signals (absolute stick, throttle in deg); ``surfaces``: actuator
    positions (deg); ``accel2``: specific force (n, 3) at ``accel2_location_ft``.
    """
    n = truth["theta"].shape[-1]

    def meas(name: str, value: NDArray[np.float64]) -> NDArray[np.float64]:
        v = skewed(np.asarray(value, dtype=float), spec.rate_hz, spec.skew_s.get(name, 0.0))
        sigma = spec.noise.get(name, 0.0)
        return v + spec.bias.get(name, 0.0) + (sigma * rng.standard_normal(n) if sigma else 0.0)

    out: dict[str, NDArray[np.float64]] = {}
    for name in ("dlon", "dlat", "dped", "dthrt"):
        out[name] = meas(name, refs[name])
    for name in ("de_inj", "df_inj", "dh_inj"):
        out[name] = np.asarray(refs[name], dtype=float).copy()
    for name in ("de", "df", "da", "dh", "dr"):
        out[name] = meas(name, surfaces[name])
    out["dT"] = meas("dT", truth["dT"])
    out["alpha"] = vanes["alpha"]
    out["beta"] = vanes["beta"]
    out["vtas"] = meas("vtas", truth["vtas"])
    out["h"] = meas("h", truth["h"])
    sound = isa(out["h"]).speed_of_sound_ftps
    out["mach"] = out["vtas"] / sound
    out["qbar"] = 0.5 * isa(out["h"]).density_slugft3 * out["vtas"] ** 2
    for name in ("phi", "theta", "psi", "p", "q", "r", "ax", "ay", "az"):
        out[name] = meas(name, truth[name])
    out["ax2"] = meas("ax2", accel2[:, 0])
    out["az2"] = meas("az2", accel2[:, 2])
    a, b, vt = out["alpha"] * DEG, out["beta"] * DEG, out["vtas"]
    out["u"] = vt * np.cos(a) * np.cos(b)
    out["v"] = vt * np.sin(b)
    out["w"] = vt * np.sin(a) * np.cos(b)
    p, q, r = out["p"] * DEG, out["q"] * DEG, out["r"] * DEG
    th, ph = out["theta"] * DEG, out["phi"] * DEG
    g = G_FTPS2
    out["udot"] = out["ax"] - q * out["w"] + r * out["v"] - g * np.sin(th)
    out["vdot"] = out["ay"] - r * out["u"] + p * out["w"] + g * np.cos(th) * np.sin(ph)
    out["wdot"] = out["az"] + q * out["u"] - p * out["v"] + g * np.cos(th) * np.cos(ph)
    return {name: out[name] for name in RECORD_UNITS}
