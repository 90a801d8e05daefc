"""A study's owner adds a collaborator on its people page; a third researcher never sees it."""

from contextlib import ExitStack

import pytest

from tests.browser.axe import serious_violations
from tests.browser.contexts import browser_context


@pytest.fixture
def browser_page(browser, live_server):
    """Return a function opening one more fresh context (its own cookies) on the live server."""
    with ExitStack() as stack:

        def open_page():
            context = stack.enter_context(
                browser_context(
                    browser,
                    timeout_ms=10_000,
                    base_url=live_server.url,
                    viewport={"width": 1280, "height": 900},
                    bypass_csp=True,
                )
            )
            return context.new_page()

        yield open_page


def sign_in(page, username: str):
    page.goto("/accounts/login/")
    page.fill("#id_username", username)
    page.fill("#id_password", "pw-for-tests")
    page.click("button[type=submit]")
    page.wait_for_url(lambda url: "/accounts/login/" not in url)


@pytest.mark.django_db(transaction=True)
def test_the_owner_adds_a_collaborator_who_then_sees_the_study_and_a_third_does_not(
    page, browser_page
):
    from studies.study_services import study_create
    from tests.factories import ResearcherFactory

    owner = ResearcherFactory(username="olga")
    ResearcherFactory(username="carl")
    ResearcherFactory(username="tess")
    study_create(slug="olgas-study", title="Olga's study", owner=owner)

    sign_in(page, "olga")
    page.goto("/studies/olgas-study/")
    page.get_by_role("link", name="People").click()
    page.wait_for_url("**/studies/olgas-study/people/")
    assert serious_violations(page) == []
    page.get_by_label("Username").fill("nobody")
    page.get_by_role("button", name="Add", exact=True).click()
    assert "There is no account named “nobody”." in page.locator(".people-problems").inner_text()
    page.get_by_label("Username").fill("carl")
    page.get_by_label("Role", exact=True).select_option("researcher")
    page.get_by_role("button", name="Add", exact=True).click()
    page.wait_for_selector("tr[data-member=carl][data-role=researcher]")
    assert "carl added as collaborator." in page.content()
    assert serious_violations(page) == []

    collaborator = browser_page()
    sign_in(collaborator, "carl")
    assert collaborator.locator("[data-study=olgas-study]").count() == 1
    collaborator.locator("[data-study=olgas-study] h2 a").click()
    collaborator.wait_for_url("**/studies/olgas-study/")
    assert collaborator.locator("h1").inner_text() == "Olga's study"

    third = browser_page()
    sign_in(third, "tess")
    assert third.locator("[data-study=olgas-study]").count() == 0
    response = third.goto("/studies/olgas-study/")
    assert response.status == 404
