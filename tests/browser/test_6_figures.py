"""The paper's figures that had no view (issue 20, item 4), each drawn from the service's
payload with its traces and axis titles: Fig. 5's trim shots, validation doublets and covered
airspeed range; Figs. 14-15 (LSS windows, trim gradients); Fig. 19 (LSS data with the repurposed
LSS in the trim tables); Table 4 (loadings); Fig. 20 (heavy vs light); Fig. 21 (scaled stitched
model vs the light point model vs flight); Figs. 32-33 with the identified point models; the
inputs under the outputs of Figs. 17 and 25."""

from __future__ import annotations

import pytest
from test_1_views import (
    DATA,
    INPUT,
    MODEL,
    STITCHED,
    api,
    bode_titles,
    bode_trace_names,
    check_plot,
    time_trace_names,
)

pytestmark = pytest.mark.browser


@pytest.fixture
def stitched_page(page, live):
    sv = api(live, f"/api/dashboard/campaigns/{live.campaign_id}/stitched")
    page.open(f"#/campaign/{live.campaign_id}/stitched", "stitched", timeout_ms=120_000)
    return page, sv


def test_overview_envelope_has_trim_shots_validation_points_and_the_covered_range(page, live):
    ov = api(live, f"/api/dashboard/campaigns/{live.campaign_id}/overview")
    page.open(f"#/campaign/{live.campaign_id}", "overview")
    info = page.plot("plot-envelope")
    kinds = {c["kind"]: c for c in ov["conditions"]}
    assert sorted(kinds["trim shot"]["records"]) == ["trim_200kias", "trim_300kias", "trim_420kias"]
    assert len(kinds["validation doublet"]["records"]) == 6
    assert {"trim shots", "validation doublets"} <= set(info["names"])
    lo, hi = ov["boundary"]["kias"]
    assert lo == min(p["kias"] for p in ov["test_points"]) and hi >= 419  # 200 KIAS TP1 to the 420 KIAS trim shot
    trace = page.page.evaluate("""() => document.getElementById('plot-envelope').data
        .find(t => t.name.startsWith('airspeed range covered'))""")
    assert trace["fill"] == "toself" and len(trace["x"]) == 2 * len(ov["boundary"]["alt_ft"]) + 1
    # the aircraft's envelope of the manifest (Fig. 5's outline): 440 KCAS up to where Mach 0.9
    # takes over, from the ground (Edwards, 2,300 ft) to the ceiling
    from flightid.physics.atmosphere import kias_to_vtas, mach

    env = ov["flight_envelope"]
    assert env["limits"] == {"kcas_max": 440.0, "mach_max": 0.9, "ceiling_ft": 50000.0, "kcas_min": 150.0,
                             "ground_ft": 2300.0}
    outline = page.page.evaluate("""() => document.getElementById('plot-envelope').data
        .find(t => t.name.startsWith('flight envelope'))""")
    n = len(env["alt_ft"])
    assert len(outline["x"]) == 2 * n + 1 and outline["x"][0] == outline["x"][-1]
    assert env["alt_ft"][0] == 2300.0 and env["alt_ft"][-1] == 50000.0 and max(env["mach_high"]) == 0.9
    # the payload carries 6 significant digits
    assert abs(env["mach_high"][0] - float(mach(kias_to_vtas(440.0, 2300.0), 2300.0))) < 1e-6
    assert all(lo < hi for lo, hi in zip(env["mach_low"], env["mach_high"]))
    assert all(m <= 0.9 for m in outline["x"])
    assert page.errors == []


def test_lss_windows_and_trim_gradients(stitched_page):
    page, sv = stitched_page
    assert {lss["test_point"] for lss in sv["lss"]} == {"TP1", "TP3", "TP3L"}
    for i, lss in enumerate(sv["lss"]):
        assert lss["record_id"] and lss["channels"] and len(lss["segments_s"]) == len(lss["points"]) == 5
        info = check_plot(page, f"plot-lss-time-{i}", [DATA] * len(lss["channels"]), {"Time (s)", "V (ft/s)", "θ (deg)"})
        shapes = page.page.evaluate(f"() => document.getElementById('plot-lss-time-{i}').layout.shapes")
        assert [[s["x0"], s["x1"]] for s in shapes] == lss["segments_s"]  # the stabilised windows, shaded
        n = len(lss["gradients"])
        assert n == 5
        info = check_plot(page, f"plot-lss-gradients-{i}", ["window averages", "trim gradient (fit)"] * n,
                          {"u (ft/s)", "θ (deg)", "w (ft/s)", "δe (deg)", "thrust (lbf)"})
        notes = page.page.evaluate(f"() => document.getElementById('plot-lss-gradients-{i}').layout.annotations.map(a => a.text)")
        assert any(t.startswith("dtheta/du = ") and "deg/(ft/s)" in t for t in notes), notes
        assert info["legend"]
    assert page.errors == []


