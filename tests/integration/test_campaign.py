"""The synthetic flight-test campaign (issue 3): trims, closed-loop stability, linearization,
calibration, record validity, and the signal properties that make identification hard.

Truth: the airframe's exact linearization (``truth.json``, recomputed here where cheap), the
paper's Table 2/3 (AIAA 2018-0525) for the calibration targets of issue 3, and
``flightid.io.campaign.validate_campaign`` for the records. Spectral properties are measured with
``scipy.signal`` (a test oracle, not engine code): Welch averages with Hann windows and 50 %
overlap, auto- and cross-spectra summed over all sweeps of a point before forming the coherence
(the multi-record averaging of CIFER).
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest
import scipy.signal

from flightid.aircraft import F16_GEOMETRY, HEAVY, LIGHT
from flightid.flightsim.airframe import STATE_NAMES, Airframe
from flightid.flightsim.campaign import (
    ALT_FT,
    LOADINGS,
    TEST_POINTS,
    VALIDATION,
    _schedule,
    plan_campaign,
)
from flightid.flightsim.control_laws import FcsConfig, closed_loop
from flightid.flightsim.sensors import SensorSpec
from flightid.io.campaign import load_campaign, validate_campaign

FS_HZ = 64.0
ACCEL_ROWS = [i for i, n in enumerate(STATE_NAMES) if n not in ("phi", "psi", "north", "east", "h")]
# Table 2 of the paper (300 KIAS, 20 kft, heavy); u, w ft/s, q rad/s, surfaces deg.
PAPER_TABLE2 = {"Xw": 0.04917, "Zw": -0.6184, "Mq": -0.5354, "Zde": -1.746, "Zdf": -1.413,
                "Mde": -0.1638, "Mdf": 0.008682}
PAPER_TABLE2_OTHER = {"Xu": -0.002277, "Zu": -0.04708, "Mu": 0.0002066, "Mw": 0.0}
BANDS_RADPS = ((0.3, 0.6), (0.6, 1.0), (1.0, 2.0), (2.0, 3.0), (3.0, 5.0), (5.0, 8.0),
               (8.0, 12.0), (12.0, 15.0))
PRIMARY_RESPONSE = {"dlon": "q", "dlat": "p", "dped": "r", "df_inj": "az", "dh_inj": "p"}


@cache
def airframe(loading: str) -> Airframe:
    return Airframe(LOADINGS[loading])


@cache
def schedule():  # type: ignore[no-untyped-def]
    return _schedule(airframe("heavy"), FcsConfig())


@pytest.fixture(scope="module")
def sweeps(quick_campaign: Path) -> dict[tuple[str, str], list]:
    """The quick campaign's sweep records, by (test point, excited input)."""
    c = load_campaign(quick_campaign)
    out: dict[tuple[str, str], list] = {}
    for e in c.records:
        if e.maneuver == "sweep":
            out.setdefault((e.test_point, e.excited_input), []).append(c.load_record(e))
    return out


