"""Reads of the listening survey: entries, participants, cells, dashboard, exports and responses."""

import hashlib
import json
import random
from collections import defaultdict
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from datetime import datetime
from typing import Any

import pandas as pd
from django.db.models import Count, Exists, OuterRef, Q, Sum, TextField
from django.db.models.functions import Cast
from django.utils import timezone

from studies.models import SceneObject, Study, Utterance
from studies.steps import Step, monologue_steps, study_steps
from survey.entry import Entry
from survey.errors import Refused
from survey.models import (
    FINISHED_STATES,
    SCREEN_STATES,
    SCREENS_OF,
    Answer,
    Cell,
    DeclineCount,
    Event,
    Participant,
    Question,
    QuestionOrder,
    Rating,
    Screen,
    State,
    SurveySettings,
)
from survey.screens import screen_cells, screen_columns, screen_outcomes

RESPONSES_COLUMNS = ["participant", "monologue", "prefix", "q1", "q2", "attention_passed"]
STEP_ORDER = [s.value for s in State]
WIDE_COLUMNS = [
    "participant",
    "platform",
    "worker_id",
    "platform_study_id",
    "platform_session_id",
    "assignment_id",
    "hit_id",
    "is_test",
    "is_simulated",
    "is_imported",
    "state",
    "monologue",
    "prefix",
    "question_order",
    "q1",
    "q2",
    "q1_seconds",
    "q2_seconds",
    "rating_source",
    "rating_form",
    "rating",
    "rating_seconds",
    "attention_passed",
    "completion_code",
    "age",
    "gender",
    "native_language",
    "audio_check_attempts",
    "headphone_screen",
    "plays",
    "seconds_played",
    "hidden_seconds",
    "utterances_ended",
    "created_at",
    "consent_at",
    "completed_at",
    *[f"entered_{step}" for step in STEP_ORDER],
]
EVENT_COLUMNS = [
    "participant",
    "step",
    "kind",
    "question",
    "object",
    "utterance",
    "value",
    "client_ms",
    "server_at",
]


# All a Prolific participant sees when the study cannot send them back with a code.
PROLIFIC_NOT_SET_UP = "This study is not set up yet."


def survey_settings_for(*, study: Study) -> SurveySettings:
    """Return the study's survey settings (unsaved defaults when none were stored yet)."""
    try:
        return study.survey_settings
    except SurveySettings.DoesNotExist:
        return SurveySettings(study=study)


def prolific_entry_on(settings: SurveySettings) -> bool:
    """Return whether the study takes Prolific participants: it has a completion URL for them."""
    return bool(settings.prolific_completion_url)


def screen_out_code_missing(settings: SurveySettings) -> bool:
    """Return whether a headphone test is on, screening out, without Prolific's screen-out code."""
    return (
        bool(SCREENS_OF[settings.headphone_screen])
        and settings.screen_fail == SurveySettings.ScreenFail.SCREEN_OUT
        and not settings.prolific_code_screened_out
    )


def prolific_codes_missing(*, settings: SurveySettings) -> bool:
    """Return whether a Prolific participant could end without a code, so entries are refused."""
    return not settings.prolific_code_valid or screen_out_code_missing(settings)


def prolific_warnings(*, settings: SurveySettings) -> list[str]:
    """Return what the researcher must know about the study's Prolific set-up (empty when none)."""
    if not prolific_entry_on(settings):
        return []
    if screen_out_code_missing(settings):
        return [
            "Prolific participants are refused: the headphone test screens out, and this study "
            "has no Prolific screen-out code."
        ]
    if prolific_codes_missing(settings=settings):
        return ["Prolific participants are refused: this study has no Prolific completion codes."]
    if not settings.prolific_code_technical:
        return [
            'This study has no Prolific "technical problem" code: Prolific participants whose '
            "audio cannot be played are asked to return the study on Prolific."
        ]
    return []


def study_for_participants(*, slug: str) -> Study | None:
    """Return the study slug with its scene, settings and readiness in one query, or None."""
    return (
        Study.objects.select_related("scene", "survey_settings")
        .annotate(
            has_objects=Exists(SceneObject.objects.filter(study=OuterRef("pk"))),
            has_utterances=Exists(Utterance.objects.filter(monologue__study=OuterRef("pk"))),
        )
        .filter(slug=slug)
        .first()
    )


