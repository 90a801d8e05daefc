"""A researcher logs in with a real browser and sees the study list."""

import pytest

from studies.demo_accounts import demo_accounts_create
from tests.browser.axe import serious_violations


@pytest.mark.django_db(transaction=True)
def test_demo_researcher_logs_in_and_sees_the_studies(page, login, demo_study):
    demo_accounts_create()
    login("researcher", "demo-researcher")
    assert page.locator("h1").inner_text() == "Studies"
    assert page.locator("[data-study=ofai-tube] h2").inner_text().startswith("OFAI tube task")


@pytest.mark.django_db(transaction=True)
def test_wrong_password_is_refused(page, demo_study):
    demo_accounts_create()
    page.goto("/accounts/login/")
    page.fill("#id_username", "researcher")
    page.fill("#id_password", "wrong")
    page.click("button[type=submit]")
    assert "correct username and password" in page.locator(".error-box").inner_text()


@pytest.mark.django_db(transaction=True)
def test_the_login_page_has_no_serious_accessibility_violation(page):
    page.goto("/accounts/login/")
    assert serious_violations(page) == []
