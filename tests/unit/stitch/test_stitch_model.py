"""The stitched model against the truth airframe: anchors, trims between anchors and at another
loading, the paper's Fig. 21 scaling check, simulations from trim, validation JRMS."""

from __future__ import annotations

import numpy as np
import pytest
from stitchtruth import ALT_FT

from flightid.aircraft import HEAVY, LIGHT
from flightid.conventions import DEG
from flightid.errors import FlightIdError
from flightid.flightsim.airframe import Airframe
from flightid.physics.rigidbody import rk4_step
from flightid.stitch.baseline import StitchPointModel
from flightid.stitch.model import StitchedModel, validate_record
from flightid.stitch.trends import DEFAULT_PAIRS, bode

CHECKED = ("Xu", "Zu", "Mu", "Xw", "Zw", "Mw", "Mq", "Xde", "Zde", "Mde", "Zdf", "Mdf", "Xdt",
           "Yv", "Yp", "Yr", "Lv", "Nv", "Lp", "Lr", "Np", "Nr", "Yda", "Ydh", "Ydr", "Lda", "Ldh",
           "Ldr", "Nda", "Ndh", "Ndr", "Xq", "Zq")
FLOOR = {"X": 1e-5, "Y": 1e-5, "Z": 1e-5, "L": 1e-6, "M": 1e-7, "N": 1e-6}
"""Absolute floors (per-mass/per-inertia units) below which a derivative is not compared."""


def test_linearization_reproduces_anchors(model: StitchedModel,
                                          heavy_points: list[StitchPointModel]) -> None:
    print(f"\n{'TP':>4} {'name':>5} {'stitched':>13} {'point model':>13} {'rel err %':>9}")
    worst = 0.0
    for pm in heavy_points:
        lin = model.linearize(model.trim(pm.vtas_ftps, alt_ft=pm.alt_ft, loading=pm.loading))
        got = {**lin.longitudinal, **lin.lateral}
        want = {**pm.longitudinal, **pm.lateral}
        for n in CHECKED:
            if abs(want[n]) < FLOOR[n[0]]:
                assert abs(got[n] - want[n]) < FLOOR[n[0]], (pm.test_point, n)
                continue
            rel = abs(got[n] / want[n] - 1.0)
            worst = max(worst, rel)
            if n in ("Zw", "Mq", "Mw", "Zde", "Mde", "Xu", "Zu", "Mu", "Yv", "Lv", "Nv", "Lp",
                     "Nr", "Lda", "Nda", "Ldr", "Ndr"):
                print(f"{pm.test_point:>4} {n:>5} {got[n]:13.6g} {want[n]:13.6g} {100 * rel:9.5f}")
            assert rel < 0.01, (pm.test_point, n)
    print(f"worst relative error over all anchors and derivatives: {100 * worst:.2e} %")


@pytest.mark.parametrize("loading", [HEAVY, LIGHT], ids=["heavy", "light"])
def test_trim_between_anchors(model: StitchedModel, loading) -> None:
    truth = Airframe(loading)
    print(f"\n{loading.name}: {'KIAS':>5} {'d alpha':>9} {'d de':>9} {'d thrust':>9} "
          f"{'residual':>9}")
    for kias in (200.0, 270.0, 300.0, 330.0, 390.0, 420.0):
        st = model.trim(kias=kias, alt_ft=ALT_FT, loading=loading)
        tt = truth.trim(ALT_FT, kias)
        da, dde = st.alpha_deg - tt.alpha_deg, st.de_deg - tt.de_deg
        print(f"{'':>{len(loading.name) + 1}} {kias:5.0f} {da:9.4f} {dde:9.4f} "
              f"{st.thrust_lbf - tt.thrust_lbf:9.1f} {st.residual_max:9.1e}")
        assert st.residual_max < 1e-6
        if kias == 330.0:
            assert abs(da) < 0.5 and abs(dde) < 0.5
        assert abs(da) < 0.5 and abs(dde) < 0.5