def study_problems(*, study: Study) -> list[str]:
    """Return why participants cannot take part in study yet (empty when it is ready)."""
    # A study from study_for_participants knows its readiness; any other asks the database.
    has_objects = getattr(study, "has_objects", None)
    if has_objects is None:
        has_objects = study.scene_objects.exists()
    has_utterances = getattr(study, "has_utterances", None)
    if has_utterances is None:
        has_utterances = Utterance.objects.filter(monologue__study=study).exists()
    problems = []
    if not hasattr(study, "scene"):
        problems.append("the study has no scene")
    if not has_objects:
        problems.append("the scene has no objects")
    if not has_utterances:
        problems.append("the study has no monologue with utterances")
    return problems


def participant_by_token(*, slug: str, token: str) -> Participant | None:
    """Return the participant with token in the study slug (with study, settings and cell)."""
    # Every participant request makes this look-up. The token is unique, so the row is found by
    # it alone and its study's slug compared here: the same answer without a join in the
    # filter, and no ordering or deferred columns to compile (the texts are short enough).
    found = list(
        Participant.objects.select_related("study__survey_settings", "cell__monologue")
        .filter(token=token)
        .order_by()[:1]
    )
    return found[0] if found and found[0].study.slug == slug else None


def participant_of_worker(*, study: Study, platform: str, worker_id: str) -> Participant | None:
    """Return the participation of a platform's worker in study (None without a worker id)."""
    if not worker_id:
        return None
    return (
        Participant.objects.select_related("study__survey_settings", "cell__monologue")
        .filter(study=study, platform=platform, worker_id=worker_id)
        .first()
    )


def participant_seed(participant: Participant, purpose: str) -> int:
    """Return a reproducible seed for one random draw of one participant."""
    text = f"{participant.study_id}:{participant.pk}:{purpose}"
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "big")


def entry_repeat_check(*, study: Study, entry: Entry) -> Participant | None:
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


def entry_ready_check(*, study: Study, entry: Entry) -> None:
    """Raise Refused for a Prolific newcomer the study cannot send back with a completion code."""
    settings = survey_settings_for(study=study)
    if entry.platform == Participant.Platform.PROLIFIC and (
        not prolific_entry_on(settings) or prolific_codes_missing(settings=settings)
    ):
        raise Refused(PROLIFIC_NOT_SET_UP)


def entry_check(*, study: Study, entry: Entry) -> Participant | None:
    """Return the worker's unfinished participation, None for a newcomer; raise Refused for a repeat."""
    existing = entry_repeat_check(study=study, entry=entry)
    if existing is None:
        entry_ready_check(study=study, entry=entry)
    return existing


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


def participant_label(participant: Participant) -> str:
    """Return the participant's id in exports: an imported or simulated id, else P + the row number."""
    return _label(
        participant.pk, participant.is_imported, participant.is_simulated, participant.worker_id
    )


def _label(pk: int, is_imported: bool, is_simulated: bool, worker_id: str) -> str:
    if (is_imported or is_simulated) and worker_id:
        return worker_id
    return f"P{pk}"


def cell_loads(*, study: Study, now: datetime) -> dict[int, int]:
    """Return per cell id the valid completions plus live reservations that balance counts."""
    counted = Participant.objects.filter(study=study, is_test=False, cell__isnull=False).filter(
        Q(state=State.COMPLETED, attention_passed=True)
        | (~Q(state__in=FINISHED_STATES) & Q(reserved_until__gt=now))
    )
    return dict(counted.values("cell").annotate(n=Count("pk")).values_list("cell", "n"))


