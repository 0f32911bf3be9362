"""Sensor corrections from the kinematic consistency checks (docs/method.md §6).

The checks of :mod:`flightid.checks.consistency` give, per record, a scale factor K and a time
shift tau of each sensor against the kinematics. :func:`combine_checks` pools the records of one
test point (inverse-variance weighted means); :func:`corrections_from` turns the pooled checks
into the :class:`SensorCorrections` the identification applies: the rate-gyro lags (pitch, roll,
yaw checks) are removed from the rate responses, the vane scale factors (alpha, beta checks)
divide the vane responses, and the vane lags start the Pade sensor delays ``tau_alpha`` /
``tau_beta``. A check is used only when its cost is at most :data:`CHECK_J_MAX` and its result
is significant (the thresholds below).

Examples
--------
>>> c = SensorCorrections(lag_s={"q": 0.02}, scale={"alpha": 1.05})
>>> float(abs(c.response_factor("q", [1.0])[0]))
1.0
>>> round(float(abs(c.response_factor("alpha", [1.0])[0])), 4)
0.9524
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flightid.interpolation import delayed

CHECK_J_MAX: float = 50.0
LAG_SIGNIFICANCE: float = 1.5
"""A gyro lag is removed when it exceeds this many Cramer-Rao bounds (rate-gyro skews of 10-20
ms sit near 2 bounds on 75-s sweeps)."""
SCALE_SIGNIFICANCE: float = 3.0
SCALE_J_MAX: float = 20.0
"""A vane scale factor is applied only when it differs from 1 by more than 3 bounds and the check
fits well: the alpha/beta checks compare the vane (air-relative) with inertial kinematics, so
turbulence biases K by a few percent (on the synthetic campaign K_alpha = 0.97-0.99 for a true
1.02); a wrong scale would bias every vane response."""
RATE_CHECKS: Mapping[str, str] = {"pitch": "q", "roll": "p", "yaw": "r"}
VANE_CHECKS: Mapping[str, str] = {"alpha": "alpha", "beta": "beta"}


@dataclass(frozen=True)
class SensorCorrections:
    """What the consistency checks found at one test point.

    ``lag_s``: rate-gyro lags (s) to remove from q, p, r; ``scale``: vane scale factors of alpha,
    beta (measured / true); ``vane_lag_s``: vane lags (s), start values of the Pade delays.
    """

    lag_s: dict[str, float] = field(default_factory=dict)
    scale: dict[str, float] = field(default_factory=dict)
    vane_lag_s: dict[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"lag_s": self.lag_s, "scale": self.scale, "vane_lag_s": self.vane_lag_s}

    def response_factor(self, output: str, freq_radps: Any) -> np.ndarray:
        """Multiply a measured output/input response by this to correct the sensor: e^{+j w lag}
        for a lagging rate gyro, 1/K for a vane scale factor."""
        w = np.asarray(freq_radps, dtype=float)
        f = np.exp(1j * w * self.lag_s.get(output, 0.0))
        return f / self.scale.get(output, 1.0)

    def correct_signal(self, output: str, time_s: Any, x: Any) -> np.ndarray:
        """A measured time history corrected the same way (lag removed by interpolation)."""
        t, x = np.asarray(time_s, dtype=float), np.asarray(x, dtype=float)
        lag = self.lag_s.get(output, 0.0)
        if lag:
            x = delayed(t, x, -lag)
        return x / self.scale.get(output, 1.0)


@dataclass(frozen=True)
class CombinedCheck:
    """One check over several records: inverse-variance weighted K and tau (ms) and their
    bounds, the worst cost, and which records went in."""

    check: str
    K: float
    K_cr: float
    tau_ms: float
    tau_cr_ms: float
    cost: float
    records: tuple[str, ...]


def combine_checks(per_record: Sequence[Mapping[str, tuple[str, Any]]]
                   ) -> dict[str, CombinedCheck]:
    """Weighted means (weights 1/CR^2) of each check over the records that ran it (the
    per-record checks of one test point), instead of a second pass over the pooled records."""
    groups: dict[str, list[tuple[str, Any]]] = {}
    for res in per_record:
        for k, (name, c) in res.items():
            if np.isfinite(c.cost) and c.K_cr > 0 and c.tau_cr_ms > 0:
                groups.setdefault(k, []).append((name, c))
    out = {}
    for k, items in groups.items():
        wk = np.array([1.0 / c.K_cr**2 for _, c in items])
        wt = np.array([1.0 / c.tau_cr_ms**2 for _, c in items])
        out[k] = CombinedCheck(
            k, float(np.sum(wk * [c.K for _, c in items]) / wk.sum()), float(wk.sum() ** -0.5),
            float(np.sum(wt * [c.tau_ms for _, c in items]) / wt.sum()),
            float(wt.sum() ** -0.5), float(max(c.cost for _, c in items)),
            tuple(n for n, _ in items))
    return out


def corrections_from(checks: Mapping[str, Any]) -> SensorCorrections:
    """Sensor corrections from pooled checks (module docstring for the acceptance rule)."""
    lag, scale, vlag = {}, {}, {}
    for name, c in checks.items():
        ok = np.isfinite(c.cost) and c.cost <= CHECK_J_MAX
        if name in RATE_CHECKS and ok and abs(c.tau_ms) > LAG_SIGNIFICANCE * c.tau_cr_ms:
            lag[RATE_CHECKS[name]] = c.tau_ms / 1e3
        if name in VANE_CHECKS and ok:
            if abs(c.K - 1.0) > SCALE_SIGNIFICANCE * c.K_cr and c.cost <= SCALE_J_MAX:
                scale[VANE_CHECKS[name]] = c.K
            if c.tau_ms > LAG_SIGNIFICANCE * c.tau_cr_ms:
                vlag[VANE_CHECKS[name]] = c.tau_ms / 1e3
    return SensorCorrections(lag, scale, vlag)
