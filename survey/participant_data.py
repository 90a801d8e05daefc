"""Reads of one participant's data, as a researcher exports it on the participant's request."""

from typing import Any

from django.utils import timezone

from studies.models import Study
from survey.models import Participant
from survey.selectors.participants import participant_label


def participants_of_platform_id(*, study: Study, platform_id: str) -> list[Participant]:
    """Return the study's participations under a Prolific PID or MTurk workerId (oldest first)."""
    if not platform_id:
        return []
    return list(
        Participant.objects.filter(study=study, worker_id=platform_id)
        .select_related("cell__monologue", "consent_version")
        .order_by("pk")
    )


def _iso(value) -> str | None:
    return value.isoformat() if value else None


def participant_record(*, participant: Participant) -> dict[str, Any]:
    """Return everything stored about one participation, as plain JSON-ready data."""
    cell = participant.cell
    consent = participant.consent_version
    return {
        "participant": participant_label(participant),
        "platform": participant.platform,
        "platform_ids": {
            "worker_id": participant.worker_id,
            "platform_study_id": participant.platform_study_id,
            "platform_session_id": participant.platform_session_id,
            "assignment_id": participant.assignment_id,
            "hit_id": participant.hit_id,
        },
        "pseudonymised_at": _iso(participant.pseudonymised_at),
        "consent": {
            "agreed_at": _iso(participant.consent_at),
            "version": consent.version if consent else None,
            "sha256": consent.sha256 if consent else None,
            "text": consent.text if consent else None,
        },
        "state": participant.state,
        "is_test": participant.is_test,
        "cell": {"monologue": cell.monologue.slug, "prefix": cell.prefix} if cell else None,
        "question_order": participant.question_order,
        "reserved_until": _iso(participant.reserved_until),
        "audio_check_attempts": participant.audio_check_attempts,
        "attention_passed": participant.attention_passed,
        "completion_code": participant.completion_code,
        "prolific_code": participant.prolific_code,
        "demographics": {
            "age": participant.age,
            "gender": participant.gender,
            "native_language": participant.native_language,
        },
        "answers": [
            {
                "question": a.question,
                "chosen": a.chosen,
                "none_chosen": a.none_chosen,
                "answered_at": _iso(a.answered_at),
                "seconds_taken": a.seconds_taken,
            }
            for a in participant.answers.order_by("question")
        ],
        "events": [
            {
                "step": e.step,
                "kind": e.kind,
                "question": e.question,
                "object": e.object_slug,
                "utterance": e.utterance,
                "value": e.value,
                "client_ms": e.client_ms,
                "server_at": _iso(e.server_at),
            }
            for e in participant.events.order_by("server_at", "pk")
        ],
        "step_times": participant.step_times,
        "created_at": _iso(participant.created_at),
        "completed_at": _iso(participant.completed_at),
        "last_seen_at": _iso(participant.last_seen_at),
    }


def participant_export(*, study: Study, participants: list[Participant]) -> dict[str, Any]:
    """Return the JSON document of one person's participations in study."""
    return {
        "study": study.slug,
        "exported_at": timezone.now().isoformat(),
        "participations": [participant_record(participant=p) for p in participants],
    }
