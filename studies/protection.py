"""Refuse edits that would invalidate collected data, and log the harmless ones."""

from collections.abc import Callable
from datetime import timedelta
from typing import Any

from django.db.models import Subquery
from django.utils import timezone

from studies.models import Study, StudyChange

# What a guard is asked about; the target is the row the change touches (an Utterance, a
# Monologue whose utterance count or order changes, a SceneObject).
CHANGES = (
    "utterance_text",
    "utterance_audio",
    "monologue_recording",
    "utterance_delete",
    "monologue_delete",
    "monologue_length",
    "utterance_order",
    "object_delete",
    "object_reslug",
    "distractor_delete",
    "probe_points",
)

# The end of every refusal: what the researcher can do instead.
DUPLICATE_HINT = "To change it, duplicate the study (its material, without data) and edit the copy."

# Guards are registered by the apps that hold the data (annotator: mentions; survey:
# participants, answers, assignments), since studies may not import them.
_guards: list[Callable[..., list[str]]] = []


class MaterialProtected(Exception):
    """Raised when a change to the material would invalidate collected data."""

    def __init__(self, problems: list[str]) -> None:
        super().__init__("; ".join(problems))
        self.problems = list(problems)


def register_guard(guard: Callable[..., list[str]]) -> None:
    """Add guard(study=, change=, target=) -> problems to the checks of every material change."""
    if guard not in _guards:
        _guards.append(guard)


def material_check(*, study: Study, change: str, target: Any) -> None:
    """Raise MaterialProtected if any registered guard refuses the change."""
    if change not in CHANGES:
        raise ValueError(f"Unknown material change {change!r}.")
    problems = [
        problem for guard in _guards for problem in guard(study=study, change=change, target=target)
    ]
    if problems:
        raise MaterialProtected(problems)


def material_change_record(*, study: Study, user: Any, what: str) -> None:
    """Record a harmless edit (labels, colours, hotspot shapes, consent text) in the study's change log."""
    # One INSERT is atomic by itself; callers that write more hold their own transaction.
    StudyChange.objects.create(
        study=study,
        user=user if user is not None and user.is_authenticated else None,
        what=what[:500],
    )


def material_change_merge(*, study_id: int, user: Any, what: str, within: timedelta) -> None:
    """Record a harmless edit, or move the same user's same edit made within `within` to now."""
    what, now = what[:500], timezone.now()
    if user is not None and user.is_authenticated:
        # One UPDATE finds the latest such row (the index on study and time serves it) and
        # moves it to now: a run of saves shows as one change, made when the run last saved.
        latest = StudyChange.objects.filter(
            study_id=study_id, user_id=user.pk, what=what, at__gte=now - within
        ).order_by("-at", "-id")
        if StudyChange.objects.filter(pk=Subquery(latest.values("pk")[:1])).update(at=now):
            return
    StudyChange.objects.create(
        study_id=study_id,
        user=user if user is not None and user.is_authenticated else None,
        what=what,
    )
