"""Write operations of cue agreement: a researcher's decision of a step x object's cue status."""

from django.contrib.auth.models import AbstractBaseUser
from django.core.exceptions import ValidationError
from django.db import transaction

from annotator.models import CueAdjudication
from modeling.engine.cues import CUE_STATUSES
from studies.models import Monologue, SceneObject
from studies.steps import monologue_steps


@transaction.atomic
def cue_adjudication_set(
    *,
    monologue: Monologue,
    step: int,
    scene_object: SceneObject,
    status: str,
    user: AbstractBaseUser | None,
) -> CueAdjudication:
    """Record the cue status of a step x object (an empty status withdraws it), keeping history."""
    if status not in ("", *CUE_STATUSES):
        raise ValidationError(f"Unknown cue status {status!r}; use {', '.join(CUE_STATUSES)}.")
    if monologue.study_id != scene_object.study_id:
        raise ValidationError("The object and the monologue belong to different studies.")
    n_steps = len(monologue_steps(monologue=monologue))
    if not 1 <= step <= n_steps:
        raise ValidationError(f"{monologue.title} has steps 1 to {n_steps}, not {step}.")
    # The monologue's row is locked so that two decisions on one item never both stay current.
    Monologue.objects.select_for_update().filter(pk=monologue.pk).first()
    CueAdjudication.objects.filter(
        monologue=monologue, step=step, scene_object=scene_object, is_current=True
    ).update(is_current=False)
    return CueAdjudication.objects.create(
        monologue=monologue,
        step=step,
        scene_object=scene_object,
        status=status,
        decided_by=user,
        is_current=True,
    )