def pooled(records: list, a: str, b: str, window_s: float
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(omega rad/s, G_aa, G_bb, coherence) from Welch spectra summed over ``records``."""
    gaa = gbb = gab = 0.0
    n = int(window_s * FS_HZ)
    for r in records:
        x, y = r.channels[a], r.channels[b]
        f, paa = scipy.signal.welch(x, FS_HZ, nperseg=n)
        _, pbb = scipy.signal.welch(y, FS_HZ, nperseg=n)
        _, pab = scipy.signal.csd(x, y, FS_HZ, nperseg=n)
        gaa, gbb, gab = gaa + paa, gbb + pbb, gab + pab
    return 2 * np.pi * f, gaa, gbb, np.abs(gab) ** 2 / (gaa * gbb)


def band_mean(w: np.ndarray, values: np.ndarray, lo: float, hi: float) -> float:
    m = (w >= lo) & (w <= hi)
    return float(np.mean(values[m]))


# --- manifest and records -------------------------------------------------------------------
def test_records_pass_validation_and_cover_the_plan(quick_campaign: Path,
                                                    quick_truth: dict) -> None:
    problems = validate_campaign(quick_campaign)
    for p in problems:
        print(p)
    assert problems == []
    c = load_campaign(quick_campaign)
    print(f"{len(c.records)} records, test points {sorted(c.test_points)}, "
          f"loadings {sorted(c.loadings)}")
    assert set(c.test_points) == {"TP1", "TP3", "TP3L"}
    count: dict[tuple, int] = {}
    for e in c.records:
        key = (e.test_point or e.extra.get("condition"), e.maneuver, e.excited_input)
        count[key] = count.get(key, 0) + 1
    for tp in ("TP3", "TP3L"):  # two sweeps per excited input, all maneuvers
        for inp in PRIMARY_RESPONSE:
            assert count[(tp, "sweep", inp)] == 2, (tp, inp)
        for inp in ("dlon", "dlat", "dped"):
            assert count[(tp, "doublet", inp)] == 1
        assert count[(tp, "lss", "dlon")] == 1 and count[(tp, "shss", "dped")] == 1
    assert sum(v for k, v in count.items() if k[1] == "trim") == 3
    v330l = [e for e in c.records if e.extra.get("condition") == "V330L"]
    assert len(v330l) == 3 and all(e.extra.get("validation") and e.loading == "light"
                                   for e in v330l)
    assert set(quick_truth["records"]) == {Path(e.file).stem for e in c.records}
    # the full plan has every point of issue 3
    full = plan_campaign(quick=False)
    points = {(r.condition.id, r.condition.kias, r.condition.loading) for r in full
              if r.condition.role == "identification"}
    assert points == {(tp, k, ld) for tp, k, ld in TEST_POINTS}
    shots = sorted(r.condition.kias for r in full if r.maneuver == "trim")
    assert shots == list(np.arange(180.0, 441.0, 20.0))
    for tp, _, _ in TEST_POINTS:
        for inp in PRIMARY_RESPONSE:
            assert sum(r.condition.id == tp and r.excited_input == inp and r.maneuver == "sweep"
                       for r in full) >= 2


# --- trims ------------------------------------------------------------------------------------
def test_trims_converge_at_every_point_and_loading(quick_truth: dict) -> None:
    """Residual accelerations (ft/s^2, rad/s^2, lbf/s^2) at the trims written to truth.json,
    recomputed from x0/controls0 with a fresh airframe, and at every condition of the full
    campaign (identification, validation incl. 330 KIAS light, trim shots, LSS points)."""
    rows = []
    for cid, cond in quick_truth["conditions"].items():
        tr = cond["trim"]
        x0 = np.array([tr["x0"][n] for n in STATE_NAMES])
        u0 = np.array(list(tr["controls0"].values()))
        res = np.max(np.abs(airframe(cond["loading"]).state_derivative(x0, u0)[ACCEL_ROWS]))
        rows.append((cid, cond["kias"], cond["loading"], res))
        assert res < 1e-6 and tr["residual_max"] < 1e-6
    conditions = {(k, ld) for _, k, ld in TEST_POINTS + VALIDATION}
    conditions |= {(k, "heavy") for k in np.arange(180.0, 441.0, 20.0)}
    for kias, loading in sorted(conditions):
        tr = airframe(loading).trim(ALT_FT, float(kias))
        rows.append((f"full {kias:.0f}", kias, loading, tr.residual_max))
        assert tr.residual_max < 1e-6
    for cid, points in quick_truth["lss"].items():  # fixed-throttle stabilized points
        loading = quick_truth["conditions"][cid]["loading"]
        for pt in points:
            tr = airframe(loading).trim(ALT_FT, pt["kias"], throttle_deg=pt["throttle_deg"])
            rows.append((f"{cid} LSS {pt['offset_kt']:+.0f} kt", pt["kias"], loading,
                         tr.residual_max))
            assert tr.residual_max < 1e-6
            assert tr.gamma_deg == pytest.approx(pt["gamma_deg"], abs=1e-6)
    print("condition            KIAS  loading  max |residual acceleration|")
    for cid, k, ld, res in rows:
        print(f"{cid:20s} {k:5.0f}  {ld:7s}  {res:.1e}")


# --- closed loop ------------------------------------------------------------------------------
def test_closed_loop_stable_at_every_point_and_loading(quick_truth: dict) -> None:
    """Eigenvalues of the FCS closed around the exact linear airframe (actuators, vane filters,
    washout, frame delay) at every condition of the full campaign; the quick truth.json values
    are the same computation."""
    fcs, sensors = FcsConfig(), SensorSpec()
    conditions = sorted({(k, ld) for _, k, ld in TEST_POINTS + VALIDATION}
                        | {(k, "heavy") for k in np.arange(180.0, 441.0, 20.0)})
    print("KIAS loading  max Re(lambda)   slowest / least-damped closed-loop roots")
    for kias, loading in conditions:
        tr = airframe(loading).trim(ALT_FT, float(kias))
        lin = airframe(loading).linearize(tr)
        gains = schedule().at(tr.qbar_psf)
        lam = closed_loop(lin.longitudinal, lin.lateral, gains, fcs,
                          sensors.alpha_scale).eigenvalues()
        zeta = -lam.real / np.abs(lam)
        worst = lam[np.argsort(-lam.real)[:4]]
        print(f"{kias:4.0f} {loading:6s}  {lam.real.max(): .4f}   "
              + "  ".join(f"{z.real:.3f}{z.imag:+.3f}j" for z in worst)
              + f"   min zeta {zeta.min():.2f}")
        assert lam.real.max() < 0.0, (kias, loading)
    for cid, cond in quick_truth["conditions"].items():
        lam = np.array([complex(*z) for z in cond["closed_loop_eigenvalues"]])
        assert lam.real.max() < 0.0, cid
        print(f"truth.json {cid:6s}: {len(lam)} eigenvalues, max Re {lam.real.max():.4f}")


def test_records_stay_near_trim(quick_campaign: Path, quick_truth: dict) -> None:
    """The nonlinear closed loop flies every record without departing: attitude, alpha and
    airspeed excursions stay moderate (bounds: linear-ish flight-test practice)."""
    c = load_campaign(quick_campaign)
    worst = {"dalpha": 0.0, "phi": 0.0, "dtheta": 0.0, "dV": 0.0}
    for e in c.records:
        r = c.load_record(e)
        trim = quick_truth["conditions"][e.extra["condition"]]["trim"]
        # records start at trim; logged channels carry sensor biases, so refer to sample 0
        d = {"dalpha": np.max(np.abs(r["alpha"] - r["alpha"][0])),
             "phi": np.max(np.abs(r["phi"])),
             "dtheta": np.max(np.abs(r["theta"] - r["theta"][0])),
             "dV": np.max(np.abs(r["vtas"] - trim["vtas_ftps"]))}
        for k, v in d.items():
            worst[k] = max(worst[k], float(v))
        assert np.all(np.isfinite(np.column_stack(list(r.channels.values()))))
    print("largest excursions over all records:", {k: round(v, 2) for k, v in worst.items()})
    assert worst["dalpha"] < 8.0 and worst["phi"] < 45.0 and worst["dtheta"] < 15.0
    assert worst["dV"] < 60.0  # LSS spans +-20 kt (~ +-45 ft/s at 20,000 ft)


# --- linearization ----------------------------------------------------------------------------
def test_truth_linearization_checked_two_ways(quick_truth: dict) -> None:
    """truth.json derivatives (central differences) against the complex-step linearization of
    the same trim at every condition, and analytic entries (Xdt = 1/m, Zdt = 0, gravity terms
    in the Eq. 7 matrix)."""
    worst = 0.0
    for cid, cond in quick_truth["conditions"].items():
        af = airframe(cond["loading"])
        tr = af.trim(cond["alt_ft"], cond["kias"])
        cs = af.linearize(tr, method="complex")
        for axis in ("longitudinal", "lateral"):
            for k, v in cond[axis].items():
                ref = cs.longitudinal[k] if axis == "longitudinal" else cs.lateral[k]
                err = abs(v - ref)
                assert err <= 1e-6 * abs(ref) + 1e-9, (cid, k, v, ref)
                if abs(ref) > 1e-6:
                    worst = max(worst, err / abs(ref))
        lo = cond["longitudinal"]
        mass = (HEAVY if cond["loading"] == "heavy" else LIGHT).mass_slug
        assert lo["Xdt"] == pytest.approx(1.0 / mass, rel=1e-8)
        assert abs(lo["Zdt"]) < 1e-10
        f, _ = cs.longitudinal_matrices()
        assert f[0, 3] == pytest.approx(-lo["g"] * np.cos(lo["Theta0"]), rel=1e-13)
    print(f"largest relative difference central vs complex step: {worst:.1e}")


# --- calibration ------------------------------------------------------------------------------
def test_calibration_targets_of_issue_3(quick_truth: dict) -> None:
    cond = quick_truth["conditions"]
    tp3 = cond["TP3"]["longitudinal"]
    print("derivative       truth      Table 2    ratio   (300 KIAS, 20,000 ft, heavy)")
    for name, paper in PAPER_TABLE2.items():
        print(f"{name:8s} {tp3[name]: 11.5g} {paper: 11.5g} {tp3[name] / paper: 8.3f}")
    for name, paper in PAPER_TABLE2_OTHER.items():
        print(f"{name:8s} {tp3[name]: 11.5g} {paper: 11.5g}   (not a target)")
    for name, paper in PAPER_TABLE2.items():
        assert 0.75 <= tp3[name] / paper <= 1.25, name
    assert abs(tp3["Mw"]) < 2e-4  # "close to zero": |Mw| U0 < 0.13 rad/s^2 per rad of alpha
    modes = {m["name"]: m for m in cond["TP3"]["modes"]}
    print("mode            zeta     omega   (Table 3)")
    table3 = {"short period": (0.9863, 0.5962), "phugoid": (-0.0745, 0.1081),
              "Dutch roll": (0.1606, 2.384), "roll": (1.0, 2.192), "spiral": (1.0, 0.02441)}
    for name, m in modes.items():
        print(f"{name:14s} {m['damping']: 7.4f} {m['frequency_radps']: 8.4f}   {table3.get(name)}")
    sp, ph, dr = modes["short period"], modes["phugoid"], modes["Dutch roll"]
    assert 0.5 <= sp["frequency_radps"] <= 0.7 and sp["damping"] > 0.8
    assert ph["damping"] < 0.0 and ph["eigenvalue_real"] > 0.0   # slightly unstable
    assert ph["damping"] > -0.2
    assert 0.1 <= dr["damping"] <= 0.25 and 2.0 <= dr["frequency_radps"] <= 3.0
    assert 1.5 <= modes["roll"]["frequency_radps"] <= 3.0 and modes["roll"]["damping"] == 1.0
    assert modes["spiral"]["frequency_radps"] < 0.1
    # 200 KIAS: the short period is two stable real poles; 420 KIAS: one unstable near +1 rad/s
    low = [m for m in cond["TP1"]["modes"] if m["name"].startswith("real root (short period")]
    high = [m for m in cond["T420"]["modes"] if m["name"].startswith("real root (short period")]
    print("200 KIAS short period:", [round(m["eigenvalue_real"], 4) for m in low],
          " 420 KIAS:", [round(m["eigenvalue_real"], 4) for m in high])
    assert len(low) == 2 and all(m["eigenvalue_imag"] == 0 and m["eigenvalue_real"] < 0
                                 for m in low)
    assert len(high) == 2 and all(m["eigenvalue_imag"] == 0 for m in high)
    unstable = max(m["eigenvalue_real"] for m in high)
    assert 0.5 <= unstable <= 1.8 and min(m["eigenvalue_real"] for m in high) < 0.0
    # nondimensional Cm_alpha = Mw Iyy V / (qbar S c) rises with Mach above 0.6
    cma = []
    for cid in ("TP3", "V330", "T420"):
        tr, lo = cond[cid]["trim"], cond[cid]["longitudinal"]
        cma.append((tr["mach"], lo["Mw"] * HEAVY.iyy_slugft2 * tr["vtas_ftps"]
                    / (tr["qbar_psf"] * F16_GEOMETRY.wing_area_ft2 * F16_GEOMETRY.chord_ft)))
    print("Mach, Cm_alpha (1/rad):", [(round(m, 3), round(c, 4)) for m, c in cma])
    assert cma[0][0] > 0.6 and cma[0][1] < cma[1][1] < cma[2][1]


# --- what makes identification hard -----------------------------------------------------------
def test_roll_sweeps_rudder_coherent_with_asymmetric_flaperon(sweeps: dict) -> None:
    """dr is coherent with da during dlat sweeps (the beta feedback to the rudder, Fig. 10): the
    average coherence over 1-5 rad/s is above 0.6 at every point. Windows of 20 s (resolution
    0.31 rad/s), both sweeps of a point pooled (about 12 averages); the 10 s value is printed."""
    print("point  mean coherence dr/da 1-5 rad/s (20 s windows)  (10 s windows)")
    for (tp, inp), recs in sorted(sweeps.items()):
        if inp != "dlat":
            continue
        w, _, _, coh = pooled(recs, "da", "dr", 20.0)
        w10, _, _, coh10 = pooled(recs, "da", "dr", 10.0)
        mean = band_mean(w, coh, 1.0, 5.0)
        print(f"{tp:5s}  {mean:.3f}   ({band_mean(w10, coh10, 1.0, 5.0):.3f}); per band "
              + " ".join(f"{band_mean(w, coh, lo, hi):.2f}" for lo, hi in BANDS_RADPS))
        assert mean > 0.6, tp


def test_pitch_sweeps_symmetric_flaperon_not_coherent_with_tail(sweeps: dict) -> None:
    """During dlon sweeps df is not driven by the pitch loop: its coherence with de, averaged
    over 1-5 rad/s (as for the roll sweeps) and over 0.3-15 rad/s, stays below 0.3 (20 s
    windows). Single bands are printed, not asserted: for unrelated signals the estimate's
    expected value is about 1/n_averages (0.17 for TP1's single quick sweep, 6 windows)."""
    for (tp, inp), recs in sorted(sweeps.items()):
        if inp != "dlon":
            continue
        w, _, _, coh = pooled(recs, "de", "df", 20.0)
        bands = [band_mean(w, coh, lo, hi) for lo, hi in BANDS_RADPS]
        mean15, mean_all = band_mean(w, coh, 1.0, 5.0), band_mean(w, coh, 0.3, 15.0)
        print(f"{tp:5s} ({len(recs)} sweeps) df/de coherence: 1-5 rad/s {mean15:.3f}, "
              f"0.3-15 rad/s {mean_all:.3f}; bands " + " ".join(f"{b:.2f}" for b in bands))
        assert mean15 < 0.3 and mean_all < 0.3, tp


def test_sweeps_cover_0p3_to_15_radps(sweeps: dict) -> None:
    """Coverage, defined as: in every band of 0.3-15 rad/s (BANDS_RADPS) the primary response
    (q, p, r for dlon, dlat, dped; az for df_inj; p for dh_inj) is coherent with the excited
    input, band-mean coherence > 0.6. The input autospectrum is printed in dB below its peak
    over 0.3-15 rad/s and only checked against a 30 dB floor: the sweep amplitudes are held to
    70 % of the actuator rate limits, so they fall as 1/omega at the top of the band (measured
    down to -21 dB, e.g. TP3 dped at 12-15 rad/s, rudder-rate bound). Composite windows as in
    CIFER: 25 s below 1 rad/s (resolution 0.25 rad/s), 10 s above (0.63 rad/s); each window's
    dB referred to its own peak."""
    print("point input  response  band: coherence/dB ...")
    for (tp, inp), recs in sorted(sweeps.items()):
        out = PRIMARY_RESPONSE[inp]
        spectra = {win: pooled(recs, inp, out, win) for win in (25.0, 10.0)}
        cells = []
        for lo, hi in BANDS_RADPS:
            win = 25.0 if hi <= 1.0 else 10.0
            w, gaa, _, coh = spectra[win]
            ref = gaa[(w >= 0.3) & (w <= 15.0)].max()
            db = 10 * np.log10(band_mean(w, gaa, lo, hi) / ref)
            c = band_mean(w, coh, lo, hi)
            cells.append((lo, hi, c, db))
        print(f"{tp:5s} {inp:6s} {out:3s}  " + " ".join(f"{c:.2f}/{db:.0f}" for _, _, c, db in cells))
        for lo, hi, c, db in cells:
            assert c > 0.6 and db > -30.0, (tp, inp, lo, hi, c, db)


def test_sweeps_stay_within_actuator_rate_limits(sweeps: dict) -> None:
    """Sweep amplitudes are sized to keep surface rates at 70 % of the rate limits: the logged
    surfaces (4-sample moving average against the 0.05 deg noise) never exceed the limits, so
    the sweeps stay in the linear range of the actuators."""
    limits = dict(zip(("de", "df", "da", "dh", "dr"), FcsConfig().rate_limit_degps))
    worst = dict.fromkeys(limits, 0.0)
    for recs in sweeps.values():
        for r in recs:
            for s in limits:
                x = np.convolve(r.channels[s], np.ones(4) / 4.0, mode="valid")
                worst[s] = max(worst[s], float(np.max(np.abs(np.diff(x))) * FS_HZ))
    print("largest surface rates in sweeps (deg/s):", {s: round(v, 1) for s, v in worst.items()},
          "limits", limits)
    for s, lim in limits.items():
        assert worst[s] < lim, s
