"""Writes of the listening survey: the participant's state machine, assignment and imports."""

import hashlib
import math
import random
import secrets
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from datetime import datetime, timedelta
from itertools import repeat
from typing import Any, NoReturn

import numpy as np
import pandas as pd
from django.db import IntegrityError, connection, connections, models, transaction
from django.db.models import Count, F, Q
from django.utils import timezone

from modeling.engine.inputs import LinguisticTable, line_order, parse_responses, row_lines
from modeling.engine.problems import Problems
from studies.models import Monologue, Study
from survey.audio import audio_duration
from survey.models import (
    FINISHED_STATES,
    Answer,
    Cell,
    DeclineCount,
    Event,
    Participant,
    Question,
    QuestionOrder,
    State,
    SurveySettings,
)
from survey.selectors import listening, prolific_codes_missing, survey_settings_for

AUDIO_CHECK_WORDS = ("apple", "river", "candle", "window")
MAX_AUDIO_CHECK_ATTEMPTS = 5
MAX_EVENTS_PER_POST = 100
# A page sends its events with fetch(keepalive), which browsers cap at 64 KB per request.
MAX_EVENTS_BODY_BYTES = 64 * 1024
MAX_EVENTS_PER_PARTICIPANT = 5000
# A request takes a moment to travel; a client whose timer fired on time must not be refused.
CLOCK_TOLERANCE_SECONDS = 1.0
# Audio decoders and players differ by a few per cent in speed and in where they start.
LISTEN_FRACTION = 0.9
# All a Prolific participant sees when the study cannot send them back with a code.
PROLIFIC_NOT_SET_UP = "This study is not set up yet."


class StepError(Exception):
    """A participant's post that does not fit their current step; nothing was changed."""

    def __init__(self, message: str, *, current: bool = False):
        super().__init__(message)
        self.message = message
        self.current = current


class Refused(Exception):
    """An entry that is turned away politely (for example a repeat worker)."""

    def __init__(self, message: str):
        super().__init__(message)
        self.message = message


class NotOpen(Exception):
    """An entry into a study that is not live (a draft, or closed); status says which."""

    def __init__(self, status: str):
        super().__init__(f"The study is {status}.")
        self.status = status


class ImportProblems(Problems):
    """Rows that cannot be imported; ``problems`` holds one line per fault."""


@dataclass(frozen=True)
class Entry:
    """The platform parameters a participant arrived with."""

    platform: str
    worker_id: str = ""
    platform_study_id: str = ""
    platform_session_id: str = ""
    assignment_id: str = ""
    hit_id: str = ""
    turk_submit_to: str = ""
    is_test: bool = False


def _shown(value: Any) -> str:
    """Return a value sent by a client or a file as a refusal quotes it: repr, cut short."""
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def participant_seed(participant: Participant, purpose: str) -> int:
    """Return a reproducible seed for one random draw of one participant."""
    text = f"{participant.study_id}:{participant.pk}:{purpose}"
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "big")


def survey_settings_ensure(*, study: Study) -> SurveySettings:
    """Return the study's survey settings, creating the defaults the first time."""
    settings, _ = SurveySettings.objects.get_or_create(study=study)
    return settings


@transaction.atomic
def survey_settings_update(*, study: Study, **fields: Any) -> SurveySettings:
    """Store the study's survey settings, then rebuild its condition cells from them."""
    settings = SurveySettings.objects.select_for_update().filter(study=study).first()
    if settings is None:
        settings = SurveySettings(study=study)
    unknown = set(fields) - {f.name for f in SurveySettings._meta.concrete_fields}
    if unknown or "study" in fields:
        raise TypeError(f"Not a survey setting: {sorted(unknown | ({'study'} & set(fields)))}")
    for name, value in fields.items():
        setattr(settings, name, value)
    settings.save()
    cells_sync(study=study)
    return settings


def survey_settings_copy(*, source: Study, copy: Study) -> None:
    """Give the study copy the survey settings of source (registered for study_duplicate)."""
    settings = SurveySettings.objects.filter(study=source).first()
    if settings is not None:
        settings.pk = None
        settings.study = copy
        settings.save()


def _settings_of(study: Study) -> SurveySettings:
    """Return the settings loaded with the study, or fetch (and create) them."""
    try:
        return study.survey_settings
    except SurveySettings.DoesNotExist:
        return survey_settings_ensure(study=study)


