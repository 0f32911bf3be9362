"""Browser tests of the dashboard (issue 8): Python playwright drives Debian chromium
(``executable_path``; never ``playwright install``) against ONE live service per session that
holds the processed quick campaign (``liveserver.py``).

Without chromium the tests skip with the reason, except under ``CI=true`` where they fail.
Every page collects console errors and uncaught exceptions; a test ends by asserting none
appeared (``page.errors``). Screenshots go to ``tests/artifacts/screenshots/``.

The modules share the one service and run in file order: ``test_1_views`` (reads), then
``test_2_workflows`` (uploads, reviews), then ``test_3_export`` (accepts every point model and
builds the stitched model).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from liveserver import CHROMIUM_ARGS, LiveService, find_chromium, load_processed_campaign, start_service  # noqa: E402

SCREENSHOTS = HERE.parent / "artifacts" / "screenshots"
VIEWPORT = {"width": 1280, "height": 800}


def _no_browser(reason: str) -> None:
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(f"browser tests cannot run under CI=true: {reason}", pytrace=False)
    pytest.skip(reason)


@pytest.fixture(scope="session")
def chromium_path() -> str:
    path = find_chromium()
    if not path or not Path(path).exists():
        _no_browser("chromium not found (set CHROMIUM_PATH, or apt-get install chromium; .ci/run does)")
    return path


@pytest.fixture(scope="session")
def browser(chromium_path: str) -> Iterator[object]:
    try:
        from playwright.sync_api import sync_playwright
    except ImportError as e:  # pragma: no cover - playwright is a test dependency
        _no_browser(f"python playwright is not installed ({e})")
    pw = sync_playwright().start()
    try:
        b = pw.chromium.launch(executable_path=chromium_path, args=CHROMIUM_ARGS)
    except Exception as e:  # noqa: BLE001 - any launch failure means no browser here
        pw.stop()
        _no_browser(f"chromium at {chromium_path} does not start: {e}")
    yield b
    b.close()
    pw.stop()


@pytest.fixture(scope="session")
def live(tmp_path_factory: pytest.TempPathFactory, quick_campaign: Path, quick_pipeline: Path,
         chromium_path: str) -> Iterator[LiveService]:
    """The service with the quick campaign uploaded and its pipeline job succeeded."""
    service = start_service(tmp_path_factory.mktemp("dashboard") / "data", quick_pipeline)
    try:
        load_processed_campaign(service, quick_campaign)
        yield service
    finally:
        service.stop()


class Page:
    """A playwright page at 1280 x 800 that records console errors and page errors."""

    def __init__(self, page: object, base_url: str) -> None:
        self.page = page
        self.base_url = base_url
        self.errors: list[str] = []
        page.on("console", lambda m: self.errors.append(f"console.{m.type}: {m.text} {m.location}")
                if m.type == "error" else None)
        page.on("pageerror", lambda e: self.errors.append(f"pageerror: {e}"))

    def open(self, hash_route: str, view: str | None = None, timeout_ms: float = 30_000) -> None:
        """Go to ``/#...`` and wait until the router marks the view rendered."""
        url = f"{self.base_url}/{hash_route}"
        if self.page.url.startswith(self.base_url):
            # a hash change is a same-document navigation: clear the mark so the wait sees the new view
            self.page.evaluate("() => { delete document.body.dataset.ready; }")
        if self.page.url == url:
            self.page.reload()
        else:
            self.page.goto(url)
        self.wait_view(view, timeout_ms)

    def wait_view(self, view: str | None = None, timeout_ms: float = 30_000) -> None:
        sel = f'body[data-ready="{view}"]' if view else "body[data-ready]"
        self.page.wait_for_selector(sel, timeout=timeout_ms, state="attached")

    def plot(self, plot_id: str) -> dict:
        """A rendered Plotly figure: trace names, SVG trace count, axis titles (SVG text)."""
        self.page.wait_for_selector(f"#{plot_id} .main-svg", timeout=20_000)
        return self.page.evaluate(
            """id => { const el = document.getElementById(id);
                 return { names: el.data.map(t => t.name), n_data: el.data.length,
                          n_svg_traces: el.querySelectorAll('.scatterlayer .trace').length,
                          axis_titles: [...el.querySelectorAll('text[class$="title"]')]
                             .filter(t => /^[xy]\\d*title$/.test(t.getAttribute('class')))
                             .map(t => t.textContent),
                          legend: [...el.querySelectorAll('.legendtext')].map(t => t.textContent),
                          modebar_image: !!el.querySelector('.modebar-btn[data-title="Download plot as a PNG"]') }; }""",
            plot_id)

    def screenshot(self, name: str) -> Path:
        """``name.png`` (the whole page) and ``name-1280x800.png`` (what the screen shows)."""
        SCREENSHOTS.mkdir(parents=True, exist_ok=True)
        path = SCREENSHOTS / f"{name}.png"
        self.page.evaluate("() => window.scrollTo(0, 0)")
        self.page.screenshot(path=str(SCREENSHOTS / f"{name}-1280x800.png"))
        self.page.screenshot(path=str(path), full_page=True)
        return path


REVIEWER = "test pilot"
"""The user the session's browser context is signed in as (role reviewer)."""


@pytest.fixture(scope="session")
def context(browser: object, live: LiveService) -> Iterator[object]:
    """One browser context for the session, signed in as the reviewer ``REVIEWER``: its HTTP
    cache keeps Plotly.js (4.8 MB) compiled."""
    ctx = browser.new_context(viewport=VIEWPORT, accept_downloads=True)
    live.sign_in(ctx, REVIEWER)
    yield ctx
    ctx.close()


@pytest.fixture
def page(context: object, live: LiveService) -> Iterator[Page]:
    p = Page(context.new_page(), live.base_url)
    yield p
    p.page.close()


@pytest.fixture
def fresh_page(browser: object, live: LiveService) -> Iterator[Page]:
    """A page in a new browser context of its own: nobody signed in, no cache."""
    ctx = browser.new_context(viewport=VIEWPORT)
    p = Page(ctx.new_page(), live.base_url)
    yield p
    ctx.close()
