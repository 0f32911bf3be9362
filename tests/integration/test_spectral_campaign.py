"""Frequency-response engine on the quick synthetic campaign against its exact truth (issue 4).

Truth: the Eq. 7/8 derivatives of ``truth.json`` built into the project's model structures
(``longitudinal_structure`` / ``lateral_structure``, surfaces in deg, outputs in record units:
deg, deg/s, ft/s^2), with the sensor effects the records carry applied to the model output, so
like is compared with like:

* alpha, beta: the vane filter of Eq. 4 (first-order Pade, ``tau_alpha_s``/``tau_beta_s``) as
  the structure's ``tau_alpha``/``tau_beta`` and the vane scale factor ``alpha_scale``/``beta_scale``;
* every channel with a time skew in ``sensors.skew_s`` (rate gyros 15 ms, accelerometers 5 ms):
  ``exp(-skew s)``;
* accelerometers at ``accel_location_ft`` (lever arm terms of the structure's Sensor);
* the surfaces are logged without skew, so T_yu is the bare airframe response to them.

Records: all sweep records of one test point; longitudinal JIO with references (dlon, df_inj) and
surfaces (de, df), lateral with (dlat, dped, dh_inj) and (da, dh, dr).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from flightid.checks.consistency import CHECKS_BY_AXIS, kinematic_checks
from flightid.checks.correlation import input_correlation_per_record
from flightid.identify.structures import Sensor, lateral_structure, longitudinal_structure
from flightid.identify.tfit import fit_response
from flightid.io.records import Record, read_records
from flightid.spectral import flowpath_spectra, responses_from_spectra

AXES = {
    "longitudinal": (("de", "df"), ("q", "alpha", "az", "theta"), ("dlon", "df_inj")),
    "lateral": (("da", "dh", "dr"), ("p", "r", "beta", "ay", "phi"), ("dlat", "dped", "dh_inj")),
}
EXCITES = {"longitudinal": ("dlon", "df_inj"), "lateral": ("dlat", "dped", "dh_inj")}
MUST_SHOW = ("q/de", "alpha/de", "az/de", "q/df", "p/da", "r/da", "p/dh", "r/dr", "beta/dr")
TOL_DB, TOL_DEG, MIN_COH = 1.5, 10.0, 0.6

_CACHE: dict[tuple[str, str], list[Record]] = {}


def sweeps(campaign: Path, tp: str) -> list[Record]:
    key = (str(campaign), tp)
    if key not in _CACHE:
        files = sorted(campaign.parent.glob(f"{tp.lower()}_sweep_*.csv"))
        _CACHE[key] = [r for f in files for r in read_records(f)]
    return _CACHE[key]


def truth_response(truth: dict, tp: str, axis: str, w: np.ndarray,
                   outputs: tuple[str, ...] | None = None) -> np.ndarray:
    """T (f, outputs, inputs) of the truth airframe with the record's sensor effects (outputs:
    the axis's of ``AXES`` unless given)."""
    inputs, axis_outputs, _ = AXES[axis]
    outputs = outputs or axis_outputs
    lin, sens = truth["conditions"][tp][axis], truth["sensors"]
    x, y, z = sens["accel_location_ft"]
    sensors = {o: Sensor(o, x, y, z) for o in outputs if o in ("ax", "ay", "az")}
    build = longitudinal_structure if axis == "longitudinal" else lateral_structure
    st = build(lin, inputs=inputs, outputs=outputs, sensors=sensors)
    values = {k: lin.get(k, 0.0) for k in st.parameter_names if not k.startswith("tau_")}
    values.update({f"tau_{o}": sens[f"tau_{o}_s"] for o in outputs if o in ("alpha", "beta")})
    T = st.build(values).frequency_response(w)
    for k, o in enumerate(outputs):
        T[:, k, :] *= np.exp(-1j * w * sens["skew_s"].get(o, 0.0))[:, None]
        T[:, k, :] *= sens.get(f"{o}_scale", 1.0)
    return T


