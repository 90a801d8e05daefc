"""Write a study's distractor scenes, the pictures the attention check shows beside the real one."""

from pathlib import PurePosixPath

from django.core.files.base import ContentFile
from django.db import transaction
from django.db.models import Max

from studies.images import ImageError, image_check
from studies.models import DistractorScene, Study
from studies.protection import material_change_record, material_check

MAX_LABEL_CHARS = DistractorScene._meta.get_field("label").max_length


class DistractorRefused(ValueError):
    """An upload that is not an image a study may show, or a bad label; the message says why."""


@transaction.atomic
def distractor_create(
    *, study: Study, data: bytes, name: str, label: str = "", user=None
) -> DistractorScene:
    """Add the image as the study's last distractor scene, checked like every study image."""
    try:
        image_check(data, name)
    except ImageError as error:
        raise DistractorRefused(str(error)) from None
    label = " ".join(label.split()) or PurePosixPath(name).stem[:MAX_LABEL_CHARS]
    if len(label) > MAX_LABEL_CHARS:
        raise DistractorRefused(f"A label may have at most {MAX_LABEL_CHARS} characters.")
    study = Study.objects.select_for_update().get(pk=study.pk)
    order = (study.distractors.aggregate(last=Max("order"))["last"] or 0) + 1
    distractor = DistractorScene(study=study, label=label, order=order)
    suffix = PurePosixPath(name).suffix.lower()
    distractor.image.save(f"distractor-{order}{suffix}", ContentFile(data), save=False)
    distractor.save()
    material_change_record(study=study, user=user, what=f"Added distractor scene {label!r}")
    return distractor


@transaction.atomic
def distractor_delete(*, distractor: DistractorScene, user=None) -> None:
    """Remove a distractor scene, unless participants were shown it in the attention check."""
    study = Study.objects.select_for_update().get(pk=distractor.study_id)
    # The attention check's answer is the position chosen among the pictures shown: removing
    # one would change what a participant at that step chose, and what the others were shown.
    material_check(study=study, change="distractor_delete", target=distractor)
    label, storage, name = distractor.label, distractor.image.storage, distractor.image.name
    distractor.delete()
    transaction.on_commit(lambda: storage.delete(name))
    material_change_record(study=study, user=user, what=f"Removed distractor scene {label!r}")
