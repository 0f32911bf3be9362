"""Baselining (docs/method.md §11.1-11.2) against the truth airframe's exact linearizations."""

from __future__ import annotations

import dataclasses

import pytest
from stitchtruth import ALT_FT

from flightid.aircraft import HEAVY, LIGHT
from flightid.errors import FlightIdError
from flightid.flightsim.airframe import Airframe
from flightid.stitch.baseline import (
    LAT_DERIVATIVES,
    LON_DERIVATIVES,
    StitchPointModel,
    baseline,
    cg_position_ft,
    from_force_form,
    inertia_ratio_estimate,
    move_moment_reference,
    point_models_from_results,
    to_force_form,
)

LOADING_FREE = ("Xu", "Zw", "Mq", "Zde", "Mde", "Zdf", "Mdf", "Yv", "Lv", "Nv", "Lp", "Nr", "Lda",
                "Nda", "Ldr", "Ndr", "Ydr", "Ldh", "Xdt")
"""Derivatives whose force-form value hardly depends on the trim (alpha, de, thrust) of the
loading; Zu, Xw, Mu, Mw, Xde, Xdf, Lr, Np, Yr do (lift-, alpha- and deflection-dependent)."""


def _compare(got: dict, want: dict, names: tuple[str, ...], title: str) -> dict[str, float]:
    print(f"\n{title}\n{'name':>6} {'baselined':>13} {'truth':>13} {'rel err %':>10}")
    errs = {}
    for n in names:
        rel = abs(got[n] - want[n]) / (abs(want[n]) if abs(want[n]) > 1e-9 else 1.0)
        errs[n] = rel
        print(f"{n:>6} {got[n]:13.6g} {want[n]:13.6g} {100 * rel:10.4f}")
    return errs


def test_force_form_round_trip(heavy_points: list[StitchPointModel]) -> None:
    pm = heavy_points[2]
    A, B = to_force_form(pm.longitudinal, pm.lateral, LIGHT)
    lon, lat = from_force_form(A, B, LIGHT)
    for k in LON_DERIVATIVES:
        assert lon[k] == pytest.approx(pm.longitudinal[k], rel=1e-12, abs=1e-300)
    for k in LAT_DERIVATIVES:
        assert lat[k] == pytest.approx(pm.lateral[k], rel=1e-12, abs=1e-300)


def test_cg_transfer_formulas_exact_at_one_state(truth_heavy: Airframe) -> None:
    """Same flight state, two loadings: the truth Jacobians differ only by mass, inertia and the
    moment reference (the truth takes its air data at the aero reference point, so the
    ``omega x d`` velocity term of 11.2 is in it too): baselining must be exact."""
    trim = truth_heavy.trim(ALT_FT, 300.0)
    pm_l = StitchPointModel.from_linear_airframe(Airframe(LIGHT).linearize(trim), "TP3")
    pm_l = dataclasses.replace(pm_l, loading=LIGHT)  # light mass/inertia/cg at the heavy state
    pm_h = StitchPointModel.from_linear_airframe(truth_heavy.linearize(trim), "TP3")
    A, B = to_force_form(pm_l.longitudinal, pm_l.lateral, LIGHT)
    A, B = move_moment_reference(A, B, cg_position_ft(LIGHT) - cg_position_ft(HEAVY))
    lon, lat = from_force_form(A, B, HEAVY)
    truth = {**pm_h.longitudinal, **pm_h.lateral}
    _compare(lon, pm_h.longitudinal, LON_DERIVATIVES, "same state, light -> heavy")
    _compare(lat, pm_h.lateral, LAT_DERIVATIVES, "")
    for n, v in {**lon, **lat}.items():
        assert abs(v - truth[n]) <= 1e-6 * abs(truth[n]) + 1e-10, n