def cell_table(*, study: Study, now: datetime | None = None) -> list[dict[str, Any]]:
    """Return per active cell: target, valid, excluded, in progress, expired, technical problems.

    Test runs are never counted; a technical problem is neither in progress nor expired.
    """
    now = now or timezone.now()
    settings = survey_settings_for(study=study)
    counted = Q(participants__is_test=False)
    completed = counted & Q(participants__state=State.COMPLETED)
    open_ = counted & ~Q(participants__state__in=FINISHED_STATES)
    cells = (
        Cell.objects.filter(study=study, active=True)
        .select_related("monologue")
        .annotate(
            valid=Count("participants", filter=completed & Q(participants__attention_passed=True)),
            excluded=Count(
                "participants", filter=completed & Q(participants__attention_passed=False)
            ),
            in_progress=Count(
                "participants", filter=open_ & Q(participants__reserved_until__gt=now)
            ),
            expired=Count("participants", filter=open_ & Q(participants__reserved_until__lte=now)),
            technical=Count(
                "participants", filter=counted & Q(participants__state=State.TECHNICAL_PROBLEM)
            ),
        )
    )
    # Where a prefix ends inside an utterance, the dashboard says after which words.
    inner = {
        (slug, step.number): step
        for slug, steps in study_steps(study=study).items()
        if not all(s.ends_utterance for s in steps)
        for step in steps
    }
    return [
        {
            "cell": cell,
            "label": str(cell),
            "ends": _step_end_words(inner.get((cell.monologue.slug, cell.prefix))),
            "target": settings.target_per_cell,
            "valid": cell.valid,
            "excluded": cell.excluded,
            "in_progress": cell.in_progress,
            "expired": cell.expired,
            "technical": cell.technical,
            "missing": max(0, settings.target_per_cell - cell.valid),
        }
        for cell in cells
    ]


def _step_end_words(step: Step | None, words: int = 3) -> str:
    """Return the last words of the prefix ending with step ("…fill it"), or "" for none."""
    if step is None:
        return ""
    before = step.text[: step.end].split()
    more = len(before) > words or step.number > 1  # earlier words or steps come before
    return ("…" if more else "") + " ".join(before[-words:])


def dashboard(*, study: Study, now: datetime | None = None) -> dict[str, Any]:
    """Return everything the researcher's live dashboard shows for study."""
    now = now or timezone.now()
    cells = cell_table(study=study, now=now)
    totals = {
        key: sum(row[key] for row in cells)
        for key in ("target", "valid", "excluded", "in_progress", "expired", "technical", "missing")
    }
    people = Participant.objects.filter(study=study)
    declines = DeclineCount.objects.filter(study=study).values_list("count", flat=True).first()
    recent = list(people.select_related("cell__monologue").order_by("-last_seen_at", "-pk")[:15])
    exclusion_reasons = []
    failed_attention = people.filter(
        is_test=False, state=State.COMPLETED, attention_passed=False
    ).count()
    if failed_attention:
        exclusion_reasons.append(
            ("Failed the attention check (scene not recognised)", failed_attention)
        )
    technical = people.filter(is_test=False, state=State.TECHNICAL_PROBLEM).count()
    if technical:
        exclusion_reasons.append(
            ("Technical problem (the recording could not be played)", technical)
        )
    screened_out = people.filter(is_test=False, state=State.SCREENED_OUT).count()
    if screened_out:
        exclusion_reasons.append(
            ("Failed the headphone test (left before the study, never counted)", screened_out)
        )
    test_runs = people.filter(is_test=True).count()
    if test_runs:
        exclusion_reasons.append(("Researcher test runs (never counted)", test_runs))
    return {
        "cells": cells,
        "totals": totals,
        "at_consent": people.filter(is_test=False, state=State.CONSENT).count(),
        "audio_check": people.filter(is_test=False, state=State.AUDIO_CHECK).count(),
        "screening": people.filter(
            is_test=False, state__in=[State.CALIBRATION, *SCREEN_STATES.values()]
        ).count(),
        "screens": [
            {"screen": Screen(screen).label, "key": screen, **counts}
            for screen, counts in screen_outcomes(study=study).items()
            if screen in SCREENS_OF[survey_settings_for(study=study).headphone_screen]
            or counts["passed"]
            or counts["failed"]
        ],
        "declines": declines or 0,
        "simulated": people.filter(is_simulated=True).count(),
        "imported": people.filter(is_imported=True).count(),
        "recent": recent,
        "exclusion_reasons": exclusion_reasons,
        "warnings": prolific_warnings(settings=survey_settings_for(study=study)),
        "now": now,
    }


