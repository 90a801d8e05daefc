"""Write operations of the cue layer: cue kinds, cues (with undo), the layers setting."""

import math
from collections.abc import Iterable
from typing import Any

from django.contrib.auth.models import AbstractBaseUser
from django.core.exceptions import PermissionDenied, ValidationError
from django.db import transaction
from django.db.models import Max

from annotator import cue_selectors, selectors
from annotator.models import AnnotationSettings, Cue, CueKind, CueSource, MentionAction
from annotator.services import _log, _open_submission
from studies.models import Monologue, SceneObject, Study

KIND_NAME_MAX_LENGTH = CueKind._meta.get_field("name").max_length
NO_CUE_LAYER = "Cues are not annotated in this study."
NOT_A_CUE_ANNOTATOR = "You do not annotate cues in this study."
NO_RECORDING = "This monologue has no recording to mark cues on."
NOT_YOUR_CUE = "This is not your cue."
UNKNOWN_KIND = "Unknown cue kind for this study."
UNKNOWN_OBJECT = "Unknown object for this study."
NOT_A_NUMBER = "A cue's start and end must be numbers of seconds."
STARTS_BEFORE_ZERO = "A cue cannot start before the recording does (0 s)."
ENDS_BEFORE_START = "A cue must end after it starts."


def cue_snapshot(cue: Cue) -> dict[str, Any]:
    """Return the JSON-safe state of a cue that undo and redo restore."""
    return {
        "id": cue.id,
        "source": cue.source_id,
        "kind": cue.kind_id,
        "object": cue.scene_object_id,
        "start": cue.start_seconds,
        "end": cue.end_seconds,
    }


@transaction.atomic
def cue_kinds_ensure(*, study: Study) -> list[CueKind]:
    """Give study the kinds gaze and gesture when it lacks them; return its kinds in order."""
    names = set(CueKind.objects.filter(study=study).values_list("name", flat=True))
    missing = [
        CueKind(study=study, name=name, counts_as=counts_as, position=position)
        for position, (name, counts_as) in enumerate(cue_selectors.DEFAULT_CUE_KINDS)
        if name not in names
    ]
    if missing:
        CueKind.objects.bulk_create(missing, ignore_conflicts=True)
    return list(cue_selectors.cue_kinds_of(study=study))


@transaction.atomic
def cue_kind_add(*, study: Study, name: str, counts_as: str) -> CueKind:
    """Add a kind of cue to the study ("holds up"), counting as gaze or gesture."""
    name = " ".join(name.split()).lower()
    if not name:
        raise ValidationError("Name the kind of cue.")
    if len(name) > KIND_NAME_MAX_LENGTH:
        raise ValidationError(
            f"A cue kind's name may be at most {KIND_NAME_MAX_LENGTH} characters."
        )
    if counts_as not in CueKind.CountsAs.values:
        raise ValidationError("A cue kind counts as gaze or as gesture.")
    cue_kinds_ensure(study=study)
    if CueKind.objects.filter(study=study, name=name).exists():
        raise ValidationError(f"The study already has the cue kind {name!r}.")
    last = CueKind.objects.filter(study=study).aggregate(last=Max("position"))["last"]
    return CueKind.objects.create(
        study=study, name=name, counts_as=counts_as, position=(last or 0) + 1
    )


@transaction.atomic
def cue_kind_remove(*, study: Study, kind: CueKind) -> None:
    """Remove a kind the study added, when no cue has it."""
    if kind.study_id != study.id:
        raise ValidationError(UNKNOWN_KIND)
    if kind.name in dict(cue_selectors.DEFAULT_CUE_KINDS):
        raise ValidationError(f"Every study has the cue kind {kind.name!r}.")
    if Cue.objects.filter(kind=kind).exists():
        raise ValidationError(f"Cues of the kind {kind.name!r} exist; it cannot be removed.")
    kind.delete()


def _open_cue_layer(*, annotator: AbstractBaseUser, monologue: Monologue) -> float:
    """Check that annotator may mark cues on monologue now; return the recording's duration."""
    _open_submission(annotator=annotator, monologue=monologue)
    if not cue_selectors.study_has_cue_layer(study=monologue.study):
        raise PermissionDenied(NO_CUE_LAYER)
    if not cue_selectors.user_annotates_cues(annotator=annotator, study=monologue.study):
        raise PermissionDenied(NOT_A_CUE_ANNOTATOR)
    duration = cue_selectors.recording_duration(monologue=monologue)
    if duration is None:
        raise ValidationError(NO_RECORDING)
    return duration


def _checked_kind(*, study: Study, kind_id: int) -> CueKind:
    kind = CueKind.objects.filter(study=study, id=kind_id).first()
    if kind is None:
        raise ValidationError(UNKNOWN_KIND)
    return kind


def _checked_object(*, study: Study, object_id: int) -> SceneObject:
    found = SceneObject.objects.filter(study=study, id=object_id).first()
    if found is None:
        raise ValidationError(UNKNOWN_OBJECT)
    return found


def _check_times(*, start: float, end: float, duration: float) -> None:
    """Raise ValidationError unless 0 <= start < end <= duration."""
    if not (math.isfinite(start) and math.isfinite(end)):
        raise ValidationError(NOT_A_NUMBER)
    if start < 0:
        raise ValidationError(STARTS_BEFORE_ZERO)
    if not start < end:
        raise ValidationError(ENDS_BEFORE_START)
    if end > duration:
        raise ValidationError(
            f"The cue ends at {end:.3f} s, after the recording's end ({duration:.3f} s)."
        )


