"""The survey's three exports as rows: responses, participants (wide) and events (long)."""

import json
from collections import defaultdict
from collections.abc import Iterator
from datetime import datetime
from typing import Any

import pandas as pd
from django.db.models import Count, Exists, OuterRef, Q, Sum, TextField
from django.db.models.functions import Cast

from studies.models import Study
from survey.models import (
    Answer,
    Event,
    Participant,
    Question,
    Rating,
    State,
)
from survey.screens import screen_cells, screen_columns
from survey.selectors.participants import _label, participant_label
from survey.selectors.settings import survey_settings_for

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
