"""DERIVID-like fits recover known models from perturbed exact frequency responses."""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

from flightid.errors import FlightIdError
from flightid.identify.derivid import (
    ResponseData,
    as_response,
    determine_structure,
    fit_point_model,
    model_responses,
)
from flightid.identify.structures import (
    TABLE2_LONGITUDINAL,
    TABLE2_TRIM,
    Sensor,
    lateral_structure,
    longitudinal_structure,
    parameter_set,
)

W = np.geomspace(0.1, 20.0, 250)
BAND = (0.3, 12.0)
LON_CONFIG = {
    "fixed": {k: TABLE2_LONGITUDINAL[k] for k in ("Xu", "Zu", "Xdt", "Zdt", "Mdt")},
    "eliminated": ["Xq", "Zq", "Mw", "Xde", "Xdf"],
    "constraints": [{"parameter": "Mu", "equation": {"c0": 0.0, "Mw": 0.074059,
                                                     "Mde": -0.0012908, "Mdf": -0.00056088}}],
}
LAT_TRUTH = {"Yv": -0.15, "Yp": 0.0, "Yr": 0.0, "Lv": -0.06, "Lp": -2.5, "Lr": 0.5, "Nv": 0.01,
             "Np": -0.02, "Nr": -0.4, "Yda": 0.0, "Lda": -0.49, "Nda": -0.005, "Ydr": 0.12,
             "Ldr": 0.05, "Ndr": -0.06, "tau_da": 0.0, "tau_dr": 0.0, "tau_beta": 0.0}


def _perturbed(model, pairs, seed: int, level: float = 0.02) -> list[ResponseData]:
    """Exact responses times (1 + complex noise of ``level`` rms per part), coherence 0.8-0.98."""
    rng = np.random.default_rng(seed)
    out = []
    for r in model_responses(model, W, pairs):
        noise = 1 + level * (rng.standard_normal(W.size) + 1j * rng.standard_normal(W.size))
        coh = 0.89 + 0.09 * np.sin(3 * np.log(W) + rng.uniform(0, 6))
        out.append(ResponseData(r.output, r.input, W, r.response * noise, coh, BAND))
    return out


def _start(truth, free, factor_seed: int = 3):
    rng = np.random.default_rng(factor_seed)
    return {k: (v * (1 + 0.3 * rng.choice([-1, 1])) if k in free else v) for k, v in truth.items()}


def _check(result, truth, max_err_percent: float) -> None:
    print(f"\n{'param':8s} {'truth':>11s} {'estimate':>11s} {'err%':>8s} {'CR%':>7s} "
          f"{'CRsc%':>7s} {'I%':>7s} {'err/CR':>7s}")
    for p in result.parameters:
        if p.status in ("free", "constrained"):
            t = truth[p.name]
            err = 100 * (p.value - t) / abs(t)
            ins = "" if p.insensitivity_percent is None else f"{p.insensitivity_percent:7.3f}"
            print(f"{p.name:8s} {t:11.5g} {p.value:11.5g} {err:8.3f} {p.cr_percent:7.3f} "
                  f"{p.cr_scaled_percent:7.3f} {ins:>7s} {abs(p.value - t) / p.cr:7.3f}")
            if p.status == "free":
                assert abs(p.value - t) < 3 * p.cr, p.name
                if p.cr_percent <= 20.0:  # identifiable by the guideline
                    assert abs(err) < max_err_percent, p.name
                else:  # the data do not see it: it must be flagged
                    assert p.name in result.flags.high_cr
    print(f"J_ave = {result.j_ave:.3f}; costs " +
          ", ".join(f"{c.output}/{c.input} {c.cost:.2f}" for c in result.costs))
    assert result.j_ave < 5.0


