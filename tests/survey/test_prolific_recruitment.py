"""Recruitment on Prolific from the app, against the fake Prolific server on 127.0.0.1."""

import time
from decimal import Decimal

import pytest

from survey.models import Cell
from survey.prolific.client import ProlificClient
from survey.prolific.models import ProlificAction, ProlificLink, ProlificSubmission, ProlificTask
from survey.prolific.recruiting import study_create, submissions_review
from survey.prolific.setup import ProlificSetupError
from survey.prolific.tasks import prolific_task_execute, prolific_task_queue
from tests.survey.prolific_world import (
    fill_cells,
    linked,
    study_with_cells,
    take_part,
)

pytestmark = pytest.mark.django_db

URL = "https://survey.example.org/s/x/?PROLIFIC_PID={{%PROLIFIC_PID%}}"


@pytest.fixture(autouse=True)
def _short_backoff(monkeypatch):
    """Retry after milliseconds, not seconds: the tests that count the pauses record them."""
    monkeypatch.setattr("survey.prolific.client.BACKOFF", 0.001)


def client_of(fake, sleeps=None) -> ProlificClient:
    return ProlificClient(
        token=fake.token,
        backoff=0.5,
        sleep=(sleeps.append if sleeps is not None else lambda s: None),
    )


def run(study, kind: str) -> ProlificTask:
    """Queue kind and return the task (the suite's tasks run where they are queued)."""
    task = prolific_task_queue(study=study, kind=kind, user=None, study_url=URL)
    task.refresh_from_db()
    return task


def published(fake, **setup):
    study = study_with_cells(cells=2, target=3)
    linked(study, fake, **setup)
    assert run(study, "create").status == "finished"
    assert run(study, "publish").status == "finished"
    study.refresh_from_db()
    return study


def test_a_draft_gets_cells_times_target_places_and_the_three_codes(fake_prolific):
    study = study_with_cells(cells=2, target=3)
    linked(study, fake_prolific)

    task = run(study, "create")

    assert task.status == "finished", task.error
    link = ProlificLink.objects.get(study=study)
    draft = fake_prolific.studies[link.prolific_study_id]
    assert draft["status"] == "UNPUBLISHED"
    assert draft["total_available_places"] == 6 == link.total_places
    assert [c["code"] for c in draft["completion_codes"]] == ["C0VALID", "C0EXCL", "C0TECH"]
    assert draft["external_study_url"] == URL
    assert draft["prolific_id_option"] == "url_parameters"
    assert draft["reward"] == 150
    assert link.actions.filter(kind="create").get().detail.endswith("6 places (2 cells x 3).")


def test_a_draft_whose_answer_was_lost_is_found_again_not_made_twice(fake_prolific):
    study = study_with_cells(cells=1, target=2)
    link = linked(study, fake_prolific)
    fake_prolific.fail(502, path="/studies/", times=1)  # the answer to the create is lost
    # Prolific made it before its answer was lost: the same internal name is on Prolific.
    fake_prolific._study_create(
        {
            "name": "n",
            "description": "d",
            "external_study_url": URL,
            "prolific_id_option": "url_parameters",
            "completion_codes": [{"code": "C", "code_type": "COMPLETED", "actions": [{}]}],
            "total_available_places": 2,
            "estimated_completion_time": 10,
            "reward": 150,
            "internal_name": link.internal_name,
        }
    )

    study_create(link=link, client=client_of(fake_prolific), study_url=URL)

    assert len(fake_prolific.studies) == 1
    assert link.prolific_study_id in fake_prolific.studies
    assert "found on Prolific" in link.actions.get(kind="create").detail


def test_valid_completes_are_approved_once_excluded_and_technical_as_set(fake_prolific):
    study = published(fake_prolific, excluded_action="reject", technical_action="return")
    fill_cells(fake_prolific, study, 2)
    excluded, _ = take_part(fake_prolific, study, "excluded")
    technical, _ = take_part(fake_prolific, study, "technical")

    task = run(study, "review")
    again = run(study, "review")  # nothing new: nothing is sent again

    assert task.status == again.status == "finished", task.error
    sid = study.prolific_link.prolific_study_id
    approved = fake_prolific.of_study(sid, "APPROVED")
    assert len(approved) == 4
    assert set(fake_prolific.approvals.values()) == {1}
    rejected = fake_prolific.of_study(sid, "REJECTED")
    assert [s["participant_id"] for s in rejected] == [excluded.worker_id]
    returned = [s for s in fake_prolific.of_study(sid) if s["return_requested"]]
    assert [s["participant_id"] for s in returned] == [technical.worker_id]
    decisions = dict(ProlificSubmission.objects.values_list("participant_id", "decision"))
    assert decisions[excluded.worker_id] == "reject"
    assert decisions[technical.worker_id] == "return"
    assert ProlificAction.objects.filter(kind="approve").get().count == 4


