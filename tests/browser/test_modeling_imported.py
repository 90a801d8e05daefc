"""A researcher runs a study imported from a fractional data set on its imported table."""

import pytest

from modeling.engine.io import read_linguistic, read_responses, write_engine_csvs
from modeling.engine.simulate import simulate_study
from modeling.models import ModelRun


@pytest.mark.django_db(transaction=True)
def test_the_run_form_starts_on_the_imported_table(page, login, tmp_path):
    from modeling.imports import engine_data_import
    from tests.factories import ResearcherFactory

    # Three noisy annotators: a mean such as 0/0.333/0.667, which gold cannot hold.
    simulated = simulate_study(n_annotators=3, annotator_noise=0.3, seed=5)
    linguistic, responses = write_engine_csvs(simulated.linguistic, simulated.responses, tmp_path)
    engine_data_import(
        slug="sim",
        linguistic=read_linguistic(linguistic),
        responses=read_responses(responses),
        create=True,
    )
    login(ResearcherFactory().username)
    page.goto("/")
    page.click("text=Model runs and reports")
    source = page.locator("#id_source")
    assert source.input_value() == "imported"
    assert "imported linguistic table" in source.inner_text()
    page.fill("#id_bootstrap", "50")
    page.click("button:has-text('Train and evaluate')")
    page.wait_for_selector("#accuracy-table")
    run = ModelRun.objects.get()
    assert run.source == "imported" and run.is_finished
    assert "imported" in page.inner_text("body")
