"""The survey settings page: what the admin edited, as a normal page with its own validation."""

import pytest
from django.test import Client
from django.urls import reverse

from survey.models import Cell, SurveySettings
from tests.factories import AnnotatorFactory

pytestmark = pytest.mark.django_db

VALID = {
    "target_per_cell": "12",
    "reservation_minutes": "20",
    "exclusion_group": "",
    "memorise_seconds": "10",
    "replay_policy": "once",
    "audio_check": "on",
    "none_option": "",
    "counterbalance_order": "on",
    "prolific_completion_url": "https://app.prolific.com/submissions/complete",
    "prolific_code_valid": "CVALID",
    "prolific_code_excluded": "CEXCL",
    "prolific_code_technical": "CTECH",
    "mturk_mode": "live",
}


@pytest.fixture
def rclient(researcher) -> Client:
    client = Client()
    client.force_login(researcher)
    return client


def url(study) -> str:
    return reverse("survey:settings", args=[study.slug])


def test_only_researchers_open_the_settings(client, demo_study, rclient):
    assert client.get(url(demo_study)).status_code == 302
    client.force_login(AnnotatorFactory())
    assert client.get(url(demo_study)).status_code == 403
    html = rclient.get(url(demo_study)).content.decode()
    assert "Survey settings" in html and 'name="target_per_cell"' in html
    assert f'href="/studies/{demo_study.slug}/"' in html  # back to the study's page


def test_saving_stores_every_setting_and_rebuilds_the_cells(rclient, demo_study):
    response = rclient.post(url(demo_study), VALID, follow=True)
    assert "Survey settings saved" in response.content.decode()
    settings = SurveySettings.objects.get(study=demo_study)
    assert (settings.target_per_cell, settings.reservation_minutes) == (12, 20)
    assert (settings.memorise_seconds, settings.replay_policy) == (10, "once")
    assert settings.audio_check and settings.counterbalance_order and not settings.none_option
    assert settings.prolific_code_valid == "CVALID" and settings.mturk_mode == "live"
    # Counterbalanced: two question orders per monologue x prefix (4 monologues x 4 utterances).
    assert Cell.objects.filter(study=demo_study, active=True).count() == 4 * 4 * 2


def test_a_bare_host_is_read_as_https(rclient, demo_study):
    rclient.post(url(demo_study), {**VALID, "prolific_completion_url": "example.org/done"})
    assert SurveySettings.objects.get(study=demo_study).prolific_completion_url == (
        "https://example.org/done"
    )


@pytest.mark.parametrize(
    ("change", "field", "message"),
    [
        ({"target_per_cell": "0"}, None, "The target per cell must be at least 1."),
        ({"reservation_minutes": "0"}, None, "A reservation must last at least 1 minute."),
        (
            {"target_per_cell": "-3"},
            "target_per_cell",
            "Ensure this value is greater than or equal to 0.",
        ),
        (
            {"memorise_seconds": "601"},
            "memorise_seconds",
            "Show the scene for at most 600 seconds.",
        ),
        (
            {"replay_policy": "twice"},
            "replay_policy",
            "Select a valid choice. twice is not one of the available choices.",
        ),
        (
            {"prolific_completion_url": "http://example.org"},
            "prolific_completion_url",
            "The completion URL must start with https://.",
        ),
        ({"prolific_completion_url": "not a url"}, "prolific_completion_url", "Enter a valid URL."),
        (
            {"prolific_code_valid": "C 1"},
            "prolific_code_valid",
            "A Prolific code holds only letters, digits, '-' and '_'.",
        ),
        (
            {"prolific_code_valid": "C1&x=2"},
            "prolific_code_valid",
            "A Prolific code holds only letters, digits, '-' and '_'.",
        ),
        (
            {"prolific_code_excluded": "CVALID"},
            "prolific_code_excluded",
            "The same code as 'Prolific code: completed': Prolific could not tell these participants apart.",
        ),
        (
            {"prolific_code_valid": ""},
            "prolific_code_valid",
            "Set the completion code before the others.",
        ),
        (
            {"prolific_code_valid": "C" * 41},
            "prolific_code_valid",
            "Ensure this value has at most 40 characters (it has 41).",
        ),
        (
            {"mturk_mode": "prod"},
            "mturk_mode",
            "Select a valid choice. prod is not one of the available choices.",
        ),
    ],
)
def test_a_bad_setting_is_refused_with_its_message_and_nothing_is_written(
    rclient, demo_study, change, field, message
):
    response = rclient.post(url(demo_study), {**VALID, **change})
    assert response.status_code == 400
    form = response.context["form"]
    errors = form.non_field_errors() if field is None else form.errors[field]
    assert message in errors, form.errors
    assert not SurveySettings.objects.filter(study=demo_study).exists()
    assert not Cell.objects.filter(study=demo_study).exists()
