"""CIFER plot conventions in every view (issue 20, item 3): one fixed frequency range with decade
ticks on every frequency axis, the coherence guideline (0.6) and the shaded fit band, response
units in the magnitude titles, overlaid phases on one branch, legends outside the plot area,
eigenvalue maps labelled and coloured by mode, rejected / fixed / other-loading point models
marked apart in the trends, and one method statement per axis that is the pipeline's."""

from __future__ import annotations

import pytest
from test_1_views import api

pytestmark = pytest.mark.browser

DECADES = [0.1, 1, 10, 100]

FIGURE = """id => { const el = document.getElementById(id); const L = el._fullLayout;
  const box = el.querySelector('.legend'); const r0 = el.getBoundingClientRect();
  const lb = box ? box.getBoundingClientRect() : null;
  return { layout: { xaxis: el.layout.xaxis, shapes: el.layout.shapes || [], annotations: el.layout.annotations || [] },
           plot_area: { x0: L._size.l, y0: L._size.t, x1: L._size.l + L._size.w, y1: L._size.t + L._size.h },
           legend: lb ? { x0: lb.left - r0.left, y0: lb.top - r0.top, x1: lb.right - r0.left, y1: lb.bottom - r0.top } : null,
           xticks: [...el.querySelectorAll('.xaxislayer-above .xtick text')].map(t => t.textContent),
           traces: el.data.map(t => ({ name: t.name, x: t.x, y: t.y, yaxis: t.yaxis || 'y', text: t.text,
                                        marker: t.marker || null, mode: t.mode })) }; }"""


def figure(page, plot_id: str) -> dict:
    page.plot(plot_id)  # waits until drawn
    return page.page.evaluate(FIGURE, plot_id)


def frequency_plots(page) -> list[str]:
    return page.page.evaluate("""() => [...document.querySelectorAll('.plot')].filter(el => el.layout
        && el.layout.xaxis && el.layout.xaxis.type === 'log').map(el => el.id)""")


def assert_decade_axis(fig: dict, plot_id: str) -> None:
    ax = fig["layout"]["xaxis"]
    assert ax["tickvals"] == DECADES and ax["range"] == [-1, 2] and ax["autorange"] is False, (plot_id, ax)
    assert fig["xticks"] == ["0.1", "1", "10", "100"], (plot_id, fig["xticks"])


def assert_legend_outside(fig: dict, plot_id: str) -> None:
    lg, pa = fig["legend"], fig["plot_area"]
    assert lg is not None, f"{plot_id}: no legend"
    overlap_x = min(lg["x1"], pa["x1"]) - max(lg["x0"], pa["x0"])
    overlap_y = min(lg["y1"], pa["y1"]) - max(lg["y0"], pa["y0"])
    assert overlap_x <= 1 or overlap_y <= 1, f"{plot_id}: legend {lg} inside the plot area {pa}"


def phase_at(trace: dict, f0: float) -> float:
    k = min(range(len(trace["x"])), key=lambda i: abs(trace["x"][i] / f0 - 1) if trace["y"][i] is not None else 1e9)
    return trace["y"][k]