@transaction.atomic
def cells_sync(*, study: Study) -> list[Cell]:
    """Create the study's condition cells (monologue x prefix [x order]) and return the active ones."""
    settings = survey_settings_ensure(study=study)
    orders = [o.value for o in QuestionOrder] if settings.counterbalance_order else [""]
    wanted: set[int] = set()
    for monologue in study.monologues.prefetch_related("utterances"):
        utterances = sorted(monologue.utterances.all(), key=lambda u: u.order)
        seconds = 0.0
        for prefix, utterance in enumerate(utterances, start=1):
            seconds += audio_duration(utterance.audio) or 0.0
            for order in orders:
                cell, _ = Cell.objects.update_or_create(
                    study=study,
                    monologue=monologue,
                    prefix=prefix,
                    question_order=order,
                    defaults={"active": True, "audio_seconds": round(seconds, 3)},
                )
                wanted.add(cell.pk)
    Cell.objects.filter(study=study).exclude(pk__in=wanted).update(active=False)
    return list(Cell.objects.filter(study=study, active=True))


def _now() -> datetime:
    return timezone.now()


def _advance(participant: Participant, *, expected: str, to: str, **fields: Any) -> None:
    """Move participant from state expected to state to, or raise StepError if it moved on."""
    now = fields.pop("now", None) or _now()
    step_times = {**participant.step_times, to: now.isoformat()}
    updated = Participant.objects.filter(pk=participant.pk, state=expected).update(
        state=to, step_started_at=now, step_times=step_times, last_seen_at=now, **fields
    )
    if updated != 1:
        raise StepError("This step was already answered; nothing was changed.", current=True)
    participant.state = to
    participant.step_started_at = now
    participant.step_times = step_times
    for name, value in fields.items():
        setattr(participant, name, value)


def _expect(participant: Participant, state: str) -> None:
    if participant.state != state:
        raise StepError("This step was already answered; nothing was changed.", current=True)


def _refuse_repeat(*, study: Study, entry: Entry) -> Participant | None:
    """Return the worker's unfinished participation to resume, or raise Refused for a repeat."""
    if not entry.worker_id:
        return None
    existing = Participant.objects.filter(
        study=study, platform=entry.platform, worker_id=entry.worker_id
    ).first()
    if existing is not None:
        if existing.state == State.COMPLETED:
            raise Refused("You have already taken part in this study. Thank you!")
        return existing
    group_id = survey_settings_for(study=study).exclusion_group_id
    if group_id is not None:
        elsewhere = (
            Participant.objects.filter(
                platform=entry.platform,
                worker_id=entry.worker_id,
                study__survey_settings__exclusion_group=group_id,
                consent_at__isnull=False,
            )
            .exclude(study=study)
            .exists()
        )
        if elsewhere:
            raise Refused(
                "You have already taken part in a related study, so you cannot take part in "
                "this one. Thank you for your interest!"
            )
    return None


def _create(*, study: Study, entry: Entry, token: str) -> Participant:
    """Create the participant row, or return the row a racing identical entry just created."""
    now = _now()
    try:
        with transaction.atomic():
            return Participant.objects.create(
                study=study,
                token=token,
                platform=entry.platform,
                worker_id=entry.worker_id,
                platform_study_id=entry.platform_study_id,
                platform_session_id=entry.platform_session_id,
                assignment_id=entry.assignment_id,
                hit_id=entry.hit_id,
                turk_submit_to=entry.turk_submit_to,
                is_test=entry.is_test,
                step_started_at=now,
                step_times={State.CONSENT: now.isoformat()},
            )
    except IntegrityError:
        # A double click posts the same token twice; the same worker in two tabs posts the
        # same worker id: either way the first row is the participation.
        existing = Participant.objects.filter(study=study, token=token).first()
        if existing is None and entry.worker_id:
            existing = Participant.objects.filter(
                study=study, platform=entry.platform, worker_id=entry.worker_id
            ).first()
        if existing is None:
            raise
        return existing


def _refuse_unready(*, study: Study, entry: Entry) -> None:
    """Refuse a Prolific newcomer whom the study could not send back with a completion code."""
    if entry.platform == Participant.Platform.PROLIFIC and prolific_codes_missing(
        settings=survey_settings_for(study=study)
    ):
        raise Refused(PROLIFIC_NOT_SET_UP)


def entry_check(*, study: Study, entry: Entry) -> Participant | None:
    """Return the worker's unfinished participation, None for a newcomer; raise Refused for a repeat."""
    existing = _refuse_repeat(study=study, entry=entry)
    if existing is None:
        _refuse_unready(study=study, entry=entry)
    return existing


