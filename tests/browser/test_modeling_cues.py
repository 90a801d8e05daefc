"""The report's cue section in Chromium: a newcomer opens the second demo study's run and reads it."""

import pytest

from modeling.models import ModelRun
from studies.models import Study
from tests.browser.axe import serious_violations

pytestmark = pytest.mark.django_db(transaction=True)


def test_the_demo_report_answers_does_adding_cues_help(page, login, seeded_demo):
    tea = Study.objects.get(slug="tea-kitchen")
    run = ModelRun.objects.get(study=tea, train_on="this")
    login("researcher", "demo-researcher")
    page.goto(f"/modeling/{tea.slug}/runs/{run.pk}/")
    section = page.locator("section#cues")
    section.scroll_into_view_if_needed()
    assert section.locator("h2").inner_text() == "Does adding cues help?"
    verdict = section.locator("#cues-verdict").inner_text()
    assert "with cues the ML-model" in verdict and "log-loss" in verdict
    # Accuracy and log-loss with and without cues, one row per model and its twin.
    rows = section.locator("#cues-table tbody tr")
    assert rows.count() == 4
    assert rows.first.locator("th").inner_text().startswith("U-model")
    assert section.locator("#cues-tests li").count() == 4
    assert "exact McNemar p" in section.locator("#cues-tests").inner_text()
    # The 27-row tables as heat maps: shaded cells, a row per (S_t-1, L_t, C_t).
    for table in ("#cue-table", "#cue-ml-table", "#cue-fsm-table"):
        assert section.locator(f"{table} tbody tr").count() == 27
    shaded = section.locator("#cue-fsm-table tbody tr").nth(1).locator("td").nth(1)
    assert "shade-10" in shaded.get_attribute("class")  # (I, N, gaze) -> A under fsm_mm
    colour = shaded.evaluate("cell => getComputedStyle(cell).backgroundColor")
    assert colour not in ("rgba(0, 0, 0, 0)", "transparent")
    # The heat-map figure loads.
    figure = section.locator("figure[data-figure=table-mm] img")
    figure.scroll_into_view_if_needed()
    page.wait_for_function(
        "() => { const i = document.querySelector('figure[data-figure=\"table-mm\"] img');"
        " return i && i.complete && i.naturalWidth > 0; }",
        timeout=60_000,
    )
    assert serious_violations(page) == []
    # The first demo study's run has no cues, and no cue section.
    plain = ModelRun.objects.get(study=seeded_demo)
    page.goto(f"/modeling/{seeded_demo.slug}/runs/{plain.pk}/")
    page.wait_for_selector("#accuracy-table")
    assert page.locator("section#cues").count() == 0
