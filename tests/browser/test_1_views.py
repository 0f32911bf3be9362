"""Every view of the dashboard loads on the processed quick campaign without console errors; its
plots hold the traces the service's read endpoints describe (count and names) and carry axis
titles with units. A screenshot of each view goes to tests/artifacts/screenshots/."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.browser

BODE_TITLES = {"Phase (deg)", "Frequency (rad/s)"}
DATA, MODEL, STITCHED, INPUT = "flight data", "identified model", "stitched model", "measured input"


def bode_titles(unit: str | None) -> set[str]:
    """The axis titles of a Bode figure: the magnitude's carries the response's unit."""
    return BODE_TITLES | {f"Magnitude (dB){unit}" if unit else "Magnitude (dB)"}  # two lines: dB, then the unit


def time_trace_names(v: dict, model: str) -> list[str]:
    """What timeFigure draws: flight data and model per output, then the measured inputs."""
    return [n for _ in v["outputs"] for n in (DATA, model)] + [INPUT for _ in v.get("inputs") or []]


def api(live, path: str, **params):
    with live.client() as c:
        r = c.get(path, params=params)
        r.raise_for_status()
        return r.json()


def bode_trace_names(curves: list[dict]) -> list[str]:
    """What bodeFigure draws: magnitude and phase of each curve, coherence where it has one."""
    names = []
    for c in curves:
        names += [c["name"], c["name"]] + ([c["name"]] if c.get("coherence") else [])
    return names


def check_plot(page, plot_id: str, names: list[str], titles: set[str]) -> dict:
    assert names, f"{plot_id}: the endpoint gave nothing to draw"
    info = page.plot(plot_id)
    for _ in range(25):  # a responsive redraw (the page grew a scroll bar) may be redrawing the titles
        if titles <= set(info["axis_titles"]):
            break
        page.page.wait_for_timeout(200)
        info = page.plot(plot_id)
    assert info["names"] == names, (plot_id, info["names"])
    assert info["n_svg_traces"] == len(names), (plot_id, info)
    assert titles <= set(info["axis_titles"]), (plot_id, info["axis_titles"])
    assert all("(" in t and ")" in t for t in info["axis_titles"]), f"an axis without unit: {info['axis_titles']}"
    assert info["modebar_image"], f"{plot_id}: no image export button"
    return info


def test_home_lists_the_campaign(page, live):
    page.open("#/", "home")
    assert page.page.locator("#campaign-table a", has_text="Quick synthetic campaign").count() == 1
    page.screenshot("0-campaigns")
    assert page.errors == []


def test_overview(page, live):
    ov = api(live, f"/api/dashboard/campaigns/{live.campaign_id}/overview")
    page.open(f"#/campaign/{live.campaign_id}", "overview")
    labels = {"accepted": "accepted", "provisional": "in review (provisional)", "rejected": "rejected",
              "none": "no point model"}
    boundary = [f"airspeed range covered ({ov['boundary']['kias'][0]:.3g}-{ov['boundary']['kias'][1]:.3g} KIAS)"]
    boundary += ["flight envelope (440 KCAS / Mach 0.9, 50,000 ft)"]
    info = check_plot(page, "plot-envelope", [labels[t["status"]] for t in ov["envelope"]] + boundary
                      + [f"{c['kind']}s" for c in ov["conditions"]] + ["ground level (2,300 ft)"],
                      {"Mach number (-)", "Pressure altitude (ft)"})
    assert {c["kind"] for c in ov["conditions"]} == {"trim shot", "validation doublet"}
    assert sum(len(t["test_points"]) for t in ov["envelope"]) == len(ov["test_points"]) == 3
    rows = page.page.locator("#test-point-table tbody tr")
    assert rows.count() == len(ov["test_points"])
    n_pm = sum(len(p["point_models"]) for p in ov["test_points"])
    assert n_pm > 0 and page.page.locator("#test-point-table a.pm-link").count() == n_pm
    assert info["legend"]
    page.screenshot("1-overview")
    assert page.errors == []


def test_record_browser_linked_zoom(page, live):
    recs = api(live, "/api/records", campaign_id=live.campaign_id)
    rec = next(r for r in recs if r["maneuver"] == "sweep" and r["axis"] == "pitch")
    page.open(f"#/campaign/{live.campaign_id}/records/{rec['id']}", "records")
    shown = [c for c in ("dlon", "dlat", "dped", "de", "da", "dr", "p", "q", "r", "alpha", "beta", "ax", "ay", "az")
             if c in rec["channels"]]
    info = page.plot("plot-timehistory")
    assert sorted(info["names"]) == sorted(shown) and info["n_svg_traces"] == len(shown)
    assert "Time (s)" in info["axis_titles"] and "Angular rates (deg/s)" in info["axis_titles"]
    # one shared time axis: zooming it changes every panel
    layout = page.page.evaluate("""() => { const el = document.getElementById('plot-timehistory');
        return Object.keys(el.layout).filter(k => /^xaxis\\d*$/.test(k)); }""")
    assert layout == ["xaxis"]
    page.page.evaluate("() => Plotly.relayout('plot-timehistory', {'xaxis.range': [10, 20]})")
    assert page.page.evaluate("() => document.getElementById('plot-timehistory').layout.xaxis.range") == [10, 20]
    page.screenshot("3-records")
    assert page.errors == []


def test_checks(page, live):
    ck = api(live, f"/api/dashboard/campaigns/{live.campaign_id}/checks")
    assert ck["summary"] and ck["consistency"], "the quick campaign has consistency checks"
    page.open(f"#/campaign/{live.campaign_id}/checks", "checks")
    for i, c in enumerate(ck["consistency"]):
        check_plot(page, f"plot-consistency-{i}", bode_trace_names(c["curves"]), bode_titles(c["unit"]))
    for i, c in enumerate(ck["correlation"]):
        if c["coherence"]:
            names = [s["name"] for s in c["coherence"]] + [s["name"] for s in c["autospectra"]]
            check_plot(page, f"plot-correlation-{i}", names, {"Coherence γ² (-)", "Autospectrum (dB)", "Frequency (rad/s)"})
            assert "This sweep alone" in page.page.locator(f"#sweep-coherence-{i}").text_content()
    assert page.page.locator("#consistency-table tbody tr").count() == len(ck["summary"])
    page.screenshot("4-checks")
    assert page.errors == []


@pytest.mark.parametrize("axis", ["longitudinal", "lateral"])
def test_frequency_responses(page, live, axis):
    fr = api(live, f"/api/dashboard/campaigns/{live.campaign_id}/frequency-responses", axis=axis)
    page.open(f"#/campaign/{live.campaign_id}/responses?tp={fr['test_point']}&axis={axis}", "responses")
    assert fr["windows_vs_composite"] and fr["direct_vs_chosen"] and fr["responses"]
    info = check_plot(page, "plot-windows", bode_trace_names(fr["windows_vs_composite"]),
                      bode_titles(fr["figure_unit"]) | {"Coherence (-)"})
    assert len([n for n in info["names"] if n.startswith("window")]) >= 2
    check_plot(page, "plot-direct-jio", bode_trace_names(fr["direct_vs_chosen"]), bode_titles(fr["figure_unit"]))
    fitted = 0
    for i, r in enumerate(fr["responses"]):
        info = check_plot(page, f"plot-fit-{i}", bode_trace_names(r["curves"]), bode_titles(r["unit"]))
        assert DATA in info["names"]
        if MODEL in info["names"]:  # a response the point model fitted: its fit band is shaded
            fitted += 1
            shapes = page.page.evaluate(f"() => document.getElementById('plot-fit-{i}').layout.shapes")
            assert shapes and [shapes[0]["x0"], shapes[0]["x1"]] == r["band_radps"]
    assert fitted >= 3
    page.screenshot(f"5-responses-{axis}")
    assert page.errors == []


def test_review(page, live):
    pms = api(live, "/api/point-models", campaign_id=live.campaign_id, latest="true")
    pm = pms[0]
    plots = api(live, f"/api/dashboard/point-models/{pm['id']}/plots")
    page.open(f"#/campaign/{live.campaign_id}/point-model/{pm['id']}", "review")
    for i, f in enumerate(plots["fits"]):
        check_plot(page, f"plot-fit-{i}", bode_trace_names(f["curves"]), bode_titles(f["unit"]) | {"Coherence (-)"})
    with_th = [v for v in plots["verification"] if v["outputs"]]
    assert with_th, "the point model has verification time histories"
    for i, v in enumerate(with_th):
        assert v["inputs"], "Fig. 17: the inputs are drawn under the outputs"
        info = check_plot(page, f"plot-verification-{i}", time_trace_names(v, MODEL), {"Time (s)"})
        assert f"{v['outputs'][0]['channel']} ({v['outputs'][0]['unit']})" in info["axis_titles"]
        assert f"{v['inputs'][0]['channel']} ({v['inputs'][0]['unit']})" in info["axis_titles"]
    rows = page.page.locator("#parameter-table tbody tr")
    assert rows.count() == len(plots["parameters"])
    header = page.page.locator("#parameter-table thead").text_content()
    assert "CR bound (%)" in header and "Insensitivity (%)" in header and "Unit" in header
    assert "CR colored (%)" in header
    units = page.page.locator("#parameter-table tbody").text_content()
    assert all(p["unit"] in units for p in plots["parameters"] if p.get("unit"))
    free = [p for p in plots["parameters"] if p["status"] == "free"]
    assert free and all(p["cr_colored_percent"] > 0 for p in free)
    flagged = [p for p in plots["parameters"] if p["flags"]]
    assert page.page.locator("#parameter-table tr.flag-bad").count() == len(flagged)
    assert page.page.locator("#cost-table tbody tr").count() == len(plots["costs"]) + 1
    assert page.page.locator("#mode-table tbody tr").count() == len(plots["modes"])
    assert page.page.locator("#version-table tbody tr").count() >= 1
    page.screenshot("6-review")
    assert page.errors == []


def test_jobs(page, live):
    page.open(f"#/campaign/{live.campaign_id}/jobs/{live.pipeline_job_id}", "jobs")
    row = page.page.locator("#job-table tbody tr", has_text=f"#{live.pipeline_job_id}")
    assert row.count() == 1 and "succeeded" in row.text_content()
    assert page.page.locator("#job-progress").get_attribute("value") == "1"
    assert "succeeded" in page.page.locator("#job-log").text_content()
    page.screenshot("9-jobs")
    assert page.errors == []


def test_deep_link_survives_reload(page, live):
    pm = api(live, "/api/point-models", campaign_id=live.campaign_id, latest="true")[-1]
    page.open(f"#/campaign/{live.campaign_id}/point-model/{pm['id']}", "review")
    page.page.reload()
    page.wait_view("review")
    assert f"{pm['test_point']} {pm['axis']}" in page.page.locator("#title-review").text_content()
    assert page.page.locator('#nav a[aria-current="page"]').text_content() == "Point-model review"
    assert page.errors == []


def test_keyboard_reaches_the_decision_buttons(page, live):
    pm = api(live, "/api/point-models", campaign_id=live.campaign_id, latest="true")[0]
    page.open(f"#/campaign/{live.campaign_id}/point-model/{pm['id']}", "review")
    seen = set()
    for _ in range(80):
        page.page.keyboard.press("Tab")
        seen.add(page.page.evaluate("() => document.activeElement.id || document.activeElement.textContent.trim()"))
        if {"accept", "reject"} <= seen:
            break
    assert {"review-note", "accept", "reject"} <= seen
    outline = page.page.evaluate("() => getComputedStyle(document.activeElement).outlineStyle")
    assert outline != "none"  # visible focus
    assert page.errors == []


def test_trends(page, live):
    tr = api(live, f"/api/dashboard/campaigns/{live.campaign_id}/trends")
    page.open(f"#/campaign/{live.campaign_id}/trends", "trends")
    assert len(tr["derivatives"]) >= 6
    for i, p in enumerate(tr["derivatives"]):
        check_plot(page, f"plot-derivative-{i}", ["stitched model", "stitched anchors"]
                          + [g["name"] for g in p["point_models"]], {"Indicated airspeed (kt)", f"{p['name']} ({p['unit']})"})
        ident = [g for g in p["point_models"] if g["key"] == "identified"]
        assert ident and len(ident[0]["kias"]) >= 1  # reference-loading point models with error bars
    for axis in ("longitudinal", "lateral"):
        check_plot(page, f"plot-eigen-{axis}", [m["mode"] for m in tr["eigenvalues"][axis]],
                   {"Real part (1/s)", "Imaginary part (rad/s)"})
    assert len(tr["responses_over_airspeed"]) >= 3
    for i, r in enumerate(tr["responses_over_airspeed"]):
        check_plot(page, f"plot-airspeed-response-{i}", bode_trace_names(r["curves"]), bode_titles(r["unit"]))
    check_plot(page, "plot-cm-mach", ["Cm_alpha", "Cm_u"], {"Mach number (-)", "Cm_alpha (1/rad)", "Cm_u (-)"})
    page.screenshot("7-trends")
    assert page.errors == []


def test_stitched_model_view(page, live):
    sv = api(live, f"/api/dashboard/campaigns/{live.campaign_id}/stitched")
    page.open(f"#/campaign/{live.campaign_id}/stitched", "stitched")
    assert sv["trim"] and sv["loading"]["pairs"] and sv["validation"]
    names = [n for p in sv["trim"] for n in ("stitched trim table", "trim data (flight)", "repurposed LSS grid")
             + (("LSS data (flight)",) if p["lss"]["kias"] else ())]
    check_plot(page, "plot-trim", names, {"Indicated airspeed (kt)", "alpha (deg)", "thrust (lbf)"})
    for i, p in enumerate(sv["loading"]["pairs"]):
        info = check_plot(page, f"plot-loading-{i}", bode_trace_names(p["curves"]), bode_titles(p["unit"]))
        assert {"25343 lb", "27387 lb"} <= set(info["names"])
    for i, v in enumerate(sv["validation"]):
        check_plot(page, f"plot-validation-{i}", time_trace_names(v, STITCHED), {"Time (s)"})
    assert page.page.locator("#validation-table tbody tr").count() == len(sv["validation"])
    page.screenshot("8-stitched")
    assert page.errors == []
