"""The Prolific flow in Chromium against the fake Prolific server: from a draft to every cell full."""

import pytest

from survey.models import Cell
from tests.browser.axe import serious_violations
from tests.browser.test_background_run import worker  # noqa: F401  (the fixture)
from tests.factories import ResearcherFactory
from tests.survey.prolific_world import study_with_cells, take_part

pytestmark = pytest.mark.django_db(transaction=True)


def work(page, button: str) -> None:
    """Click a work button, then reload until the worker has finished it."""
    page.click(f"button:has-text('{button}')")
    for _ in range(100):
        status = page.inner_text("[data-task-status]")
        if "Finished" in status or "Failed" in status:
            break
        page.wait_for_timeout(200)
        page.reload()
    assert "Finished" in page.inner_text("[data-task-status]"), page.inner_text("main")


def fits(page, width: int, height: int) -> None:
    """Assert the page has no sideways scrolling and no serious axe violation at width x height."""
    page.set_viewport_size({"width": width, "height": height})
    overflow = page.evaluate(
        "document.documentElement.scrollWidth - document.documentElement.clientWidth"
    )
    wide = page.evaluate(
        "[...document.querySelectorAll('main *')].filter(e => !e.closest('.table-scroll') && e.getBoundingClientRect().right >"
        " document.documentElement.clientWidth + 1).slice(0, 5).map(e => e.outerHTML.slice(0, 80))"
    )
    assert overflow <= 0, f"{overflow}px wider than {width}: {wide}"
    assert serious_violations(page) == []


def test_the_prolific_flow_from_draft_to_every_cell_full(
    page,
    login,
    fake_prolific,
    worker,  # noqa: F811 (the imported fixture)
):
    study = study_with_cells(cells=2, target=3, slug="prolific-flow")
    login(ResearcherFactory().username)

    page.goto(f"/survey/{study.slug}/settings/")
    page.fill("#id_prolific-token", fake_prolific.token)
    page.click("button:has-text('Store the token')")
    assert "A token is set" in page.inner_text("[data-token-state]")
    assert fake_prolific.token not in page.content()
    assert serious_violations(page) == []

    page.goto(f"/survey/{study.slug}/")
    page.click("a:has-text('Prolific')")
    page.fill("#id_name", "Which object is meant?")
    page.fill("#id_description", "Look at a scene, listen to a recording, click what is meant.")
    page.fill("#id_reward", "1.50")
    page.fill("#id_bonus", "0.20")
    page.click("button:has-text('Save the recruitment settings')")
    assert "Recruitment settings saved." in page.inner_text(".messages")

    work(page, "Create the draft study (6 places)")
    assert page.inner_text("[data-prolific-status]") == "UNPUBLISHED"
    assert page.inner_text("[data-prolific-places]") == "0 taken of 6"
    fits(page, 1366, 768)

    work(page, "Publish the study")
    assert page.inner_text("[data-prolific-status]") == "ACTIVE"

    # Six participants take the six places: four valid, one excluded, one whose reservation
    # lapsed while they were still listening.
    first, last = Cell.objects.filter(study=study, active=True).order_by("pk")
    for cell in (first, first, last, last):
        take_part(fake_prolific, study, "valid", cell=cell)
    take_part(fake_prolific, study, "excluded", cell=first)
    take_part(fake_prolific, study, "expired", cell=last)

    work(page, "Review submissions and fill the cells")
    assert page.inner_text("[data-prolific-places]") == "6 taken of 8"
    assert "The cells still lack 2 valid completes" in page.inner_text("[data-shortfall]")
    log = page.inner_text("[data-actions]")
    assert "5 submissions approved (1 of them excluded or with a technical problem, as set)." in log
    assert "2 places added (now 8)" in log
    assert "Bonuses paid to 4 participants (0.20 each)." in log

    take_part(fake_prolific, study, "valid", cell=first)
    take_part(fake_prolific, study, "valid", cell=last)
    work(page, "Review submissions and fill the cells")

    assert "Every cell has reached its target" in page.inner_text("[data-shortfall]")
    assert page.inner_text("[data-status='APPROVED'] td.num") == "7"
    assert set(fake_prolific.approvals.values()) == {1}
    assert len(fake_prolific.paid_bonuses()) == 6
    fits(page, 1366, 768)
    fits(page, 390, 844)
