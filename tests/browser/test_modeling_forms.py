"""A researcher reads "Which form should a robot use?" on the demo's report, desktop and phone."""

import pytest

from tests.browser.axe import violations


@pytest.mark.django_db(transaction=True)
@pytest.mark.parametrize("viewport", [(1366, 768), (390, 844)], ids=["desktop", "phone"])
def test_the_form_models_section_reads_on_desktop_and_phone(page, login, seeded_demo, viewport):
    from modeling.models import ModelRun

    run = ModelRun.objects.filter(study=seeded_demo, status=ModelRun.Status.FINISHED).first()
    page.set_viewport_size({"width": viewport[0], "height": viewport[1]})
    login("researcher", "demo-researcher")
    page.goto(f"/modeling/{seeded_demo.slug}/runs/{run.pk}/")
    section = page.locator("#forms")
    section.scroll_into_view_if_needed()
    assert section.locator("h2").inner_text() == "Which form should a robot use?"
    assert section.locator("#forms-table tbody tr").count() == 4
    assert "Here the status-informed models" in page.inner_text("#forms-verdict")
    assert section.locator("table.form-confusion").count() == 4
    assert "CogSci 2023" in page.inner_text("#forms-literature")
    tree = page.locator("figure[data-figure=form-tree] img")
    tree.scroll_into_view_if_needed()
    page.wait_for_function(
        "() => { const i = document.querySelector('figure[data-figure=form-tree] img');"
        " return i && i.complete && i.naturalWidth > 0; }"
    )
    page.click("#forms summary")
    assert "class:" in page.inner_text("#forms-rules")
    # The section fits its card: wide tables scroll inside their own box, not the page.
    assert page.evaluate(
        "() => { const s = document.querySelector('#forms'); return s.scrollWidth <= s.clientWidth; }"
    )
    assert violations(page, "#forms") == []
