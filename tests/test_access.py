"""Every researcher-only page refuses anonymous users and annotators, across the apps."""

import pytest
from django.urls import reverse

from modeling.models import ModelRun
from tests.factories import AnnotatorFactory, ResearcherFactory, UserFactory

pytestmark = pytest.mark.django_db


def researcher_pages(study) -> list[str]:
    """Return the URL of every page and download that only researchers may open."""
    run = ModelRun.objects.filter(study=study).first()
    slug = study.slug
    urls = [
        reverse("admin:studies_study_change", args=[study.pk]),
        reverse("annotator:agreement", args=[slug]),
        reverse("annotator:manage", args=[slug]),
        reverse("annotator:export-annotations", args=[slug]),
        reverse("annotator:export-linguistic", args=[slug]),
        reverse("annotator:export-agreement", args=[slug]),
        reverse("survey:dashboard", args=[slug]),
        reverse("survey:test-run", args=[slug]),
        *(
            reverse("survey:export", args=[slug, kind])
            for kind in ("participants", "events", "responses")
        ),
        reverse("modeling:study", args=[slug]),
        reverse("modeling:compare", args=[slug]),
        reverse("modeling:report", args=[slug, run.pk]),
        reverse("modeling:download", args=[slug, run.pk]),
        reverse("modeling:evaluation", args=[slug, run.pk]),
        reverse("modeling:model", args=[slug, run.pk]),
        reverse("modeling:table", args=[slug, run.pk, "accuracy"]),
        reverse("modeling:figure", args=[slug, run.pk, "accuracy", "svg"]),
    ]
    return urls


def test_anonymous_users_are_sent_to_log_in(client, seeded_demo):
    for url in researcher_pages(seeded_demo):
        response = client.get(url)
        assert response.status_code == 302, url
        assert "login" in response["Location"], url


@pytest.mark.parametrize("make_user", [AnnotatorFactory, UserFactory], ids=["annotator", "no-role"])
def test_annotators_and_role_less_users_are_refused(client, seeded_demo, make_user):
    client.force_login(make_user())
    for url in researcher_pages(seeded_demo):
        response = client.get(url)
        assert response.status_code in (302, 403, 404), (url, response.status_code)
        if response.status_code == 302:
            assert "login" in response["Location"], url


def test_researchers_open_every_page(client, seeded_demo):
    client.force_login(ResearcherFactory())
    for url in researcher_pages(seeded_demo):
        response = client.get(url)
        assert response.status_code in (200, 302), (url, response.status_code)
        if response.status_code == 302:  # the test-run link starts a flagged participation
            assert "/s/" in response["Location"], url