def _answers_by_participant(participants: list[Participant]) -> dict[int, dict[str, Answer]]:
    answers: dict[int, dict[str, Answer]] = defaultdict(dict)
    for answer in Answer.objects.filter(participant__in=participants):
        answers[answer.participant_id][answer.question] = answer
    return answers


def _object_order(study: Study) -> dict[str, int]:
    return dict(study.scene_objects.values_list("slug", "order"))


def _joined(answer: Answer | None, order: dict[str, int]) -> str:
    return "" if answer is None else _chosen_text(answer.chosen, order)


def _chosen_text(chosen: list[str] | None, order: dict[str, int]) -> str:
    if chosen is None:
        return ""
    return ";".join(sorted(chosen, key=lambda slug: (order.get(slug, 0), slug)))


def responses_rows(*, study: Study) -> list[dict[str, Any]]:
    """Return the responses.csv rows: completed participants that are not test runs.

    Read as values in two queries, without model instances: a study may hold 100,000 people.
    """
    included = Q(study=study, state=State.COMPLETED, is_test=False)
    # A participant who only rated a continuation answered no status question: no response.
    answered = Exists(Answer.objects.filter(participant=OuterRef("pk")))
    participants = (
        Participant.objects.filter(included)
        .filter(answered | Q(rating_source=""))
        .order_by("pk")
        .values_list(
            "pk",
            "is_imported",
            "is_simulated",
            "worker_id",
            "cell__monologue__slug",
            "cell__prefix",
            "attention_passed",
        )
    )
    chosen: dict[int, dict[str, list[str]]] = defaultdict(dict)
    # chosen as its JSON text, parsed once per distinct answer: a crowd repeats a few answers,
    # and decoding every row was a third of reading 100,000 participants.
    answers = (
        Answer.objects.filter(
            participant__study=study,
            participant__state=State.COMPLETED,
            participant__is_test=False,
        )
        .annotate(chosen_text=Cast("chosen", output_field=TextField()))
        .values_list("participant_id", "question", "chosen_text")
    )
    decoded: dict[str, list[str]] = {}
    for participant_id, question, text in answers.iterator(chunk_size=10_000):
        if text not in decoded:
            decoded[text] = json.loads(text)
        chosen[participant_id][question] = decoded[text]
    order = _object_order(study)
    rows = []
    for pk, is_imported, is_simulated, worker_id, monologue, prefix, passed in participants:
        mine = chosen.get(pk, {})
        rows.append(
            {
                "participant": _label(pk, is_imported, is_simulated, worker_id),
                "monologue": monologue,
                "prefix": prefix,
                "q1": _chosen_text(mine.get(Question.Q1), order),
                "q2": _chosen_text(mine.get(Question.Q2), order),
                "attention_passed": bool(passed),
            }
        )
    return rows


def responses_table(*, study: Study) -> pd.DataFrame:
    """Return the study's responses in the engine's responses.csv shape (no test runs)."""
    frame = pd.DataFrame(responses_rows(study=study), columns=RESPONSES_COLUMNS)
    return frame.astype(
        {
            "participant": str,
            "monologue": str,
            "prefix": int,
            "q1": str,
            "q2": str,
            "attention_passed": bool,
        }
    )


def listening_evidence(*, participants: list[Participant]) -> dict[int, dict[str, float]]:
    """Return per participant id: plays, seconds played, hidden seconds, utterances ended."""
    rows = (
        Event.objects.filter(participant__in=participants, step=State.LISTEN)
        .values("participant")
        .annotate(
            plays=Count("pk", filter=Q(kind=Event.Kind.PLAY)),
            ended=Count("pk", filter=Q(kind=Event.Kind.ENDED)),
            played=Sum("value", filter=Q(kind__in=[Event.Kind.PAUSE, Event.Kind.ENDED])),
            hidden=Sum("value", filter=Q(kind=Event.Kind.VISIBLE)),
        )
    )
    return {
        row["participant"]: {
            "plays": row["plays"],
            "seconds_played": round(row["played"] or 0.0, 3),
            "hidden_seconds": round(row["hidden"] or 0.0, 3),
            "utterances_ended": row["ended"],
        }
        for row in rows
    }


