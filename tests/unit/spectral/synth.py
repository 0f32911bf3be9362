"""Synthetic sweep records with known truth for the spectral tests (docs/method.md §12.1)."""

from __future__ import annotations

import numpy as np
from scipy import signal

DT_S = 1.0 / 64.0


def sweep(duration_s: float, w_min_radps: float = 0.3, w_max_radps: float = 25.0, *,
          dt_s: float = DT_S, trim_s: float = 3.0, dwell_periods: float = 0.0,
          noise_ratio: float = 0.1, seed: int = 0) -> np.ndarray:
    """Exponential sweep of docs/method.md §12.1 (C1 = 4, C2 = 0.0187) between trim pieces, unit
    amplitude, after ``dwell_periods`` periods at w_min, plus first-order filtered noise of
    ``noise_ratio`` amplitude (corner w_max)."""
    t = np.arange(0.0, duration_s, dt_s)
    t_rec = duration_s - 2 * trim_s
    t_dwell = dwell_periods * 2 * np.pi / w_min_radps
    tau = np.clip(t - trim_s - t_dwell, 0.0, t_rec - t_dwell)
    k = 0.0187 * (np.exp(4.0 * tau / (t_rec - t_dwell)) - 1.0)
    w = w_min_radps + k * (w_max_radps - w_min_radps)
    theta = np.cumsum(w) * dt_s
    x = np.where((t > trim_s) & (t < trim_s + t_rec), np.sin(theta - theta[np.searchsorted(t, trim_s)]), 0.0)
    rng = np.random.default_rng(seed)
    b, a = signal.bilinear([w_max_radps], [1.0, w_max_radps], fs=1.0 / dt_s)
    n = signal.lfilter(b, a, rng.standard_normal(t.size))
    return x + noise_ratio * n / np.std(n)


def simulate(sys: signal.StateSpace | signal.TransferFunction, u: np.ndarray, dt_s: float = DT_S) -> np.ndarray:
    """Response of a continuous LTI system to samples ``u`` (n,) or (n, m) with linear interpolation
    between samples (scipy.signal.lsim)."""
    t = np.arange(u.shape[0]) * dt_s
    _, y, _ = signal.lsim(sys, u, t)
    return y


def tf_eval(num, den, w_radps, tau_s: float = 0.0) -> np.ndarray:
    s = 1j * np.asarray(w_radps)
    return np.polyval(num, s) / np.polyval(den, s) * np.exp(-tau_s * s)


def errors_db_deg(h_est: np.ndarray, h_true: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    d_db = 20 * np.log10(np.abs(h_est) / np.abs(h_true))
    d_deg = np.degrees(np.angle(h_est / h_true))
    return d_db, d_deg
