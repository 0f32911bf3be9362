"""The review flow (issue 20, item 2): the list opens anchor-first with J_ave, worst CR, flags and
status per row; the decision bar stays in view and names what is outside the guidelines; a
flagged model is accepted only with a note; Back leaves the review view (the forwarder replaces
its history entry); the skip link focuses the view; one column below 1000 px; keys a / r / n
with visible focus."""

from __future__ import annotations

import pytest
from test_1_views import api

pytestmark = pytest.mark.browser


def test_queue_opens_anchor_first_and_back_leaves_the_view(page, live):
    q = api(live, f"/api/dashboard/campaigns/{live.campaign_id}/review-queue")
    assert q["anchor"] == "TP3" and q["rows"][0]["test_point"] == "TP3" and q["rows"][0]["axis"] == "longitudinal"
    page.open(f"#/campaign/{live.campaign_id}", "overview")
    page.page.click('#nav a:has-text("Point-model review")')
    page.wait_view("review")
    first = next((r for r in q["rows"] if r["status"] == "provisional"), q["rows"][0])
    assert page.page.url.endswith(f"/point-model/{first['id']}")
    rows = page.page.locator("#point-model-list tbody tr")
    assert rows.count() == len(q["rows"])
    assert rows.nth(0).text_content().startswith("TP3 longitudinal anchor")
    header = page.page.locator("#point-model-list thead").text_content()
    assert all(c in header for c in ("J_ave", "Worst CR (%)", "Flags", "Status"))
    assert page.page.locator("#point-model-list td.flag-bad").count() >= 1  # worst CRs beyond 20 % are marked
    page.page.evaluate("() => { delete document.body.dataset.ready; }")
    page.page.go_back()
    page.wait_view("overview")  # not the forwarder again
    assert page.errors == []


def test_decision_bar_names_the_findings_and_asks_for_a_note(page, live):
    q = api(live, f"/api/dashboard/campaigns/{live.campaign_id}/review-queue")
    row = next(r for r in q["rows"] if r["outside_guidelines"])
    page.open(f"#/campaign/{live.campaign_id}/point-model/{row['id']}", "review")
    text = page.page.locator("#outside-guidelines").text_content()
    assert all(f in text for f in row["outside_guidelines"])
    before = api(live, f"/api/point-models/{row['id']}/reviews")
    accept = page.page.locator("#accept")
    page.page.fill("#review-note", "")
    # disabled until the note is written (aria-disabled: it stays in the tab order and says why)
    assert accept.get_attribute("aria-disabled") == "true" and page.page.locator("#note-hint").is_visible()
    page.page.fill("#review-note", "why")
    assert accept.get_attribute("aria-disabled") == "false" and not page.page.locator("#note-hint").is_visible()
    page.page.fill("#review-note", "  ")
    assert accept.get_attribute("aria-disabled") == "true"
    accept.dispatch_event("click")  # a click on the disabled button asks for the note
    page.page.wait_for_selector("#note-required")
    assert page.page.evaluate("() => document.activeElement.id") == "review-note"
    page.page.locator("#review-message").evaluate("e => e.replaceChildren()")
    page.page.locator("h1").click()
    page.page.keyboard.press("a")  # and so does the key
    page.page.wait_for_selector("#note-required")
    assert page.page.evaluate("() => document.activeElement.id") == "review-note"
    assert api(live, f"/api/point-models/{row['id']}/reviews") == before  # nothing recorded without the note
    # the bar stays in view while the plots scroll by
    page.page.evaluate("() => window.scrollTo(0, document.body.scrollHeight)")
    top = page.page.evaluate("() => document.getElementById('decision').getBoundingClientRect().top")
    assert 0 <= top < 120
    assert page.errors == []