def test_excluded_participants_are_approved_by_default_and_their_places_made_up(fake_prolific):
    study = published(fake_prolific)
    first, last = Cell.objects.filter(study=study, active=True).order_by("pk")
    fill_cells(fake_prolific, study, 2)
    take_part(fake_prolific, study, "valid", cell=last)
    # The sixth place went to a participant who failed the scene check in the first cell.
    take_part(fake_prolific, study, "excluded", cell=first)
    link = study.prolific_link

    run(study, "review")

    link.refresh_from_db()
    # 5 valid of 6 wanted, no open place: one place added.
    assert link.total_places == 7
    assert fake_prolific.studies[link.prolific_study_id]["total_available_places"] == 7
    assert len(fake_prolific.of_study(link.prolific_study_id, "APPROVED")) == 6
    assert link.actions.filter(kind="places").get().count == 1


def test_an_expired_reservation_gets_its_place_back_and_every_cell_reaches_its_target(
    fake_prolific,
):
    study = published(fake_prolific)
    link = study.prolific_link
    first = Cell.objects.filter(study=study, active=True).order_by("pk").first()
    take_part(fake_prolific, study, "expired", cell=first)
    fill_cells(fake_prolific, study, 2)
    take_part(fake_prolific, study, "valid", cell=Cell.objects.filter(study=study).last())

    run(study, "review")
    link.refresh_from_db()
    assert link.total_places == 7  # the lapsed reservation still holds its place on Prolific

    take_part(fake_prolific, study, "valid", cell=first)
    run(study, "review")

    from survey.prolific.selectors import cells_shortfall

    assert cells_shortfall(study=study) == (0, 2)
    assert len(fake_prolific.of_study(link.prolific_study_id, "APPROVED")) == 6
    assert link.actions.filter(kind="places").count() == 1


def test_bonuses_are_paid_once_per_valid_complete(fake_prolific):
    study = published(fake_prolific, bonus=Decimal("0.25"))
    valid = [p for p, _ in fill_cells(fake_prolific, study, 1)]
    take_part(fake_prolific, study, "excluded")
    fake_prolific.fail(503, path="/pay/", times=5)  # the payment fails every retry

    first = run(study, "review")
    assert first.status == "failed"
    assert "HTTP 503" in first.error
    assert fake_prolific.paid_bonuses() == {}
    second = run(study, "review")
    third = run(study, "review")

    assert second.status == third.status == "finished", second.error
    assert fake_prolific.paid_bonuses() == {p.worker_id: 25 for p in valid}
    assert len(fake_prolific.bonuses) == 1  # the batch set up before the failure, paid later


def test_a_submission_approved_meanwhile_on_prolific_is_not_approved_again(fake_prolific):
    study = published(fake_prolific)
    pairs = fill_cells(fake_prolific, study, 1)
    # The researcher approved one on Prolific after the app last read the submissions.
    link = study.prolific_link
    rows = list(fake_prolific.of_study(link.prolific_study_id))
    real_bulk = fake_prolific._bulk_approve

    def approve_first_by_hand(body):
        if not fake_prolific.approvals:
            fake_prolific._approve(fake_prolific.submissions[pairs[0][1]["id"]])
        return real_bulk(body)

    fake_prolific._bulk_approve = approve_first_by_hand

    submissions_review(link=link, client=client_of(fake_prolific))

    assert all(fake_prolific.submissions[s["id"]]["status"] == "APPROVED" for s in rows)
    assert set(fake_prolific.approvals.values()) == {1}


def test_rate_limits_are_waited_out_and_5xx_retried_with_backoff(fake_prolific):
    study = published(fake_prolific)
    fill_cells(fake_prolific, study, 1)
    fake_prolific.fail(429, retry_after="2", path="/submissions/", times=1)
    fake_prolific.fail(500, path="bulk-approve", times=2)
    sleeps: list[float] = []

    counts = submissions_review(link=study.prolific_link, client=client_of(fake_prolific, sleeps))

    assert counts["approved"] == 2
    assert sleeps == [2.0, 0.5, 1.0]