def jio_vs_truth(campaign: Path, truth: dict, tp: str) -> list[dict]:
    """One row per must-show pair: JIO errors against truth where JIO coherence >= 0.6."""
    rows = []
    recs = sweeps(campaign, tp)
    for axis, (inputs, outputs, refs) in AXES.items():
        rs = [r for r in recs if r.metadata["excited_input"] in EXCITES[axis]]
        spectra = flowpath_spectra(rs, None, list(inputs + outputs + refs))
        jio = responses_from_spectra(spectra, inputs, outputs, references=refs, method="jio")
        for (o, i), r in jio.items():
            if f"{o}/{i}" not in MUST_SHOW:
                continue
            T = truth_response(truth, tp, axis, r.freq_radps)[:, outputs.index(o), inputs.index(i)]
            e = r.response / T
            db, deg = np.abs(20 * np.log10(np.abs(e))), np.abs(np.degrees(np.angle(e)))
            ok = r.coherence >= MIN_COH
            out = ok & ((db > TOL_DB) | (deg > TOL_DEG))
            rows.append({
                "pair": f"{o}/{i}", "n": int(ok.sum()),
                "band": (float(r.freq_radps[ok].min()), float(r.freq_radps[ok].max())),
                "max_db": float(db[ok].max()), "w_db": float(r.freq_radps[ok][db[ok].argmax()]),
                "max_deg": float(deg[ok].max()), "w_deg": float(r.freq_radps[ok][deg[ok].argmax()]),
                "frac_out": float(out.sum() / max(ok.sum(), 1)),
                "med_db": float(np.median(db[ok])), "med_deg": float(np.median(deg[ok])),
            })
    print(f"\n{tp}: JIO vs truth where JIO coherence >= {MIN_COH} (tolerance {TOL_DB} dB, {TOL_DEG} deg)")
    print(" pair       pts  band rad/s     max dB (at)    max deg (at)  median dB/deg  out of tol")
    for r in rows:
        print(f" {r['pair']:<9} {r['n']:4d}  {r['band'][0]:.2f}-{r['band'][1]:5.2f}  {r['max_db']:5.2f} ({r['w_db']:5.2f})"
              f"  {r['max_deg']:5.1f} ({r['w_deg']:5.2f})   {r['med_db']:.2f}/{r['med_deg']:4.1f}     {100 * r['frac_out']:4.1f} %")
    return rows


@pytest.mark.parametrize("tp", ["TP3", "TP3L"])
def test_jio_mostly_within_tolerance_of_truth(quick_campaign: Path, quick_truth: dict, tp: str) -> None:
    """A guard with a margin under the strict test below: for every must-show pair at least 60 %
    of the points with JIO coherence >= 0.6 are within 1.5 dB and 10 deg of the truth and the
    median errors are below 1 dB and 6 deg; over all pairs at least 85 % are within. Measured
    (quick campaign, seed 0, this tree): 100 % of the coherent points within tolerance on TP3 and
    TP3L, medians <= 0.24 dB and 1.5 deg."""
    rows = jio_vs_truth(quick_campaign, quick_truth, tp)
    assert {r["pair"] for r in rows} == set(MUST_SHOW)
    n_in = sum(r["n"] * (1.0 - r["frac_out"]) for r in rows)
    n_all = sum(r["n"] for r in rows)
    print(f"{tp}: {100 * n_in / n_all:.1f} % of {n_all} coherent points within tolerance")
    for r in rows:
        assert r["n"] >= 20, r
        assert r["frac_out"] <= 0.40, r
        assert r["med_db"] < 1.0 and r["med_deg"] < 6.0, r
    assert n_in / n_all >= 0.85


@pytest.mark.parametrize("tp", ["TP3", "TP3L"])
def test_jio_within_tolerance_of_truth_wherever_coherent(quick_campaign: Path, quick_truth: dict,
                                                         tp: str) -> None:
    """Issue 4: JIO bare-airframe responses within 1.5 dB and 10 deg of the truth linearization
    wherever the JIO coherence >= 0.6 (the must-show pairs).

    Measured (quick campaign, seed 0): the worst pairs are r/da, 1.22 dB (8.6 rad/s) / 7.7 deg
    (3.0 rad/s) on TP3 and 0.85 dB (5.1 rad/s) / 7.5 deg (3.7 rad/s) on TP3L, and alpha/de
    8.5 deg (TP3, 0.68 rad/s). The margin is small and the test holds for this seed, not for
    every seed: on seeds 1-3 r/da reaches 10.6, 10.0 and 10.9 deg (TP3, TP3L seed 1, TP3 seed
    3), 10.2 deg on TP3L seed 2, and r/dr 10.4 deg or 1.50-1.53 dB (TP3 seed 2, TP3L seed 1):
    at coherence 0.6 the random error (docs/method.md §2.7) is about 4 deg. The systematic part:
    without turbulence and sensor noise TP3's r/da is 5.2 deg off at 3.5 rad/s (the sweeps
    measure the nonlinear airframe's describing function, truth.json the small-signal
    linearization)."""
    rows = jio_vs_truth(quick_campaign, quick_truth, tp)
    bad = [r["pair"] for r in rows if r["max_db"] > TOL_DB or r["max_deg"] > TOL_DEG]
    assert not bad, f"out of tolerance: {bad}"