def test_trim_at_another_altitude(model: StitchedModel) -> None:
    """Density scaling (11.3) at the same true airspeed; Mach differs, so not exact."""
    print(f"\n{'alt ft':>7} {'KIAS':>5} {'d alpha':>8} {'d de':>8}")
    for alt, kias in ((15000.0, 300.0), (25000.0, 300.0)):
        st = model.trim(kias=kias, alt_ft=alt)
        tt = Airframe(HEAVY).trim(alt, kias)
        print(f"{alt:7.0f} {kias:5.0f} {st.alpha_deg - tt.alpha_deg:8.3f} "
              f"{st.de_deg - tt.de_deg:8.3f}")
        assert abs(st.alpha_deg - tt.alpha_deg) < 0.5 and abs(st.de_deg - tt.de_deg) < 0.5


def _fig21(model: StitchedModel, loading, truth_lin, label: str) -> None:
    w = np.logspace(np.log10(0.5), 1.0, 40)
    lin = model.linearize(model.trim(kias=300.0, alt_ft=ALT_FT, loading=loading))
    got = bode(lin.longitudinal, lin.lateral, DEFAULT_PAIRS, w)
    want = bode(truth_lin.longitudinal, truth_lin.lateral, DEFAULT_PAIRS, w)
    print(f"\n{label}: max |error| over 0.5-10 rad/s")
    for k in got:
        dm = np.max(np.abs(got[k][0] - want[k][0]))
        dp = np.max(np.abs((got[k][1] - want[k][1] + 180.0) % 360.0 - 180.0))
        print(f"  {k:6} {dm:6.3f} dB {dp:6.3f} deg")
        assert dm < 2.0 and dp < 10.0, k


def test_fig21_light_loading_from_heavy_tables(model: StitchedModel,
                                               truth_light: Airframe) -> None:
    """Stitched model (all anchors heavy) retrimmed and linearized at LIGHT vs the truth."""
    _fig21(model, LIGHT, truth_light.linearize(truth_light.trim(ALT_FT, 300.0)),
           "heavy tables at the light loading vs light truth")


def test_fig21_light_tp3_scaled_to_heavy(model_from_light_tp3: StitchedModel,
                                         truth_heavy: Airframe) -> None:
    """The paper's direction: TP3 identified light, baselined to heavy, vs the heavy truth."""
    _fig21(model_from_light_tp3, HEAVY, truth_heavy.linearize(truth_heavy.trim(ALT_FT, 300.0)),
           "light TP3 scaled to heavy vs heavy truth")


@pytest.mark.parametrize("kias,loading", [(300.0, HEAVY), (330.0, HEAVY), (330.0, LIGHT)])
def test_zero_input_holds_trim(model: StitchedModel, kias: float, loading) -> None:
    trim = model.trim(kias=kias, loading=loading)
    t = np.arange(0.0, 10.0 + 1e-9, 0.01)
    sim = model.simulate(t, trim)
    x = sim.states[:, 0, :]
    drift = np.max(np.abs(np.delete(x - trim.x0, [9, 10], axis=1)))  # north, east move
    print(f"\n{kias} KIAS {loading.name}: max drift over 10 s {drift:.2e}")
    assert drift < 1e-6
    assert np.allclose(x[:, 9], trim.x0[0] * np.cos(trim.x0[7]) * t + trim.x0[2]
                       * np.sin(trim.x0[7]) * t, rtol=1e-9)


def _doublet(t: np.ndarray, amp_deg: float, t0: float = 1.0, width: float = 1.0) -> np.ndarray:
    return amp_deg * (((t >= t0) & (t < t0 + width)) * 1.0 - ((t >= t0 + width)
                                                              & (t < t0 + 2 * width)))


def _truth_sim(af: Airframe, trim, t: np.ndarray, surfaces: dict) -> dict:
    """RK4 of the truth airframe with the throttle held (thrust stays at trim)."""
    x = trim.x0.copy()
    xs = np.empty((t.size, 14))
    us = np.tile(trim.controls0, (t.size, 1))
    for j, name in enumerate(("de", "df", "da", "dh", "dr")):
        if name in surfaces:
            us[:, j] += surfaces[name]
    dt = t[1] - t[0]
    for k in range(t.size):
        xs[k] = x
        if k + 1 < t.size:
            x = rk4_step(af.state_derivative, x, dt, us[k])
    return af.outputs(xs, us)


@pytest.fixture(scope="module")
def truth_doublet(truth_light: Airframe) -> dict:
    trim = truth_light.trim(ALT_FT, 300.0)
    t = np.arange(0.0, 8.0 + 1e-9, 0.02)
    de = _doublet(t, 1.0)
    out = _truth_sim(truth_light, trim, t, {"de": de})
    return {"t": t, "de": de, "out": out, "trim": trim}