@pytest.mark.parametrize("axis", ["longitudinal", "lateral"])
def test_frequency_axes_guideline_band_units_phase_and_legend(page, live, axis):
    fr = api(live, f"/api/dashboard/campaigns/{live.campaign_id}/frequency-responses", axis=axis)
    page.open(f"#/campaign/{live.campaign_id}/responses?tp={fr['test_point']}&axis={axis}", "responses")
    ids = frequency_plots(page)
    assert len(ids) == 2 + len(fr["responses"])
    for plot_id in ids:
        fig = figure(page, plot_id)
        assert_decade_axis(fig, plot_id)
        assert_legend_outside(fig, plot_id)
    # the coherence panel carries the 0.6 guideline; the fit band is shaded where the model was fitted
    fig = figure(page, "plot-windows")
    guide = [s for s in fig["layout"]["shapes"] if s.get("type") == "line" and s.get("yref") == "y3"]
    assert len(guide) == 1 and guide[0]["y0"] == guide[0]["y1"] == 0.6
    fitted = [(i, r) for i, r in enumerate(fr["responses"]) if r["band_radps"]]
    assert fitted
    for i, r in fitted:
        fig = figure(page, f"plot-fit-{i}")
        bands = [s for s in fig["layout"]["shapes"] if s.get("type") == "rect"]
        assert [[b["x0"], b["x1"]] for b in bands] == [r["band_radps"]]
        assert any(s.get("type") == "line" and s.get("y0") == 0.6 for s in fig["layout"]["shapes"])
    # the response's unit in the magnitude title: q/de is (deg/s)/deg, p/da the same
    pair = "q/de" if axis == "longitudinal" else "p/da"
    k = next(i for i, r in enumerate(fr["responses"]) if r["label"] == pair)
    assert fr["responses"][k]["unit"] == "(deg/s)/deg"
    assert "Magnitude (dB)(deg/s)/deg" in page.plot(f"plot-fit-{k}")["axis_titles"]  # two lines of one title
    # overlaid phases (windows and composite) on one branch at the first common frequency
    fig = figure(page, "plot-windows")
    phases = [t for t in fig["traces"] if t["yaxis"] == "y2"]
    assert len(phases) >= 3
    f0 = max(min(t["x"]) for t in phases)
    ref = phase_at(phases[0], f0)
    assert all(abs(phase_at(t, f0) - ref) < 180 for t in phases), [phase_at(t, f0) for t in phases]
    assert page.errors == []


def test_frequency_axes_are_fixed_in_every_view(page, live):
    pm = api(live, "/api/point-models", campaign_id=live.campaign_id, latest="true")[0]
    for route, view in ((f"#/campaign/{live.campaign_id}/checks", "checks"),
                        (f"#/campaign/{live.campaign_id}/point-model/{pm['id']}", "review"),
                        (f"#/campaign/{live.campaign_id}/trends", "trends"),
                        (f"#/campaign/{live.campaign_id}/stitched", "stitched")):
        page.open(route, view, timeout_ms=90_000)
        ids = frequency_plots(page)
        assert ids, view
        for plot_id in ids:
            fig = figure(page, plot_id)
            assert_decade_axis(fig, plot_id)
    assert page.errors == []


def test_eigenvalue_maps_labelled_and_coloured_by_mode(page, live):
    tr = api(live, f"/api/dashboard/campaigns/{live.campaign_id}/trends")
    page.open(f"#/campaign/{live.campaign_id}/trends", "trends", timeout_ms=90_000)
    expected = {"longitudinal": {"phugoid", "short period"}, "lateral": {"Dutch roll", "roll", "spiral"}}

    def named(names: set[str], axis: str) -> bool:
        """Every family present; a pair that splits into real roots at some airspeed is named so
        (``real root (short period, fast)``), never numbered."""
        return expected[axis] <= names and all(n in expected[axis] or n.startswith("real root (") for n in names)
    for axis in ("longitudinal", "lateral"):
        modes = tr["eigenvalues"][axis]
        assert named({m["mode"] for m in modes}, axis), [m["mode"] for m in modes]
        fig = figure(page, f"plot-eigen-{axis}")
        assert [t["name"] for t in fig["traces"]] == [m["mode"] for m in modes]
        colours = [t["marker"]["color"] for t in fig["traces"]]
        assert len(set(colours)) == len(colours), colours  # one colour per mode
        labels = {a["text"].replace("<b>", "").replace("</b>", "") for a in fig["layout"]["annotations"]}
        assert labels == {m["mode"] for m in modes}
        for t, m in zip(fig["traces"], modes):  # every root carries its airspeed
            assert t["mode"] == "markers+text" and t["text"] == [f"{k:.0f}" for k in m["kias"]]
        assert_legend_outside(fig, f"plot-eigen-{axis}")
    assert page.errors == []


