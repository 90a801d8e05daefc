"""A participant's request for their data: the export, recorded in the audit log."""

from typing import Any

from django.db import transaction

from studies.models import Study
from survey.audit import audit_record
from survey.models import DataAudit
from survey.participant_data import participant_export, participants_of_platform_id
from survey.services.erasure import NOT_FOUND, RequestRefused, platform_id_clean


@transaction.atomic
def participant_data_export(*, study: Study, platform_id: str, user: Any) -> dict[str, Any]:
    """Return every stored field of the study's participations under platform_id, and audit it."""
    cleaned = platform_id_clean(platform_id)
    participants = participants_of_platform_id(study=study, platform_id=cleaned)
    if not participants:
        raise RequestRefused(NOT_FOUND)
    audit_record(
        study=study,
        action=DataAudit.Action.PARTICIPANT_EXPORT,
        user=user,
        detail=f"{len(participants)} participation(s) exported as JSON.",
    )
    return participant_export(study=study, participants=participants)
