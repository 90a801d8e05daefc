"""A researcher uploads a large data set that a worker imports, and watches it to the result."""

import threading

import pytest

from modeling import import_jobs
from modeling.engine.io import write_engine_csvs
from modeling.engine.simulate import simulate_study
from studies.models import ImportJob, Study
from tests.browser.test_background_run import worker  # noqa: F401  (the fixture)

pytestmark = pytest.mark.django_db(transaction=True)


@pytest.fixture
def held_import(monkeypatch):
    """Hold the import's writing stage until the test releases it, so its progress is seen."""
    release = threading.Event()
    real = import_jobs.engine_data_import

    def held(**kwargs):
        assert release.wait(timeout=60)
        return real(**kwargs)

    monkeypatch.setattr(import_jobs, "engine_data_import", held)
    return release


def test_a_large_data_set_is_imported_in_the_background_with_its_progress(
    page,
    login,
    tmp_path,
    settings,
    held_import,
    worker,  # noqa: F811 (the imported fixture)
):
    from tests.factories import ResearcherFactory

    settings.BACKGROUND_IMPORT_BYTES = 1000
    simulated = simulate_study(n_annotators=1, annotator_noise=0.0, seed=5)
    linguistic, responses = write_engine_csvs(simulated.linguistic, simulated.responses, tmp_path)
    login(ResearcherFactory().username)
    page.goto("/studies/import/")
    page.click("a:has-text('new study from a data set')")
    page.fill("#id_slug", "uploaded")
    page.set_input_files("#id_linguistic", str(linguistic))
    page.set_input_files("#id_responses", str(responses))
    page.click("button:has-text('Import')")

    page.wait_for_selector("#background-progress")
    job = ImportJob.objects.get()
    assert page.url.endswith(job.get_absolute_url())
    page.evaluate("window.stillTheSamePage = true")
    page.wait_for_selector(
        "[data-progress-text]:has-text('checking and storing (1 of 2 steps done)')",
        timeout=30_000,
    )
    assert page.inner_text("[data-status-label]") == "Running"
    assert page.get_attribute("[data-progress-bar]", "value") == "1"
    assert page.evaluate("window.stillTheSamePage") is True
    held_import.set()

    page.wait_for_selector("#import-result", timeout=60_000)
    page.click("#import-result a")
    page.wait_for_selector("h1:has-text('Model runs of')")
    assert page.url.endswith("/modeling/uploaded/")
    job.refresh_from_db()
    assert job.status == "finished" and job.study == Study.objects.get(slug="uploaded")