@transaction.atomic
def cue_create(
    *,
    annotator: AbstractBaseUser,
    monologue: Monologue,
    kind_id: int,
    object_id: int,
    start: float,
    end: float,
) -> Cue:
    """Store a cue of annotator on monologue after checking the layer, kind, object and times."""
    duration = _open_cue_layer(annotator=annotator, monologue=monologue)
    kind = _checked_kind(study=monologue.study, kind_id=kind_id)
    scene_object = _checked_object(study=monologue.study, object_id=object_id)
    _check_times(start=start, end=end, duration=duration)
    source, _ = CueSource.objects.get_or_create(monologue=monologue, annotator=annotator)
    cue = Cue.objects.create(
        source=source, kind=kind, scene_object=scene_object, start_seconds=start, end_seconds=end
    )
    cue.history = _log(
        annotator=annotator,
        monologue=monologue,
        kind=MentionAction.Kind.CREATE,
        layer=MentionAction.Layer.CUE,
        before=None,
        after=cue_snapshot(cue),
    ).history
    return cue


def _own(*, annotator: AbstractBaseUser, cue: Cue) -> Monologue:
    """Return the cue's monologue, refusing a cue that is not the annotator's own."""
    if cue.source.annotator_id != annotator.pk:
        raise PermissionDenied(NOT_YOUR_CUE)
    return cue.source.monologue


@transaction.atomic
def cue_update(
    *,
    annotator: AbstractBaseUser,
    cue: Cue,
    kind_id: int | None = None,
    object_id: int | None = None,
    start: float | None = None,
    end: float | None = None,
) -> Cue:
    """Change a cue's kind, target object and/or times."""
    monologue = _own(annotator=annotator, cue=cue)
    duration = _open_cue_layer(annotator=annotator, monologue=monologue)
    before = cue_snapshot(cue)
    if kind_id is not None:
        cue.kind = _checked_kind(study=monologue.study, kind_id=kind_id)
    if object_id is not None:
        cue.scene_object = _checked_object(study=monologue.study, object_id=object_id)
    new_start = cue.start_seconds if start is None else start
    new_end = cue.end_seconds if end is None else end
    _check_times(start=new_start, end=new_end, duration=duration)
    cue.start_seconds, cue.end_seconds = new_start, new_end
    cue.save()
    after = cue_snapshot(cue)
    if after != before:
        _log(
            annotator=annotator,
            monologue=monologue,
            kind=MentionAction.Kind.UPDATE,
            layer=MentionAction.Layer.CUE,
            before=before,
            after=after,
        )
    return cue


@transaction.atomic
def cue_delete(*, annotator: AbstractBaseUser, cue: Cue) -> None:
    """Delete one of the annotator's cues."""
    monologue = _own(annotator=annotator, cue=cue)
    _open_cue_layer(annotator=annotator, monologue=monologue)
    before = cue_snapshot(cue)
    cue.delete()
    _log(
        annotator=annotator,
        monologue=monologue,
        kind=MentionAction.Kind.DELETE,
        layer=MentionAction.Layer.CUE,
        before=before,
        after=None,
    )


@transaction.atomic
def cue_layers_update(
    *,
    study: Study,
    layers: str,
    cue_annotators_mode: str,
    cue_annotator_ids: Iterable[int] = (),
) -> AnnotationSettings:
    """Store which layers the study's annotators do and who of them marks cues."""
    if layers not in AnnotationSettings.Layers.values:
        raise ValidationError(f"Unknown annotation layers {layers!r}.")
    if cue_annotators_mode not in AnnotationSettings.CueAnnotators.values:
        raise ValidationError(f"Unknown choice of cue annotators {cue_annotators_mode!r}.")
    chosen = set(cue_annotator_ids)
    known = {user.id for user in selectors.annotator_users()}
    if chosen - known:
        raise ValidationError(f"Not annotators: {sorted(chosen - known)}.")
    mode = AnnotationSettings.CueAnnotators
    has_cues = layers != AnnotationSettings.Layers.MENTIONS
    if has_cues and cue_annotators_mode == mode.CHOSEN and not chosen:
        raise ValidationError(
            "Choose at least one cue annotator, or let every annotator mark cues."
        )
    study_settings, _ = AnnotationSettings.objects.update_or_create(
        study=study, defaults={"layers": layers, "cue_annotators_mode": cue_annotators_mode}
    )
    study_settings.cue_annotators.set(chosen)
    if has_cues:
        cue_kinds_ensure(study=study)
    return study_settings


def cue_kinds_copy(*, source: Study, copy: Study) -> None:
    """Give the study copy the cue kinds and cue annotators of source (for study_duplicate)."""
    CueKind.objects.bulk_create(
        CueKind(study=copy, name=kind.name, counts_as=kind.counts_as, position=kind.position)
        for kind in cue_selectors.cue_kinds_of(study=source)
    )
    original = AnnotationSettings.objects.filter(study=source).first()
    copied = AnnotationSettings.objects.filter(study=copy).first()
    if original is not None and copied is not None:
        copied.cue_annotators.set(original.cue_annotators.all())