def _refuse_not_live(*, study: Study, entry: Entry) -> None:
    """Refuse a newcomer to a draft or closed study; a researcher's test run may enter a draft."""
    # Read afresh: the consent page may have been shown before the study was closed.
    status = Study.objects.filter(pk=study.pk).values_list("status", flat=True).first()
    if status != Study.LIVE and not entry.is_test:
        raise NotOpen(status or Study.CLOSED)


@transaction.atomic
def participant_join(*, study: Study, entry: Entry, token: str) -> Participant:
    """Register a consenting participant and assign a cell, or return their existing participation."""
    existing = _refuse_repeat(study=study, entry=entry)
    if existing is not None:
        # Whoever started before the study closed may finish: closing loses no one's work.
        return existing
    _refuse_not_live(study=study, entry=entry)
    _refuse_unready(study=study, entry=entry)
    if not hasattr(study, "scene"):
        raise StepError("This study is not open yet. Please try again later.")
    participant = _create(study=study, entry=entry, token=token)
    if participant.state != State.CONSENT:
        return participant
    return _consent(participant)


@transaction.atomic
def decline_record(*, study: Study) -> None:
    """Count a declined consent; nothing else about the person is stored."""
    counter, _ = DeclineCount.objects.get_or_create(study=study)
    DeclineCount.objects.filter(pk=counter.pk).update(count=F("count") + 1)


def _consent(participant: Participant) -> Participant:
    """Record consent and move on to the audio check or, without it, assign a cell."""
    _expect(participant, State.CONSENT)
    settings = _settings_of(participant.study)
    now = _now()
    if settings.audio_check:
        word = random.Random(participant_seed(participant, "audio-check")).choice(AUDIO_CHECK_WORDS)
        _advance(
            participant,
            expected=State.CONSENT,
            to=State.AUDIO_CHECK,
            consent_at=now,
            audio_check_word=word,
            now=now,
        )
        return participant
    _assign(participant=participant, settings=settings, expected=State.CONSENT, consent_at=now)
    return participant


@transaction.atomic
def participant_audio_check(*, participant: Participant, word: str) -> bool:
    """Check the word the participant heard; assign a cell when it is right."""
    _expect(participant, State.AUDIO_CHECK)
    if word not in AUDIO_CHECK_WORDS:
        raise StepError("Choose one of the four words.")
    if participant.audio_check_attempts >= MAX_AUDIO_CHECK_ATTEMPTS:
        raise StepError(
            "The word was not recognised after several tries. Please check that your sound is "
            "on and try again on a device with working audio."
        )
    if word != participant.audio_check_word:
        Participant.objects.filter(pk=participant.pk, state=State.AUDIO_CHECK).update(
            audio_check_attempts=F("audio_check_attempts") + 1
        )
        participant.audio_check_attempts += 1
        return False
    settings = _settings_of(participant.study)
    _assign(participant=participant, settings=settings, expected=State.AUDIO_CHECK)
    return True


def _assign(
    *, participant: Participant, settings: SurveySettings, expected: str, **fields: Any
) -> None:
    """Give participant the least-filled cell (valid completions plus live reservations)."""
    study = participant.study
    # Locking the study's cell rows serialises concurrent assignments on PostgreSQL; SQLite
    # serialises every writer anyway, and the guarded update below keeps each step single.
    cells = list(Cell.objects.select_for_update().filter(study=study, active=True).order_by("pk"))
    if not cells:
        cells = cells_sync(study=study)
        cells = list(
            Cell.objects.select_for_update().filter(study=study, active=True).order_by("pk")
        )
    if not cells:
        raise StepError("This study has no monologues yet; please try again later.")
    now = _now()
    loads = cell_loads(study=study, now=now)
    fewest = min(loads.get(cell.pk, 0) for cell in cells)
    candidates = [cell for cell in cells if loads.get(cell.pk, 0) == fewest]
    rng = random.Random(participant_seed(participant, "cell"))
    cell = rng.choice(candidates)
    order = cell.question_order or rng.choice([o.value for o in QuestionOrder])
    _advance(
        participant,
        expected=expected,
        to=State.MEMORISE,
        cell=cell,
        question_order=order,
        reserved_until=now + timedelta(minutes=settings.reservation_minutes),
        now=now,
        **fields,
    )


def cell_loads(*, study: Study, now: datetime) -> dict[int, int]:
    """Return per cell id the valid completions plus live reservations that balance counts."""
    counted = Participant.objects.filter(study=study, is_test=False, cell__isnull=False).filter(
        Q(state=State.COMPLETED, attention_passed=True)
        | (~Q(state__in=FINISHED_STATES) & Q(reserved_until__gt=now))
    )
    return dict(counted.values("cell").annotate(n=Count("pk")).values_list("cell", "n"))


