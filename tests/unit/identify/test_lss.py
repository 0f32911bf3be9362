"""LSS trim gradients and the speed derivatives of Eq. 11 (docs/method.md §10)."""

from __future__ import annotations

import numpy as np
import pytest

from flightid.conventions import DEG
from flightid.identify.lss import (
    average_segments,
    find_stabilized_segments,
    speed_derivative_constraints,
    speed_derivatives,
    trim_gradients,
)
from flightid.identify.structures import (
    TABLE2_LONGITUDINAL,
    TABLE2_TRIM,
    longitudinal_structure,
    parameter_set,
)

T2 = TABLE2_LONGITUDINAL
U0, W0, TH0 = TABLE2_TRIM.U0_ftps, TABLE2_TRIM.W0_ftps, TABLE2_TRIM.Theta0_rad
DE0 = 1.5  # trim tail deflection, deg


def _equilibrium(du: np.ndarray) -> dict[str, np.ndarray]:
    """Trim of the linear Table 2 model at speed changes ``du`` with throttle and flaperon
    fixed: solve udot = wdot = qdot = 0 for (dw, dtheta, dde), q = 0."""
    s = longitudinal_structure(TABLE2_TRIM)
    m = s.build({k: T2.get(k, 0.0) for k in s.parameter_names})
    A, B = m.F[:3], m.G[:3]
    K = np.column_stack([A[:, 1], A[:, 3], B[:, 0]])  # unknowns dw, dtheta, dde
    sol = np.linalg.solve(K, -np.outer(A[:, 0], du))
    u, w = U0 + du, W0 + sol[0]
    return {"airspeed": np.hypot(u, w), "alpha": np.degrees(np.arctan2(w, u)),
            "theta": np.degrees(TH0 + sol[1]), "de": DE0 + sol[2], "dw": sol[0],
            "dtheta_rad": sol[1], "dde": sol[2]}


def test_equilibrium_gradients_reproduce_the_model_speed_derivatives() -> None:
    du = np.linspace(-30.0, 30.0, 7)
    eq = _equilibrium(du)
    gr = trim_gradients(eq["airspeed"], eq["alpha"], eq["theta"], {"de": eq["de"]})
    # the equilibrium is linear in du: exact slopes
    assert gr["w"].slope == pytest.approx(eq["dw"][-1] / du[-1], rel=1e-9)
    derivs = {k: T2[k] for k in ("Xw", "Zw", "Mw", "Xde", "Zde", "Mde")}
    got = speed_derivatives(gr, derivs, TABLE2_TRIM, inputs=("de",))
    print({k: (got[k], T2[k]) for k in got})
    for k in ("Xu", "Zu", "Mu"):
        assert got[k] == pytest.approx(T2[k], rel=1e-6), k


def test_paper_fig15_gradients_give_table2_mu() -> None:
    gr = {"theta": -0.01111, "w": -0.074059, "de": 0.0012908, "df": 0.00056088, "dT": 0.001123}
    got = speed_derivatives(gr, T2, TABLE2_TRIM)
    print(f"Eq. 11 with Fig. 15: Mu {got['Mu']:.6g} (Table 2 {T2['Mu']}), "
          f"Zu {got['Zu']:.5g} ({T2['Zu']}), Xu {got['Xu']:.5g} ({T2['Xu']})")
    assert got["Mu"] == pytest.approx(T2["Mu"], rel=0.01)
    # Zu, Xu of Table 2 are "fixed" values from elsewhere: only the same sign and size
    assert got["Zu"] == pytest.approx(T2["Zu"], rel=0.15)
    assert got["Xu"] == pytest.approx(T2["Xu"], rel=0.25)


def test_synthetic_lss_time_history() -> None:
    rng = np.random.default_rng(5)
    dt = 1 / 64
    levels = np.array([0.0, 17.0, 34.0, 51.0, -17.0, -34.0, -51.0])  # ~10 kt apart, ft/s
    eq = _equilibrium(levels)
    hold, ramp = 20.0, 15.0
    knots_t, knots = [0.0], [0]
    for k in range(1, levels.size):
        knots_t += [knots_t[-1] + hold, knots_t[-1] + hold + ramp]
        knots += [k - 1, k]
    knots_t.append(knots_t[-1] + hold)
    knots.append(levels.size - 1)
    t = np.arange(0.0, knots_t[-1], dt)
    rec = {}
    for name in ("airspeed", "alpha", "theta", "de"):
        clean = np.interp(t, knots_t, eq[name][knots])
        noise = {"airspeed": 0.5, "alpha": 0.02, "theta": 0.03, "de": 0.01}[name]
        rec[name] = clean + noise * rng.standard_normal(t.size)
    segs = find_stabilized_segments(t, rec, min_duration_s=8.0)
    print([(round(s.start_s, 1), round(s.end_s, 1)) for s in segs])
    assert len(segs) == levels.size
    avg = average_segments(t, rec, segs)
    gr = trim_gradients(avg["airspeed"], avg["alpha"], avg["theta"], {"de": avg["de"]})
    exact = trim_gradients(eq["airspeed"], eq["alpha"], eq["theta"], {"de": eq["de"]})
    print(f"{'gradient':8s} {'exact':>12s} {'estimate':>12s} {'stderr':>10s}")
    for k in gr:
        print(f"{k:8s} {exact[k].slope:12.6g} {gr[k].slope:12.6g} {gr[k].slope_stderr:10.2g}")
        assert gr[k].slope == pytest.approx(exact[k].slope, rel=0.03), k
        assert abs(gr[k].slope - exact[k].slope) < 4 * gr[k].slope_stderr + 1e-12
    got = speed_derivatives(gr, T2, TABLE2_TRIM, inputs=("de",))
    print({k: (round(got[k], 7), T2[k]) for k in got})
    assert got["Mu"] == pytest.approx(T2["Mu"], rel=0.03)
    assert got["Zu"] == pytest.approx(T2["Zu"], rel=0.03)


def test_constraints_plug_into_parameter_set() -> None:
    gr = {"theta": -0.01111, "w": -0.074059, "de": 0.0012908, "df": 0.00056088, "dT": 0.001123}
    cons = speed_derivative_constraints(gr, TABLE2_TRIM, which=("Mu", "Zu"))
    s = longitudinal_structure(TABLE2_TRIM)
    ps = parameter_set(s, T2, {"constraints": cons, "fixed": {"Xu": T2["Xu"]}})
    vals = ps.expand()
    assert vals["Mu"] == pytest.approx(speed_derivatives(gr, T2, TABLE2_TRIM)["Mu"], rel=1e-12)
    zu = cons[1]["equation"]
    assert zu["c0"] == pytest.approx(32.174 * np.sin(TH0) * -0.01111 * DEG, rel=1e-12)