def test_roll_sweeps_rudder_direct_is_wrong_and_report_recommends_jio(quick_campaign: Path,
                                                                        quick_truth: dict) -> None:
    """Paper Figs. 9-13: in each roll sweep the surfaces are correlated (flaperons and differential
    tail ganged, rudder through the beta feedback), the per-record report recommends JIO, and the
    direct (SISO) rudder responses from the roll sweeps are far from the truth while JIO from all
    lateral records is close (median errors over 0.5-10 rad/s)."""
    recs = sweeps(quick_campaign, "TP3")
    roll = [r for r in recs if r.metadata["excited_input"] == "dlat"]
    reports = input_correlation_per_record(roll, None, ["da", "dh", "dr"], references=["dlat"])
    for rep in reports:
        print(rep.records[0], rep.recommendation, {f"{a}/{b}": round(v, 2)
                                                   for (a, b), v in rep.average_coherence.items() if a < b})
        assert rep.recommendation == "jio" and rep.reliable
        assert rep.average_coherence[("da", "dh")] > 0.8
        assert rep.average_coherence[("da", "dr")] > 0.3
    inputs, outputs, refs = AXES["lateral"]
    direct = responses_from_spectra(flowpath_spectra(roll, None, list(inputs + outputs)),
                                    inputs, outputs, method="direct")
    lat = [r for r in recs if r.metadata["excited_input"] in EXCITES["lateral"]]
    jio = responses_from_spectra(flowpath_spectra(lat, None, list(inputs + outputs + refs)),
                                 inputs, outputs, references=refs, method="jio")
    for o in ("p", "r", "beta"):
        med = {}
        for name, res in (("direct", direct), ("jio", jio)):
            r = res[(o, "dr")]
            band = (r.freq_radps >= 0.5) & (r.freq_radps <= 10.0)
            T = truth_response(quick_truth, "TP3", "lateral", r.freq_radps)[:, outputs.index(o), 2]
            e = r.response[band] / T[band]
            med[name] = (float(np.median(np.abs(20 * np.log10(np.abs(e))))),
                         float(np.median(np.abs(np.degrees(np.angle(e))))))
        print(f"{o}/dr median |error| 0.5-10 rad/s: direct from roll sweeps {med['direct'][0]:.1f} dB "
              f"{med['direct'][1]:.0f} deg; JIO {med['jio'][0]:.1f} dB {med['jio'][1]:.0f} deg")
        assert med["direct"][0] > 6.0 or med["direct"][1] > 30.0
        assert med["jio"][0] < 1.0 and med["jio"][1] < 5.0


