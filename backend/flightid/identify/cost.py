"""The CIFER frequency-response cost (``docs/method.md`` §7 and 8.2).

For one frequency response, over ``n_omega`` (default 20) log-spaced points of its fit band::

    J = (20 / n_omega) * sum_k W_gamma(w_k) * [ W_g (|T^|dB - |T|dB)^2 + W_p (phase^ - phase)^2 ]
    W_g = 1.0, W_p = 0.01745 (1 dB costs as much as 7.57 deg), W_gamma = [1.58 (1 - exp(-gamma^2))]^2

magnitudes in dB, phases in deg with the error wrapped to (-180, 180]. ``gamma^2`` is the
magnitude-squared coherence (not gamma^4: pyAircraftIden's slip). NAVFIT-like transfer-function
fits, DERIVID-like state-space fits and the kinematic consistency checks all use this module.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

W_G: float = 1.0
"""Magnitude weight (per dB^2)."""
W_P: float = 0.01745
"""Phase weight (per deg^2)."""
N_OMEGA: int = 20
"""Fit points per response."""
MIN_COHERENCE: float = 0.6
"""Default lower coherence limit of a fit band."""


def coherence_weight(coherence: ArrayLike) -> NDArray[np.float64]:
    """W_gamma = [1.58 (1 - exp(-gamma^2))]^2 for magnitude-squared coherence ``coherence``."""
    g2 = np.clip(np.asarray(coherence, dtype=float), 0.0, 1.0)
    return (1.58 * (1.0 - np.exp(-g2))) ** 2


def wrap_deg(angle_deg: ArrayLike) -> NDArray[np.float64]:
    """Wrap an angle (deg) into (-180, 180]."""
    a = np.asarray(angle_deg, dtype=float)
    return 180.0 - np.mod(180.0 - a, 360.0)


@dataclass(frozen=True)
class FitPoints:
    """A response sampled on its fit grid: what the CIFER cost compares a model against.

    ``freq_radps`` are the ``n_omega`` log-spaced points (rad/s); ``response`` the complex data
    there; ``coherence`` the magnitude-squared coherence there; ``weight`` = W_gamma.
    """

    freq_radps: NDArray[np.float64]
    response: NDArray[np.complex128]
    coherence: NDArray[np.float64]

    @property
    def weight(self) -> NDArray[np.float64]:
        return coherence_weight(self.coherence)

    @property
    def n_omega(self) -> int:
        return int(self.freq_radps.size)


def sample_response(
    freq_radps: ArrayLike,
    response: ArrayLike,
    coherence: ArrayLike,
    band_radps: tuple[float, float],
    n_omega: int = N_OMEGA,
) -> FitPoints:
    """Interpolate a response (dB and unwrapped phase) and its coherence onto the fit grid.

    The grid is ``n_omega`` log-spaced points over ``band_radps`` (rad/s), docs/method.md §7.
    """
    w = np.asarray(freq_radps, dtype=float)
    h = np.asarray(response, dtype=complex)
    g2 = np.asarray(coherence, dtype=float)
    lo, hi = band_radps
    if not (lo > 0 and hi > lo):
        raise ValueError(f"fit band must satisfy 0 < lo < hi, got {band_radps}")
    grid = np.geomspace(lo, hi, n_omega)
    mag_db = 20.0 * np.log10(np.maximum(np.abs(h), 1e-300))
    phase = np.unwrap(np.angle(h))
    mag_i = np.interp(grid, w, mag_db)
    ph_i = np.interp(grid, w, phase)
    g2_i = np.clip(np.interp(grid, w, g2), 0.0, 1.0)
    return FitPoints(grid, 10.0 ** (mag_i / 20.0) * np.exp(1j * ph_i), g2_i)


def residuals(model_response: ArrayLike, points: FitPoints) -> NDArray[np.float64]:
    """Residual vector r with ``sum(r**2) == J`` (stacked magnitude then phase terms)."""
    t_hat = np.asarray(model_response, dtype=complex)
    scale = np.sqrt(20.0 / points.n_omega * points.weight)
    d_mag = 20.0 * np.log10(np.maximum(np.abs(t_hat), 1e-300)) - 20.0 * np.log10(
        np.maximum(np.abs(points.response), 1e-300)
    )
    d_ph = wrap_deg(np.degrees(np.angle(t_hat) - np.angle(points.response)))
    return np.concatenate([scale * np.sqrt(W_G) * d_mag, scale * np.sqrt(W_P) * d_ph])


def cost(model_response: ArrayLike, points: FitPoints) -> float:
    """The CIFER cost J of one response (docs/method.md §7)."""
    r = residuals(model_response, points)
    return float(r @ r)