def test_longitudinal_recovery_table2() -> None:
    sensors = {"az2": Sensor("az", x_ft=-12.0), "ax2": Sensor("ax", z_ft=1.5)}
    s = longitudinal_structure(TABLE2_TRIM, outputs=("q", "alpha", "ax", "ax2", "az", "az2",
                                                     "udot", "wdot", "theta"), sensors=sensors)
    truth = {**TABLE2_LONGITUDINAL, "tau_alpha": 0.0}
    ps0 = parameter_set(s, truth, LON_CONFIG)
    truth = ps0.expand()  # Mu from the constraint
    model = s.build(truth)
    pairs = [(o, i) for o in s.outputs for i in ("de", "df")]
    result = fit_point_model(s, _perturbed(model, pairs, 1), start=_start(truth, ps0.free),
                             config=LON_CONFIG)
    print(result.table())
    _check(result, truth, 3.0)
    mu = result.estimate("Mu")
    v = result.values
    assert mu.value == pytest.approx(0.074059 * v["Mw"] - 0.0012908 * v["Mde"]
                                     - 0.00056088 * v["Mdf"], rel=1e-13, abs=1e-18)
    assert v["Xu"] == TABLE2_LONGITUDINAL["Xu"] and v["Xq"] == 0.0 and v["Mw"] == 0.0
    assert {m.name for m in result.modes} == {"short period", "phugoid"}
    assert result.flags.j_ave_ok and not result.flags.high_cr
    doc = json.loads(json.dumps(result.to_dict()))
    assert doc["parameters"][0]["name"] == "Xu" and len(doc["costs"]) == len(pairs)


def test_lateral_recovery_f16_like() -> None:
    s = lateral_structure(TABLE2_TRIM, inputs=("da", "dr"))
    cfg = {"eliminated": ["Yp", "Yr", "Yda"]}
    ps0 = parameter_set(s, LAT_TRUTH, cfg)
    model = s.build(LAT_TRUTH)
    pairs = [(o, i) for o in s.outputs for i in s.inputs]
    result = fit_point_model(s, _perturbed(model, pairs, 2), start=_start(LAT_TRUTH, ps0.free),
                             config=cfg)
    print(result.table())
    print([(m.name, round(m.zeta, 4), round(m.omega_radps, 4)) for m in result.modes])
    _check(result, LAT_TRUTH, 3.0)
    assert result.flags.high_cr == ("Lr",)  # roll due to yaw rate: seen by no response here
    assert {m.name for m in result.modes} == {"Dutch roll", "roll", "spiral"}


def test_delay_and_pade_recovered() -> None:
    s = longitudinal_structure(TABLE2_TRIM, inputs=("de",), outputs=("q", "alpha", "az"))
    truth = {k: TABLE2_LONGITUDINAL.get(k, 0.0) for k in s.parameter_names}
    truth.update(tau_de=0.02, tau_alpha=0.045)
    cfg = {"free": ["Zw", "Mq", "Zde", "Mde", "tau_de", "tau_alpha"]}
    model = s.build(truth)
    start = {**truth, "tau_de": 0.01, "tau_alpha": 0.03, "Mq": -0.4, "Zde": -2.0}
    # data on the fit grid itself, so no interpolation error: exact recovery expected
    w_fit = np.geomspace(0.3, 12.0, 20)
    result = fit_point_model(s, model_responses(model, w_fit, [(o, "de") for o in s.outputs],
                                                0.95), start=start, config=cfg)
    print(result.table())
    for k in cfg["free"]:
        assert result.values[k] == pytest.approx(truth[k], rel=1e-6), k
    assert result.j_ave < 1e-12


def test_structure_determination_eliminates_true_zeros() -> None:
    s = longitudinal_structure(TABLE2_TRIM, inputs=("de", "df"))
    truth = {k: TABLE2_LONGITUDINAL.get(k, 0.0) for k in s.parameter_names}
    model = s.build(truth)
    pairs = [(o, i) for o in s.outputs for i in s.inputs]
    data = _perturbed(model, pairs, 4)
    cfg = {"fixed": {"Xu": truth["Xu"], "Zu": truth["Zu"], "Mu": truth["Mu"]},
           "eliminated": ["Xde", "Xdf"]}
    start = {**truth, "Xq": 0.5, "Zq": -1.0, "Mw": 0.001}  # truly zero, started nonzero
    full = fit_point_model(s, data, start=start, config=cfg)
    result = determine_structure(s, data, start=start, config=cfg)
    print(full.table())
    print(result.table())
    for step in result.log:
        print(step)
    eliminated = {st.parameter for st in result.log if st.action == "eliminated"}
    assert {"Xq", "Zq", "Mw"} <= eliminated
    assert eliminated <= {"Xq", "Zq", "Mw"}  # nothing real is removed
    assert result.j_ave <= full.j_ave * 1.05
    assert all(result.estimate(k).status == "eliminated" for k in ("Xq", "Zq", "Mw"))
    assert result.flags.all_ok


