"""A researcher starts a model run from the study's modeling page and reads the report."""

import pytest

from modeling.engine.io import read_linguistic, read_responses, write_engine_csvs
from modeling.engine.simulate import simulate_study
from modeling.models import ModelRun


@pytest.mark.django_db(transaction=True)
def test_researcher_starts_a_run_and_sees_table_and_figure(page, login, tmp_path):
    from modeling.imports import engine_data_import
    from tests.factories import ResearcherFactory

    simulated = simulate_study(n_annotators=1, annotator_noise=0.0, seed=5)
    linguistic, responses = write_engine_csvs(simulated.linguistic, simulated.responses, tmp_path)
    engine_data_import(
        slug="sim",
        linguistic=read_linguistic(linguistic),
        responses=read_responses(responses),
        create=True,
    )
    researcher = ResearcherFactory()
    login(researcher.username)
    page.goto("/")
    page.click("text=Model runs and reports")
    page.fill("#id_bootstrap", "100")
    page.click("button:has-text('Train and evaluate')")
    page.wait_for_selector("#accuracy-table")
    assert ModelRun.objects.count() == 1
    # The five models of the paper's protocol and the maximum-likelihood CSF.
    assert page.locator("#accuracy-table tbody tr").count() == 6
    assert "U-model" in page.inner_text("#accuracy-table")
    figure = page.locator("figure[data-figure=accuracy] img")
    figure.scroll_into_view_if_needed()
    page.wait_for_function(
        "() => { const i = document.querySelector('figure[data-figure=accuracy] img');"
        " return i && i.complete && i.naturalWidth > 0; }"
    )
    # The prediction filters hide rows without reloading.
    total = page.locator("#predictions-table tbody tr:visible").count()
    page.select_option("select[name=monologue]", "m1")
    assert page.locator("#predictions-table tbody tr:visible").count() == total // 4
    assert "of 128 predictions" in page.inner_text("[data-count]")
