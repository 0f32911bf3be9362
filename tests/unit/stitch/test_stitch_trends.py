"""Trends over airspeed and loading (Figs. 26-33) against the truth airframe."""

from __future__ import annotations

import json

import numpy as np
from stitchtruth import ALT_FT

from flightid.aircraft import HEAVY, loading_for_weight
from flightid.flightsim.airframe import Airframe
from flightid.stitch.baseline import StitchPointModel
from flightid.stitch.model import StitchedModel
from flightid.stitch.trends import (
    bode,
    derivative_tables,
    eigenvalues_over_airspeed,
    frequency_responses_over_airspeed,
    frequency_responses_over_loading,
    nondimensional_over_mach,
    state_space,
)

W = np.logspace(np.log10(0.5), 1.0, 30)


def _phase_err(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs((a - b + 180.0) % 360.0 - 180.0)


def _interpolated_point_model(points: list[StitchPointModel], vtas_ftps: float) -> tuple[dict, dict]:
    """Eq. 7/8 derivatives linearly interpolated in true airspeed between the two neighbouring
    anchors (all at one loading, so per-mass and force-form interpolation agree)."""
    v = np.array([p.vtas_ftps for p in points])
    j = int(np.clip(np.searchsorted(v, vtas_ftps) - 1, 0, v.size - 2))
    f = (vtas_ftps - v[j]) / (v[j + 1] - v[j])
    a, b = points[j], points[j + 1]
    return ({k: (1 - f) * a.longitudinal[k] + f * b.longitudinal[k] for k in a.longitudinal},
            {k: (1 - f) * a.lateral[k] + f * b.lateral[k] for k in a.lateral})


def test_responses_over_airspeed(model: StitchedModel, truth_heavy: Airframe,
                                 heavy_points: list[StitchPointModel]) -> None:
    """Figs. 26-28 at anchors (200, 300, 420 KIAS: the truth) and between them (330, 390 KIAS:
    the anchors' point models interpolated linearly in airspeed, which is what the tables
    define, with the stitched trim's U0, W0, Theta0).

    The truth is not the reference between anchors: its derivatives do not vary linearly in
    airspeed. At 330 KIAS the interpolated Mw is 7.6e-4 1/(ft*s) against the truth's 2.6e-4
    (near-neutral static stability, Mw ~ 0); that one derivative alone, put into the truth's
    model, gives the 1.4 dB / 30 deg q/de error at 0.5 rad/s the stitched model shows (the trim
    differences alone give 0.001 dB / 0.004 deg). The errors against the truth are printed."""
    kias = (200.0, 300.0, 330.0, 390.0, 420.0)
    pairs = (("q", "de"), ("p", "da"), ("r", "dr"))
    tr = frequency_responses_over_airspeed(model, kias, pairs=pairs, freq_radps=W)
    json.dumps(tr.to_dict())
    print(f"\n{'KIAS':>5} {'pair':>5} {'reference':>13} {'max dB err':>10} {'max deg err':>11}"
          f" | vs truth: {'dB':>6} {'deg':>7}")
    for i, k in enumerate(kias):
        lin = truth_heavy.linearize(truth_heavy.trim(ALT_FT, k))
        truth = bode(lin.longitudinal, lin.lateral, pairs, W)
        if k in (200.0, 300.0, 420.0):
            ref, label = truth, "truth"
        else:
            st = model.linearize(model.trim(kias=k, alt_ft=ALT_FT))
            lon, lat = _interpolated_point_model(heavy_points, st.trim.vtas_ftps)
            kin = {n: st.longitudinal[n] for n in ("U0", "W0", "Theta0", "g")}
            ref = bode({**lon, **kin}, {**lat, **kin, "Vtot": st.lateral["Vtot"]}, pairs, W)
            label = "interpolated"
        for key, (mag, ph) in ref.items():
            dm = np.max(np.abs(tr.magnitude_db[key][i] - mag))
            dp = np.max(_phase_err(tr.phase_deg[key][i], ph))
            tm = np.max(np.abs(tr.magnitude_db[key][i] - truth[key][0]))
            tp = np.max(_phase_err(tr.phase_deg[key][i], truth[key][1]))
            print(f"{k:5.0f} {key:>5} {label:>13} {dm:10.4f} {dp:11.4f} | {tm:16.3f} {tp:7.3f}")
            assert dm < 0.05 and dp < 0.5, (k, key)
    # high-frequency pitch response grows with speed (Fig. 26)
    assert np.all(np.diff(tr.magnitude_db["q/de"][:, -1]) > 0)


def test_eigenvalues_over_airspeed(model: StitchedModel, truth_heavy: Airframe) -> None:
    kias = (200.0, 250.0, 300.0, 360.0, 420.0)
    ev = eigenvalues_over_airspeed(model, kias)
    json.dumps(ev.to_dict())
    print("\nKIAS  longitudinal eigenvalues (stitched) | truth")
    for i, k in enumerate(kias):
        lin = truth_heavy.linearize(truth_heavy.trim(ALT_FT, k))
        t_lon = np.sort_complex(np.linalg.eigvals(state_space(lin.longitudinal,
                                                              "longitudinal").F))
        t_lat = np.sort_complex(np.linalg.eigvals(state_space(lin.lateral, "lateral").F))
        print(f"{k:4.0f}  {np.round(ev.longitudinal[i], 3)} | {np.round(t_lon, 3)}")
        np.testing.assert_allclose(ev.longitudinal[i], t_lon, rtol=1e-4, atol=1e-5)
        np.testing.assert_allclose(ev.lateral[i], t_lat, rtol=1e-4, atol=1e-5)
    dr = [next(m for m in modes if m["name"] == "Dutch roll") for modes in ev.modes]
    print("Dutch roll omega", [round(m["omega_radps"], 3) for m in dr],
          "zeta", [round(m["zeta"], 3) for m in dr])
    # Fig. 30: the Dutch roll stiffens with speed over the envelope. Not monotonic between
    # 200 and 250 KIAS: the truth's own omega is 2.321 then 2.306 rad/s (equal eigenvalues
    # above), so only the envelope trend is asserted.
    omegas = [m["omega_radps"] for m in dr]
    assert omegas[-1] > omegas[2] > omegas[0]


def test_nondimensional_over_mach(model: StitchedModel) -> None:
    nd = nondimensional_over_mach(model, (200.0, 250.0, 300.0, 360.0, 420.0))
    json.dumps(nd.to_dict())
    print("\nMach     Cm_alpha  Cm_u     Cm_q     Cm_de (per rad)")
    for row in zip(nd.mach, nd.Cm_alpha, nd.Cm_u, nd.Cm_q, nd.Cm_de):
        print("  ".join(f"{x:8.4f}" for x in row))
    assert np.all(nd.Cm_de < 0) and np.all(nd.Cm_q < 0)
    assert np.all(np.diff(nd.mach) > 0)


def test_responses_over_loading(model: StitchedModel) -> None:
    """Figs. 32-33: weights 22,500-28,400 lb (extrapolated beyond the two Table 4 loadings)
    against the truth airframe flown at the same loadings."""
    weights = (22500.0, 25343.0, 26925.0, 27387.0, 28400.0)
    tr = frequency_responses_over_loading(model, weights, freq_radps=W)
    json.dumps(tr.to_dict())
    print(f"\n{'weight':>7} {'pair':>5} {'max dB err':>10} {'max deg err':>11}")
    for i, wt in enumerate(weights):
        af = Airframe(loading_for_weight(wt))
        lin = af.linearize(af.trim(ALT_FT, 300.0))
        want = bode(lin.longitudinal, lin.lateral, (("q", "de"), ("w", "df")), W)
        for key, (mag, ph) in want.items():
            dm = np.max(np.abs(tr.magnitude_db[key][i] - mag))
            dp = np.max(_phase_err(tr.phase_deg[key][i], ph))
            print(f"{wt:7.0f} {key:>5} {dm:10.3f} {dp:11.3f}")
            assert dm < 2.0 and dp < 10.0


def test_derivative_tables_json(model: StitchedModel) -> None:
    d = derivative_tables(model, ["M_w", "M_q", "L_da"])
    json.dumps(d)
    assert len(d["derivatives"]["M_q"]) == len(d["anchor_vtas_ftps"]) == 5
    assert d["units"]["M_q"] == "ft*lbf/(rad/s)"
    assert model.tables.reference == HEAVY
