"""Specific-force form of Eq. 11 and the density referral of LSS data (docs/method.md §10)."""

from __future__ import annotations

import numpy as np
import pytest

from flightid.conventions import DEG, G_FTPS2
from flightid.identify.lss import specific_force_signals, speed_derivative_constraints, trim_gradients
from flightid.identify.structures import TABLE2_LONGITUDINAL, TABLE2_TRIM
from flightid.physics.atmosphere import isa

T2 = TABLE2_LONGITUDINAL
U0, W0, TH0 = TABLE2_TRIM.U0_ftps, TABLE2_TRIM.W0_ftps, TABLE2_TRIM.Theta0_rad
NAMES = ("Xw", "Xq", "Zw", "Zq", "Mw", "Mq", "Xde", "Zde", "Mde")


def _value(c: dict, derivs: dict) -> float:
    eq = dict(c["equation"])
    return eq.pop("c0") + sum(v * derivs.get(k, 0.0) for k, v in eq.items())


def test_specific_force_form_recovers_speed_derivatives_from_unsteady_points() -> None:
    """Points that are NOT stabilized (random w, q, de, nonzero accelerations) but obey the Eq. 7
    force equations give Xu, Zu, Mu exactly in the specific-force form."""
    rng = np.random.default_rng(3)
    du = np.linspace(-35.0, 35.0, 9)
    dw = -0.1 * du + rng.normal(0, 2.0, du.size)
    q = rng.normal(0, 0.5, du.size) * DEG          # rad/s
    dde = 0.01 * du + rng.normal(0, 0.1, du.size)
    ax = T2["Xu"] * du + T2["Xw"] * dw + T2["Xq"] * q + T2["Xde"] * dde
    az = T2["Zu"] * du + T2["Zw"] * dw + T2["Zq"] * q + T2["Zde"] * dde
    qdot = T2["Mu"] * du + T2["Mw"] * dw + T2["Mq"] * q + T2["Mde"] * dde  # rad/s^2
    u, w = U0 + du, W0 + dw
    g = trim_gradients(np.hypot(u, w), np.degrees(np.arctan2(w, u)), np.full(du.size, 4.0),
                       {"de": 1.0 + dde},
                       {"ax": ax, "az": az - G_FTPS2, "q": q / DEG, "qdot": qdot / DEG})
    cons = speed_derivative_constraints(g, TABLE2_TRIM, inputs=("de",))
    derivs = {k: T2[k] for k in NAMES}
    for c in cons:
        assert set(c["equation"]) >= {"c0", c["parameter"][0] + "w", c["parameter"][0] + "q"}
        # u = V cos(alpha) is the regressor, so the slopes are exact up to the w/u coupling
        assert _value(c, derivs) == pytest.approx(T2[c["parameter"]], rel=2e-3,
                                                  abs=1e-9), c["parameter"]


def test_specific_force_form_is_eq11_in_stabilized_flight() -> None:
    """ax = g sin(theta), az = -g cos(theta), q = qdot = 0: both forms give the same equations."""
    du = np.linspace(-20.0, 20.0, 5)
    th = TH0 - 2e-4 * du                               # rad
    w = W0 - 0.1 * du
    u = U0 + du
    V, alpha = np.hypot(u, w), np.degrees(np.arctan2(w, u))
    ctrl = {"de": 1.0 + 0.01 * du}
    plain = speed_derivative_constraints(trim_gradients(V, alpha, np.degrees(th), ctrl),
                                         TABLE2_TRIM, inputs=("de",))
    sf = speed_derivative_constraints(trim_gradients(
        V, alpha, np.degrees(th), ctrl,
        {"ax": G_FTPS2 * np.sin(th), "az": -G_FTPS2 * np.cos(th), "q": 0 * du, "qdot": 0 * du}),
        TABLE2_TRIM, inputs=("de",))
    derivs = {k: T2[k] for k in NAMES}
    for a, b in zip(plain, sf):
        assert _value(b, derivs) == pytest.approx(_value(a, derivs), rel=2e-3, abs=1e-8)


def test_density_referral_removes_the_altitude_effect() -> None:
    """An aerodynamic force proportional to density at fixed airspeed, flown over 1,600 ft of
    altitude change, is constant after referral; thrust per mass is kept as measured."""
    t = np.arange(0.0, 20.0, 0.05)
    h = 20000.0 + 800.0 * np.sin(0.3 * t)
    sigma = isa(h).density_slugft3 / isa(20000.0).density_slugft3
    m, thrust = 850.0, 3000.0
    ch = {"vtas": np.full(t.size, 675.0), "alpha": np.full(t.size, 4.0),
          "theta": np.full(t.size, 4.0), "h": h, "q": np.zeros(t.size),
          "ax": 1.2 * sigma + thrust / m, "az": -32.0 * sigma, "dT": np.full(t.size, thrust)}
    out = specific_force_signals(t, ch, m, ref_alt_ft=20000.0)
    assert np.ptp(out["az"]) < 1e-9 and out["az"][0] == pytest.approx(-32.0)
    assert np.ptp(out["ax"]) < 1e-9 and out["ax"][0] == pytest.approx(1.2 + thrust / m)
