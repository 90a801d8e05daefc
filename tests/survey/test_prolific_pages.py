"""The Prolific token on the survey settings, the Prolific page, its set-up and its work."""

from decimal import Decimal

import pytest
from django.urls import reverse

from survey.prolific.models import ProlificAction, ProlificLink, ProlificTask
from survey.prolific.secrets import NO_KEY, token_decrypt
from tests.survey.prolific_world import fill_cells, linked, study_with_cells
from tests.worker import queue_worker

pytestmark = pytest.mark.django_db

SETUP = {
    "name": "Which object is meant?",
    "description": "Look at a scene and listen.",
    "estimated_minutes": "10",
    "reward": "1.50",
    "bonus": "0",
    "excluded_action": "approve",
    "technical_action": "return",
}


@pytest.fixture
def study():
    return study_with_cells(cells=2, target=3)


def settings_page(rclient, study) -> str:
    return rclient.get(reverse("survey:settings", args=[study.slug])).content.decode()


def post_token(rclient, study, **data):
    fields = {
        f"prolific-{name}" if name == "token" else name: value for name, value in data.items()
    }
    return rclient.post(reverse("survey:prolific-token", args=[study.slug]), fields, follow=True)


def test_a_pasted_token_is_stored_encrypted_and_never_shown_again(rclient, study):
    assert "No token is set" in settings_page(rclient, study)

    response = post_token(rclient, study, token="tok-EN_secret.123")

    assert "stored encrypted; it is not shown again" in response.content.decode()
    link = ProlificLink.objects.get(study=study)
    assert "tok-EN_secret.123" not in link.token_encrypted
    assert token_decrypt(link.token_encrypted) == "tok-EN_secret.123"
    page = settings_page(rclient, study)
    assert "A token is set" in page and "Replace the token" in page
    assert "tok-EN_secret" not in page
    prolific = rclient.get(reverse("survey:prolific", args=[study.slug])).content.decode()
    assert "tok-EN_secret" not in prolific
    assert ProlificAction.objects.get().detail == "Token set."


def test_a_token_is_replaced_and_removed(rclient, study):
    post_token(rclient, study, token="first")
    post_token(rclient, study, token="second")
    assert token_decrypt(ProlificLink.objects.get().token_encrypted) == "second"

    response = post_token(rclient, study, remove="1")

    assert "The Prolific token is removed" in response.content.decode()
    assert ProlificLink.objects.get().token_encrypted == ""
    assert "No token is set" in settings_page(rclient, study)
    assert list(ProlificAction.objects.values_list("detail", flat=True)) == [
        "Token removed.",
        "Token replaced.",
        "Token set.",
    ]


@pytest.mark.parametrize(
    ("token", "message"),
    [
        ("", "Paste the API token from Prolific"),
        ("two words", "That is not a Prolific API token"),
        ("x" * 201, "Paste the API token from Prolific (Settings, API tokens), at most 200"),
    ],
)
def test_a_bad_token_is_refused_with_its_reason_and_nothing_stored(rclient, study, token, message):
    response = post_token(rclient, study, token=token)

    assert message in response.content.decode()
    assert not ProlificLink.objects.filter(token_encrypted__gt="").exists()


def test_removing_a_token_that_is_not_there_says_so(rclient, study):
    response = post_token(rclient, study, remove="1")
    assert "This study has no Prolific token to remove." in response.content.decode()


def test_without_a_key_a_deployment_takes_no_token_and_says_why(rclient, study, settings):
    settings.PROLIFIC_TOKEN_KEY = ""
    settings.DEBUG = False

    response = post_token(rclient, study, token="abc")

    assert NO_KEY in response.content.decode()
    assert not ProlificLink.objects.exists()


def test_without_a_token_the_prolific_page_says_how_to_recruit_and_offers_no_work(rclient, study):
    page = rclient.get(reverse("survey:prolific", args=[study.slug])).content.decode()
    assert "No Prolific API token is set" in page
    assert "Create the draft study" not in page
    dashboard = rclient.get(reverse("survey:dashboard", args=[study.slug])).content.decode()
    assert reverse("survey:prolific", args=[study.slug]) in dashboard

    response = rclient.post(
        reverse("survey:prolific-work", args=[study.slug, "create"]), follow=True
    )

    assert "Paste a Prolific API token on the survey settings page first." in (
        response.content.decode()
    )
    assert not ProlificTask.objects.exists()