def _seconds_since(start: datetime | None, now: datetime) -> float:
    return (now - start).total_seconds() if start else math.inf


@transaction.atomic
def participant_memorised(*, participant: Participant) -> None:
    """Move on from the labelled scene once it was shown for the study's minimum time."""
    _expect(participant, State.MEMORISE)
    settings = _settings_of(participant.study)
    now = _now()
    shown = _seconds_since(participant.step_started_at, now)
    if shown + CLOCK_TOLERANCE_SECONDS < settings.memorise_seconds:
        raise StepError(
            f"Please look at the scene for at least {settings.memorise_seconds} seconds "
            "before you continue."
        )
    _advance(participant, expected=State.MEMORISE, to=State.LISTEN, now=now)


@transaction.atomic
def participant_listened(*, participant: Participant) -> None:
    """Move on to the questions once the recording could have been played to its end."""
    _expect(participant, State.LISTEN)
    now = _now()
    needed = participant.cell.audio_seconds * LISTEN_FRACTION
    if _seconds_since(participant.step_started_at, now) + CLOCK_TOLERANCE_SECONDS < needed:
        raise StepError("The recording has not finished yet; please listen to it to the end.")
    _advance(participant, expected=State.LISTEN, to=State.QUESTIONS, now=now)


@transaction.atomic
def participant_technical_problem(
    *, participant: Participant, utterance: int | None = None, client_ms: float = 0.0
) -> Participant:
    """End a participation whose audio cannot be played, free its reservation and log it.

    Only the listen step can be left this way. The participant is never counted; they get a
    completion code of their own, and on Prolific the study's technical-problem code.
    """
    _expect(participant, State.LISTEN)
    prefix = participant.cell.prefix
    if utterance is not None and not 1 <= utterance <= prefix:
        raise StepError(f"The utterance must be between 1 and {prefix}.")
    now = _now()
    _advance(
        participant,
        expected=State.LISTEN,
        to=State.TECHNICAL_PROBLEM,
        reserved_until=None,
        completion_code=_completion_code(),
        prolific_code=_prolific_code(participant, _settings_of(participant.study), technical=True),
        now=now,
    )
    Event.objects.create(
        participant=participant,
        step=State.LISTEN,
        kind=Event.Kind.TECHNICAL,
        utterance=utterance,
        client_ms=client_ms,
        server_at=now,
    )
    return participant


def question_sequence(participant: Participant) -> tuple[str, str]:
    """Return the participant's two questions in the order they are asked."""
    if participant.question_order == QuestionOrder.Q2_FIRST:
        return (Question.Q2, Question.Q1)
    return (Question.Q1, Question.Q2)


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


def answer_record(
    *, participant: Participant, question: str, chosen: Sequence[str], none: bool = False
) -> Answer:
    """Store the participant's answer to question; the second answer moves on to attention."""
    _expect(participant, State.QUESTIONS)
    if question not in Question.values:
        raise StepError("Unknown question.")
    try:
        with transaction.atomic():
            return _answer_store(participant, question, list(chosen), none)
    except IntegrityError as error:
        # The unique answer per question backs up the row lock below on every database.
        raise StepError(
            "This question was already answered; nothing was changed.", current=True
        ) from error


def first_question_answered(participant: Participant) -> bool:
    """Return whether the first question of the participant's order has its answer."""
    # Answering the first question records the entry into the second in the same
    # transaction, so the participant's row alone tells; no need to read the answers.
    return question_sequence(participant)[1] in participant.step_times


