"""Refuse edits that would invalidate collected data, and log the harmless ones."""

from collections.abc import Callable
from typing import Any

from django.db import transaction

from studies.models import Study, StudyChange

# What a guard is asked about; the target is the row the change touches (an Utterance, a
# Monologue whose utterance count or order changes, a SceneObject).
CHANGES = (
    "utterance_text",
    "utterance_delete",
    "monologue_delete",
    "monologue_length",
    "utterance_order",
    "object_delete",
    "object_reslug",
    "distractor_delete",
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


@transaction.atomic
def material_change_record(*, study: Study, user: Any, what: str) -> None:
    """Record a harmless edit (labels, colours, hotspot shapes, consent text) in the study's change log."""
    StudyChange.objects.create(
        study=study,
        user=user if user is not None and user.is_authenticated else None,
        what=what[:500],
    )