def test_doublet_matches_truth_and_stays_near_trim(model: StitchedModel,
                                                   truth_doublet: dict) -> None:
    t, de, truth = truth_doublet["t"], truth_doublet["de"], truth_doublet["out"]
    trim = model.trim(kias=300.0, alt_ft=ALT_FT, loading=LIGHT)
    sim = model.simulate(t, trim, {"de": de}, perturbation=True)
    o = sim.outputs
    print(f"\n1-deg de doublet, light, 300 KIAS: {'output':>6} {'max |truth-trim|':>16} "
          f"{'max |stitched-truth|':>20}")
    for name, ref in (("q", 0.0), ("alpha", truth_doublet["trim"].alpha_deg),
                      ("theta", truth_doublet["trim"].theta_deg), ("az", None)):
        ref = truth[name][0] if ref is None else ref
        dev = np.max(np.abs(truth[name] - ref))
        err = np.max(np.abs((o[name] - o[name][0]) - (truth[name] - truth[name][0])))
        print(f"{'':>36}{name:>6} {dev:16.4f} {err:20.4f}")
        assert err < 0.1 * dev + 0.02, name
    # near trim: the near-neutral short period (0.6 rad/s) gives the truth 3.7 deg of alpha
    assert np.max(np.abs(o["alpha"] - trim.alpha_deg)) < 5.0
    assert np.max(np.abs(o["vtas"] / trim.vtas_ftps - 1.0)) < 0.02
    assert np.max(np.abs(o["phi"])) < 1e-9 and np.max(np.abs(o["beta"])) < 1e-9


def test_validate_record_jrms(model: StitchedModel, truth_doublet: dict) -> None:
    """Fig. 25: a light-loading pitch doublet 'record' (truth airframe) against the model
    trimmed at that condition and loading; JRMS well below the guideline of 1-2."""
    t, truth = truth_doublet["t"], truth_doublet["out"]
    tr = truth_doublet["trim"]
    inputs = {"de": tr.de_deg + truth_doublet["de"], "df": np.full(t.size, tr.df_deg)}
    outputs = {k: truth[k] for k in ("q", "alpha", "theta", "az", "ax")}
    res = validate_record(model, t, inputs, outputs, LIGHT, ALT_FT, kias=300.0)
    print(f"\nJRMS {res.jrms:.4f}; per output {res.rms_per_output}; biases {res.input_bias}; "
          f"shifts {res.output_shift}")
    assert res.jrms < 0.3
    res0 = validate_record(model, t, inputs, outputs, LIGHT, ALT_FT, kias=300.0,
                           estimate_bias=False)
    assert res0.jrms >= res.jrms - 1e-12
    with pytest.raises(FlightIdError):
        validate_record(model, t, inputs, {"zz": t}, LIGHT, ALT_FT, kias=300.0)



def test_validate_record_recovers_a_bias_where_the_airframe_diverges(model: StitchedModel
                                                                     ) -> None:
    """VERIFY's bias estimate on a nonlinear, unstable model: 330 KIAS heavy, between the 300
    and 360 KIAS anchors, where the tables give an unstable speed mode. The 'record' is the
    stitched model itself, flown 20 s with a 0.3 deg doublet and the elevator 0.02 deg off its
    recorded value, outputs shifted by known references; it drifts 34 deg in pitch. The estimate
    must find the bias and shifts and reproduce the record; one linearized solve from zero bias
    does not (JRMS 2.65). Limit: a bias of 0.05 deg makes this record loop, and the iteration
    then does not converge either."""
    t = np.arange(0.0, 20.0 + 1e-9, 0.02)
    tr = model.trim(kias=330.0, alt_ft=ALT_FT, loading=HEAVY)
    de = _doublet(t, 0.3, t0=2.0)
    bias_true = 0.02
    flown = model.simulate(t, tr, {"de": de + bias_true}, perturbation=True)
    shift = {"q": 0.2, "alpha": -0.3, "theta": 0.5, "az": 1.0, "ax": -0.1}
    outputs = {k: np.asarray(flown.outputs[k]) + s for k, s in shift.items()}
    drift = np.ptp(flown.outputs["theta"])
    inputs = {"de": tr.de_deg + de, "df": np.full(t.size, tr.df_deg)}
    res = validate_record(model, t, inputs, outputs, HEAVY, ALT_FT, kias=330.0,
                          bias_inputs=["de"])
    one = validate_record(model, t, inputs, outputs, HEAVY, ALT_FT, kias=330.0,
                          bias_inputs=["de"], bias_iterations=1)
    print(f"\ntheta range {drift:.1f} deg; bias {res.input_bias['de']:.5f} (true {bias_true}), "
          f"JRMS {res.jrms:.2e} (one step: {one.jrms:.3f}, bias {one.input_bias['de']:.4f})")
    assert drift > 10.0
    assert abs(res.input_bias["de"] - bias_true) < 1e-3
    assert res.jrms < 0.01
    for k, s in shift.items():
        assert abs(res.output_shift[k] - s) < 0.01, k
    assert one.jrms > 1.0


