"""Refresh the dashboard screenshots in ``docs/`` (``docs/dashboard-<view>.png``): the quick
campaign on the browser tests' live service (``liveserver.py``), every point model accepted and
the stitched model built, each view in headless chromium at 1440 x 900 once all its plots are
drawn (what the screen shows, from the top of the view).

    PYTHONPATH=backend .venv/bin/python tests/browser/screenshots.py [--out docs]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT / "tests"))
import conftest  # noqa: E402  (tests/conftest.py: the cached quick campaign)

sys.path.insert(0, str(HERE))
from liveserver import (  # noqa: E402
    CHROMIUM_ARGS,
    cached_quick_pipeline,
    find_chromium,
    load_processed_campaign,
    start_service,
)

VIEWPORT = {"width": 1440, "height": 900}


def views(cid: int, pm_id: int, job_id: int) -> dict[str, tuple[str, str]]:
    """file stem -> (route, the view name the router marks when it is drawn)."""
    c = f"#/campaign/{cid}"
    return {"overview": (c, "overview"), "records": (f"{c}/records", "records"), "checks": (f"{c}/checks", "checks"),
            "frequency-responses": (f"{c}/responses", "responses"), "review": (f"{c}/point-model/{pm_id}", "review"),
            "trends": (f"{c}/trends", "trends"), "stitched": (f"{c}/stitched", "stitched"),
            "jobs": (f"{c}/jobs/{job_id}", "jobs"), "upload": (f"{c}/upload", "upload")}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs")
    args = ap.parse_args()
    chromium = find_chromium()
    if not chromium:
        print("chromium not found (CHROMIUM_PATH or apt-get install chromium)", file=sys.stderr)
        return 2
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as tmp:
        live = start_service(Path(tmp) / "data", cached_quick_pipeline())
        try:
            load_processed_campaign(live, conftest.campaign_dir() / "campaign.toml")
            with live.client("docs.reviewer") as c:  # not the admin, who started the pipeline job
                pms = c.get("/api/point-models", params={"campaign_id": live.campaign_id, "latest": True}).json()
                for p in pms:
                    etag = c.get(f"/api/point-models/{p['id']}").headers["etag"]
                    c.post(f"/api/point-models/{p['id']}/review", headers={"If-Match": etag},
                           json={"decision": "accept", "note": "screenshots"}).raise_for_status()
                job = live.wait_job(c.post("/api/stitched-models", json={"campaign_id": live.campaign_id}).json()["id"])
                queue = c.get(f"/api/dashboard/campaigns/{live.campaign_id}/review-queue").json()
            with sync_playwright() as pw:
                browser = pw.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
                page = browser.new_page(viewport=VIEWPORT)
                for stem, (route, view) in views(live.campaign_id, queue["rows"][0]["id"], job["id"]).items():
                    page.goto(f"{live.base_url}/{route}")
                    page.wait_for_selector(f'body[data-ready="{view}"]', timeout=180_000, state="attached")
                    page.wait_for_timeout(300)  # responsive relayouts settle
                    path = args.out / f"dashboard-{stem}.png"
                    page.screenshot(path=str(path))
                    print(f"{path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}")
                    page.evaluate("() => { delete document.body.dataset.ready; }")
                browser.close()
        finally:
            live.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
