"""Issue 6 must-shows for the stitched model on the quick synthetic campaign (and, in the slow
``test_full_campaign_stitch``, on the full one from the pipeline's own results and export).

Two stitches of the same campaign (trim shots, validation records from the manifest):
``identified`` from the pipeline's identified point models (``quick_results``; skips while
``flightid.pipeline`` is missing) and ``truth`` from the exact point models of ``truth.json``
(isolates the stitching from the identification). Must-shows, each against the truth airframe
(:class:`flightid.flightsim.airframe.Airframe`):

* linearization at every anchor reproduces its baselined point model within 1 %;
* validation doublets (330 KIAS: off-anchor, both loadings) give JRMS <= 2;
* frequency responses at the light loading within 2 dB and 10 deg over 0.5-10 rad/s (Fig. 21);
* trim at 330 KIAS within 0.5 deg of the truth alpha and de (both loadings);
* export -> reader -> simulation bit-identical to the in-memory model.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from flightid.errors import FlightIdError
from flightid.flightsim.airframe import Airframe
from flightid.io.campaign import load_campaign
from flightid.stitch.campaign import StitchResult, export_all, stitch_campaign, truth_point_models
from flightid.stitch.export import load_stitched
from flightid.stitch.model import StitchedModel
from flightid.stitch.trends import DEFAULT_PAIRS, bode

ALT_FT = 20000.0
W_FIG21 = np.logspace(np.log10(0.5), 1.0, 40)


@pytest.fixture(scope="module")
def campaign(quick_campaign: Path):
    return load_campaign(quick_campaign)


@pytest.fixture(scope="module")
def truth_stitch(campaign, quick_truth: dict) -> StitchResult:
    return stitch_campaign(truth_point_models(quick_truth), campaign, campaign.root)


@pytest.fixture(scope="module")
def identified_stitch(campaign, quick_results: dict) -> StitchResult:
    return stitch_campaign(quick_results["point_models"], campaign, campaign.root)


@pytest.fixture(params=["identified", "truth"])
def stitched(request) -> tuple[str, StitchResult]:
    return request.param, request.getfixturevalue(f"{request.param}_stitch")


def test_anchor_linearization_within_1_percent(stitched) -> None:
    label, res = stitched
    print(f"\n{label}: {'anchor':>6} {'loading':>7} {'KIAS':>6} {'max rel err %':>13} "
          f"{'worst':>6} {'max abs (small)':>15}")
    for c in res.anchor_check:
        print(f"{'':>{len(label) + 1}} {c['test_point']:>6} {c['identified_loading']:>7} "
              f"{c['kias']:6.1f} {100 * c['max_rel_error']:13.2e} {c['worst']:>6} "
              f"{c['max_abs_error_small']:15.2e}")
    assert {c["test_point"] for c in res.anchor_check} == set(res.model.tables.anchor_names)
    assert all(c["max_rel_error"] < 0.01 for c in res.anchor_check)


def test_validation_jrms(stitched) -> None:
    label, res = stitched
    v = res.validation
    print(f"\n{label}: {'record':>20} {'loading':>7} {'KIAS':>5} {'JRMS':>6}  rms per output")
    for name, r in v.items():
        rms = " ".join(f"{k}={x:.3f}" for k, x in r["rms_per_output"].items())
        print(f"{'':>{len(label) + 1}} {name:>20} {r['loading']:>7} {r['kias']:5.0f} "
              f"{r['jrms']:6.3f}  {rms}")
    assert len(v) == 6 and {r["loading"] for r in v.values()} == {"heavy", "light"}
    off_anchor = [r for r in v.values()
                  if min(abs(r["kias"] - k) for k in res.tables["anchor_kias"]) > 10.0]
    assert len(off_anchor) == 6
    assert all(r["jrms"] <= 2.0 for r in v.values())
    for r in v.values():  # Fig. 25 data: decimated, aligned histories
        n = len(r["time_s"])
        assert 50 < n <= 400 and all(len(x) == n for x in r["measured"].values())
        assert all(len(x) == n for x in r["simulated"].values())


def _fig21_errors(model: StitchedModel, light, kias: float) -> dict[str, tuple[float, float]]:
    af = Airframe(light)
    want_lin = af.linearize(af.trim(ALT_FT, kias))
    lin = model.linearize(model.trim(kias=kias, alt_ft=ALT_FT, loading=light))
    got = bode(lin.longitudinal, lin.lateral, DEFAULT_PAIRS, W_FIG21)
    want = bode(want_lin.longitudinal, want_lin.lateral, DEFAULT_PAIRS, W_FIG21)
    return {k: (float(np.max(np.abs(got[k][0] - want[k][0]))),
                float(np.max(np.abs((got[k][1] - want[k][1] + 180.0) % 360.0 - 180.0))))
            for k in got}


@pytest.mark.parametrize("label", ["identified", "truth"])
def test_fig21_light_loading_frequency_responses(request, label: str, campaign) -> None:
    """The paper's Fig. 21 check at the light point (300 KIAS, heavy-referenced tables retrimmed
    and linearized at the light loading). 330 KIAS is printed for information only: it lies
    beyond the last anchor (300 KIAS), where the derivative tables hold their end values while
    the truth derivatives keep changing with speed (q/de there: ~2.1 dB).

    Measured (quick campaign, seed 0): from the exact point models within 0.36 dB and 3.1 deg;
    from the pipeline's identified ones within 0.87 dB and 6.0 deg (r/dr; r/da 0.53 dB 5.5 deg)."""
    res = request.getfixturevalue(f"{label}_stitch")
    light = campaign.loadings["light"]
    err = _fig21_errors(res.model, light, 300.0)
    info = _fig21_errors(res.model, light, 330.0)
    print(f"\n{label}, light loading, max |error| over 0.5-10 rad/s: 300 KIAS | 330 KIAS (info)")
    for k, (dm, dp) in err.items():
        print(f"  {k:6} {dm:6.3f} dB {dp:7.3f} deg | {info[k][0]:6.3f} dB {info[k][1]:7.3f} deg")
    bad = {k: v for k, v in err.items() if not (v[0] < 2.0 and v[1] < 10.0)}
    assert not bad, bad