def test_calls_are_bounded_and_the_failure_said_in_plain_words(fake_prolific, settings):
    study = published(fake_prolific)
    fake_prolific.fail(429, retry_after="1", times=20)
    client = client_of(fake_prolific)
    settings.TASKS = {"default": {"BACKEND": "django_tasks.backends.dummy.DummyBackend"}}

    task = prolific_task_queue(study=study, kind="review", user=None, study_url=URL)
    task = prolific_task_execute(task_id=task.pk, client=client)

    assert client.calls == 5
    assert task.status == "failed"
    assert "asked the app to slow down 5 times in a row" in task.error
    assert study.prolific_link.actions.filter(kind="error").exists()


def test_a_refused_token_is_said_plainly(fake_prolific):
    study = study_with_cells()
    linked(study, fake_prolific)
    fake_prolific.token = "another"

    task = run(study, "create")

    assert task.status == "failed"
    assert task.error.startswith("Prolific refused the API token while listing your Prolific")
    assert not ProlificLink.objects.get(study=study).prolific_study_id


def test_submissions_are_read_across_pages(fake_prolific):
    study = published(fake_prolific)
    fake_prolific.page_size_max = 2
    fill_cells(fake_prolific, study, 3)

    counts = submissions_review(link=study.prolific_link, client=client_of(fake_prolific))

    assert counts["read"] == counts["approved"] == 6
    pages = [p for m, p in fake_prolific.calls if p.endswith("/submissions/")]
    assert len(pages) == 3


@pytest.mark.parametrize(
    ("kind", "message"),
    [
        ("publish", "Create the draft study on Prolific first."),
        ("review", "Create the draft study on Prolific first."),
    ],
)
def test_work_out_of_order_is_refused_and_nothing_queued(fake_prolific, kind, message):
    study = study_with_cells()
    linked(study, fake_prolific)
    with pytest.raises(ProlificSetupError) as raised:
        prolific_task_queue(study=study, kind=kind, user=None)
    assert raised.value.messages == [message]
    assert not ProlificTask.objects.exists()
    assert fake_prolific.calls == []


def _no_codes(study):
    from survey.models import SurveySettings

    SurveySettings.objects.filter(study=study).update(prolific_code_technical="")


def _entry_off(study):
    from survey.models import SurveySettings

    SurveySettings.objects.filter(study=study).update(prolific_completion_url="")


def _no_cells(study):
    Cell.objects.filter(study=study).update(active=False)


def _no_setup(study):
    ProlificLink.objects.filter(study=study).update(reward_minor=0)


@pytest.mark.parametrize(
    ("spoil", "message"),
    [
        (
            _no_codes,
            "Set the three Prolific completion codes (completed, excluded, technical problem).",
        ),
        (_entry_off, "The Prolific entry is off: set the Prolific completion URL."),
        (_no_cells, "The study has no condition cells yet: add its monologues."),
        (_no_setup, "Save the recruitment settings (title, description, reward) first."),
    ],
)
def test_a_draft_is_refused_until_the_study_is_ready_for_it(fake_prolific, spoil, message):
    study = study_with_cells()
    linked(study, fake_prolific)
    spoil(study)

    with pytest.raises(ProlificSetupError) as raised:
        prolific_task_queue(study=study, kind="create", user=None)

    assert raised.value.messages == [message]
    assert not ProlificTask.objects.exists() and fake_prolific.calls == []


def test_a_second_draft_or_a_second_publish_is_refused(fake_prolific):
    study = published(fake_prolific)
    for kind, message in (
        ("create", "This study already has its Prolific study."),
        ("publish", "The Prolific study is already published."),
    ):
        with pytest.raises(ProlificSetupError) as raised:
            prolific_task_queue(study=study, kind=kind, user=None)
        assert raised.value.messages == [message]
    assert len(fake_prolific.studies) == 1


def test_an_id_from_prolific_that_does_not_fit_is_refused_before_writing(fake_prolific):
    study = study_with_cells()
    linked(study, fake_prolific)
    fake_prolific._id = lambda: "f" * 65

    task = run(study, "create")

    assert task.status == "failed"
    assert task.error.startswith("Prolific answered a study id the app cannot store")
    assert ProlificLink.objects.get(study=study).prolific_study_id == ""


def test_a_withdrawn_participants_prolific_ids_are_forgotten_and_never_stored_again(
    fake_prolific,
):
    from survey.prolific.recruiting import prolific_participant_forget

    study = published(fake_prolific)
    (gone, submission), _ = fill_cells(fake_prolific, study, 1)
    run(study, "review")
    link = ProlificLink.objects.get(study=study)

    assert prolific_participant_forget(study=study, participant_id=gone.worker_id) == 1
    gone.delete()  # as the participant's own erasure does
    run(study, "review")

    stored = list(ProlificSubmission.objects.values_list("participant_id", "submission_id"))
    stored += list(ProlificAction.objects.values_list("detail", "kind"))
    assert not [row for row in stored if gone.worker_id in str(row) or submission["id"] in str(row)]
    assert link.submissions.count() == 2