def test_response_protocol_and_errors() -> None:
    obj = SimpleNamespace(output_name="q", input_name="de", freq_radps=W,
                          response=np.ones(W.size, complex), coherence=np.full(W.size, 0.9))
    r = as_response(obj)
    assert (r.output, r.input, r.band_radps) == ("q", "de", None)
    s = longitudinal_structure(TABLE2_TRIM, inputs=("de",), outputs=("q",))
    bad_coh = ResponseData("q", "de", W, np.ones(W.size, complex), np.full(W.size, 0.3))
    with pytest.raises(FlightIdError, match="no_coherent_band"):
        fit_point_model(s, [bad_coh], start=TABLE2_LONGITUDINAL, config={"free": ["Mq"]})
    with pytest.raises(FlightIdError, match="response_duplicate"):
        fit_point_model(s, [obj, obj], start=TABLE2_LONGITUDINAL, config={"free": ["Mq"]})
    with pytest.raises(FlightIdError, match="response_not_in_structure"):
        fit_point_model(s, [ResponseData("az", "de", W, np.ones(W.size, complex),
                                         np.ones(W.size))], config={"free": ["Mq"]})
    with pytest.raises(FlightIdError):
        as_response(SimpleNamespace(output="q", input="de", freq_radps=W[::-1],
                                    response=np.ones(W.size), coherence=np.ones(W.size)))


def test_structure_determination_keeps_a_parameter_the_cost_needs() -> None:
    # exact data: a small but real Mw (I% ~ 76) cannot go without raising J_ave
    s = longitudinal_structure(TABLE2_TRIM, inputs=("de",), outputs=("q", "alpha", "az", "theta"))
    truth = {**{k: TABLE2_LONGITUDINAL.get(k, 0.0) for k in s.parameter_names}, "Mw": 2e-5}
    data = model_responses(s.build(truth), np.geomspace(*BAND, 20),
                           [(o, "de") for o in s.outputs], 0.9)
    result = determine_structure(s, data, start=truth,
                                 config={"free": ["Zw", "Mw", "Mq", "Zde", "Mde"]})
    for step in result.log:
        print(step)
    assert [(st.parameter, st.action) for st in result.log] == [("Mw", "restored (keep)")]
    assert result.estimate("Mw").status == "free"
    assert result.values["Mw"] == pytest.approx(2e-5, rel=1e-6)


def _table2_monte_carlo(n_seeds: int, noise) -> tuple[list[str], np.ndarray, np.ndarray,
                                                        np.ndarray, np.ndarray]:
    """Table-2 fits (q, alpha, az for de, df; six free) to exact responses perturbed at the
    random-error level of n_d = 10, ``noise(rng, n)`` giving the unit-variance sequence along the
    20 fit points of each magnitude and phase. Returns (free names, truth, estimates, scaled and
    colored bounds (absolute), one row per seed)."""
    s = longitudinal_structure(TABLE2_TRIM, outputs=("q", "alpha", "az"))
    truth = {k: TABLE2_LONGITUDINAL.get(k, 0.0) for k in s.parameter_names}
    ps = parameter_set(s, truth, {"free": ["Zw", "Mq", "Zde", "Zdf", "Mde", "Mdf"]})
    w = np.geomspace(*BAND, 20)
    T = s.build(truth).frequency_response(w)
    est, scaled, colored = [], [], []
    for seed in range(n_seeds):
        rng = np.random.default_rng(seed)
        data = []
        for k, (o, i) in enumerate((o, i) for o in s.outputs for i in s.inputs):
            g2 = 0.84 + 0.14 * np.sin(2.0 * np.log(w) + k)
            eps = np.sqrt(1 - g2) / np.sqrt(g2 * 2 * 10.0)
            h = T[:, s.outputs.index(o), s.inputs.index(i)]
            h = h * (1 + eps * noise(rng, w.size)) * np.exp(1j * eps * noise(rng, w.size))
            data.append(ResponseData(o, i, w, h, g2))
        r = fit_point_model(s, data, ps, n_starts=1)
        est.append([r.values[k] for k in ps.free])
        scaled.append([abs(r.values[k]) * r.estimate(k).cr_scaled_percent / 100 for k in ps.free])
        colored.append([abs(r.values[k]) * r.estimate(k).cr_colored_percent / 100
                        for k in ps.free])
    return (list(ps.free), np.array([truth[k] for k in ps.free]), np.array(est),
            np.array(scaled), np.array(colored))


