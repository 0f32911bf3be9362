"""Longitudinal static stability (LSS): trim gradients and the speed derivatives
(``docs/method.md`` §10, Eqs. 10-11 and Fig. 15 of the paper).

At neighbouring trim points (xdot = 0) the Eq. 7 equilibrium gives, per unit change of the
body-x velocity u (ft/s)::

    Xu = -(Xw dw/du + X_d dd/du ...) + g cos(Theta0) dtheta/du
    Zu = -(Zw dw/du + Z_d dd/du ...) + g sin(Theta0) dtheta/du
    Mu = -(Mw dw/du + M_d dd/du ...)

summed over the inputs d (de, df, dT). dtheta/du is in rad/(ft/s) inside these equations
(gradients are reported in deg/(ft/s) as in Fig. 15 and converted here), surface gradients in
deg/(ft/s), thrust in lbf/(ft/s), w and u = V cos(alpha), w = V sin(alpha) in ft/s.
The equations come as fixed values or as constraint dicts for
:func:`flightid.identify.structures.parameter_set` (the paper fixes Xu, Zu and constrains Mu).

Stabilized segments are found where the 2-s least-squares slopes of airspeed, alpha and theta
all stay below thresholds for at least ``min_duration_s``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flightid.conventions import DEG, G_FTPS2
from flightid.errors import FlightIdError
from flightid.identify.structures import derivative_name, reference_trim

DEFAULT_RATE_LIMITS: Mapping[str, float] = {"airspeed": 0.3, "alpha": 0.05, "theta": 0.1}
"""Largest steady rates: airspeed ft/s^2, alpha and theta deg/s."""


@dataclass(frozen=True)
class Segment:
    """A stabilized segment [start_s, end_s] (s)."""

    start_s: float
    end_s: float


def _sliding_slope(t: NDArray[np.float64], x: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    """Least-squares slope of x over a centred window of n samples (uniform t)."""
    k = np.arange(n) - (n - 1) / 2.0
    dt = t[1] - t[0]
    kernel = k[::-1] / (np.sum(k**2) * dt)
    slope = np.convolve(x, kernel, mode="same")
    half = n // 2
    slope[:half] = np.inf
    slope[x.size - half:] = np.inf
    return slope


def find_stabilized_segments(time_s: ArrayLike, signals: Mapping[str, ArrayLike],
                             rate_limits: Mapping[str, float] = DEFAULT_RATE_LIMITS,
                             min_duration_s: float = 8.0, slope_window_s: float = 2.0
                             ) -> list[Segment]:
    """Segments where the slope of every signal named in ``rate_limits`` stays below its limit.

    ``signals`` holds e.g. ``airspeed`` (ft/s), ``alpha`` and ``theta`` (deg) on a uniform
    ``time_s`` grid. The slope is the least-squares slope over ``slope_window_s``; the segment
    edges are pulled in by half a window so transients stay out.
    """
    t = np.asarray(time_s, dtype=float)
    if t.size < 3 or np.any(np.diff(t) <= 0):
        raise FlightIdError("lss_time", "LSS time must increase and hold at least 3 samples",
                            field="time_s")
    n = max(3, int(round(slope_window_s / (t[1] - t[0]))) | 1)
    steady = np.ones(t.size, dtype=bool)
    for name, limit in rate_limits.items():
        if name not in signals:
            raise FlightIdError("lss_signal", f"LSS record has no signal {name!r}", channel=name)
        steady &= np.abs(_sliding_slope(t, np.asarray(signals[name], dtype=float), n)) < limit
    segs = []
    edges = np.flatnonzero(np.diff(np.concatenate([[0], steady.astype(int), [0]])))
    half = (n // 2) * (t[1] - t[0])
    for a, b in zip(edges[::2], edges[1::2]):
        t0, t1 = t[a] + half, t[b - 1] - half
        if t1 - t0 >= min_duration_s:
            segs.append(Segment(float(t0), float(t1)))
    return segs


def average_segments(time_s: ArrayLike, signals: Mapping[str, ArrayLike],
                     segments: Sequence[Segment]) -> dict[str, NDArray[np.float64]]:
    """Mean of every signal over each segment (one value per segment)."""
    t = np.asarray(time_s, dtype=float)
    out = {}
    for name, x in signals.items():
        x = np.asarray(x, dtype=float)
        out[name] = np.array([x[(t >= s.start_s) & (t <= s.end_s)].mean() for s in segments])
    return out


@dataclass(frozen=True)
class Gradient:
    """Least-squares straight line ``y = intercept + slope u``; ``slope_stderr`` is the
    standard error of the slope (units of y per ft/s)."""

    slope: float
    slope_stderr: float
    intercept: float


def linear_gradient(u_ftps: ArrayLike, y: ArrayLike) -> Gradient:
    """Least-squares slope of ``y`` against ``u_ftps`` with its standard error."""
    u, y = np.asarray(u_ftps, dtype=float), np.asarray(y, dtype=float)
    if u.size < 2 or np.ptp(u) == 0:
        raise FlightIdError("lss_points", "trim gradients need at least two trim points at "
                            "different speeds")
    X = np.column_stack([np.ones_like(u), u - u.mean()])
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    dof = u.size - 2
    s2 = float(np.sum((y - X @ coef) ** 2) / dof) if dof > 0 else float("nan")
    se = float(np.sqrt(s2 / np.sum((u - u.mean()) ** 2)))
    return Gradient(float(coef[1]), se, float(coef[0] - coef[1] * u.mean()))


def trim_gradients(airspeed_ftps: ArrayLike, alpha_deg: ArrayLike, theta_deg: ArrayLike,
                   controls: Mapping[str, ArrayLike],
                   motion: Mapping[str, ArrayLike] | None = None) -> dict[str, Gradient]:
    """Fig. 15 gradients vs body-x velocity u = V cos(alpha) at the trim points.

    Keys ``"theta"`` (deg/(ft/s)), ``"w"`` ((ft/s)/(ft/s), w = V sin(alpha)) and one per control
    in ``controls`` (its units per ft/s), e.g. ``de``, ``df`` (deg), ``dT`` (lbf). ``motion``
    optionally holds segment means of the specific forces ``ax``, ``az`` (ft/s^2), the pitch rate
    ``q`` (deg/s) and the pitch acceleration ``qdot`` (deg/s^2); their gradients switch
    :func:`speed_derivative_constraints` to the specific-force form.
    """
    V, a = np.asarray(airspeed_ftps, dtype=float), np.asarray(alpha_deg, dtype=float) * DEG
    u, w = V * np.cos(a), V * np.sin(a)
    out = {"theta": linear_gradient(u, theta_deg), "w": linear_gradient(u, w)}
    out.update({k: linear_gradient(u, v) for k, v in controls.items()})
    out.update({k: linear_gradient(u, v) for k, v in (motion or {}).items()})
    return out


def _slope(g: Gradient | float) -> float:
    return g.slope if isinstance(g, Gradient) else float(g)


def speed_derivative_constraints(gradients: Mapping[str, Gradient | float], trim: Any,
                                 inputs: Sequence[str] = ("de", "df", "dT"),
                                 which: Sequence[str] = ("Xu", "Zu", "Mu")
                                 ) -> list[dict[str, Any]]:
    """Eq. 11 as constraint dicts ``{"parameter": "Mu", "equation": {"c0": ..., "Mw": ...}}``.

    ``gradients`` holds ``theta`` (deg/(ft/s)), ``w`` and one per input (missing inputs count
    as zero gradient, e.g. dT at fixed throttle).

    Specific-force form, used when ``gradients`` also holds ``ax``, ``az``, ``q`` and ``qdot``
    (:func:`trim_gradients` ``motion``): the Eq. 7 output equations give, at every segment mean,
    ``ax = Xu u + Xw w + Xq q + X_d d``, ``az = Zu u + Zw w + Zq q + Z_d d`` and
    ``qdot = Mu u + Mw w + Mq q + M_d d`` (perturbations; ax, az specific forces), so::

        Xu = d(ax)/du - Xw dw/du - Xq dq/du - X_d dd/du    (and Z, M alike, qdot for M)

    In stabilized flight ax = g sin(theta), az = -g cos(theta), q = qdot = 0 and this is Eq. 11
    exactly; when a segment is not quite stabilized (a residual climb, a load factor away from
    1 g, a slow pitch rate) the measured accelerations carry what the gravity terms of Eq. 11
    miss, so the gradients stay right. Accelerations in ft/s^2, q in deg/s, qdot in deg/s^2.
    """
    th = reference_trim(trim).Theta0_rad
    specific = all(k in gradients for k in ("ax", "az", "q", "qdot"))
    if specific:
        dq = _slope(gradients["q"]) * DEG
        c0 = {"X": _slope(gradients["ax"]), "Z": _slope(gradients["az"]),
              "M": _slope(gradients["qdot"]) * DEG}
    else:
        dth = _slope(gradients.get("theta", 0.0)) * DEG
        c0 = {"X": G_FTPS2 * np.cos(th) * dth, "Z": G_FTPS2 * np.sin(th) * dth, "M": 0.0}
    out = []
    for name in which:
        a = name[0]
        eq: dict[str, float] = {"c0": float(c0[a]), a + "w": -_slope(gradients["w"])}
        if specific:
            eq[a + "q"] = -dq
        for i in inputs:
            if i in gradients:
                eq[derivative_name(a, i)] = -_slope(gradients[i])
        out.append({"parameter": name, "equation": eq})
    return out


def speed_derivatives(gradients: Mapping[str, Gradient | float], derivatives: Mapping[str, float],
                      trim: Any, inputs: Sequence[str] = ("de", "df", "dT")
                      ) -> dict[str, float]:
    """Xu, Zu, Mu by Eq. 11 from the gradients and the other derivatives (Xw, Zde, ...)."""
    out = {}
    for c in speed_derivative_constraints(gradients, trim, inputs):
        eq = dict(c["equation"])
        c0 = eq.pop("c0")
        missing = [k for k in eq if k not in derivatives]
        if missing:
            raise FlightIdError("lss_derivatives", f"Eq. 11 for {c['parameter']} needs "
                                f"{missing}", field=missing[0])
        out[c["parameter"]] = c0 + sum(v * derivatives[k] for k, v in eq.items())
    return out


def specific_force_signals(time_s: ArrayLike, channels: Mapping[str, ArrayLike],
                           mass_slug: float, alpha_scale: float = 1.0,
                           ref_alt_ft: float | None = None) -> dict[str, NDArray[np.float64]]:
    """Per-sample inputs of the specific-force form of Eq. 11, referred to one air density.

    From record channels ``vtas`` (ft/s), ``alpha`` (deg, divided by ``alpha_scale``),
    ``theta`` (deg), ``h`` (ft), ``ax``, ``az`` (ft/s^2), ``q`` (deg/s), the surfaces (deg) and
    ``dT`` (lbf): ``airspeed``, ``alpha``, ``theta``, the controls, ``q``, ``qdot`` (deg/s^2, central
    differences) and ``ax``, ``az`` with their aerodynamic parts divided by
    ``sigma = rho(h)/rho(ref_alt_ft)`` (thrust ``dT/m`` kept as measured). Why: at fixed throttle
    the aircraft climbs or descends between LSS points (+-800 ft on the synthetic campaign), and
    the aerodynamic force scales with density at a given airspeed, which Eq. 7 has no term for;
    unreferred, that density change correlates with speed and biased Zu by 20-30 %.
    ``ref_alt_ft`` defaults to the mean altitude.
    """
    from flightid.physics.atmosphere import isa

    t = np.asarray(time_s, dtype=float)
    c = {k: np.asarray(v, dtype=float) for k, v in channels.items()}
    need = [k for k in ("vtas", "alpha", "theta", "h", "ax", "az", "q") if k not in c]
    if need:
        raise FlightIdError("lss_signal", f"the specific-force LSS form needs channels {need}",
                            channel=need[0])
    h0 = float(np.mean(c["h"])) if ref_alt_ft is None else float(ref_alt_ft)
    sigma = np.asarray(isa(c["h"]).density_slugft3) / float(isa(h0).density_slugft3)
    thrust = c["dT"] / mass_slug if "dT" in c else 0.0
    out = {"airspeed": c["vtas"], "alpha": c["alpha"] / alpha_scale, "theta": c["theta"],
           "q": c["q"], "qdot": np.gradient(c["q"], t) / sigma,
           "ax": (c["ax"] - thrust) / sigma + thrust, "az": c["az"] / sigma}
    for k in ("de", "df", "dT"):
        if k in c:
            out[k] = c[k]
    return out
