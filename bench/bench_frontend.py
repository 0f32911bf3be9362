"""Time to the first interactive plot of every dashboard view, on localhost (issues 8, 20).

A live service (``tests/browser/liveserver.py``) holds the processed quick campaign; Debian
chromium (headless, through playwright) opens each view and the times are read from the
browser's own performance timeline, relative to the navigation start: the mark
``flightid:first-plot`` that ``frontend/js/plots.js`` sets when the first ``Plotly.newPlot`` of
the page has resolved (the plot is drawn and answers to zoom and hover), the first contentful
paint (text: tables, "loading plot..." placeholders), and when the view finished (every plot).
A view without plots (jobs) reports its first paint and its finish. Cold runs use a fresh
browser context (empty HTTP cache: the 1.5 MB Plotly.js cartesian bundle is fetched and
compiled); warm runs reload in the same context. Each profile also runs with the CPU throttled
4x (CDP ``Emulation.setCPUThrottlingRate``). Target: first plot within 1.5 s cold.

    .venv/bin/python bench/bench_frontend.py [--runs 3] [--views overview,review,...]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
import conftest  # noqa: E402  (tests/conftest.py: the cached quick campaign)

sys.path.insert(0, str(ROOT / "tests" / "browser"))
from liveserver import (  # noqa: E402
    CHROMIUM_ARGS,
    cached_quick_pipeline,
    find_chromium,
    load_processed_campaign,
    start_service,
)

TARGET_MS = 1500.0
VIEWS = ("overview", "checks", "responses", "review", "trends", "stitched", "jobs")


def measure(page, url: str, view: str) -> dict[str, float]:
    page.goto(url)
    page.wait_for_selector(f'body[data-ready="{view}"]', timeout=180_000, state="attached")
    return page.evaluate("""() => {
        const mark = performance.getEntriesByName('flightid:first-plot')[0];
        const fcp = performance.getEntriesByName('first-contentful-paint')[0];
        const js = performance.getEntriesByType('resource').find(r => r.name.includes('/vendor/plotly/') && r.name.endsWith('.min.js'));
        return { first_plot_ms: mark ? mark.startTime : NaN, first_paint_ms: fcp ? fcp.startTime : NaN,
                 done_ms: performance.now(), plotly_kb: js ? js.encodedBodySize / 1000 : 0 }; }""")


def routes(live, c) -> dict[str, str]:
    pm = c.get("/api/point-models", params={"campaign_id": live.campaign_id, "latest": "true"}).json()[0]
    base = f"{live.base_url}/#/campaign/{live.campaign_id}"
    return {"overview": base, "checks": f"{base}/checks", "responses": f"{base}/responses", "review": f"{base}/point-model/{pm['id']}",
            "trends": f"{base}/trends", "stitched": f"{base}/stitched", "jobs": f"{base}/jobs/{live.pipeline_job_id}"}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--views", default=",".join(VIEWS))
    ap.add_argument("--throttle", type=float, default=4.0, help="CPU slow-down factor of the throttled profile")
    args = ap.parse_args()
    chromium = find_chromium()
    if not chromium:
        print("chromium not found (CHROMIUM_PATH or apt-get install chromium)", file=sys.stderr)
        return 2
    from playwright.sync_api import sync_playwright

    views = [v for v in args.views.split(",") if v in VIEWS]
    rows = []
    campaign = conftest.campaign_dir() / "campaign.toml"
    with tempfile.TemporaryDirectory() as tmp:
        live = start_service(Path(tmp) / "data", cached_quick_pipeline())
        try:
            load_processed_campaign(live, campaign)
            with live.client() as c:
                urls = routes(live, c)  # the first cold run also pays the service's one computation of the view
            with sync_playwright() as pw:
                browser = pw.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
                for view in views:
                    for rate in (1.0, args.throttle):
                        cold, warm = [], []
                        for _ in range(args.runs):
                            ctx = browser.new_context(viewport={"width": 1280, "height": 800})
                            live.sign_in(ctx, "bench reviewer")  # the session cookie, as after the login view
                            page = ctx.new_page()
                            cdp = ctx.new_cdp_session(page)
                            cdp.send("Emulation.setCPUThrottlingRate", {"rate": rate})
                            cold.append(measure(page, urls[view], view))
                            page.goto("about:blank")
                            warm.append(measure(page, urls[view], view))
                            ctx.close()
                        rows.append((view, rate, cold, warm))
                browser.close()
        finally:
            live.stop()
    load = os.getloadavg()
    print(f"quick campaign, {args.runs} runs per cell, chromium headless 1280x800, localhost; "
          f"load average {load[0]:.1f} on {os.cpu_count()} CPUs at the end")
    print(f"{'view':<10}{'CPU':>5}{'profile':>8}{'first paint':>13}{'first plot':>12}{'all drawn':>11}{'bundle kB':>11}  target")
    med = lambda rs, k: statistics.median(r[k] for r in rs)  # noqa: E731
    for view, rate, cold, warm in rows:
        for label, rs in (("cold", cold), ("warm", warm)):
            fp = med(rs, "first_plot_ms")
            verdict = "" if math.isnan(fp) or rate != 1.0 else ("ok" if fp <= TARGET_MS else f"{fp / TARGET_MS:.1f}x")
            print(f"{view:<10}{rate:>4.0f}x{label:>8}{med(rs, 'first_paint_ms'):>11.0f}ms"
                  f"{fp:>10.0f}ms{med(rs, 'done_ms'):>9.0f}ms{med(rs, 'plotly_kb'):>11.0f}  {verdict}")
    print("(median ms from navigation start; 'first plot' NaN: the view draws none; bundle kB: size of the Plotly.js body (from cache when warm))")
    return 0


if __name__ == "__main__":
    from _report import printed_fragment

    with printed_fragment("bench_frontend", "Dashboard: time to the first paint and the first interactive plot",
                          "Every view in headless chromium, from the browser's performance timeline "
                          "(first contentful paint, mark `flightid:first-plot`, all plots drawn), cold and "
                          "warm, at full CPU and throttled 4x; target 1.5 s to the first plot cold."):
        code = main()
    sys.exit(code)