def test_monte_carlo_scatter_matches_scaled_bounds() -> None:
    """docs/method.md §16: over noise seeds with the coherence's random-error statistics (n_d = 10),
    the estimates scatter like the residual-scaled bound and like the colored-residual one, which
    white residuals leave close to it (bench/bench_identify.py: 30 seeds)."""
    free, truth_v, est, crs, col = _table2_monte_carlo(12, lambda rng, n: rng.standard_normal(n))
    ratio = est.std(axis=0, ddof=1) / crs.mean(axis=0)
    ratio_col = est.std(axis=0, ddof=1) / col.mean(axis=0)
    z = np.abs(est - truth_v) / crs
    print("scatter / CR_scaled:", {k: round(float(v), 3) for k, v in zip(free, ratio)})
    print("scatter / CR_colored:", {k: round(float(v), 3) for k, v in zip(free, ratio_col)})
    print("fraction within 2 CR_scaled:",
          {k: round(float(v), 3) for k, v in zip(free, (z < 2).mean(axis=0))})
    assert np.all((ratio > 0.5) & (ratio < 1.8))  # 12 seeds: the sd itself is uncertain by ~20 %
    assert np.all((ratio_col > 0.5) & (ratio_col < 1.8))
    assert np.all((z < 2).mean(axis=0) >= 0.75)


def _ar1(rng: np.random.Generator, n: int, rho: float) -> np.ndarray:
    """Unit-variance first-order autoregressive sequence (correlation rho between neighbours)."""
    x = np.empty(n)
    x[0] = rng.standard_normal()
    for k in range(1, n):
        x[k] = rho * x[k - 1] + math.sqrt(1.0 - rho**2) * rng.standard_normal()
    return x


def test_colored_residual_bound_follows_errors_correlated_along_frequency() -> None:
    """Errors correlated between neighbouring fit points (first-order autoregressive along the
    grid, rho = 0.8, the random-error level of n_d = 10): over 40 seeds the residual-scaled bound,
    which takes the points as independent, is too small by more than a factor 2 for some
    parameters; the colored-residual bound (docs/method.md §8.5) is within a factor 2 of the scatter
    for every one (measured 1.02-1.88 against 1.66-2.77)."""
    free, _, est, scaled, colored = _table2_monte_carlo(40, lambda rng, n: _ar1(rng, n, 0.8))
    sd = est.std(axis=0, ddof=1)
    r_scaled, r_colored = sd / scaled.mean(axis=0), sd / colored.mean(axis=0)
    print("scatter / CR_scaled:", {k: round(float(v), 2) for k, v in zip(free, r_scaled)})
    print("scatter / CR_colored:", {k: round(float(v), 2) for k, v in zip(free, r_colored)})
    assert r_scaled.max() > 2.0
    assert np.all((r_colored > 0.5) & (r_colored < 2.0))
    assert np.all(r_colored < r_scaled)


def test_spectral_frequency_response_is_accepted_as_is() -> None:
    """Interface check: flightid.spectral's FrequencyResponse fits the protocol unchanged."""
    response = pytest.importorskip("flightid.spectral.response")
    s = longitudinal_structure(TABLE2_TRIM, inputs=("de",), outputs=("q",))
    truth = {k: TABLE2_LONGITUDINAL.get(k, 0.0) for k in s.parameter_names}
    exact = model_responses(s.build(truth), W, [("q", "de")])[0]
    fr = response.FrequencyResponse(freq_radps=W, response=exact.response,
                                    coherence=np.full(W.size, 0.9),
                                    random_error=np.full(W.size, 0.05), input="de", output="q")
    r = fit_point_model(s, [fr], start={**truth, "Mq": -0.7}, config={"free": ["Mq", "Mde"]})
    assert r.values["Mq"] == pytest.approx(truth["Mq"], rel=1e-3)


