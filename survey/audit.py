"""The audit log of actions on participant data: what was done, when and by whom, never whose."""

from dataclasses import dataclass
from datetime import datetime
from typing import Any

from django.db import transaction

from studies.lifecycle import REOPENED
from studies.models import Study, StudyChange
from survey.models import DataAudit

# Who acted when no researcher did.
PARTICIPANT = "the participant"
SCHEDULE = "the retention schedule"
COMMAND_LINE = "the command line"


@transaction.atomic
def audit_record(
    *, study: Study, action: str, user: Any = None, actor: str = "", detail: str = ""
) -> DataAudit:
    """Record one action on the study's participant data (user, or actor when no user acted)."""
    if action not in DataAudit.Action.values:
        raise ValueError(f"unknown audit action {action!r}")
    signed_in = user is not None and user.is_authenticated
    name = user.get_username() if signed_in else actor
    if not name:
        raise ValueError("an audit record needs a user or an actor")
    limit = DataAudit._meta.get_field("detail").max_length
    return DataAudit.objects.create(
        study=study,
        action=action,
        user=user if signed_in else None,
        actor=name[: DataAudit._meta.get_field("actor").max_length],
        detail=detail[:limit],
    )


@dataclass(frozen=True)
class AuditEntry:
    """One line of the audit log as its page shows it."""

    at: datetime
    action: str
    label: str
    actor: str
    detail: str


def audit_entries(*, study: Study, limit: int) -> list[AuditEntry]:
    """Return the study's latest actions on participant data, its reopenings included."""
    entries = [
        AuditEntry(row.at, row.action, row.get_action_display(), row.actor, row.detail)
        for row in DataAudit.objects.filter(study=study).order_by("-at", "-pk")[:limit]
    ]
    # A reopening is recorded once, in the study's history; the log shows it from there.
    reopenings = (
        StudyChange.objects.filter(study=study, what=REOPENED)
        .select_related("user")
        .order_by("-at", "-pk")[:limit]
    )
    entries += [
        AuditEntry(
            change.at,
            "reopen",
            "Reopened the study",
            change.user.get_username() if change.user else "unknown",
            "Participants may enter again.",
        )
        for change in reopenings
    ]
    return sorted(entries, key=lambda entry: entry.at, reverse=True)[:limit]