def test_trim_330_kias(stitched, campaign) -> None:
    label, res = stitched
    print(f"\n{label}: {'loading':>7} {'KIAS':>5} {'alpha st':>8} {'truth':>7} {'de st':>7} "
          f"{'truth':>7}")
    for name in ("heavy", "light"):
        lo = campaign.loadings[name]
        st = res.model.trim(kias=330.0, alt_ft=ALT_FT, loading=lo)
        tt = Airframe(lo).trim(ALT_FT, 330.0)
        print(f"{'':>{len(label) + 1}} {name:>7} {330:5d} {st.alpha_deg:8.3f} "
              f"{tt.alpha_deg:7.3f} {st.de_deg:7.3f} {tt.de_deg:7.3f}")
        assert abs(st.alpha_deg - tt.alpha_deg) < 0.5 and abs(st.de_deg - tt.de_deg) < 0.5


def test_result_json_strict(stitched) -> None:
    label, res = stitched
    d = res.to_dict()
    text = json.dumps(d, allow_nan=False)
    tab = d["tables"]
    assert len(tab["derivatives"]["Mq"]["anchors"]) == len(tab["anchor_names"])
    assert len(tab["derivatives"]["Mq"]["curve"]) == len(tab["kias"])
    assert tab["derivatives"]["Mq"]["unit"] == "rad/s^2/(rad/s)"
    assert set(d["trends"]) >= {"responses_over_airspeed", "eigenvalues_over_airspeed",
                                "nondimensional_over_mach", "responses_over_loading"}
    ir = d["inertia_ratio"][0]
    print(f"\n{label}: results.json stitched part {len(text) / 1e3:.0f} kB; Eq. 12 "
          f"Lda_light/Lda_heavy {ir['derivative_ratio']:.4f} vs Ixx_heavy/Ixx_light "
          f"{ir['inertia_ratio']:.4f} ({ir['error_percent']:+.2f} %)")
    assert abs(ir["error_percent"]) < 10.0


def test_export_reader_simulation_bit_identical(truth_stitch: StitchResult, tmp_path: Path,
                                                campaign) -> None:
    paths = export_all(truth_stitch, tmp_path, {"results.json": "sha256:test"})
    assert set(paths) == {"json", "hdf5", "csv"}
    m = truth_stitch.model
    t = np.arange(0.0, 5.0, 0.01)
    de = 1.0 * ((t >= 1.0) & (t < 2.0)) - 1.0 * ((t >= 2.0) & (t < 3.0))
    light = campaign.loadings["light"]
    ref = m.simulate(t, m.trim(kias=330.0, loading=light), {"de": de, "da": de},
                     perturbation=True)
    for fmt, p in paths.items():
        back = load_stitched(p)
        prov = back.tables.provenance
        assert prov["input_hashes"]["results.json"] == "sha256:test"
        assert "campaign.toml" in prov["input_hashes"]
        assert [a["source"]["lateral"]["model_id"] for a in prov["anchors"]] == [
            "truth-TP1-lateral", "truth-TP3-lateral"]
        got = back.simulate(t, back.trim(kias=330.0, loading=light), {"de": de, "da": de},
                            perturbation=True)
        same = np.array_equal(got.states, ref.states)
        print(f"{fmt}: {p.name}: simulation bit-identical: {same}")
        assert same, fmt