def test_a_submission_the_app_cannot_match_to_a_finished_participation_is_left_to_review(
    fake_prolific, rclient
):
    from django.urls import reverse

    study = published(fake_prolific)
    link = ProlificLink.objects.get(study=study)
    stranger = fake_prolific.join(link.prolific_study_id, "5f" * 12)  # never came to the app
    fake_prolific.submit(stranger["id"], "WRONGCODE")
    _, submission = take_part(fake_prolific, study, "active")
    fake_prolific.submit(submission["id"], "C0VALID")  # claims a code the app never gave

    counts = submissions_review(link=link, client=client_of(fake_prolific))

    assert counts["left"] == 2 and "approved" not in counts
    assert len(fake_prolific.of_study(link.prolific_study_id, "AWAITING REVIEW")) == 2
    page = rclient.get(reverse("survey:prolific", args=[study.slug])).content.decode()
    assert "2 awaiting review are left for you on Prolific." in page


def test_prolifics_own_refusal_is_passed_on_in_its_words(fake_prolific):
    study = published(fake_prolific)
    client = client_of(fake_prolific)
    from survey.prolific.client import ProlificError

    with pytest.raises(ProlificError) as raised:
        client.study_transition(study.prolific_link.prolific_study_id, "PUBLISH")

    assert raised.value.status == 400
    assert str(raised.value) == (
        "Prolific refused the request while asking Prolific to publish the study: "
        "A study in status ACTIVE cannot publish."
    )


def test_work_left_running_by_a_lost_worker_is_failed_and_may_be_started_again(fake_prolific):
    from datetime import timedelta

    from django.utils import timezone

    from survey.prolific.tasks import prolific_tasks_stalled_fail

    study = published(fake_prolific)
    link = ProlificLink.objects.get(study=study)
    lost = ProlificTask.objects.create(
        link=link,
        kind="review",
        status="running",
        worker="gone:1",
        heartbeat_at=timezone.now() - timedelta(hours=1),
    )

    assert prolific_tasks_stalled_fail() == 1

    lost.refresh_from_db()
    assert lost.status == "failed"
    assert lost.error.startswith("The work on Prolific was left unfinished: its worker stopped")
    assert run(study, "review").status == "finished"


def test_prolifics_rate_limit_is_kept_to_by_waiting_as_it_says(fake_prolific):
    study = published(fake_prolific)
    fill_cells(fake_prolific, study, 3)
    fake_prolific.page_size_max = 1  # six pages to read, and more calls than the limit allows
    fake_prolific.rate_limit, fake_prolific.rate_window = 3, 0.5
    sleeps: list[float] = []

    def sleep(seconds: float) -> None:
        sleeps.append(seconds)
        time.sleep(seconds)

    client = ProlificClient(token=fake_prolific.token, sleep=sleep)

    counts = submissions_review(link=study.prolific_link, client=client)

    assert counts["approved"] == 6
    assert sleeps and all(0 < s <= 0.5 for s in sleeps)


def test_a_researchers_erasure_forgets_the_participants_prolific_submission_too(
    fake_prolific, researcher
):
    from survey.services.erasure import participants_erase

    study = published(fake_prolific)
    (gone, submission), _ = fill_cells(fake_prolific, study, 1)
    run(study, "review")

    participants_erase(study=study, platform_id=gone.worker_id, user=researcher)
    run(study, "review")

    stored = list(ProlificSubmission.objects.values_list("participant_id", "submission_id"))
    assert not [row for row in stored if gone.worker_id in str(row) or submission["id"] in str(row)]


def test_the_draft_carries_the_screen_out_code_when_the_study_has_one(fake_prolific):
    from survey.prolific.recruiting import _study_fields

    study = published(fake_prolific)
    settings = study.survey_settings
    link = ProlificLink.objects.get(study=study)
    assert "SCREENED_OUT" not in str(_study_fields(link, "https://x.test/s/", 10))
    settings.prolific_code_screened_out = "C0SCREEN"
    settings.save()
    link = ProlificLink.objects.get(study=study)
    codes = _study_fields(link, "https://x.test/s/", 10)["completion_codes"]
    assert {
        "code": "C0SCREEN",
        "code_type": "SCREENED_OUT",
        "actions": codes[0]["actions"],
    } in codes
