"""Refuse removing a distractor scene that participants were shown in the attention check."""

from django.db.models import Q

from studies.protection import DUPLICATE_HINT
from survey.models import Participant, State


def distractor_guard(*, study, change: str, target) -> list[str]:
    """Return why target (a distractor scene) may not be removed, or nothing."""
    if change != "distractor_delete":
        return []
    shown = (
        Participant.objects.filter(study=study, is_test=False)
        .filter(Q(attention_passed__isnull=False) | Q(state=State.ATTENTION))
        .count()
    )
    if not shown:
        return []
    return [
        f"The distractor scene {target.label!r} cannot be removed: {shown} participant(s) were "
        f"shown it in the attention check, whose answers depend on the pictures shown. "
        f"{DUPLICATE_HINT}"
    ]