def test_rejected_fixed_and_other_loading_points_marked_apart(page, live):
    trends_url = f"/api/dashboard/campaigns/{live.campaign_id}/trends"
    with live.client() as c:
        etag = c.get(trends_url).headers["etag"]
        assert c.get(trends_url, headers={"If-None-Match": etag}).status_code == 304  # the browser's copy is current
        pms = c.get("/api/point-models", params={"campaign_id": live.campaign_id, "latest": "true"}).json()
        target = next(p for p in pms if p["test_point"] == "TP1" and p["axis"] == "longitudinal")
        pm_etag = c.get(f"/api/point-models/{target['id']}").headers["etag"]
    with live.client("conventions.test") as rc:  # a reviewer who did not start the pipeline job
        r = rc.post(f"/api/point-models/{target['id']}/review", headers={"If-Match": pm_etag},
                    json={"decision": "reject", "note": "marker check"})
        r.raise_for_status()
    with live.client() as c:
        assert c.get(trends_url, headers={"If-None-Match": etag}).status_code == 200  # a review is a new data version
    try:
        tr = api(live, f"/api/dashboard/campaigns/{live.campaign_id}/trends", derivatives="Zw,Mq,Xu")
        page.open(f"#/campaign/{live.campaign_id}/trends?d=Zw,Mq,Xu", "trends", timeout_ms=90_000)
        seen = set()
        for i, p in enumerate(tr["derivatives"]):
            fig = figure(page, f"plot-derivative-{i}")
            groups = {g["key"]: g for g in p["point_models"]}
            traces = {t["name"]: t for t in fig["traces"]}
            for g in groups.values():
                assert g["name"] in traces and traces[g["name"]]["x"] == g["kias"]
            symbols = [traces[g["name"]]["marker"]["symbol"] for g in groups.values()]
            assert len(set(symbols)) == len(symbols), symbols
            seen |= set(groups)
            if "rejected" in groups:
                assert groups["rejected"]["test_points"] == ["TP1"]
                assert traces["rejected point models"]["marker"]["symbol"].startswith("x")
            if p["name"] == "Xu":  # constrained by the LSS trim gradients (Eq. 11): drawn without a bound of its own
                assert "fixed" in groups
        assert {"identified", "rejected", "other_loading", "fixed"} <= seen
        assert page.errors == []
    finally:
        with live.client("conventions.test") as c:  # leave the campaign as the other tests expect it
            etag = c.get(f"/api/point-models/{target['id']}").headers["etag"]
            c.post(f"/api/point-models/{target['id']}/review", headers={"If-Match": etag},
                   json={"decision": "accept", "note": "restored"}).raise_for_status()


def test_one_method_statement_per_axis(page, live):
    for tp in ("TP1", "TP3"):
        ck = api(live, f"/api/dashboard/campaigns/{live.campaign_id}/checks", test_point=tp)
        page.open(f"#/campaign/{live.campaign_id}/checks?tp={tp}", "checks", timeout_ms=90_000)
        items = page.page.locator("#method-choice li")
        assert items.count() == len(ck["methods"]) == 2
        for axis, m in ck["methods"].items():
            li = page.page.locator(f"#method-{axis}")
            text = li.text_content()
            assert li.get_attribute("data-method") == m["method"]
            assert text.startswith(f"{axis}: ") and "because" in text
            assert {"jio": "JIO", "conditioned": "conditioned", "direct": "direct"}[m["method"]] in text.split("because")[0]
            fr = api(live, f"/api/dashboard/campaigns/{live.campaign_id}/frequency-responses", test_point=tp, axis=axis)
            assert fr["method"] == m["method"] and fr["statement"] == m["statement"]
        body = page.page.locator("main").text_content()
        assert "Recommendation" not in body  # single sweeps are evidence, not a second verdict
        assert page.page.locator("[id^=sweep-coherence-]").count() == len(ck["correlation"])
    fr = api(live, f"/api/dashboard/campaigns/{live.campaign_id}/frequency-responses", test_point="TP3", axis="lateral")
    page.open(f"#/campaign/{live.campaign_id}/responses?tp=TP3&axis=lateral", "responses")
    assert page.page.locator("#fr-method").text_content() == fr["statement"]
    assert page.errors == []