def _iso(value: datetime | None) -> str:
    return value.isoformat() if value else ""


def participants_wide(*, study: Study) -> list[dict[str, Any]]:
    """Return one row per participant with every recorded field (test runs included, flagged)."""
    participants = list(
        Participant.objects.filter(study=study).select_related("cell__monologue").order_by("pk")
    )
    answers = _answers_by_participant(participants)
    ratings = {r.participant_id: r for r in Rating.objects.filter(participant__study=study)}
    evidence = listening_evidence(participants=participants)
    screening = screen_cells(participants=participants)
    order = _object_order(study)
    rows = []
    for p in participants:
        mine = answers.get(p.pk, {})
        heard = evidence.get(p.pk, {})
        q1, q2 = mine.get(Question.Q1), mine.get(Question.Q2)
        rated = ratings.get(p.pk)
        rows.append(
            {
                "participant": participant_label(p),
                "platform": p.platform,
                "worker_id": p.worker_id,
                "platform_study_id": p.platform_study_id,
                "platform_session_id": p.platform_session_id,
                "assignment_id": p.assignment_id,
                "hit_id": p.hit_id,
                "is_test": p.is_test,
                "is_simulated": p.is_simulated,
                "is_imported": p.is_imported,
                "state": p.state,
                "monologue": p.cell.monologue.slug if p.cell else "",
                "prefix": p.cell.prefix if p.cell else "",
                "question_order": p.question_order,
                "q1": "none" if q1 and q1.none_chosen else _joined(q1, order),
                "q2": "none" if q2 and q2.none_chosen else _joined(q2, order),
                "q1_seconds": q1.seconds_taken if q1 and q1.seconds_taken is not None else "",
                "q2_seconds": q2.seconds_taken if q2 and q2.seconds_taken is not None else "",
                "rating_source": p.rating_source,
                "rating_form": rated.form if rated else "",
                "rating": rated.value if rated else "",
                "rating_seconds": rated.seconds_taken
                if rated and rated.seconds_taken is not None
                else "",
                "attention_passed": "" if p.attention_passed is None else p.attention_passed,
                "completion_code": p.completion_code or "",
                "age": p.age or "",
                "gender": p.gender,
                "native_language": p.native_language,
                "audio_check_attempts": p.audio_check_attempts,
                "headphone_screen": p.headphone_screen,
                "plays": heard.get("plays", 0),
                "seconds_played": heard.get("seconds_played", 0.0),
                "hidden_seconds": heard.get("hidden_seconds", 0.0),
                "utterances_ended": heard.get("utterances_ended", 0),
                "created_at": _iso(p.created_at),
                "consent_at": _iso(p.consent_at),
                "completed_at": _iso(p.completed_at),
                **{f"entered_{step}": p.step_times.get(step, "") for step in STEP_ORDER},
                **screening.get(p.pk, {}),
            }
        )
    return rows


def participants_columns(*, study: Study) -> list[str]:
    """Return participants.csv's columns: every recorded field, then the screening's trials."""
    return [*WIDE_COLUMNS, *screen_columns(study=study, settings=survey_settings_for(study=study))]


def events_long(*, study: Study) -> Iterator[dict[str, Any]]:
    """Yield one row per logged client event of the study, in time order."""
    events = (
        Event.objects.filter(participant__study=study)
        .select_related("participant")
        .order_by("participant_id", "server_at", "pk")
    )
    for event in events.iterator(chunk_size=2000):
        yield {
            "participant": participant_label(event.participant),
            "step": event.step,
            "kind": event.kind,
            "question": event.question,
            "object": event.object_slug,
            "utterance": event.utterance if event.utterance is not None else "",
            "value": event.value if event.value is not None else "",
            "client_ms": event.client_ms,
            "server_at": event.server_at.isoformat(),
        }


def plays_utterance_files(cell: Cell, steps: list[Step] | None = None) -> bool:
    """Return whether cell's prefix is played as its utterance files (steps are utterances)."""
    if steps is None:
        steps = monologue_steps(monologue=cell.monologue)
    return all(step.ends_utterance for step in steps)
