"""Sensor corrections from pooled kinematic checks (docs/method.md §6): the acceptance rule."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from flightid.checks.corrections import CHECK_J_MAX, SensorCorrections, combine_checks, corrections_from


def check(K=1.0, K_cr=0.01, tau_ms=0.0, tau_cr_ms=2.0, cost=5.0):
    return SimpleNamespace(K=K, K_cr=K_cr, tau_ms=tau_ms, tau_cr_ms=tau_cr_ms, cost=cost)


def test_combine_weights_by_inverse_variance() -> None:
    a, b = check(K=1.0, K_cr=0.01, tau_ms=10.0, tau_cr_ms=1.0), check(K=1.1, K_cr=0.02,
                                                                       tau_ms=20.0, tau_cr_ms=2.0)
    c = combine_checks([{"pitch": ("r1", a)}, {"pitch": ("r2", b)}])["pitch"]
    assert c.K == pytest.approx((1.0 / 1e-4 + 1.1 / 4e-4) / (1 / 1e-4 + 1 / 4e-4))
    assert c.K_cr == pytest.approx((1 / 1e-4 + 1 / 4e-4) ** -0.5)
    assert c.tau_ms == pytest.approx((10.0 + 20.0 / 4) / 1.25) and c.records == ("r1", "r2")


def test_acceptance_rule() -> None:
    corr = corrections_from({
        "pitch": check(tau_ms=15.0, tau_cr_ms=5.0),        # 3 bounds: removed
        "roll": check(tau_ms=5.0, tau_cr_ms=5.0),          # 1 bound: kept
        "yaw": check(tau_ms=30.0, tau_cr_ms=5.0, cost=CHECK_J_MAX + 1),  # bad fit: not used
        "alpha": check(K=1.05, K_cr=0.01, tau_ms=40.0, tau_cr_ms=5.0),  # scale and vane lag
        "beta": check(K=1.02, K_cr=0.01, cost=30.0),       # scale with a poor fit: not applied
    })
    assert corr.lag_s == {"q": 0.015}
    assert corr.scale == {"alpha": 1.05}
    assert corr.vane_lag_s == {"alpha": 0.04}


def test_corrections_undo_a_lag_and_a_scale() -> None:
    t = np.arange(0.0, 10.0, 0.01)
    truth = np.sin(1.3 * t)
    corr = SensorCorrections(lag_s={"q": 0.02}, scale={"alpha": 1.05})
    lagged = np.sin(1.3 * (t - 0.02))
    assert np.max(np.abs(corr.correct_signal("q", t, lagged) - truth)[50:-50]) < 1e-4
    assert np.allclose(corr.correct_signal("alpha", t, 1.05 * truth), truth)
    w = np.array([1.0, 3.0])
    assert np.allclose(corr.response_factor("q", w) * np.exp(-1j * w * 0.02), 1.0)
