"""Time to first interactive plot of the point-model review view, on localhost (issue 8).

A live service (``tests/browser/liveserver.py``) holds the processed quick campaign; Debian
chromium (headless, through playwright) opens ``#/campaign/1/point-model/N`` and the time is
read from the browser's own performance timeline: the mark ``flightid:first-plot`` that
``frontend/js/plots.js`` sets when the first ``Plotly.newPlot`` of the page has resolved (the
plot is drawn and answers to zoom and hover), relative to the navigation start. Cold runs use a
fresh browser context (no HTTP cache: Plotly.js, 4.8 MB, is fetched and compiled each time); warm
runs reload in the same context. Target: under 1.5 s.

    .venv/bin/python bench/bench_frontend.py [--runs 7]
"""

from __future__ import annotations

import argparse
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


def measure(page, url: str) -> dict[str, float]:
    page.goto(url)
    page.wait_for_selector('body[data-ready="review"]', timeout=60_000)
    return page.evaluate("""() => {
        const nav = performance.getEntriesByType('navigation')[0];
        const mark = performance.getEntriesByName('flightid:first-plot')[0];
        const js = performance.getEntriesByType('resource').find(r => r.name.endsWith('/vendor/plotly.min.js'));
        return { first_plot_ms: mark ? mark.startTime : NaN, dom_content_loaded_ms: nav.domContentLoadedEventEnd,
                 plotly_js_ms: js ? js.responseEnd - js.startTime : NaN }; }""")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    args = ap.parse_args()
    chromium = find_chromium()
    if not chromium:
        print("chromium not found (CHROMIUM_PATH or apt-get install chromium)", file=sys.stderr)
        return 2
    from playwright.sync_api import sync_playwright

    campaign = conftest.campaign_dir() / "campaign.toml"
    with tempfile.TemporaryDirectory() as tmp:
        live = start_service(Path(tmp) / "data", cached_quick_pipeline())
        try:
            load_processed_campaign(live, campaign)
            with live.client() as c:
                pm = c.get("/api/point-models", params={"campaign_id": live.campaign_id, "latest": "true"}).json()[0]
            url = f"{live.base_url}/#/campaign/{live.campaign_id}/point-model/{pm['id']}"
            with sync_playwright() as pw:
                browser = pw.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
                cold, warm = [], []
                for _ in range(args.runs):
                    ctx = browser.new_context(viewport={"width": 1280, "height": 800})
                    live.sign_in(ctx, "bench reviewer")  # the session cookie, as after the login view
                    page = ctx.new_page()
                    cold.append(measure(page, url))
                    page.goto("about:blank")
                    warm.append(measure(page, url))
                    ctx.close()
                browser.close()
        finally:
            live.stop()
    load = os.getloadavg()
    print(f"review view of point model {pm['id']} ({pm['test_point']} {pm['axis']}), {args.runs} runs, chromium headless, "
          f"1280x800; load average {load[0]:.1f} on {os.cpu_count()} CPUs during the run")
    for label, rows in (("cold (fresh context)", cold), ("warm (HTTP cache)", warm)):
        fp = sorted(r["first_plot_ms"] for r in rows)
        med = statistics.median(fp)
        print(f"  {label:22s} first interactive plot: median {med:7.0f} ms  min {fp[0]:6.0f}  max {fp[-1]:6.0f}"
              f"  | DOMContentLoaded median {statistics.median(r['dom_content_loaded_ms'] for r in rows):5.0f} ms"
              f"  | plotly.min.js fetch median {statistics.median(r['plotly_js_ms'] for r in rows):5.0f} ms"
              f"  | target {TARGET_MS:.0f} ms: ratio {med / TARGET_MS:.2f}")
    return 0


if __name__ == "__main__":
    from _report import printed_fragment

    with printed_fragment("bench_frontend", "Dashboard: time to the first interactive plot",
                          "The point-model review view in headless chromium, from the browser's "
                          "performance timeline (mark `flightid:first-plot`), cold and warm; "
                          "target 1.5 s."):
        code = main()
    sys.exit(code)