def test_structure_determination_fixes_protected_parameters_and_keeps_others() -> None:
    """``fix_instead`` fixes a failing sensor delay at the given value instead of eliminating it;
    ``keep`` parameters are never offered."""
    s = longitudinal_structure(TABLE2_TRIM, outputs=("q", "alpha", "az"))
    truth = {**TABLE2_LONGITUDINAL, "tau_alpha": 0.0}
    ps0 = parameter_set(s, truth, LON_CONFIG)
    model = s.build(ps0.expand())
    pairs = [(o, i) for o in s.outputs for i in ("de", "df")]
    ps = ps0.with_status("tau_alpha", "free", 0.02).with_status("Xdf", "free", 0.001)
    r = determine_structure(s, _perturbed(model, pairs, 2), ps, fix_instead={"tau_alpha": 0.01},
                            keep=["Xdf"])
    steps = {st.parameter: st.action for st in r.log}
    assert "Xdf" not in steps and r.estimate("Xdf").status == "free"
    # tau_alpha (true 0) fails the guidelines: fixed at 0.01, or kept when fixing costs too much
    assert steps.get("tau_alpha") in ("fixed at 0.01", "restored (keep)"), steps
    if steps.get("tau_alpha") == "fixed at 0.01":
        assert r.estimate("tau_alpha").status == "fixed"
        assert r.estimate("tau_alpha").value == pytest.approx(0.01)


@pytest.mark.parametrize("kias,loading", [(200.0, "heavy"), (360.0, "heavy"), (420.0, "heavy"),
                                          (300.0, "light")])
def test_a_priori_start_converges_across_the_envelope(kias: float, loading: str) -> None:
    """From the a priori start the pipeline uses, a reduced structure (Xq, Xde eliminated, zero
    in this truth) fits the synthetic airframe's exact linearization (2 % noise) at every speed.
    With the former stability-axis Xw start (wrong sign above 300 KIAS) these fits ended at J_ave
    690-1080 at 360 and 420 KIAS and 300 KIAS light; now J_ave 0.61-0.62 and Mw, Mq within 1 %
    (Mw is 1e-4..5e-3 rad/s^2/(ft/s), unstable at 360-420 KIAS)."""
    airframe = pytest.importorskip("flightid.flightsim.airframe")
    from flightid.aircraft import F16_GEOMETRY, HEAVY, LIGHT
    from flightid.identify.structures import a_priori_start

    ld = {"heavy": HEAVY, "light": LIGHT}[loading]
    af = airframe.Airframe(ld)
    trim = af.trim(20000.0, kias)
    lon = af.linearize(trim).longitudinal
    s = longitudinal_structure(lon, inputs=("de", "df"))
    elim = ("Xq", "Xde")
    truth = {k: 0.0 if k in elim else lon.get(k, 0.0) for k in s.parameter_names}
    data = _perturbed(s.build(truth), [(o, i) for o in s.outputs for i in ("de", "df")], seed=1)
    g = F16_GEOMETRY
    start = a_priori_start("longitudinal", lon, trim.qbar_psf, ld.mass_slug,
                           (ld.ixx_slugft2, ld.iyy_slugft2, ld.izz_slugft2), g.wing_area_ft2,
                           g.span_ft, g.chord_ft, ("de", "df"))
    known = ("Xu", "Zu", "Mu", "Xdt", "Zdt", "Mdt")
    start.update({k: truth[k] for k in known if k in truth})
    ps = parameter_set(s, start, {"fixed": {k: truth[k] for k in ("Xu", "Zu", "Mu")},
                                  "eliminated": list(elim)})
    result = fit_point_model(s, data, ps, n_starts=3)
    v = result.values
    print(f"\n{kias:.0f} KIAS {loading}: J_ave {result.j_ave:.3f}, Xw start {start['Xw']:.4f} "
          f"(truth {truth['Xw']:.4f}), Mw {v['Mw']:.3g} (truth {truth['Mw']:.3g}), Mq "
          f"{v['Mq']:.4f} (truth {truth['Mq']:.4f})")
    assert result.j_ave < 1.0
    for k in ("Mq", "Zw", "Mde", "Zde"):
        assert v[k] == pytest.approx(truth[k], rel=0.02), k
    assert v["Mw"] == pytest.approx(truth["Mw"], rel=0.05, abs=1e-5)
