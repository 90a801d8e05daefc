"""Balance of the condition assignment when many participants consent in the same instant."""

import threading
from collections import Counter

import pytest
from django.db import connection, connections

from survey.entry import Entry
from survey.errors import StepError
from survey.models import Answer, Participant, ScreenTrial, State, SurveySettings
from survey.services.answers import answer_record
from survey.services.cells import cells_sync, survey_settings_update
from survey.services.participants import (
    participant_join,
    participant_listened,
    participant_memorised,
)
from survey.services.screening import participant_calibrated, screen_answer
from tests.survey.factories import backdate, prolific_codes

THREADS = 40
PER_THREAD = 5

pytestmark = [
    pytest.mark.postgres,
    pytest.mark.skipif(
        connection.vendor != "postgresql",
        reason="Row locks (SELECT ... FOR UPDATE) are only meaningful on PostgreSQL; SQLite "
        "serialises every writer. Run with DATABASE_URL=postgres://... to exercise this.",
    ),
]


@pytest.mark.django_db(transaction=True)
def test_two_hundred_simultaneous_consents_stay_balanced(demo_study):
    cells_sync(study=demo_study)
    prolific_codes(demo_study)
    barrier = threading.Barrier(THREADS)
    errors: list[BaseException] = []

    def arrive(thread: int) -> None:
        try:
            barrier.wait()
            for i in range(PER_THREAD):
                participant_join(
                    study=demo_study,
                    entry=Entry(platform="prolific", worker_id=f"w{thread}-{i}"),
                    token=f"token-{thread}-{i}",
                )
        except BaseException as error:
            errors.append(error)
        finally:
            connections.close_all()

    threads = [threading.Thread(target=arrive, args=(t,)) for t in range(THREADS)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert errors == []
    participants = list(Participant.objects.filter(study=demo_study))
    assert len(participants) == THREADS * PER_THREAD
    assert len({p.worker_id for p in participants}) == THREADS * PER_THREAD
    counts = Counter(p.cell_id for p in participants)
    assert len(counts) == 16
    # 200 over 16 cells: every cell gets 12 or 13, never one more than another.
    assert max(counts.values()) - min(counts.values()) <= 1, counts


@pytest.mark.django_db(transaction=True)
def test_the_same_worker_twice_at_once_gets_one_participation(demo_study):
    cells_sync(study=demo_study)
    barrier = threading.Barrier(8)
    results: list[int] = []
    errors: list[BaseException] = []

    def arrive(i: int) -> None:
        try:
            barrier.wait()
            participant = participant_join(
                study=demo_study,
                entry=Entry(
                    platform="mturk", worker_id="SAMEWORKER", assignment_id="A", hit_id="H"
                ),
                token=f"tab-{i}",
            )
            results.append(participant.pk)
        except BaseException as error:
            errors.append(error)
        finally:
            connections.close_all()

    threads = [threading.Thread(target=arrive, args=(i,)) for i in range(8)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert errors == []
    assert Participant.objects.filter(worker_id="SAMEWORKER").count() == 1
    assert len(set(results)) == 1


def _at_questions(study) -> Participant:
    participant = participant_join(
        study=study, entry=Entry(platform="direct"), token=f"q-{threading.get_ident()}"
    )
    Participant.objects.filter(pk=participant.pk).update(question_order="q1-first")
    backdate(participant)
    participant_memorised(participant=participant)
    backdate(participant)
    participant_listened(participant=participant)
    return participant


def _post_at_once(participant_pk: int, questions: list[str]) -> tuple[list[str], list[str]]:
    """Answer questions from as many connections at the same instant; return stored, refused."""
    barrier = threading.Barrier(len(questions))
    stored: list[str] = []
    refused: list[str] = []

    def answer(question: str) -> None:
        try:
            # Each connection reads the participant before any answer is stored, as two
            # browser tabs or a double click would.
            participant = Participant.objects.select_related("study").get(pk=participant_pk)
            barrier.wait()
            answer_record(participant=participant, question=question, chosen=["tube-1"])
            stored.append(question)
        except StepError as error:
            refused.append(error.message)
        finally:
            connections.close_all()

    threads = [threading.Thread(target=answer, args=(q,)) for q in questions]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    return stored, refused


@pytest.mark.django_db(transaction=True)
def test_the_same_answer_posted_at_once_is_stored_once(demo_study):
    cells_sync(study=demo_study)
    participant = _at_questions(demo_study)
    stored, refused = _post_at_once(participant.pk, ["q1"] * 6)
    assert stored == ["q1"]
    assert set(refused) == {"This question was already answered; nothing was changed."}
    assert list(
        Answer.objects.filter(participant=participant).values_list("question", flat=True)
    ) == ["q1"]
    participant.refresh_from_db()
    assert participant.state == State.QUESTIONS and "q2" in participant.step_times


@pytest.mark.django_db(transaction=True)
def test_the_second_question_posted_with_the_first_waits_its_turn(demo_study):
    cells_sync(study=demo_study)
    participant = _at_questions(demo_study)
    stored, refused = _post_at_once(participant.pk, ["q1", "q2"])
    # Whichever takes the row first decides: the first question is stored either way, and
    # the second only if it came after it.
    assert "q1" in stored
    answers = set(Answer.objects.filter(participant=participant).values_list("question", flat=True))
    assert answers == set(stored)
    participant.refresh_from_db()
    assert participant.state == (State.ATTENTION if "q2" in stored else State.QUESTIONS)
    if refused:
        assert refused == ["Answer the first question before the second."]


def _answer_trials_at_once(participant_pk: int, answers: list[int]) -> tuple[int, list[str]]:
    """Answer the current trial from as many connections at once; return stored, refusals."""
    barrier = threading.Barrier(len(answers))
    stored: list[int] = []
    refused: list[str] = []

    def post(given: int) -> None:
        try:
            participant = Participant.objects.select_related("study").get(pk=participant_pk)
            barrier.wait()
            screen_answer(participant=participant, position=1, answer=given)
            stored.append(given)
        except StepError as error:
            refused.append(error.message)
        finally:
            connections.close_all()

    threads = [threading.Thread(target=post, args=(a,)) for a in answers]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    return len(stored), refused


@pytest.mark.django_db(transaction=True)
def test_a_headphone_trial_answered_from_four_tabs_at_once_is_stored_once(demo_study):
    SurveySettings.objects.get_or_create(study=demo_study)
    survey_settings_update(study=demo_study, headphone_screen="antiphase")
    demo_study.refresh_from_db()
    participant = participant_join(study=demo_study, entry=Entry(platform="direct"), token="hp")
    participant_calibrated(participant=participant)
    backdate(participant)
    stored, refused = _answer_trials_at_once(participant.pk, [1, 2, 3, 1])
    assert stored == 1
    assert refused == ["This trial was already answered; nothing was changed."] * 3
    trials = ScreenTrial.objects.filter(participant=participant)
    assert trials.filter(answer__isnull=False).count() == 1
    assert trials.get(position=1).answer in (1, 2, 3)
