"""Writes of a participant's answers to the two questions, and the checks of an answer."""

from collections.abc import Iterable, Sequence
from typing import NoReturn

from django.db import IntegrityError, transaction
from django.utils import timezone

from survey.errors import StepError, Withdrawn
from survey.models import Answer, Participant, Question, State
from survey.selectors.steps import question_sequence, scene_object_slugs
from survey.services.settings import settings_of
from survey.services.steps import step_expect


def answer_problems(
    *, question: str, chosen: Sequence[str], none: bool, slugs: Iterable[str], none_allowed: bool
) -> list[str]:
    """Return what is wrong with an answer to question (empty when it is valid)."""
    known = set(slugs)
    problems = []
    unknown = [slug for slug in chosen if slug not in known]
    if unknown:
        problems.append(f"Unknown object: {', '.join(sorted(set(unknown)))}.")
    if len(set(chosen)) != len(chosen):
        problems.append("An object was chosen twice.")
    if none:
        if not none_allowed:
            problems.append('"None of these" is not offered in this study.')
        elif chosen:
            problems.append('Choose either objects or "none of these", not both.')
    elif question == Question.Q1 and len(chosen) != 1:
        problems.append("Choose exactly one object.")
    elif question == Question.Q2 and not chosen:
        problems.append("Choose at least one object.")
    return problems


@transaction.atomic
def answer_record(
    *, participant: Participant, question: str, chosen: Sequence[str], none: bool = False
) -> Answer:
    """Store the participant's answer to question; the second moves on to the rating or attention."""
    step_expect(participant, State.QUESTIONS)
    if question not in Question.values:
        raise StepError("Unknown question.")
    try:
        return _answer_store(participant, question, list(chosen), none)
    except IntegrityError as error:
        # The unique answer per question backs up the row lock below on every database.
        raise StepError(
            "This question was already answered; nothing was changed.", current=True
        ) from error


def _answer_store(participant: Participant, question: str, chosen: list[str], none: bool) -> Answer:
    now = timezone.now()
    started = participant.step_started_at
    first, second = question_sequence(participant)
    # One guarded update takes the participant's row (a double click waits here, then finds
    # the question answered), checks the question's turn, records the timing and, with the
    # second answer, moves on to the attention check; a refused answer below rolls it back.
    rows = Participant.objects.filter(pk=participant.pk, state=State.QUESTIONS)
    if question == first:
        rows = rows.exclude(step_times__has_key=second)
        fields = {"step_times": {**participant.step_times, second: now.isoformat()}}
    else:
        rows = rows.filter(step_times__has_key=second)
        # A participant given a continuation to rate rates it after the two questions.
        after = State.RATING if participant.rating_source else State.ATTENTION
        fields = {
            "state": after,
            "step_times": {**participant.step_times, after: now.isoformat()},
        }
    if rows.update(step_started_at=now, last_seen_at=now, **fields) != 1:
        _refuse_answer(participant, question)
    problems = answer_problems(
        question=question,
        chosen=chosen,
        none=none,
        slugs=scene_object_slugs(study=participant.study),
        none_allowed=settings_of(participant.study).none_option,
    )
    if problems:
        raise StepError(" ".join(problems))
    answer = Answer.objects.create(
        participant=participant,
        question=question,
        chosen=chosen,
        none_chosen=none,
        answered_at=now,
        seconds_taken=(now - started).total_seconds() if started else None,
    )
    participant.step_started_at = now
    for name, value in fields.items():
        setattr(participant, name, value)
    return answer


def _refuse_answer(participant: Participant, question: str) -> NoReturn:
    """Raise the StepError that says why the guarded update of an answer found no row."""
    state = Participant.objects.values_list("state", flat=True).filter(pk=participant.pk).first()
    if state is None:
        raise Withdrawn()
    if state != State.QUESTIONS:
        raise StepError("This step was already answered; nothing was changed.", current=True)
    # Still at the questions, so the turn was wrong: the first was answered already, or the
    # second came before it.
    if question == question_sequence(participant)[0]:
        raise StepError("This question was already answered; nothing was changed.", current=True)
    raise StepError("Answer the first question before the second.", current=True)