def _answer_store(participant: Participant, question: str, chosen: list[str], none: bool) -> Answer:
    now = _now()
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
        fields = {
            "state": State.ATTENTION,
            "step_times": {**participant.step_times, State.ATTENTION: now.isoformat()},
        }
    if rows.update(step_started_at=now, last_seen_at=now, **fields) != 1:
        _refuse_answer(participant, question)
    problems = answer_problems(
        question=question,
        chosen=chosen,
        none=none,
        slugs=participant.study.scene_objects.values_list("slug", flat=True),
        none_allowed=_settings_of(participant.study).none_option,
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
    state = Participant.objects.values_list("state", flat=True).get(pk=participant.pk)
    if state != State.QUESTIONS:
        raise StepError("This step was already answered; nothing was changed.", current=True)
    # Still at the questions, so the turn was wrong: the first was answered already, or the
    # second came before it.
    if question == question_sequence(participant)[0]:
        raise StepError("This question was already answered; nothing was changed.", current=True)
    raise StepError("Answer the first question before the second.", current=True)


def attention_options(participant: Participant) -> list[int | None]:
    """Return the attention check's options in display order: None is the real scene."""
    options: list[int | None] = [None, *participant.study.distractors.values_list("pk", flat=True)]
    random.Random(participant_seed(participant, "attention")).shuffle(options)
    return options


@transaction.atomic
def participant_attention(*, participant: Participant, choice: int) -> bool:
    """Record whether the participant recognised the scene; a failure only excludes them."""
    _expect(participant, State.ATTENTION)
    options = attention_options(participant)
    if not 0 <= choice < len(options):
        raise StepError("Choose one of the pictures.")
    passed = options[choice] is None
    _advance(participant, expected=State.ATTENTION, to=State.DEMOGRAPHICS, attention_passed=passed)
    return passed


def _completion_code() -> str:
    while True:
        code = "GV" + secrets.token_hex(4).upper()
        if not Participant.objects.filter(completion_code=code).exists():
            return code


def _prolific_code(
    participant: Participant, settings: SurveySettings, *, technical: bool = False
) -> str:
    """Return the study's Prolific code for how the participation ended ('' off Prolific)."""
    if participant.platform != Participant.Platform.PROLIFIC:
        return ""
    if technical:
        return settings.prolific_code_technical
    if participant.attention_passed:
        return settings.prolific_code_valid
    return settings.prolific_code_excluded or settings.prolific_code_valid


@transaction.atomic
def participant_demographics(
    *, participant: Participant, age: int, gender: str, native_language: str
) -> Participant:
    """Store the demographics and complete the participation with a unique completion code.

    A Prolific participant's code for Prolific is stored too, so every later visit shows it.
    """
    _expect(participant, State.DEMOGRAPHICS)
    problems = []
    if not 18 <= age <= 100:
        problems.append("Age must be between 18 and 100.")
    if gender not in Participant.Gender.values:
        problems.append("Choose one of the gender options.")
    if not native_language.strip():
        problems.append("Enter your native language.")
    if problems:
        raise StepError(" ".join(problems))
    now = _now()
    _advance(
        participant,
        expected=State.DEMOGRAPHICS,
        to=State.COMPLETED,
        age=age,
        gender=gender,
        native_language=native_language.strip(),
        completion_code=_completion_code(),
        prolific_code=_prolific_code(participant, _settings_of(participant.study)),
        completed_at=now,
        now=now,
    )
    return participant


EVENT_STEPS = {State.LISTEN: {"play", "pause", "ended", "hidden", "visible", "error"}}
QUESTION_EVENTS = {"select", "unselect", "none", "none-off", "hidden", "visible"}
# The fields each kind of event carries besides kind and t (required when True), as the pages
# send them: listen.js logs the utterance (the played recording) and the seconds played or
# hidden, hotspots.js the question and the object clicked (none for "none of these").
EVENT_FIELDS: dict[str, dict[str, bool]] = {
    Event.Kind.PLAY: {"utterance": True},
    Event.Kind.PAUSE: {"utterance": True, "value": True},
    Event.Kind.ENDED: {"utterance": True, "value": True},
    Event.Kind.ERROR: {"utterance": True},
    Event.Kind.HIDDEN: {"utterance": False},
    Event.Kind.VISIBLE: {"utterance": False, "value": True},
    Event.Kind.SELECT: {"question": True, "object": True},
    Event.Kind.UNSELECT: {"question": True, "object": True},
    Event.Kind.NONE: {"question": True},
    Event.Kind.NONE_OFF: {"question": True},
}
# A page open for a day is already far beyond any participation.
MAX_EVENT_SECONDS = 24 * 3600
MAX_EVENT_PROBLEMS = 20


def _number_in(value: Any, low: float, high: float) -> bool:
    # Exact for any int (no float conversion to overflow); NaN and infinities fail the range.
    return isinstance(value, int | float) and not isinstance(value, bool) and low <= value <= high


def _event_problems(event: Any, *, step: str, prefix: int, slugs: set[str]) -> list[str]:
    """Return what is wrong with one client event (empty when it can be stored)."""
    if not isinstance(event, dict):
        return ["must be an object."]
    kind = event.get("kind")
    allowed = (
        QUESTION_EVENTS if step == State.QUESTIONS else EVENT_STEPS.get(step, {"hidden", "visible"})
    )
    if not isinstance(kind, str) or kind not in allowed:
        return [f"kind {_shown(kind)} is not expected at step {step}."]
    fields = EVENT_FIELDS[kind]
    problems = []
    unexpected = sorted(_shown(name) for name in event if name not in {"kind", "t", *fields})
    if unexpected:
        problems.append(f"a {kind} event has no field {', '.join(unexpected)}.")
    problems += [
        f"a {kind} event needs {name}."
        for name, required in fields.items()
        if required and event.get(name) is None
    ]
    if not _number_in(event.get("t"), 0, MAX_EVENT_SECONDS * 1000):
        problems.append(f"t must be milliseconds between 0 and {MAX_EVENT_SECONDS * 1000}.")
    value, utterance = event.get("value"), event.get("utterance")
    if value is not None and not _number_in(value, 0, MAX_EVENT_SECONDS):
        problems.append(f"value must be seconds between 0 and {MAX_EVENT_SECONDS}.")
    if utterance is not None and (
        not isinstance(utterance, int)
        or isinstance(utterance, bool)
        or not 1 <= utterance <= prefix
    ):
        problems.append(f"utterance must be between 1 and {prefix} (the utterances played).")
    question, obj = event.get("question"), event.get("object")
    if question is not None and question not in Question.values:
        problems.append(f"question {_shown(question)} is not q1 or q2.")
    if obj is not None and (not isinstance(obj, str) or obj not in slugs):
        problems.append(f"unknown object {_shown(obj)}.")
    return problems


def event_problems(*, participant: Participant, events: Any, slugs: Iterable[str]) -> list[str]:
    """Return what is wrong with a batch of client events (empty when all are valid)."""
    if not isinstance(events, list) or not events:
        return ["events must be a non-empty list."]
    if len(events) > MAX_EVENTS_PER_POST:
        return [f"At most {MAX_EVENTS_PER_POST} events per request."]
    # The utterances of the study the participant can have heard: those of their cell's prefix.
    prefix = participant.cell.prefix if participant.cell else 0
    known = set(slugs)
    problems = [
        f"event {i}: {problem}"
        for i, event in enumerate(events, start=1)
        for problem in _event_problems(event, step=participant.state, prefix=prefix, slugs=known)
    ]
    if not problems and participant.state == State.LISTEN:
        problems = _replay_problems(participant, events)
    if len(problems) > MAX_EVENT_PROBLEMS:
        more = len(problems) - MAX_EVENT_PROBLEMS
        problems = [*problems[:MAX_EVENT_PROBLEMS], f"({more} more problems.)"]
    return problems


def _replay_problems(participant: Participant, events: list[dict]) -> list[str]:
    """Return a refusal for each play of the batch that the study's replay policy forbids."""
    problems = []
    for i, event in enumerate(events):
        if event["kind"] != Event.Kind.PLAY:
            continue
        before = [(e["kind"], e.get("utterance")) for e in events[:i]]
        heard = listening(participant=participant, pending=before)
        if not heard.may_play:
            times = "once" if heard.heard == 1 else f"{heard.heard} times"
            problems.append(
                f"event {i + 1}: the recording was heard to its end {times}, and the study's "
                "replay policy allows no further play."
            )
    return problems


@transaction.atomic
def events_record(*, participant: Participant, events: Any) -> int:
    """Store a batch of the participant's client events (audio and clicks); return the count."""
    if participant.state in FINISHED_STATES:
        raise StepError("The study is finished; no more events are recorded.")
    if participant.state == State.LISTEN:
        # Two batches at once must not both pass the replay policy on the same count of runs.
        Participant.objects.select_for_update().filter(pk=participant.pk).first()
    slugs = participant.study.scene_objects.values_list("slug", flat=True)
    problems = event_problems(participant=participant, events=events, slugs=slugs)
    if problems:
        raise StepError(" ".join(problems))
    if participant.events.count() + len(events) > MAX_EVENTS_PER_PARTICIPANT:
        raise StepError("Too many events for one participant.")
    now = _now()
    rows = [
        Event(
            participant=participant,
            step=participant.state,
            kind=event["kind"],
            question=event.get("question") or "",
            object_slug=event.get("object") or "",
            utterance=event.get("utterance"),
            value=event.get("value"),
            client_ms=event["t"],
            server_at=now,
        )
        for event in events
    ]
    Event.objects.bulk_create(rows)
    return len(rows)


def _cell_for(
    candidates: list[Cell], loads: dict[int, int], placed: dict[int, int], order: str
) -> Cell | None:
    """Return the cell of one imported row: the row's question order, else the least filled."""
    if order and any(cell.question_order for cell in candidates):
        candidates = [cell for cell in candidates if cell.question_order == order]
    # As live assignment: fewest valid completions and reservations, then fewest of this file.
    return min(candidates, key=lambda c: (loads.get(c.pk, 0), placed[c.pk]), default=None)


def _completion_codes(n: int) -> list[str]:
    """Return n distinct completion codes that no participant holds yet, in few queries."""
    codes: list[str] = []
    while len(codes) < n:
        fresh = {"GV" + secrets.token_hex(4).upper() for _ in range(n - len(codes))} - set(codes)
        taken = set(
            Participant.objects.filter(completion_code__in=fresh).values_list(
                "completion_code", flat=True
            )
        )
        codes += sorted(fresh - taken)
    return codes


def _study_ids(study: Study) -> LinguisticTable:
    """Return the study's monologues, utterance counts and objects as the engine checks ids."""
    lengths = dict(
        Monologue.objects.filter(study=study)
        .annotate(n=Count("utterances"))
        .order_by("slug")
        .values_list("slug", "n")
    )
    objects = tuple(study.scene_objects.order_by("slug").values_list("slug", flat=True))
    return LinguisticTable(
        monologues=tuple(lengths),
        objects=objects,
        lengths=np.asarray(list(lengths.values()), dtype=np.int64),
        p_l=np.zeros((len(lengths), 0, len(objects), 3)),
    )


def _storage_problems(
    frame: pd.DataFrame, *, study: Study, source: str, lines: np.ndarray
) -> list[str]:
    """Return what the file's format allows but the study's participants cannot hold."""
    problems = []
    existing = set(
        Participant.objects.filter(study=study, platform=Participant.Platform.DIRECT)
        .exclude(worker_id="")
        .values_list("worker_id", flat=True)
    )
    id_length = Participant._meta.get_field("worker_id").max_length
    for line, pid in zip(lines, frame["participant"].map(_text), strict=True):
        if "\x00" in pid:
            problems.append(f"{source}:{line}: participant {_shown(pid)} contains a NUL character")
        elif len(pid) > id_length:
            problems.append(f"{source}:{line}: participant is longer than {id_length} characters")
        elif pid in existing:
            problems.append(f"{source}:{line}: participant {pid!r} is already in this study")
    if "question_order" in frame.columns:
        orders = [o.value for o in QuestionOrder]
        for line, order in zip(lines, frame["question_order"].map(_text), strict=True):
            if order and order not in orders:
                problems.append(
                    f"{source}:{line}: question_order {_shown(order)} is not {' or '.join(orders)}"
                )
    return problems


def _text(value: Any) -> str:
    """Return a cell as stripped text; None and NaN (pandas' empty cell) are empty."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    return str(value).strip()


IMPORT_BATCH = 2000


def _prepared(field: models.Field, values: Sequence[Any], db: Any) -> list[Any]:
    """Return field.get_db_prep_save of each value, once per distinct value (answers repeat)."""
    done: dict[Any, Any] = {}
    out = []
    for value in values:
        key = tuple(value) if isinstance(value, list) else value
        if key not in done:
            done[key] = field.get_db_prep_save(value, db)
        out.append(done[key])
    return out


def _rows_insert(
    model: type[models.Model], *, common: dict[str, Any], varying: dict[str, Sequence[Any]]
) -> None:
    """Insert rows of model: the common values in every row, the varying ones row by row.

    On PostgreSQL the rows go through COPY: building a model instance and statement parameters
    for each row was most of an import's time (benchmarks/import_bench.py). Elsewhere they go
    through bulk_create in batches. Either way each field's own get_db_prep_save prepares it.
    """
    n = len(next(iter(varying.values())))
    if connection.vendor != "postgresql":
        for start in range(0, n, IMPORT_BATCH):
            model.objects.bulk_create(
                model(**common, **{name: values[i] for name, values in varying.items()})
                for i in range(start, min(n, start + IMPORT_BATCH))
            )
        return
    # The wrapper itself, not the thread-local proxy `connection`: it is asked once per value.
    db = connections[model.objects.db]
    template = model(**common)
    fields = [f for f in model._meta.concrete_fields if not f.primary_key]
    fixed = {
        f.attname: f.get_db_prep_save(f.pre_save(template, True), db)
        for f in fields
        if f.attname not in varying
    }
    by_attname = {f.attname: f for f in fields}
    prepared = {name: _prepared(by_attname[name], values, db) for name, values in varying.items()}
    quote = db.ops.quote_name
    columns = ", ".join(quote(f.column) for f in fields)
    with db.cursor() as cursor:
        statement = f"COPY {quote(model._meta.db_table)} ({columns}) FROM STDIN"
        columns_values = [
            prepared[f.attname] if f.attname in prepared else repeat(fixed[f.attname], n)
            for f in fields
        ]
        with cursor.cursor.copy(statement) as copy:
            for row in zip(*columns_values, strict=True):
                copy.write_row(row)


@transaction.atomic
def participants_import(
    *,
    study: Study,
    rows: pd.DataFrame | Iterable[Mapping[str, Any]],
    simulated: bool = False,
    source: str = "responses.csv",
) -> int:
    """Store a responses table (read_responses' frame, or its rows) as completed participants.

    All or nothing. The participants are flagged imported, or simulated for a crowd drawn by the
    engine. The engine's parser checks the format and the ids against the study, with its
    messages ``file:line: problem`` (lines from the frame's index, else from line 2). An
    optional ``question_order`` column gives a row's order; without it, a counterbalanced
    study's rows go to the order cell of their monologue and prefix that is least filled.
    """
    frame = rows if isinstance(rows, pd.DataFrame) else pd.DataFrame(list(rows))
    if len(frame) == 0:
        return 0
    lines = row_lines(frame)
    ids = _study_ids(study)
    parsed, problems = parse_responses(frame, ids, source)
    if "participant" in frame.columns:
        problems = sorted(
            problems + _storage_problems(frame, study=study, source=source, lines=lines),
            key=line_order,
        )
    if problems:
        raise ImportProblems(problems)
    if not Cell.objects.filter(study=study, active=True).exists():
        cells_sync(study=study)
    cells: dict[tuple[int, int], list[Cell]] = {}
    monologue_index = {slug: k for k, slug in enumerate(ids.monologues)}
    for cell in Cell.objects.filter(study=study, active=True).select_related("monologue"):
        key = (monologue_index[cell.monologue.slug], cell.prefix)
        cells.setdefault(key, []).append(cell)
    now = _now()
    loads = cell_loads(study=study, now=now)
    placed = {cell.pk: 0 for group in cells.values() for cell in group}
    orders = [o.value for o in QuestionOrder]
    given = (
        frame["question_order"].map(_text).tolist()
        if "question_order" in frame.columns
        else [""] * len(frame)
    )
    chosen_cells = []
    for n, (m, prefix, passed, order) in enumerate(
        zip(
            parsed.monologue.tolist(),
            parsed.prefix.tolist(),
            parsed.attention_passed.tolist(),
            given,
            strict=True,
        )
    ):
        cell = _cell_for(cells.get((m, prefix), []), loads, placed, order)
        if cell is None:
            problems.append(
                f"{source}:{lines[n]}: the study has no active cell "
                f"{ids.monologues[m]} prefix {prefix}"
            )
            continue
        placed[cell.pk] += 1
        if passed:
            loads[cell.pk] = loads.get(cell.pk, 0) + 1
        chosen_cells.append((cell, cell.question_order or order or orders[n % 2]))
    if problems:
        raise ImportProblems(problems)
    objects = np.asarray(ids.objects, dtype=object)
    q1 = [[objects[k]] if k >= 0 else [] for k in parsed.q1.tolist()]
    # q2's tokens come row by row in file order: split them at the rows' boundaries.
    q2_counts = np.bincount(parsed.q2_row, minlength=len(frame))
    q2 = np.split(objects[parsed.q2_object], np.cumsum(q2_counts)[:-1])
    participant_common = {
        "study": study,
        "platform": Participant.Platform.DIRECT,
        "state": State.COMPLETED,
        "is_imported": not simulated,
        "is_simulated": simulated,
        "consent_at": now,
        "completed_at": now,
    }
    worker_ids = [str(pid) for pid in parsed.participants]
    _rows_insert(
        Participant,
        common=participant_common,
        varying={
            "token": [secrets.token_urlsafe(24) for _ in worker_ids],
            "worker_id": worker_ids,
            "cell_id": [cell.pk for cell, _ in chosen_cells],
            "question_order": [order for _, order in chosen_cells],
            "attention_passed": parsed.attention_passed.tolist(),
            "completion_code": _completion_codes(len(frame)),
        },
    )
    # Every row of this import, and only those, was completed at `now`; ids are unique.
    pk_of = dict(
        Participant.objects.filter(
            study=study, platform=Participant.Platform.DIRECT, completed_at=now
        ).values_list("worker_id", "pk")
    )
    pks = [pk_of[pid] for pid in worker_ids]
    chosen = [answer for i in range(len(frame)) for answer in (q1[i], q2[i].tolist())]
    _rows_insert(
        Answer,
        common={"answered_at": now},
        varying={
            "participant_id": [pk for pk in pks for _ in range(2)],
            "question": [Question.Q1.value, Question.Q2.value] * len(frame),
            "chosen": chosen,
            "none_chosen": [not answer for answer in chosen],
        },
    )
    return len(frame)
