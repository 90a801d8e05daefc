"""Reads of participants: by token or worker, their seeds and labels, and whether an entry may join."""

import hashlib

from studies.models import Study
from survey.entry import Entry
from survey.errors import Refused
from survey.models import (
    Participant,
    State,
)
from survey.selectors.settings import prolific_codes_missing, prolific_entry_on, survey_settings_for

# All a Prolific participant sees when the study cannot send them back with a code.
PROLIFIC_NOT_SET_UP = "This study is not set up yet."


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


def participant_label(participant: Participant) -> str:
    """Return the participant's id in exports: an imported or simulated id, else P + the row number."""
    return _label(
        participant.pk, participant.is_imported, participant.is_simulated, participant.worker_id
    )


def _label(pk: int, is_imported: bool, is_simulated: bool, worker_id: str) -> str:
    if (is_imported or is_simulated) and worker_id:
        return worker_id
    return f"P{pk}"