def test_batch_matches_single_runs_and_wind(model: StitchedModel) -> None:
    trim = model.trim(kias=360.0)
    t = np.arange(0.0, 3.0 + 1e-9, 0.01)
    amps = np.array([0.5, -1.0, 2.0])
    de = _doublet(t, 1.0)[:, None] * amps
    batch = model.simulate(t, trim, {"de": de, "da": 0.5 * de}, perturbation=True,
                           x0=np.tile(trim.x0, (3, 1)))
    for j in range(3):
        one = model.simulate(t, trim, {"de": de[:, j], "da": 0.5 * de[:, j]}, perturbation=True)
        np.testing.assert_allclose(batch.states[:, j], one.states[:, 0], rtol=1e-12, atol=1e-9)
    calm = model.simulate(t, trim, wind_body=np.zeros((t.size, 6)))
    np.testing.assert_allclose(calm.states, model.simulate(t, trim).states, atol=1e-12)
    # a steady body-axis wind along -x is a higher airspeed: the aircraft accelerates less/decays
    gust = np.zeros((t.size, 3))
    gust[:, 2] = 5.0 * (t > 0.5)  # 5 ft/s downward gust -> alpha drops, nose-down pitch
    g = model.simulate(t, trim, wind_body=gust)
    assert np.min(g.outputs["alpha"]) < trim.alpha_deg - 0.3
    assert g.outputs["az"][-1] > g.outputs["az"][0]


def test_bad_input_raises(model: StitchedModel) -> None:
    trim = model.trim(kias=300.0)
    t = np.arange(0.0, 1.0, 0.01)
    for kwargs in ({"inputs": {"elevator": t}}, {"inputs": {"de": t[:-1]}},
                   {"wind_body": np.zeros((3, 6))}):
        with pytest.raises(FlightIdError):
            model.simulate(t, trim, **kwargs)
    with pytest.raises(FlightIdError):
        model.simulate(np.array([0.0, 0.1, 0.3]), trim)
    with pytest.raises(FlightIdError):
        model.trim()
    with pytest.raises(FlightIdError):
        model.trim(kias=300.0, alt_ft=90000.0)
    with pytest.raises(FlightIdError):
        model.linearize(trim, schedule="slow")


def test_dryden_turbulence_option(model: StitchedModel) -> None:
    """Dryden gusts (moderate, MIL-F-8785C at 20,000 ft) move alpha by about sigma_w / V."""
    from flightid.physics.turbulence import mil8785c_spec

    spec = mil8785c_spec(ALT_FT, "moderate")
    trim = model.trim(kias=300.0)
    t = np.arange(0.0, 60.0, 0.01)
    a = model.simulate(t, trim, turbulence=spec, seed=3, x0=np.tile(trim.x0, (2, 1)))
    b = model.simulate(t, trim, turbulence=spec, seed=3, x0=np.tile(trim.x0, (2, 1)))
    np.testing.assert_array_equal(a.states, b.states)  # reproducible from the seed
    alpha = a.outputs["alpha"]
    sig = np.std(alpha - alpha.mean(axis=0), axis=0)
    expect = spec.sigma_w_ftps / trim.vtas_ftps / DEG
    print(f"\nalpha std {sig} deg; sigma_w/V = {expect:.3f} deg")
    assert np.all(sig > 0.3 * expect) and np.all(sig < 3.0 * expect)
    assert not np.allclose(alpha[:, 0], alpha[:, 1])  # independent histories per member
