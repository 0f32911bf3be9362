"""Dryden turbulence (docs/method.md §14.1): simulated sigma equals the requested sigma."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate
import scipy.signal

from flightid.errors import FlightIdError
from flightid.physics.turbulence import (
    GUST_NAMES,
    DrydenSpec,
    dryden_gusts,
    mil8785c_spec,
    shaping_filters,
)


def _sigma_from_filter(num, den) -> float:
    """sqrt of the integral over 0..inf of |H(jw)|^2 (unit one-sided input PSD)."""
    def integrand(w: float) -> float:
        return abs(np.polyval(num, 1j * w) / np.polyval(den, 1j * w)) ** 2
    val = sum(scipy.integrate.quad(integrand, a, b, limit=400)[0]
              for a, b in ((0, 1), (1, 100), (100, 1e4), (1e4, np.inf)))
    return float(np.sqrt(val))


def test_simulated_sigma_matches_requested() -> None:
    spec = DrydenSpec(sigma_u_ftps=5.0, sigma_v_ftps=4.0, sigma_w_ftps=3.0)
    V, dt = 675.0, 1.0 / 128.0
    rng = np.random.default_rng(7)
    runs = np.concatenate([dryden_gusts(spec, V, dt, 128 * 400, rng) for _ in range(12)])
    simulated = runs.std(axis=0)
    filters = shaping_filters(spec, V)
    expected = {"u": 5.0, "v": 4.0, "w": 3.0}
    print("\nchannel  requested  analytic  simulated")
    for j, name in enumerate(GUST_NAMES):
        analytic = _sigma_from_filter(*filters.tf[name])
        requested = expected.get(name, analytic)
        print(f"{name:>7}  {requested:9.5f}  {analytic:8.5f}  {simulated[j]:9.5f}")
        if name in expected:
            assert analytic == pytest.approx(requested, rel=1e-3)
        assert simulated[j] == pytest.approx(requested, rel=0.04)


def test_periodogram_follows_dryden_spectrum() -> None:
    spec = DrydenSpec(3.0, 3.0, 3.0)
    V, dt = 675.0, 1.0 / 64.0
    rng = np.random.default_rng(3)
    g = dryden_gusts(spec, V, dt, 64 * 4000, rng)
    f_hz, pxx = scipy.signal.welch(g[:, 2], fs=1 / dt, nperseg=8192)
    w = 2 * np.pi * f_hz
    # one-sided PSD per rad/s from Welch's per-Hz one-sided PSD
    phi_sim = pxx / (2 * np.pi)
    L = spec.L_w_ft / V
    phi_true = spec.sigma_w_ftps**2 * (L / np.pi) * (1 + 3 * (L * w) ** 2) / (1 + (L * w) ** 2) ** 2
    band = (w > 0.2) & (w < 10)
    ratio = phi_sim[band] / phi_true[band]
    print(f"\nw PSD sim/true over 0.2-10 rad/s: mean {ratio.mean():.3f}, "
          f"min {ratio.min():.3f}, max {ratio.max():.3f}")
    assert ratio.mean() == pytest.approx(1.0, abs=0.05)


def test_mil8785c_levels() -> None:
    high = mil8785c_spec(20000.0, "light")
    assert (high.L_u_ft, high.L_w_ft, high.sigma_w_ftps) == (1750.0, 1750.0, 1.5)
    low = mil8785c_spec(500.0, "moderate")
    assert low.L_w_ft == 500.0
    assert low.sigma_w_ftps == pytest.approx(0.1 * 30 * 1.6878098571011957)
    assert low.L_u_ft == pytest.approx(500.0 / (0.177 + 0.000823 * 500.0) ** 1.2)
    mid = mil8785c_spec(1500.0, "light")
    assert low.L_w_ft < mid.L_w_ft < 1750.0
    with pytest.raises(FlightIdError):
        mil8785c_spec(20000.0, "extreme")
