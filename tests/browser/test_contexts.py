"""A test's browser context is closed only once the server has stored what its pages sent."""

import pytest

from survey.models import Event
from tests.browser.contexts import browser_context
from tests.browser.test_touch_targets import question_url

pytestmark = pytest.mark.django_db(transaction=True)


def test_leaving_a_context_waits_until_a_click_just_given_is_stored(
    browser, live_server, demo_study
):
    url = question_url(demo_study)
    with browser_context(
        browser, timeout_ms=10_000, base_url=live_server.url, bypass_csp=True
    ) as context:
        page = context.new_page()
        page.goto(url)
        first = demo_study.scene_objects.order_by("order").first()
        # Nothing here waits for the click's request: leaving the context must.
        page.locator(f".hotspot[data-object='{first.slug}']").dispatch_event("click")
    assert list(Event.objects.values_list("kind", "object_slug")) == [("select", first.slug)]
