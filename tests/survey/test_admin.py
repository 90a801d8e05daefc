"""Survey settings in the admin: saving them rebuilds the condition cells."""

import pytest
from django.urls import reverse

from survey.models import Cell, SurveySettings

pytestmark = pytest.mark.django_db


def test_saving_settings_in_the_admin_rebuilds_the_cells(demo_study, client, researcher):
    researcher.is_superuser = True
    researcher.save()
    client.force_login(researcher)
    response = client.post(
        reverse("admin:survey_surveysettings_add"),
        {
            "study": demo_study.pk,
            "target_per_cell": 5,
            "reservation_minutes": 30,
            "memorise_seconds": 15,
            "replay_policy": "none",
            "counterbalance_order": "on",
            "prolific_completion_url": "https://app.prolific.com/submissions/complete",
            "mturk_mode": "sandbox",
        },
        follow=True,
    )
    assert response.status_code == 200
    assert "32 condition cells are active" in response.content.decode()
    assert SurveySettings.objects.get(study=demo_study).counterbalance_order
    assert Cell.objects.filter(study=demo_study, active=True).count() == 32


def test_admin_refuses_a_zero_target(demo_study, client, researcher):
    researcher.is_superuser = True
    researcher.save()
    client.force_login(researcher)
    response = client.post(
        reverse("admin:survey_surveysettings_add"),
        {
            "study": demo_study.pk,
            "target_per_cell": 0,
            "reservation_minutes": 30,
            "memorise_seconds": 15,
            "replay_policy": "none",
            "prolific_completion_url": "https://app.prolific.com/submissions/complete",
            "mturk_mode": "sandbox",
        },
    )
    assert response.status_code == 200
    assert (
        "survey_target_at_least_1" in response.content.decode()
        or "at least" in response.content.decode()
    )
    assert not SurveySettings.objects.exists()