def _expected_check(truth: dict, tp: str, check: str, result) -> tuple[float, float]:
    """(K, tau_ms) the check should find on exact data: the check's ratio formed from the truth
    responses to the primary surface (with the sensor model: vane filter and scale, skews), fitted
    the same way (same band, same coherence weights) as the measured one."""
    w = result.response.freq_radps
    s = 1j * w
    sens = truth["sensors"]
    D = np.pi / 180.0
    if check == "alpha":
        T = truth_response(truth, tp, "longitudinal", w,
                           ("q", "alpha", "az", "theta", "ax"))[:, :, 0]  # to de
        lin = truth["conditions"][tp]["longitudinal"]
        U0, W0, th0 = lin["U0"], lin["W0"], lin["Theta0"]
        udot_kin = T[:, 4] - W0 * D * T[:, 0] - 32.174 * np.cos(th0) * D * T[:, 3]
        wdot_kin = (T[:, 2] + U0 * D * T[:, 0] - 32.174 * np.sin(th0) * D * T[:, 3]
                    - W0 / U0 * udot_kin)
        ratio = s * (U0**2 + W0**2) / U0 * D * T[:, 1] / wdot_kin
    elif check == "beta":
        T = truth_response(truth, tp, "lateral", w)[:, :, 2]  # to dr: p, r, beta, ay, phi
        lin = truth["conditions"][tp]["lateral"]
        U0, W0, th0 = lin["U0"], lin["W0"], lin["Theta0"]
        vdot_kin = (T[:, 3] - U0 * D * T[:, 1] + W0 * D * T[:, 0]
                    + 32.174 * np.cos(th0) * D * T[:, 4])
        ratio = s * np.hypot(U0, W0) * D * T[:, 2] / vdot_kin
    else:
        rate = {"pitch": "q", "roll": "p", "yaw": "r"}[check]
        ratio = np.exp(-s * sens["skew_s"].get(rate, 0.0))
    fit = fit_response(w, ratio, result.response.coherence, 0, 0,
                       band_radps=result.band_radps, tau_bounds_s=(-0.5, 0.5))
    return fit.K, 1e3 * fit.tau_s


@pytest.mark.parametrize("tp", ["TP3", "TP3L"])
def test_consistency_checks_recover_sensor_truth(quick_campaign: Path, quick_truth: dict, tp: str) -> None:
    """Kinematic checks (docs/method.md §6) on the sweeps of each axis, as the pipeline runs them (rate
    checks first, each acceptable rate advanced by its tau before the vane checks): scale factors
    within 2 % of the sensor truth (gyros 1, alpha vane ``alpha_scale`` = 1.02, beta vane 1.0)
    and delays within 10 ms of it (gyro skews 15 ms; the alpha and beta vane filters, 45 ms).
    Printed beside each: what the same fit gives on exact data (the check's ratio formed from the
    truth responses with the sensor model, over the same band, rate skews removed for the vane
    checks as the correction removes them). Measured (seed 0): alpha 38.5 / 42.1 ms, K 1.013 /
    1.014; beta 53.1 / 42.8 ms, K 0.996 / 0.994 (TP3 / TP3L). The pipeline's checks on other
    campaigns and seeds are in README (spectral section): turbulence and noise move K by about
    1 %, and the uncorrected az skew (5 ms) takes about 0.4 % off K_alpha."""
    sens = quick_truth["sensors"]
    no_rate_skew = {**quick_truth, "sensors": {**sens, "skew_s": {
        k: v for k, v in sens["skew_s"].items() if k not in ("p", "q", "r")}}}
    recs = sweeps(quick_campaign, tp)
    truth_K = {"pitch": 1.0, "roll": 1.0, "yaw": 1.0, "alpha": sens["alpha_scale"],
               "beta": sens["beta_scale"]}
    print(f"\n{tp} check   K (truth)        tau ms (exact data) [sensor truth]  J")
    for axis, inp in (("pitch", "dlon"), ("roll", "dlat"), ("yaw", "dped")):
        rep = kinematic_checks([r for r in recs if r.metadata["excited_input"] == inp], None,
                               checks=CHECKS_BY_AXIS[axis])
        for c, r in rep.checks.items():
            vane = c in ("alpha", "beta")
            K_exp, tau_exp = _expected_check(no_rate_skew if vane else quick_truth, tp, c, r)
            raw = {"alpha": 1e3 * sens["tau_alpha_s"], "beta": 1e3 * sens["tau_beta_s"]}.get(
                c, 1e3 * sens["skew_s"].get({"pitch": "q", "roll": "p", "yaw": "r"}.get(c, ""), 0.0))
            print(f"  {axis:5s} {c:5s} {r.K:.4f} ({truth_K[c]:.2f}, exact data {K_exp:.4f})  "
                  f"{r.tau_ms:6.1f} ({tau_exp:6.1f}) [{raw:.0f}]  {r.cost:.1f}")
            assert r.acceptable
            assert abs(r.K / truth_K[c] - 1.0) < 0.02, (c, r.K)
            assert abs(r.tau_ms - raw) < 10.0, (c, r.tau_ms, raw)
            if vane:
                assert set(rep.rate_shifts_ms) == {"pitch": {"q"}, "yaw": {"p", "r"}}[axis]
