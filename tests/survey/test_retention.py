"""Retention: platform ids replaced with random tokens once their study's limit has passed."""

import io
from datetime import timedelta

import pytest
from django.core.management import call_command
from django.urls import reverse
from django.utils import timezone

from modeling import worker as worker_module
from survey.models import DataAudit, Participant, SurveySettings
from survey.services.retention import TOKEN_PREFIX, platform_ids_pseudonymise
from tests.survey.factories import SurveySettingsFactory
from tests.survey.test_settings_page import VALID

pytestmark = pytest.mark.django_db


def joined(study, worker_id: str, days_ago: float, **fields) -> Participant:
    """Return a participant of study who entered days_ago with the platform ids given."""
    participant = Participant.objects.create(
        study=study,
        token=f"token-{worker_id}",
        platform=Participant.Platform.MTURK,
        worker_id=worker_id,
        assignment_id=f"assignment-{worker_id}",
        hit_id="HIT1",
        **fields,
    )
    Participant.objects.filter(pk=participant.pk).update(
        created_at=timezone.now() - timedelta(days=days_ago)
    )
    return participant


def test_the_command_pseudonymises_ids_older_than_the_limit_and_keeps_newer_ones(demo_study):
    SurveySettingsFactory(study=demo_study, pseudonymise_after_days=7)
    old = [joined(demo_study, f"OLD{i}", days_ago=8 + i) for i in range(3)]
    new = joined(demo_study, "NEW1", days_ago=6.9)
    out = io.StringIO()
    call_command("pseudonymise_platform_ids", stdout=out)
    assert "3 participation(s) pseudonymised" in out.getvalue()
    for participant in old:
        participant.refresh_from_db()
        assert participant.worker_id.startswith(TOKEN_PREFIX)
        assert participant.assignment_id.startswith(TOKEN_PREFIX)
        assert participant.worker_id != participant.assignment_id
        assert participant.hit_id == "HIT1"  # the HIT names the study, not the person
        assert participant.pseudonymised_at is not None
    assert len({p.worker_id for p in old}) == 3
    remaining = set(Participant.objects.values_list("worker_id", flat=True))
    assert not any(worker_id.startswith("OLD") for worker_id in remaining)
    new.refresh_from_db()
    assert (new.worker_id, new.assignment_id, new.pseudonymised_at) == (
        "NEW1",
        "assignment-NEW1",
        None,
    )
    audit = DataAudit.objects.get()
    assert audit.action == DataAudit.Action.PSEUDONYMISATION
    assert audit.actor == "the retention schedule"
    assert "3 participation(s)" in audit.detail and "OLD" not in audit.detail


def test_a_second_run_changes_nothing_and_a_study_without_a_limit_keeps_its_ids(demo_study):
    SurveySettingsFactory(study=demo_study, pseudonymise_after_days=1)
    first = joined(demo_study, "W1", days_ago=3)
    platform_ids_pseudonymise()
    first.refresh_from_db()
    token = first.worker_id
    assert platform_ids_pseudonymise() == []
    first.refresh_from_db()
    assert first.worker_id == token
    SurveySettings.objects.filter(study=demo_study).update(pseudonymise_after_days=None)
    kept = joined(demo_study, "W2", days_ago=400)
    assert platform_ids_pseudonymise() == []
    kept.refresh_from_db()
    assert kept.worker_id == "W2"
    assert DataAudit.objects.count() == 1


def test_simulated_participants_keep_their_labels(demo_study):
    SurveySettingsFactory(study=demo_study, pseudonymise_after_days=1)
    simulated = joined(demo_study, "sim-1", days_ago=5, is_simulated=True)
    platform_ids_pseudonymise()
    simulated.refresh_from_db()
    assert simulated.worker_id == "sim-1"


def test_the_worker_runs_the_retention_at_most_once_an_hour(monkeypatch):
    calls = []
    monkeypatch.setattr(worker_module, "platform_ids_pseudonymise", lambda: calls.append(1) or [])
    clock = iter([1000.0, 1000.0 + 60, 1000.0 + worker_module.RETENTION_SECONDS + 1])
    monkeypatch.setattr(worker_module.time, "monotonic", lambda: next(clock))
    worker = worker_module.Worker.__new__(worker_module.Worker)
    for _ in range(3):
        worker._retention_due()
    assert len(calls) == 2


def test_the_setting_is_saved_from_the_settings_page(rclient, demo_study):
    url = reverse("survey:settings", args=[demo_study.slug])
    response = rclient.post(url, {**VALID, "pseudonymise_after_days": "30"})
    assert response.status_code == 302
    assert SurveySettings.objects.get(study=demo_study).pseudonymise_after_days == 30
    rclient.post(url, {**VALID, "pseudonymise_after_days": ""})
    assert SurveySettings.objects.get(study=demo_study).pseudonymise_after_days is None


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("0", "Keep platform ids between 1 and 3650 days, or leave it empty."),
        ("3651", "Keep platform ids between 1 and 3650 days, or leave it empty."),
        ("-4", "Ensure this value is greater than or equal to 0."),
        ("soon", "Enter a whole number."),
    ],
)
def test_a_bad_retention_is_refused_and_nothing_is_written(rclient, demo_study, value, message):
    response = rclient.post(
        reverse("survey:settings", args=[demo_study.slug]),
        {**VALID, "pseudonymise_after_days": value},
    )
    assert response.status_code == 400
    assert message in response.context["form"].errors["pseudonymise_after_days"]
    assert not SurveySettings.objects.filter(study=demo_study).exists()


def test_the_database_refuses_a_retention_shorter_than_a_day(demo_study):
    from django.db import IntegrityError, transaction

    settings = SurveySettingsFactory(study=demo_study)
    with pytest.raises(IntegrityError), transaction.atomic():
        SurveySettings.objects.filter(pk=settings.pk).update(pseudonymise_after_days=0)
    settings.refresh_from_db()
    assert settings.pseudonymise_after_days is None
