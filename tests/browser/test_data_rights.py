"""Participants' data rights in Chromium: a withdrawal through the link, an erasure by a researcher."""

import json
import re
from pathlib import Path

import pytest

from survey.models import Answer, DataAudit, Participant
from tests.browser.axe import serious_violations
from tests.browser.contexts import browser_context

pytestmark = pytest.mark.django_db(transaction=True)

PID = "60a1b2c3d4e5f60718293a4b"


def fits(page, width: int) -> None:
    """Assert that the page needs no sideways scrolling at width."""
    assert page.evaluate("() => document.documentElement.scrollWidth") <= width


@pytest.mark.parametrize(("width", "height"), [(1366, 768), (390, 844)], ids=["laptop", "phone"])
def test_a_participant_withdraws_through_the_link_on_the_finish_page(
    browser, live_server, demo_study, width, height
):
    from tests.survey.factories import Walker

    walker = Walker(demo_study)
    walker.complete()
    pk = walker.participant.pk
    with browser_context(
        browser,
        timeout_ms=10_000,
        base_url=live_server.url,
        viewport={"width": width, "height": height},
        bypass_csp=True,
    ) as context:
        page = context.new_page()
        page.goto(walker.url("finish"))
        link = page.locator("[data-withdrawal-link]")
        assert link.is_visible()
        assert serious_violations(page) == []
        fits(page, width)  # the link is shown in full, and wraps
        link.click()
        page.wait_for_url(re.compile(r"/withdraw/"))
        assert page.locator("h1").inner_text() == "Withdraw from this study"
        assert serious_violations(page) == []
        fits(page, width)
        assert Participant.objects.filter(pk=pk).exists()  # opening the link erased nothing
        page.get_by_role("button", name="Withdraw and delete my data").click()
        page.wait_for_selector("[data-withdrawn]")
        assert "has been deleted" in page.locator("[data-withdrawn]").inner_text()
        assert serious_violations(page) == []
        fits(page, width)
        # Back on the study link, the browser is a newcomer: nothing leads to the erased data.
        page.goto(f"/s/{demo_study.slug}/")
        assert page.get_by_role("button", name="I agree").is_visible()
    assert not Participant.objects.filter(pk=pk).exists()
    assert not Answer.objects.filter(participant_id=pk).exists()
    assert DataAudit.objects.get().action == DataAudit.Action.WITHDRAWAL


def test_a_researcher_exports_then_erases_a_participant_by_prolific_id(page, login, demo_study):
    from tests.factories import ResearcherFactory
    from tests.survey.factories import Walker, prolific_codes

    ResearcherFactory(username="rita")
    prolific_codes(demo_study)
    walker = Walker(demo_study)
    walker.complete(f"?PROLIFIC_PID={PID}&STUDY_ID=s1&SESSION_ID=x1")
    Walker(demo_study).complete("?PROLIFIC_PID=someone-else")

    login("rita")
    page.goto(f"/survey/{demo_study.slug}/")
    page.get_by_role("link", name="Data rights").click()
    page.wait_for_url(re.compile(r"/data-rights/$"))
    assert serious_violations(page) == []
    fits(page, 1280)

    page.get_by_label("Prolific or MTurk id").fill("not-a-participant")
    page.get_by_role("button", name="Erase their data…").click()
    problem = page.locator(".field-problems")
    assert problem.inner_text() == "No participant of this study has this platform id."
    assert serious_violations(page) == []

    page.get_by_label("Prolific or MTurk id").fill(PID)
    with page.expect_download() as download:
        page.get_by_role("button", name="Download their data (JSON)").click()
    document = json.loads(Path(download.value.path()).read_text(encoding="utf-8"))
    assert document["participations"][0]["platform_ids"]["worker_id"] == PID

    page.get_by_label("Prolific or MTurk id").fill(PID)
    page.get_by_role("button", name="Erase their data…").click()
    page.wait_for_url(re.compile(r"/data-rights/erase/$"))
    assert "1 participation in this study" in page.locator("main").inner_text()
    assert "completed" in page.locator("[data-erase-list]").inner_text()
    assert serious_violations(page) == []
    assert Participant.objects.filter(worker_id=PID).exists()  # not before the confirmation
    page.get_by_role("button", name="Erase their data", exact=True).click()
    page.wait_for_url(re.compile(r"/data-rights/$"))
    assert "Erased: 1 participation(s)" in page.locator(".messages").inner_text()
    actions = page.locator("[data-audit-action]")
    assert actions.first.get_attribute("data-audit-action") == "erasure"
    assert "rita" in actions.first.inner_text()
    assert PID not in page.content()
    assert not Participant.objects.filter(worker_id=PID).exists()
    assert Participant.objects.filter(worker_id="someone-else").exists()

    page.get_by_role("link", name="The whole audit log").click()
    page.wait_for_url(re.compile(r"/audit/$"))
    assert [a.get_attribute("data-audit-action") for a in actions.all()] == [
        "erasure",
        "participant-export",
    ]
    assert serious_violations(page) == []
    fits(page, 1280)
    # On a phone too, no page of it needs sideways scrolling.
    page.set_viewport_size({"width": 390, "height": 844})
    for path in ("audit/", "data-rights/"):
        page.goto(f"/survey/{demo_study.slug}/{path}")
        fits(page, 390)
