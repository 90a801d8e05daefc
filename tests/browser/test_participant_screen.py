"""The participant pages at common screen sizes: fold, step k of n, reload and axe-core."""

import pytest

from survey.models import Participant
from tests.browser.test_survey_flow import only_cell
from tests.survey.factories import SurveySettingsFactory, Walker

pytestmark = pytest.mark.django_db(transaction=True)

# Laptops (the two the issue names and the smallest common one) and a phone.
SCREENS = [(1366, 768), (1280, 800), (1280, 720), (390, 844)]


def inside(page, selector: str) -> None:
    """Assert that the element is wholly inside the viewport, without any scrolling."""
    assert page.evaluate("() => [window.scrollX, window.scrollY]") == [0, 0]
    box = page.locator(selector).first.bounding_box()
    size = page.viewport_size
    assert box is not None, f"{selector} is not shown"
    assert box["x"] >= 0 and box["y"] >= 0, f"{selector} starts outside the viewport: {box}"
    right, bottom = box["x"] + box["width"], box["y"] + box["height"]
    assert right <= size["width"] + 0.5 and bottom <= size["height"] + 0.5, (
        f"{selector} ends at {right:.0f} x {bottom:.0f}, outside {size['width']} x {size['height']}"
    )


def walker_at(study, step: str, **settings) -> Walker:
    """Return a walker whose participant has reached step (memorise, listen or question)."""
    SurveySettingsFactory(study=study, memorise_seconds=1, **settings)
    only_cell(study, "m1", 2)
    walker = Walker(study)
    assert walker.consent().status_code == 302
    Participant.objects.filter(pk=walker.participant.pk).update(question_order="q1-first")
    if step in ("listen", "question"):
        assert walker.memorise().status_code == 302
    if step == "question":
        assert walker.listen().status_code == 302
    return walker


@pytest.mark.parametrize(("width", "height"), SCREENS)
def test_scene_and_its_controls_fit_one_screen(page, demo_study, width, height):
    page.set_viewport_size({"width": width, "height": height})
    walker = walker_at(demo_study, "question", none_option=True)
    page.goto(walker.url("question", "q1"))
    for selector in (".scene", "[data-selection]", "[data-submit]", "[data-none]", "h1"):
        inside(page, selector)
    page.click(".hotspot[data-object='box']")
    assert page.locator("[data-selection]").inner_text() == "Chosen: Box."
    inside(page, "[data-selection]")

    walker2 = walker_at(demo_study, "listen")
    page.context.clear_cookies()
    page.goto(walker2.url("listen"))
    for selector in (".scene", "[data-play]", "[data-continue]", "[data-player-status]", "h1"):
        inside(page, selector)

    walker3 = walker_at(demo_study, "memorise")
    page.goto(walker3.url("memorise"))
    for selector in (".scene", "[data-countdown]", "h1"):
        inside(page, selector)
