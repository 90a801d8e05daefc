"""Retention of platform ids: replaced with random tokens once a study's limit has passed."""

import secrets
from dataclasses import dataclass
from datetime import datetime, timedelta

from django.db import transaction
from django.db.models import Q
from django.utils import timezone

from survey.audit import SCHEDULE, audit_record
from survey.models import DataAudit, Participant, SurveySettings

# The ids a platform gives one person (the study and HIT ids name the study, not the person).
PERSONAL_ID_FIELDS = ("worker_id", "platform_session_id", "assignment_id")
TOKEN_PREFIX = "pseudonym-"
BATCH = 2000


def pseudonym() -> str:
    """Return a random token that stands for a platform id from now on."""
    return TOKEN_PREFIX + secrets.token_hex(12)


@dataclass(frozen=True)
class Pseudonymised:
    """How many participations of one study had their platform ids replaced."""

    study: str
    participants: int


def _due(settings: SurveySettings, now: datetime):
    cutoff = now - timedelta(days=settings.pseudonymise_after_days)
    has_an_id = Q()
    for name in PERSONAL_ID_FIELDS:
        has_an_id |= ~Q(**{name: ""})
    # Simulated participants are nobody: their ids are the demo's labels.
    return Participant.objects.filter(
        has_an_id,
        study_id=settings.study_id,
        created_at__lt=cutoff,
        pseudonymised_at__isnull=True,
        is_simulated=False,
    )


@transaction.atomic
def _study_pseudonymise(settings: SurveySettings, now: datetime) -> int:
    rows = list(
        _due(settings, now)
        .select_for_update(skip_locked=True)
        .order_by("pk")
        .only("pk", *PERSONAL_ID_FIELDS)
    )
    for participant in rows:
        for name in PERSONAL_ID_FIELDS:
            if getattr(participant, name):
                setattr(participant, name, pseudonym())
        participant.pseudonymised_at = now
    Participant.objects.bulk_update(
        rows, [*PERSONAL_ID_FIELDS, "pseudonymised_at"], batch_size=BATCH
    )
    if rows:
        audit_record(
            study=settings.study,
            action=DataAudit.Action.PSEUDONYMISATION,
            actor=SCHEDULE,
            detail=f"Platform ids of {len(rows)} participation(s) older than "
            f"{settings.pseudonymise_after_days} day(s) replaced with random tokens.",
        )
    return len(rows)


def platform_ids_pseudonymise(*, now: datetime | None = None) -> list[Pseudonymised]:
    """Replace the platform ids older than each study's limit with random tokens; one study at a time."""
    now = now or timezone.now()
    done = []
    studies = SurveySettings.objects.filter(pseudonymise_after_days__isnull=False).select_related(
        "study"
    )
    for settings in studies.order_by("pk"):
        count = _study_pseudonymise(settings, now)
        if count:
            done.append(Pseudonymised(study=settings.study.slug, participants=count))
    return done