def test_trim_tables_show_lss_data_and_repurposed_lss(stitched_page):
    page, sv = stitched_page
    lss = [p for p in sv["trim"] if p["lss"]["kias"]]
    assert {p["name"] for p in lss} == {"alpha_deg", "theta_deg", "de_deg", "df_deg", "thrust_lbf"}
    info = page.plot("plot-trim")
    assert info["names"].count("LSS data (flight)") == len(lss) and "repurposed LSS grid" in info["names"]
    assert page.errors == []


def test_loading_table_and_inertia_ratio(stitched_page):
    page, sv = stitched_page
    rows = page.page.locator("#loading-table tbody tr")
    assert rows.count() == len(sv["loadings"]["rows"]) == 2
    header = page.page.locator("#loading-table thead").text_content()
    for col in ("Fuel (lb)", "Weight (lb)", "Xcg (in)", "Zcg (in)", "Ixx (slug ft²)", "Ixz (slug ft²)"):
        assert col in header
    assert "25,343" in page.page.locator("#loading-table").text_content()  # weights in full, not 3 digits
    assert "Lda light / heavy" in page.page.locator("#inertia-ratio").text_content()
    assert page.errors == []


def test_heavy_vs_light_and_scaled_stitched_model(stitched_page):
    page, sv = stitched_page
    b = sv["baselining"]
    assert (b["heavy"], b["light"]) == ("TP3", "TP3L")
    assert [r["pair"] for r in b["heavy_vs_light"]] == ["q/de", "p/da"]
    for i, r in enumerate(b["heavy_vs_light"]):
        info = check_plot(page, f"plot-heavy-light-{i}", bode_trace_names(r["curves"]), bode_titles(r["unit"]))
        assert info["names"][0] == "TP3 (heavy) flight data" and info["names"][2] == "TP3L (light) flight data"
    assert b["scaled_vs_light"]
    for i, r in enumerate(b["scaled_vs_light"]):
        info = check_plot(page, f"plot-scaled-{i}", bode_trace_names(r["curves"]), bode_titles(r["unit"]))
        assert any(n.startswith("stitched model scaled to light") for n in info["names"])
    qde = next(r for r in b["scaled_vs_light"] if r["pair"] == "q/de")
    assert [c["name"] for c in qde["curves"]][:2] == ["TP3L flight data", "TP3L identified model"]
    assert page.errors == []


def test_loading_extrapolation_shows_the_identified_models(stitched_page):
    page, sv = stitched_page
    qde = next(i for i, p in enumerate(sv["loading"]["pairs"]) if p["pair"] == "q/de")
    info = page.plot(f"plot-loading-{qde}")
    assert {"TP3 identified model (heavy)", "TP3L identified model (light)"} <= set(info["names"])
    assert page.errors == []


def test_validation_and_verification_draw_the_inputs_under_the_outputs(stitched_page, live):
    page, sv = stitched_page
    for i, v in enumerate(sv["validation"]):
        assert v["inputs"], v["record"]
        info = check_plot(page, f"plot-validation-{i}", time_trace_names(v, STITCHED), {"Time (s)"})
        titles = info["axis_titles"]
        assert titles.index(f"{v['inputs'][0]['channel']} ({v['inputs'][0]['unit']})") > titles.index(
            f"{v['outputs'][-1]['channel']} ({v['outputs'][-1]['unit']})")  # inputs below the outputs
        assert INPUT in info["legend"]
    pm = api(live, "/api/point-models", campaign_id=live.campaign_id, latest="true")[0]
    plots = api(live, f"/api/dashboard/point-models/{pm['id']}/plots")
    page.open(f"#/campaign/{live.campaign_id}/point-model/{pm['id']}", "review")
    for i, v in enumerate([v for v in plots["verification"] if v["outputs"]]):
        info = check_plot(page, f"plot-verification-{i}", time_trace_names(v, MODEL), {"Time (s)"})
        assert v["inputs"] and {u["channel"] for u in v["inputs"]} <= {"de", "df", "da", "dh", "dr", "dT"}
        assert INPUT in info["legend"]
    assert page.errors == []