def test_inadequate_data_shows_beside_accept_and_the_accept_needs_a_note(page, live):
    """Issue 19 §2: the quick campaign's TP1 longitudinal model has a root below its fit band; the
    flag shows beside Accept, the service refuses an accept without a note (422, field ``note``),
    the UI keeps Accept disabled until the note is written, and the note is in the audit trail."""
    q = api(live, f"/api/dashboard/campaigns/{live.campaign_id}/review-queue")
    row = next(r for r in q["rows"] if r["inadequate"])
    assert (row["test_point"], row["axis"]) == ("TP1", "longitudinal")
    with live.client("adequacy.test") as c:
        etag = c.get(f"/api/point-models/{row['id']}").headers["etag"]
        r = c.post(f"/api/point-models/{row['id']}/review", headers={"If-Match": etag},
                   json={"decision": "accept", "note": ""})
        assert r.status_code == 422 and r.json()["code"] == "note_required" and r.json()["field"] == "note"
    page.open(f"#/campaign/{live.campaign_id}/point-model/{row['id']}", "review")
    flags = page.page.locator("#decision #inadequate-flags li.inadequate-flag").all_text_contents()
    assert flags == row["inadequate"] and all(f.startswith("data inadequate for ") for f in flags)
    # beside Accept: in the same toolbar, right after it
    assert page.page.evaluate("() => document.getElementById('accept').nextElementSibling.id") == "inadequate-flags"
    table = page.page.locator("#diagnostics-table").text_content()
    assert "Modes outside every band" in table and "real root (short period, slow)" in table
    assert page.page.locator("#accept").get_attribute("aria-disabled") == "true"
    note = "slow real root at 0.17 rad/s: the phugoid-band data of TP3 supports it"
    page.page.fill("#review-note", note)
    page.page.click("#accept")
    page.page.wait_for_selector("#pm-status .badge.accepted", timeout=30_000)
    assert note in page.page.locator("#audit-table").text_content()
    trail = api(live, f"/api/point-models/{row['id']}/reviews")
    assert trail[-1]["decision"] == "accept" and trail[-1]["note"] == note
    assert page.errors == []


def test_keys_focus_visibly_and_next_goes_to_the_next_unreviewed(page, live):
    q = api(live, f"/api/dashboard/campaigns/{live.campaign_id}/review-queue")
    row = q["rows"][0]
    page.open(f"#/campaign/{live.campaign_id}/point-model/{row['id']}", "review")
    page.page.locator("h1").click()  # keys act outside the form fields
    page.page.keyboard.press("a")
    if row["outside_guidelines"]:  # 'a' is the Accept button, with its rule: the note is asked for and focused
        page.page.wait_for_selector("#note-required")
        assert page.page.evaluate("() => document.activeElement.id") == "review-note"
    else:
        assert page.page.evaluate("() => document.activeElement.id") == "accept"
    assert page.page.evaluate("() => getComputedStyle(document.activeElement).outlineStyle") != "none"
    page.page.locator("h1").click()
    page.page.keyboard.press("r")  # reject needs no note: the focus lands on the button (and it is recorded)
    page.page.wait_for_selector("#pm-status .badge.rejected", timeout=30_000)
    page.page.keyboard.press("Tab")
    assert page.page.evaluate("() => getComputedStyle(document.activeElement).outlineStyle") != "none"
    with live.client("review.flow") as c:  # restore: the later tests expect every model accepted
        etag = c.get(f"/api/point-models/{row['id']}").headers["etag"]
        c.post(f"/api/point-models/{row['id']}/review", headers={"If-Match": etag},
               json={"decision": "accept", "note": "restored"}).raise_for_status()
    pending = [r for r in q["rows"] if r["status"] == "provisional" and r["id"] != row["id"]]
    page.page.locator("h1").click()
    if pending:
        page.page.evaluate("() => { delete document.body.dataset.ready; }")
        page.page.keyboard.press("n")
        page.wait_view("review")
        assert page.page.url.endswith(f"/point-model/{pending[0]['id']}")
    else:
        assert "No other model waits for review" in page.page.locator("#next-unreviewed").text_content()
    assert page.errors == []


def test_skip_link_and_one_column_below_1000px(page, live):
    q = api(live, f"/api/dashboard/campaigns/{live.campaign_id}/review-queue")
    page.page.set_viewport_size({"width": 800, "height": 900})
    page.open(f"#/campaign/{live.campaign_id}/point-model/{q['rows'][0]['id']}", "review")
    url = page.page.url
    page.page.keyboard.press("Tab")
    assert page.page.evaluate("() => document.activeElement.className") == "skip"
    page.page.keyboard.press("Enter")
    assert page.page.evaluate("() => document.activeElement.id") == "view" and page.page.url == url
    assert page.page.locator("#view h1").count() >= 1  # still the view, not "Not found"
    assert page.page.evaluate("() => document.documentElement.scrollWidth") <= 800  # nothing cut off to the right
    boxes = page.page.evaluate("""() => [...document.querySelectorAll('.grid2')].map(g =>
        getComputedStyle(g).gridTemplateColumns.split(' ').length)""")
    assert boxes and set(boxes) == {1}
    side, grow = page.page.evaluate("""() => ['.side.queue', '.row > .grow'].map(s =>
        document.querySelector(s).getBoundingClientRect().top)""")
    assert side < grow  # the queue above the model, not beside it
    page.screenshot("6-review-800px")
    assert page.errors == []