def test_baseline_light_tp3_to_heavy(light_tp3: StitchPointModel, heavy_points: list[StitchPointModel]) -> None:
    """The paper's scaling test (Section V.B): LIGHT TP3 baselined to HEAVY vs the HEAVY truth.

    Not exact: the truth aerodynamics are loading-independent in force form about a fixed
    reference point, but the light trim flies at a lower alpha (lift = weight) and another de,
    so the trim-dependent parts of the derivatives differ (Zu by the weight ratio, 8 %); the rate
    derivatives also carry the omega x d velocity term the cg-air-data truth leaves out.
    """
    a = baseline(light_tp3, HEAVY, ALT_FT)
    lon, lat = a.derivatives()
    heavy = heavy_points[2]
    e = {**_compare(lon, heavy.longitudinal, LON_DERIVATIVES, "LIGHT TP3 baselined to HEAVY"),
         **_compare(lat, heavy.lateral, LAT_DERIVATIVES, "")}
    worst = max(e[n] for n in LOADING_FREE)
    print(f"worst relative error of the loading-free derivatives {100 * worst:.2f} % "
          f"(tolerance 3 %)")
    for n in LOADING_FREE:
        assert e[n] < 0.03, n
    # Zu ~ -2 (lift)/(m U0) in force form: the lift is the weight, so it scales with it
    ratio = lon["Zu"] / heavy.longitudinal["Zu"]
    print(f"Zu light-baselined / heavy = {ratio:.4f}, W_light / W_heavy = "
          f"{LIGHT.weight_lb / HEAVY.weight_lb:.4f}")
    assert ratio == pytest.approx(LIGHT.weight_lb / HEAVY.weight_lb, rel=0.01)
    # Mw differs by a tiny amount in Cm_alpha terms (near-neutral static stability)
    qsc = 0.5 * 0.0012673 * heavy.vtas_ftps**2 * 300.0 * 11.32
    dcma = abs(lon["Mw"] - heavy.longitudinal["Mw"]) * HEAVY.iyy_slugft2 * heavy.vtas_ftps / qsc
    print(f"|delta Cm_alpha| = {dcma:.5f} /rad")
    assert dcma < 0.002
    # the trim moved to the heavy loading: alpha and de close to the heavy truth trim
    print("trim", {k: round(a.trim[k], 4) for k in ("alpha_deg", "de_deg", "thrust_lbf")},
          {k: round(heavy.trim[k], 4) for k in ("alpha_deg", "de_deg", "thrust_lbf")})
    assert a.trim["alpha_deg"] == pytest.approx(heavy.trim["alpha_deg"], abs=0.05)
    assert a.trim["de_deg"] == pytest.approx(heavy.trim["de_deg"], abs=0.05)


def test_eq12_inertia_ratio(light_tp3: StitchPointModel, heavy_points: list[StitchPointModel]) -> None:
    est = inertia_ratio_estimate(light_tp3.lateral["Lda"], heavy_points[2].lateral["Lda"],
                                 LIGHT, HEAVY)
    print(f"\nEq. 12: Lda light/heavy = {est.derivative_ratio:.4f}, Ixx heavy/light = "
          f"{est.inertia_ratio:.4f}, error {100 * est.error:.2f} % (paper: 0.61/0.49 = 1.24)")
    assert abs(est.error) < 0.03
    with pytest.raises(FlightIdError):
        inertia_ratio_estimate(-0.5, 0.0)


def _results_entry(pm: StitchPointModel, axis: str) -> dict:
    params = pm.longitudinal if axis == "longitudinal" else pm.lateral
    return {"test_point": pm.test_point, "loading": pm.loading.name, "axis": axis,
            "parameters": {k: {"value": v, "cr_percent": 1.0} for k, v in params.items()},
            "trim": {"alt_ft": pm.alt_ft, "kias": pm.kias, "vtas_ftps": pm.vtas_ftps,
                     **pm.trim}, "model_id": f"m-{pm.test_point}-{axis}", "reviewer": "ana",
            "approved_at": "2026-12-12T10:00:00Z"}


def test_point_models_from_results(heavy_points: list[StitchPointModel]) -> None:
    res = {"point_models": [_results_entry(p, ax) for p in heavy_points[:2]
                            for ax in ("longitudinal", "lateral")]}
    pms = point_models_from_results(res, {"heavy": HEAVY})
    assert [p.test_point for p in pms] == ["TP1", "TP2"]
    for got, want in zip(pms, heavy_points):
        assert got.longitudinal == want.longitudinal and got.lateral == want.lateral
        assert got.vtas_ftps == want.vtas_ftps and got.loading == HEAVY
        assert got.source["lateral"]["reviewer"] == "ana"
    bad = {"point_models": [{**_results_entry(heavy_points[0], "lateral"), "loading": "x"}]}
    with pytest.raises(FlightIdError) as err:
        point_models_from_results(bad, {"heavy": HEAVY})
    assert err.value.code == "stitch.unknown_loading"
    with pytest.raises(FlightIdError):
        point_models_from_results({"point_models": [{"axis": "lateral"}]}, {"heavy": HEAVY})
    with pytest.raises(FlightIdError):
        point_models_from_results({}, {"heavy": HEAVY})
