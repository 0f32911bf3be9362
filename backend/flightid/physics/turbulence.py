"""Dryden turbulence, MIL-F-8785C form (``docs/method.md`` §14.1).

Gust velocities ``u_g, v_g, w_g`` (ft/s, body axes, frozen field flown through at the true airspeed
V) and gust rates ``p_g, q_g, r_g`` (rad/s) come from white noise through the shaping filters::

    H_u(s) = sigma_u sqrt(2 L_u/(pi V)) / (1 + (L_u/V) s)
    H_v(s) = sigma_v sqrt(L_v/(pi V)) (1 + sqrt(3) (L_v/V) s) / (1 + (L_v/V) s)^2      (same for w)
    H_p(s) = sigma_w sqrt(0.8/V) (pi/(4 b))^(1/6) / (L_w^(1/3) (1 + (4 b/(pi V)) s))
    q_g(s) = -(s/V) / (1 + (4 b/(pi V)) s) w_g(s)         (q_g = -d w_g / dx)
    r_g(s) =  (s/V) / (1 + (3 b/(pi V)) s) v_g(s)         (r_g =  d v_g / dx)

Sign convention (the airframe's, ``flightsim/airframe.py``): the gust velocities are the velocity of
the air and the gust rates the equivalent rotation of the air, both subtracted from the body
velocity and rates. A frozen field flown through at V has ``d/dx = (1/V) d/dt`` along body x, so a
gust gradient ``d w_g/dx`` acts like a pitch rate ``-d w_g/dx`` of the air (hence the signs above;
MIL-F-8785C sources differ in sign with their conventions, section 14.1).

The filters expect white noise of unit one-sided PSD per rad/s: in discrete time with step dt they
are driven by Gaussian samples of variance pi/dt (section 14.1), discretized with a zero-order
hold. |H_p|^2 equals the p-gust spectrum of section 14.1.

Intensities: below 1000 ft AGL the low-altitude formulas from the wind at 20 ft (W20 = 15/30/45 kt
light/moderate/severe); above 2000 ft ``L = 1750 ft`` and sigma_u = sigma_v = sigma_w from
``HIGH_ALT_SIGMA_FTPS`` (a project choice, UNCONFIRMED against the MIL-F-8785C
probability-of-exceedance chart); linear interpolation of L and sigma in between.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import scipy.signal
from numpy.typing import NDArray

from flightid.conventions import KT_TO_FTPS
from flightid.errors import FlightIdError

GUST_NAMES: tuple[str, ...] = ("u", "v", "w", "p", "q", "r")
"""Order of the gust channels: u_g, v_g, w_g (ft/s), p_g, q_g, r_g (rad/s)."""

W20_KT: dict[str, float] = {"light": 15.0, "moderate": 30.0, "severe": 45.0}
"""Wind at 20 ft (kt) for the low-altitude intensities (MIL-F-8785C)."""

HIGH_ALT_SIGMA_FTPS: dict[str, float] = {"light": 1.5, "moderate": 5.0, "severe": 12.0}
"""Gust sigma above 2000 ft AGL (ft/s), project choice (UNCONFIRMED, see the module docstring)."""


@dataclass(frozen=True)
class DrydenSpec:
    """Turbulence intensities (ft/s), scale lengths (ft) and the wing span (ft, for the rates)."""

    sigma_u_ftps: float
    sigma_v_ftps: float
    sigma_w_ftps: float
    L_u_ft: float = 1750.0
    L_v_ft: float = 1750.0
    L_w_ft: float = 1750.0
    span_ft: float = 30.0

    def scaled(self, factor: float) -> DrydenSpec:
        """Same scale lengths, intensities times ``factor`` (0 turns turbulence off)."""
        return DrydenSpec(self.sigma_u_ftps * factor, self.sigma_v_ftps * factor,
                          self.sigma_w_ftps * factor, self.L_u_ft, self.L_v_ft, self.L_w_ft,
                          self.span_ft)


def mil8785c_spec(alt_agl_ft: float, level: str = "light", span_ft: float = 30.0) -> DrydenSpec:
    """MIL-F-8785C Dryden intensities and scale lengths at ``alt_agl_ft`` (section 14.1)."""
    if level not in W20_KT:
        raise FlightIdError("turbulence_level", f"turbulence level {level!r} is not one of "
                            f"{sorted(W20_KT)}", field="level")
    if not alt_agl_ft > 0.0:
        raise FlightIdError("turbulence_altitude", "altitude above ground must be > 0 ft",
                            field="alt_agl_ft")

    def low(h: float) -> tuple[float, float, float, float]:
        k = 0.177 + 0.000823 * h
        sigma_w = 0.1 * W20_KT[level] * KT_TO_FTPS
        return h / k**1.2, h, sigma_w / k**0.4, sigma_w   # L_uv, L_w, sigma_uv, sigma_w

    high = (1750.0, 1750.0, HIGH_ALT_SIGMA_FTPS[level], HIGH_ALT_SIGMA_FTPS[level])
    if alt_agl_ft <= 1000.0:
        L_uv, L_w, s_uv, s_w = low(alt_agl_ft)
    elif alt_agl_ft >= 2000.0:
        L_uv, L_w, s_uv, s_w = high
    else:
        f = (alt_agl_ft - 1000.0) / 1000.0
        L_uv, L_w, s_uv, s_w = (a + f * (b - a) for a, b in zip(low(1000.0), high))
    return DrydenSpec(s_uv, s_uv, s_w, L_uv, L_uv, L_w, span_ft)


@dataclass(frozen=True)
class ShapingFilters:
    """Continuous shaping filters (numerator, denominator in descending powers of s) per gust
    channel and the noise source each is driven by (0 = n_u, 1 = n_v, 2 = n_w, 3 = n_p)."""

    tf: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]]
    source: dict[str, int]


def shaping_filters(spec: DrydenSpec, vtas_ftps: float) -> ShapingFilters:
    """The section 14.1 shaping filters at true airspeed ``vtas_ftps`` (ft/s)."""
    V = float(vtas_ftps)
    if not V > 0.0:
        raise FlightIdError("turbulence_airspeed", "true airspeed must be > 0 ft/s",
                            field="vtas_ftps")
    b = spec.span_ft
    Tu, Tv, Tw = spec.L_u_ft / V, spec.L_v_ft / V, spec.L_w_ft / V
    ku = spec.sigma_u_ftps * np.sqrt(2.0 * spec.L_u_ft / (np.pi * V))
    kv = spec.sigma_v_ftps * np.sqrt(spec.L_v_ft / (np.pi * V))
    kw = spec.sigma_w_ftps * np.sqrt(spec.L_w_ft / (np.pi * V))
    kp = spec.sigma_w_ftps * np.sqrt(0.8 / V) * (np.pi / (4.0 * b)) ** (1 / 6) / spec.L_w_ft ** (1 / 3)
    num_v, den_v = kv * np.array([np.sqrt(3.0) * Tv, 1.0]), np.array([Tv * Tv, 2 * Tv, 1.0])
    num_w, den_w = kw * np.array([np.sqrt(3.0) * Tw, 1.0]), np.array([Tw * Tw, 2 * Tw, 1.0])
    Tq, Tr = 4.0 * b / (np.pi * V), 3.0 * b / (np.pi * V)
    tf = {
        "u": (np.array([ku]), np.array([Tu, 1.0])),
        "v": (num_v, den_v),
        "w": (num_w, den_w),
        "p": (np.array([kp]), np.array([4.0 * b / (np.pi * V), 1.0])),
        "q": (np.polymul(num_w, [-1.0 / V, 0.0]), np.polymul(den_w, [Tq, 1.0])),
        "r": (np.polymul(num_v, [1.0 / V, 0.0]), np.polymul(den_v, [Tr, 1.0])),
    }
    return ShapingFilters(tf=tf, source={"u": 0, "v": 1, "w": 2, "p": 3, "q": 2, "r": 1})


def dryden_gusts(spec: DrydenSpec, vtas_ftps: float, dt_s: float, n_samples: int,
                 rng: np.random.Generator) -> NDArray[np.float64]:
    """Gust time history, shape (n_samples, 6) in ``GUST_NAMES`` order (ft/s, rad/s).

    Four independent Gaussian noise streams of variance pi/dt drive the zero-order-hold
    discretized shaping filters; q_g and r_g share the w and v streams. The filters start at rest
    and a warm-up of 5 L/V seconds (at most 20000 samples) is discarded so the output is stationary.
    """
    filters = shaping_filters(spec, vtas_ftps)
    L_max = max(spec.L_u_ft, spec.L_v_ft, spec.L_w_ft)
    n_warm = int(min(20000, np.ceil(5.0 * L_max / vtas_ftps / dt_s)))
    noise = rng.standard_normal((n_warm + n_samples, 4)) * np.sqrt(np.pi / dt_s)
    out = np.empty((n_samples, 6))
    for j, (numd, dend) in enumerate(_discrete_filters(spec, float(vtas_ftps), float(dt_s))):
        source = noise[:, filters.source[GUST_NAMES[j]]]
        out[:, j] = scipy.signal.lfilter(numd, dend, source)[n_warm:]
    return out


@functools.lru_cache(maxsize=256)
def _discrete_filters(spec: DrydenSpec, vtas_ftps: float, dt_s: float
                      ) -> tuple[tuple[NDArray[np.float64], NDArray[np.float64]], ...]:
    """Zero-order-hold discretization of the shaping filters, in ``GUST_NAMES`` order; cached
    because every record of a flight condition uses the same ones (a campaign asks ~100 times)."""
    filters = shaping_filters(spec, vtas_ftps)
    out = []
    for name in GUST_NAMES:
        numd, dend, _ = scipy.signal.cont2discrete(filters.tf[name], dt_s, method="zoh")
        out.append((np.ravel(numd), np.asarray(dend)))
    return tuple(out)
