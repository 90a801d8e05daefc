"""Reads of a participant's steps: the questions' order, progress, choices and what they listen to."""

import random
from collections.abc import Iterable
from dataclasses import dataclass

from studies.models import SceneObject, Study
from studies.steps import Step, monologue_steps
from survey.models import (
    SCREEN_STATES,
    SCREENS_OF,
    Cell,
    Event,
    Participant,
    Question,
    QuestionOrder,
    State,
    SurveySettings,
)
from survey.selectors.participants import participant_seed
from survey.selectors.settings import survey_settings_for


def question_sequence(participant: Participant) -> tuple[str, str]:
    """Return the participant's two questions in the order they are asked."""
    if participant.question_order == QuestionOrder.Q2_FIRST:
        return (Question.Q2, Question.Q1)
    return (Question.Q1, Question.Q2)


def first_question_answered(participant: Participant) -> bool:
    """Return whether the first question of the participant's order has its answer."""
    # Answering the first question records the entry into the second in the same
    # transaction, so the participant's row alone tells; no need to read the answers.
    return question_sequence(participant)[1] in participant.step_times


def attention_options(participant: Participant) -> list[int | None]:
    """Return the attention check's options in display order: None is the real scene."""
    options: list[int | None] = [None, *participant.study.distractors.values_list("pk", flat=True)]
    random.Random(participant_seed(participant, "attention")).shuffle(options)
    return options


@dataclass(frozen=True)
class Progress:
    """Where a participant is in the study: step k of n, and that step's name."""

    step: int
    total: int
    name: str


# The participant's steps in the order they are met; the sound check and the headphone
# screening only where they are on.
PROGRESS_STEPS = [
    (State.CONSENT, "Consent"),
    (State.AUDIO_CHECK, "Sound check"),
    (State.CALIBRATION, "Sound level"),
    (State.SCREEN_ANTIPHASE, "Headphone check"),
    (State.SCREEN_HUGGINS, "Headphone check"),
    (State.MEMORISE, "Look at the scene"),
    (State.LISTEN, "Listen"),
    ("question-1", "Question 1"),
    ("question-2", "Question 2"),
    (State.RATING, "How natural"),
    (State.ATTENTION, "Which scene"),
    (State.DEMOGRAPHICS, "About you"),
    (State.COMPLETED, "Done"),
]


def participant_progress(
    *,
    state: str,
    audio_check: bool,
    question: int = 1,
    questions: bool = True,
    rating: bool = False,
    headphone_screen: str = "off",
) -> Progress:
    """Return step k of n of a participant at state (question 1 or 2 within the questions).

    questions and rating say whether the participant answers the status questions and rates a
    continuation; headphone_screen, which headphone tests they take.
    """
    screens = SCREENS_OF[headphone_screen]
    left_out = set()
    if not audio_check:
        left_out.add(State.AUDIO_CHECK)
    if not screens:
        left_out.add(State.CALIBRATION)
    left_out |= {state for screen, state in SCREEN_STATES.items() if screen not in screens}
    if not questions:
        left_out |= {"question-1", "question-2"}
    if not rating:
        left_out.add(State.RATING)
    steps = [key for key, _ in PROGRESS_STEPS if key not in left_out]
    if state == State.QUESTIONS:
        if question not in (1, 2):
            raise ValueError(f"question must be 1 or 2, not {question!r}")
        key = f"question-{question}"
    elif state == State.TECHNICAL_PROBLEM:
        key = State.LISTEN  # the step that ends this way, or one before it
    elif state == State.SCREENED_OUT:
        key = State.COMPLETED  # the participation is over
    else:
        key = state
    if key not in steps:
        raise ValueError(f"{state!r} is not a step of this study's participants")
    return Progress(step=steps.index(key) + 1, total=len(steps), name=dict(PROGRESS_STEPS)[key])


def scene_object_slugs(*, study: Study) -> list[str]:
    """Return the slugs of the study's scene objects (in no particular order)."""
    # Without the model's ordering, which joins the study for its slug.
    return list(SceneObject.objects.filter(study=study).order_by().values_list("slug", flat=True))


def current_choice(
    *, participant: Participant, question: str, known: Iterable[str] | None = None
) -> tuple[list[str], bool]:
    """Return the objects chosen for question on its page so far, and whether "none" is ticked.

    The page logs every click the moment it is given, so the event log is the choice. known
    are the study's object slugs, when the caller has read the objects already.
    """
    chosen: list[str] = []
    none = False
    kinds = [Event.Kind.SELECT, Event.Kind.UNSELECT, Event.Kind.NONE, Event.Kind.NONE_OFF]
    rows = Event.objects.filter(
        participant=participant, step=State.QUESTIONS, question=question, kind__in=kinds
    ).order_by("server_at", "pk")
    for kind, slug in rows.values_list("kind", "object_slug"):
        if kind == Event.Kind.SELECT:
            if question == Question.Q1:
                chosen = []
            if slug not in chosen:
                chosen.append(slug)
            none = False
        elif kind == Event.Kind.UNSELECT:
            chosen = [c for c in chosen if c != slug]
        else:
            none = kind == Event.Kind.NONE
            if none:
                chosen = []
    known = set(scene_object_slugs(study=participant.study) if known is None else known)
    return [c for c in chosen if c in known], none


# How many times each replay policy lets a participant hear the whole recording.
REPLAY_RUNS: dict[str, int | None] = {
    SurveySettings.Replay.NONE: 1,
    SurveySettings.Replay.ONCE: 2,
    SurveySettings.Replay.UNLIMITED: None,
}


@dataclass(frozen=True)
class Listening:
    """What a participant heard of their prefix, by the event log, and what the policy allows."""

    heard: int  # times the whole prefix was heard to its end
    runs_left: int | None  # further runs the policy allows, the one cut short included
    resume_at: int  # the utterance the next play starts at: after the last one heard

    @property
    def may_play(self) -> bool:
        return self.runs_left is None or self.runs_left > 0

    @property
    def started(self) -> bool:
        """Return whether a run was cut short (a reload mid-way): the next play resumes it."""
        return self.resume_at > 1


def listening(
    *, participant: Participant, pending: Iterable[tuple[str, int | None]] = ()
) -> Listening:
    """Return what participant heard of their prefix, with events (kind, utterance) still to store."""
    prefix = participant.cell.prefix
    stored = (
        Event.objects.filter(
            participant=participant,
            step=State.LISTEN,
            kind=Event.Kind.ENDED,
        )
        .order_by("server_at", "pk")
        .values_list("kind", "utterance")
    )
    heard, resume_at = 0, 1
    for kind, utterance in [*stored, *pending]:
        if kind != Event.Kind.ENDED or utterance is None:
            continue
        if utterance >= prefix:
            heard, resume_at = heard + 1, 1
        else:
            resume_at = utterance + 1
    allowed = REPLAY_RUNS[survey_settings_for(study=participant.study).replay_policy]
    runs_left = None if allowed is None else max(0, allowed - heard)
    return Listening(heard=heard, runs_left=runs_left, resume_at=resume_at)


def plays_utterance_files(cell: Cell, steps: list[Step] | None = None) -> bool:
    """Return whether cell's prefix is played as its utterance files (steps are utterances)."""
    if steps is None:
        steps = monologue_steps(monologue=cell.monologue)
    return all(step.ends_utterance for step in steps)