def test_bad_arguments_name_the_field(campaign, quick_truth: dict, tmp_path: Path) -> None:
    pms = truth_point_models(quick_truth)
    for kwargs, field in (({"reference_loading": "medium"}, "reference_loading"),
                          ({"campaign_dir": tmp_path}, "campaign_dir")):
        with pytest.raises(FlightIdError) as e:
            stitch_campaign(pms, campaign, **kwargs)
        assert e.value.problem.field == field
    bad = [dict(pms[0], loading="nope")]
    with pytest.raises(FlightIdError) as e:
        stitch_campaign(bad, campaign)
    assert e.value.problem.field == "point_models[0].loading"


def test_scaling_check_fig21_against_the_light_point_model(stitched) -> None:
    """``scaling_check``: the heavy-referenced stitched model at TP3L's condition and loading
    against the TP3L point model (the paper's own Fig. 21 comparison). With exact point models
    both are the truth, so the scaling alone is measured (asserted); with identified ones the
    two identifications differ too (printed)."""
    label, res = stitched
    (c,) = res.scaling_check
    print(f"\n{label}: stitched at {c['test_point']} ({c['loading']}) vs that point model:")
    for k, v in c["responses"].items():
        print(f"  {k:6} {v['max_db'] if v['max_db'] is None else round(v['max_db'], 3)} dB "
              f"{v['max_deg'] if v['max_deg'] is None else round(v['max_deg'], 3)} deg")
    assert c["test_point"] == "TP3L" and c["loading"] == "light"
    if label == "truth":
        assert all(v["max_db"] < 2.0 and v["max_deg"] < 10.0 for v in c["responses"].values())


# --- the full campaign (slow): five anchors, validation between them -------------------------
@pytest.mark.slow
def test_full_campaign_stitch(full_campaign: Path, full_pipeline: Path) -> None:
    """Issue 6 on the full campaign, from the pipeline's own ``results.json`` and exported
    ``stitched.h5`` (identified point models, all provisionally accepted; anchors TP1-TP5):
    anchors within 1 %; every validation doublet (275 and 330 KIAS heavy, between anchors, and
    330 KIAS light) JRMS <= 2; Fig. 21 at the light loading within 2 dB and 10 deg over
    0.5-10 rad/s; trim at 330 KIAS within 0.5 deg of alpha and de of the truth, both loadings.
    330 KIAS heavy is the hard case: the truth airframe's speed mode is unstable there (the
    Mach tuck, eigenvalue 0.038 +- 0.18j) and the tables interpolate Mw between -3e-5 (300) and
    1.5e-3 (360); before the bias estimate iterated, its pitch doublet gave JRMS 3.7."""
    results = json.loads((full_pipeline / "results.json").read_text())
    st = results["stitched"]
    camp = load_campaign(full_campaign)
    assert {c["test_point"] for c in st["anchor_check"]} == {"TP1", "TP2", "TP3", "TP4", "TP5"}
    assert all(c["max_rel_error"] < 0.01 for c in st["anchor_check"])
    print(f"\nfull campaign, identified: {'record':>20} {'loading':>7} {'KIAS':>5} {'JRMS':>6}"
          "  input bias")
    for name, r in st["validation"].items():
        print(f"{'':>26} {name:>20} {r['loading']:>7} {r['kias']:5.0f} {r['jrms']:6.3f}  "
              + " ".join(f"{k}={v:+.3f}" for k, v in r["input_bias"].items()))
    assert len(st["validation"]) == 9
    assert all(r["jrms"] <= 2.0 for r in st["validation"].values())
    model = load_stitched(full_pipeline / "stitched.h5")
    light = camp.loadings["light"]
    err = _fig21_errors(model, light, 300.0)
    print("  Fig. 21, light, 300 KIAS: " + ", ".join(f"{k} {dm:.2f} dB {dp:.1f} deg"
                                                     for k, (dm, dp) in err.items()))
    assert all(dm < 2.0 and dp < 10.0 for dm, dp in err.values()), err
    for name in ("heavy", "light"):
        lo = camp.loadings[name]
        s_tr = model.trim(kias=330.0, alt_ft=ALT_FT, loading=lo)
        t_tr = Airframe(lo).trim(ALT_FT, 330.0)
        print(f"  trim 330 KIAS {name}: alpha {s_tr.alpha_deg:.3f} (truth {t_tr.alpha_deg:.3f}), "
              f"de {s_tr.de_deg:.3f} (truth {t_tr.de_deg:.3f})")
        assert abs(s_tr.alpha_deg - t_tr.alpha_deg) < 0.5 and abs(s_tr.de_deg - t_tr.de_deg) < 0.5
