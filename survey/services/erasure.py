"""Erasure of a participant's data: a withdrawal through their link or by a researcher."""

from dataclasses import dataclass
from typing import Any

from django.db import transaction
from django.db.models import Q

from studies.models import Study
from survey.audit import PARTICIPANT, audit_record
from survey.errors import Withdrawn
from survey.models import Answer, Cell, DataAudit, Event, Participant, State
from survey.prolific.recruiting import prolific_participant_forget

PLATFORM_ID_LENGTH = Participant._meta.get_field("worker_id").max_length
NOT_FOUND = "No participant of this study has this platform id."


class RequestRefused(Exception):
    """A data-rights request (an erasure, an export) that cannot be done as asked; nothing changed."""

    def __init__(self, message: str):
        super().__init__(message)
        self.message = message


@dataclass(frozen=True)
class Erasure:
    """What one erasure removed: participations, their answers and events, valid completes."""

    participants: int
    answers: int
    events: int
    valid: int  # valid completes withdrawn: each reopens a place in its cell

    def summary(self) -> str:
        """Return the erasure as the audit log keeps it: counts only, nobody's id."""
        places = f"; {self.valid} valid complete(s) withdrawn, a place reopened for each"
        return (
            f"{self.participants} participation(s), {self.answers} answer(s) and "
            f"{self.events} event(s) erased{places if self.valid else ''}."
        )


def platform_id_clean(platform_id: str) -> str:
    """Return a platform id as typed, stripped, or raise RequestRefused saying what is wrong."""
    cleaned = (platform_id or "").strip()
    if not cleaned:
        raise RequestRefused("Enter the participant's Prolific or MTurk id.")
    if len(cleaned) > PLATFORM_ID_LENGTH:
        raise RequestRefused(f"A platform id has at most {PLATFORM_ID_LENGTH} characters.")
    return cleaned


def _erase(*, study: Study, rows: Q) -> Erasure:
    """Delete the study's participations that rows selects, with every row that names them."""
    # The study's cells first, in the order cell_assign takes them: an assignment racing the
    # erasure waits for it (or it for the assignment) and the counts it balances stay true.
    list(Cell.objects.select_for_update().filter(study=study).order_by("pk").values_list("pk"))
    # Then the participations: a step, an answer or an event batch of theirs in flight finishes
    # first, or finds them gone.
    found = list(
        Participant.objects.select_for_update()
        .filter(rows, study=study)
        .order_by("pk")
        .values_list("pk", "state", "attention_passed", "is_test", "platform", "worker_id")
    )
    pks = [pk for pk, *_ in found]
    valid = sum(
        1
        for _, state, passed, is_test, *_ in found
        if state == State.COMPLETED and passed and not is_test
    )
    # Submissions fetched from Prolific name the participant too: their ids become keyed
    # hashes, so that no later review stores them again.
    for worker_id in {w for *_, platform, w in found if platform == Participant.Platform.PROLIFIC}:
        prolific_participant_forget(study=study, participant_id=worker_id)
    answers, _ = Answer.objects.filter(participant_id__in=pks).delete()
    events, _ = Event.objects.filter(participant_id__in=pks).delete()
    Participant.objects.filter(pk__in=pks).delete()
    return Erasure(participants=len(pks), answers=answers, events=events, valid=valid)


@transaction.atomic
def participants_erase(*, study: Study, platform_id: str, user: Any) -> Erasure:
    """Erase every participation of the study under platform_id, at a researcher's request."""
    cleaned = platform_id_clean(platform_id)
    erasure = _erase(study=study, rows=Q(worker_id=cleaned))
    if not erasure.participants:
        raise RequestRefused(NOT_FOUND)
    audit_record(study=study, action=DataAudit.Action.ERASURE, user=user, detail=erasure.summary())
    return erasure


@transaction.atomic
def participant_withdraw(*, participant: Participant) -> Erasure:
    """Erase the participation of a participant who withdrew through their own link."""
    erasure = _erase(study=participant.study, rows=Q(pk=participant.pk))
    if not erasure.participants:
        raise Withdrawn()
    audit_record(
        study=participant.study,
        action=DataAudit.Action.WITHDRAWAL,
        actor=PARTICIPANT,
        detail=erasure.summary(),
    )
    return erasure
