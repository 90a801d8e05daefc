"""The API reference page (/api/docs/) as a reader finds it: axe reports nothing there."""

import pytest

from tests.browser.axe import violations
from tests.factories import ResearcherFactory


@pytest.mark.django_db(transaction=True)
def test_api_docs_page_has_no_accessibility_violation_of_any_impact(page, login):
    login(ResearcherFactory().username)
    page.goto("/api/docs/")
    # Swagger UI draws the reference from the schema after the page has loaded.
    page.wait_for_selector(".swagger-ui .opblock")
    page.wait_for_load_state("networkidle")
    found = violations(page)
    assert found == [], "\n".join(found)
