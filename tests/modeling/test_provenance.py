"""Each model run records the library versions and the commit it was computed with."""

import importlib.metadata

import pytest
from django.urls import reverse

from modeling import provenance
from modeling.services.runs import model_run_create


@pytest.fixture
def commit(settings):
    """Name the commit through the setting, as a deployment without git does."""
    settings.GIVENNESS_COMMIT = "0123456789abcdef0123456789abcdef01234567"
    provenance.project_commit.cache_clear()
    yield settings.GIVENNESS_COMMIT
    provenance.project_commit.cache_clear()


@pytest.mark.django_db
def test_a_run_records_what_it_was_computed_with_and_the_report_shows_it(
    client, imported_study, researcher, commit
):
    run = model_run_create(study=imported_study, user=researcher, bootstrap=50)
    assert run.computed_with == {
        "numpy": importlib.metadata.version("numpy"),
        "pandas": importlib.metadata.version("pandas"),
        "scipy": importlib.metadata.version("scipy"),
        "statsmodels": importlib.metadata.version("statsmodels"),
        "givenness": commit,
    }
    client.force_login(researcher)
    page = client.get(
        reverse("modeling:report", args=[imported_study.slug, run.pk])
    ).content.decode()
    assert f"statsmodels {run.computed_with['statsmodels']}" in page
    assert f'<code title="{commit}">0123456789ab</code>' in page


def test_the_commit_is_read_from_git_when_not_set(settings):
    settings.GIVENNESS_COMMIT = ""
    provenance.project_commit.cache_clear()
    try:
        found = provenance.project_commit()
    finally:
        provenance.project_commit.cache_clear()
    assert len(found) == 40 and int(found, 16) >= 0


@pytest.mark.django_db
def test_an_older_run_says_it_was_not_recorded(client, finished_run, researcher):
    type(finished_run).objects.filter(pk=finished_run.pk).update(computed_with={})
    client.force_login(researcher)
    url = reverse("modeling:report", args=[finished_run.study.slug, finished_run.pk])
    assert "not recorded (the run is older than that record)" in client.get(url).content.decode()
