"""Trim data and tables (Figs. 19, 22-24) against the truth airframe."""

from __future__ import annotations

import numpy as np
import pytest
from stitchtruth import ALT_FT

from flightid.aircraft import HEAVY
from flightid.conventions import KT_TO_FTPS
from flightid.errors import FlightIdError
from flightid.flightsim.airframe import Airframe
from flightid.stitch.baseline import TRIM_KEYS, StitchPointModel, baseline
from flightid.stitch.model import StitchedModel
from flightid.stitch.tables import DERIVATIVE_NAMES, StitchTables, build_tables, repurpose_lss, unit_of


def test_repurposed_lss_matches_truth_trims(heavy_points: list[StitchPointModel],
                                            truth_heavy: Airframe) -> None:
    """Fig. 19: the point model's linear equilibrium at constant altitude, +-10/20 kt."""
    print(f"\n{'TP':>4} {'dV kt':>6} {'d alpha':>9} {'d de':>9} {'d thrust':>9}")
    for pm in heavy_points:
        for p in repurpose_lss(baseline(pm, HEAVY, ALT_FT)):
            tt = truth_heavy.trim(ALT_FT, vtas_ftps=p["vtas_ftps"])
            dv = (p["vtas_ftps"] - pm.vtas_ftps) / KT_TO_FTPS
            da, dde = p["alpha_deg"] - tt.alpha_deg, p["de_deg"] - tt.de_deg
            print(f"{pm.test_point:>4} {dv:6.1f} {da:9.4f} {dde:9.4f} "
                  f"{p['thrust_lbf'] - tt.thrust_lbf:9.1f}")
            assert p["theta_deg"] == p["alpha_deg"]  # gamma = 0
            # linear extrapolation: error grows with (dV)^2, largest at the lowest speed
            assert abs(da) < 0.2 and abs(dde) < 0.05
            if dv == 0.0:
                assert abs(da) < 1e-9 and abs(dde) < 1e-9


def test_trim_fits_and_table_rules(model: StitchedModel, truth_heavy: Airframe) -> None:
    t = model.tables
    print("\ntrim fits (Fig. 24): spline degree, rms residual")
    for k, f in t.provenance["trim_fits"].items():
        print(f"  {k:11} {f['degree']} {f['rms_residual']:.4g} ({f['n_points']} points)")
    assert t.provenance["trim_fits"]["alpha_deg"]["rms_residual"] < 0.05
    assert t.provenance["trim_fits"]["alpha_deg"]["degree"] == 3
    assert t.provenance["trim_fits"]["de_deg"]["rms_residual"] < 0.05
    # the trim table against the truth trims over the whole range
    v = np.linspace(t.trim_vtas_ftps[0], t.trim_vtas_ftps[-1], 15)
    rows = t.trim_at(v)
    err = [[r[TRIM_KEYS.index(k)] - getattr(truth_heavy.trim(ALT_FT, vtas_ftps=x), k)
            for k in ("alpha_deg", "de_deg")] for x, r in zip(v, rows)]
    print("max |trim table - truth| alpha, de (deg):", np.abs(err).max(axis=0))
    assert np.abs(err).max() < 0.2
    assert np.abs(err)[1:-1].max() < 0.05  # inside the data range
    # derivative table: exact at the anchors, linear between, held outside
    for j, va in enumerate(t.anchor_vtas_ftps):
        np.testing.assert_array_equal(t.derivatives_at(va)[0], t.derivatives[j])
    mid = 0.5 * (t.anchor_vtas_ftps[1] + t.anchor_vtas_ftps[2])
    np.testing.assert_allclose(t.derivatives_at(mid)[0],
                               0.5 * (t.derivatives[1] + t.derivatives[2]), rtol=1e-12,
                               atol=1e-12)
    np.testing.assert_array_equal(t.derivatives_at(100.0)[0], t.derivatives[0])
    np.testing.assert_array_equal(t.derivatives_at(5000.0)[0], t.derivatives[-1])
    np.testing.assert_array_equal(t.trim_at(5000.0)[0], t.trim[-1])
    assert unit_of("M_w") == "ft*lbf/(ft/s)" and unit_of("X_de") == "lbf/(deg)"
    assert unit_of("tau_de") == "s" and unit_of("thrust_lbf") == "lbf"
    assert len(DERIVATIVE_NAMES) == 72


def test_speed_derivatives_quasi_static(model: StitchedModel,
                                        heavy_points: list[StitchPointModel]) -> None:
    """With the schedule following the airspeed (tau_f -> 0) the speed derivatives come from the
    trim-table gradients (docs/method.md §10, 11.5). The trim fit is constrained to each anchor's
    LSS gradients, so they agree with the point models' Xu, Zu, Mu; what is left (< 1.5 % on the
    truth anchors) is the 2-kt tabulation: the look-up is linear between grid points, and its
    chord slopes either side of an anchor differ slightly from the spline's tangent."""
    print(f"\n{'TP':>4} {'':>3} {'frozen':>12} {'quasi-static':>12} {'rel %':>7}")
    for pm in heavy_points:
        tr = model.trim(pm.vtas_ftps)
        fz = model.linearize(tr).longitudinal
        qs = model.linearize(tr, "quasi_static").longitudinal
        for k in ("Xu", "Zu", "Mu"):
            print(f"{pm.test_point:>4} {k:>3} {fz[k]:12.5g} {qs[k]:12.5g} "
                  f"{100 * (qs[k] / fz[k] - 1):7.1f}")
        for k in ("Xu", "Zu", "Mu"):
            assert qs[k] == pytest.approx(fz[k], rel=0.03), (pm.test_point, k)


def test_smoothing_and_bad_data(heavy_points: list[StitchPointModel]) -> None:
    sm = build_tables(heavy_points, HEAVY, smooth_order=2)
    raw = build_tables(heavy_points, HEAVY)
    j = DERIVATIVE_NAMES.index("M_q")
    print("\nM_q raw", raw.derivatives[:, j], "\nM_q smoothed (quadratic)", sm.derivatives[:, j])
    np.testing.assert_allclose(sm.derivatives[:, j], raw.derivatives[:, j], rtol=0.05)
    with pytest.raises(FlightIdError):
        build_tables([], HEAVY)
    with pytest.raises(FlightIdError):
        build_tables(heavy_points, HEAVY, trim_shots=[{"kias": "fast"}])
    with pytest.raises(FlightIdError):
        build_tables(heavy_points, HEAVY, trim_shots=[{"kias": 300.0, "alt_ft": 5000.0,
                                                        "alpha_deg": 3.0}])
    with pytest.raises(FlightIdError):
        StitchTables(HEAVY, ALT_FT, ("a",), np.array([1.0]), np.zeros((1, 3)),
                     np.array([1.0, 2.0]), np.zeros((2, len(TRIM_KEYS))))