def test_the_recruitment_settings_are_saved(rclient, study):
    response = rclient.post(reverse("survey:prolific-setup", args=[study.slug]), SETUP)

    assert response.status_code == 302
    link = ProlificLink.objects.get(study=study)
    assert (link.reward_minor, link.bonus_minor, link.estimated_minutes) == (150, 0, 10)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        (
            "reward",
            "0.50",
            "Prolific pays at least 6.00 an hour: for 10 minutes the reward is at least 1.00.",
        ),
        ("reward", "0", "Ensure this value is greater than or equal to 0.01."),
        ("name", "", "This field is required."),
        ("name", "n" * 121, "Ensure this value has at most 120 characters (it has 121)."),
        ("description", "   ", "This field is required."),
        ("estimated_minutes", "0", "Ensure this value is greater than or equal to 1."),
        ("estimated_minutes", "601", "Ensure this value is less than or equal to 600."),
        ("bonus", "-1", "Ensure this value is greater than or equal to 0."),
        ("excluded_action", "pay-twice", "Select a valid choice."),
        ("technical_action", "", "This field is required."),
    ],
)
def test_bad_recruitment_settings_are_refused_with_the_reason(
    rclient, study, field, value, message
):
    response = rclient.post(
        reverse("survey:prolific-setup", args=[study.slug]), {**SETUP, field: value}
    )

    assert response.status_code == 400
    assert message in response.content.decode()
    assert not ProlificLink.objects.exists()


def test_create_is_queued_for_the_worker_which_makes_the_draft(
    rclient, study, fake_prolific, database_tasks
):
    linked(study, fake_prolific)

    response = rclient.post(
        reverse("survey:prolific-work", args=[study.slug, "create"]), follow=True
    )

    assert "Create the draft study: queued for the worker." in response.content.decode()
    task = ProlificTask.objects.get()
    assert task.status == "queued" and fake_prolific.calls == []
    assert task.study_url == (
        f"http://testserver/s/{study.slug}/"
        "?PROLIFIC_PID={{%PROLIFIC_PID%}}&STUDY_ID={{%STUDY_ID%}}&SESSION_ID={{%SESSION_ID%}}"
    )
    again = rclient.post(reverse("survey:prolific-work", args=[study.slug, "create"]), follow=True)
    assert "already working on Prolific" in again.content.decode()

    queue_worker().run()

    task.refresh_from_db()
    assert task.status == "finished", task.error
    page = rclient.get(reverse("survey:prolific", args=[study.slug])).content.decode()
    assert "UNPUBLISHED" in page and "0 taken of 6" in page
    assert "Publish the study" in page


def test_the_page_shows_submissions_by_status_and_the_log(rclient, study, fake_prolific):
    linked(study, fake_prolific, bonus=Decimal("0.10"))
    for kind in ("create", "publish"):
        rclient.post(reverse("survey:prolific-work", args=[study.slug, kind]))
    fill_cells(fake_prolific, study, 3)

    response = rclient.post(
        reverse("survey:prolific-work", args=[study.slug, "review"]), follow=True
    )

    page = response.content.decode()
    assert "Review submissions and fill the cells: done." in page
    assert 'data-status="APPROVED"><td>APPROVED</td><td class="num">6</td>' in page
    assert "6 submissions approved." in page
    assert "Bonuses paid to 6 participants (0.10 each)." in page
    assert "Every cell has reached its target" in page
    dashboard = rclient.get(reverse("survey:dashboard", args=[study.slug])).content.decode()
    assert "AWAITING REVIEW, 6 taken of 6 places" in " ".join(dashboard.split())


def test_the_worker_reviews_again_on_its_own_while_the_study_recruits(
    rclient, study, fake_prolific, database_tasks, settings
):
    from django_tasks_db.models import DBTaskResult

    settings.PROLIFIC_REVIEW_MINUTES = 7
    linked(study, fake_prolific)
    for kind in ("create", "publish"):
        rclient.post(reverse("survey:prolific-work", args=[study.slug, kind]))
        queue_worker().run()
    scheduled = ProlificTask.objects.get(scheduled_for__isnull=False)
    assert scheduled.status == "queued" and scheduled.kind == "review"
    result = DBTaskResult.objects.get(id=scheduled.task_id)
    assert abs((result.run_after - scheduled.scheduled_for).total_seconds()) < 1
    page = rclient.get(reverse("survey:prolific", args=[study.slug])).content.decode()
    assert "The worker reviews the submissions again at" in page
    fill_cells(fake_prolific, study, 3)

    # Asked for now, the scheduled review is the one done: no second review is queued.
    rclient.post(reverse("survey:prolific-work", args=[study.slug, "review"]))
    queue_worker().run()

    scheduled.refresh_from_db()
    assert scheduled.status == "finished" and scheduled.scheduled_for is None
    link = ProlificLink.objects.get(study=study)
    assert len(fake_prolific.of_study(link.prolific_study_id, "APPROVED")) == 6
    # Every cell is full and nobody is still in the study: the worker stops reviewing.
    assert not ProlificTask.objects.filter(status="queued").exists()
