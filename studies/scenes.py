"""Write a study's scene image: the first upload, and a replacement that keeps the hotspots."""

from dataclasses import dataclass
from datetime import timedelta
from pathlib import PurePosixPath

from django.contrib.auth.models import AbstractBaseUser
from django.core.exceptions import ValidationError
from django.core.files.base import ContentFile
from django.core.files.storage import default_storage
from django.db import transaction
from django.utils import timezone

from studies.images import ImageError, image_check
from studies.models import Scene, Study
from studies.protection import material_change_record

# A replacement waiting for the researcher's confirmation is not study media yet: it is kept
# here, a folder the media view never serves, one file per study (named after its id).
PENDING_FOLDER = "scene-replacements"
# A replacement nobody confirmed or cancelled within this long is abandoned and deleted.
PENDING_MAX_AGE = timedelta(days=1)


@dataclass(frozen=True)
class SceneUpload:
    """An uploaded image that passed the checks, with its intrinsic size."""

    name: str
    data: bytes
    width: int
    height: int


@dataclass(frozen=True)
class Replacement:
    """What replacing a scene does to its hotspots, shown before the researcher confirms."""

    old_width: int
    old_height: int
    new_width: int
    new_height: int
    n_hotspots: int

    @property
    def scale_x(self) -> float:
        return self.new_width / self.old_width

    @property
    def scale_y(self) -> float:
        return self.new_height / self.old_height

    @property
    def aspect_changes(self) -> bool:
        """Whether the shapes stretch: the two images differ in aspect ratio by over 0.5 %."""
        return abs(self.scale_x / self.scale_y - 1) > 0.005


def scene_upload_check(*, name: str, data: bytes) -> SceneUpload:
    """Return the upload with its size, or raise ValidationError saying what is wrong."""
    safe_name = PurePosixPath(name.replace("\\", "/")).name or "scene"
    try:
        width, height = image_check(data, safe_name)
    except ImageError as error:
        raise ValidationError({"image": [str(error)]}) from None
    return SceneUpload(name=safe_name, data=data, width=width, height=height)


def scene_replacement(*, study: Study, upload: SceneUpload) -> Replacement | None:
    """Return what replacing the study's scene with upload changes, or None if it has none."""
    scene = Scene.objects.filter(study=study).first()
    if scene is None:
        return None
    return Replacement(
        old_width=scene.width,
        old_height=scene.height,
        new_width=upload.width,
        new_height=upload.height,
        n_hotspots=study.scene_objects.exclude(polygon=[]).count(),
    )


@transaction.atomic
def scene_set(
    *, study: Study, user: AbstractBaseUser, upload: SceneUpload, confirmed: bool = False
) -> Scene:
    """Store upload as the study's scene; replacing one needs confirmed=True.

    Hotspots are stored normalised to the image (0..1), so they are kept as they are: the old
    image is stretched onto the new one, a point 10 % from the left edge stays 10 % from it,
    and in pixels every x scales by new/old width and every y by new/old height.
    """
    scene = Scene.objects.select_for_update().filter(study=study).first()
    if scene is not None and not confirmed:
        raise ValidationError(
            {"confirm": ["Confirm the replacement: tick the box to keep the hotspots, stretched."]}
        )
    old_name = scene.image.name if scene is not None else None
    if scene is None:
        scene = Scene(study=study)
    scene.width, scene.height = upload.width, upload.height
    # FileField.save writes through the storage, which picks a free name and saves the row.
    scene.image.save(upload.name, ContentFile(upload.data), save=True)
    if old_name and old_name != scene.image.name:
        storage = scene.image.storage
        # Only once the new row is committed is the old file no longer referred to.
        transaction.on_commit(lambda: storage.delete(old_name))
        material_change_record(
            study=study,
            user=user,
            what=f"scene replaced by {upload.name} ({upload.width} x {upload.height} px)",
        )
    else:
        material_change_record(
            study=study,
            user=user,
            what=f"scene {upload.name} ({upload.width} x {upload.height} px)",
        )
    return scene


def _pending_names(study_id: int | None = None) -> list[str]:
    """Return the stored names of waiting replacements: the study's, or every study's."""
    try:
        _, files = default_storage.listdir(PENDING_FOLDER)
    except FileNotFoundError:
        return []
    prefix = f"{study_id}-" if study_id is not None else ""
    return [f"{PENDING_FOLDER}/{name}" for name in files if name.startswith(prefix)]


def scene_pending_store(*, study: Study, upload: SceneUpload) -> str:
    """Keep upload until it is confirmed or cancelled; return its stored name.

    It supersedes the study's earlier waiting replacement, and any study's abandoned ones (older
    than PENDING_MAX_AGE) are deleted on the way.
    """
    scene_pending_drop(study=study)
    stale = timezone.now() - PENDING_MAX_AGE
    for name in _pending_names():
        if default_storage.get_modified_time(name) < stale:
            default_storage.delete(name)
    return default_storage.save(
        f"{PENDING_FOLDER}/{study.pk}-{upload.name}", ContentFile(upload.data)
    )


def scene_pending_drop(*, study: Study) -> None:
    """Delete the study's waiting replacement, if it has one."""
    for name in _pending_names(study.pk):
        default_storage.delete(name)
