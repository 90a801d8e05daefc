"""Writes of a study as a whole: create, edit its texts, duplicate its material, delete it."""

from collections.abc import Callable
from pathlib import PurePosixPath
from typing import Any

from django.contrib.auth.models import AbstractBaseUser
from django.core.files.base import ContentFile
from django.db import transaction
from django.db.models import FileField
from django.db.models.deletion import Collector
from django.db.models.fields.files import FieldFile

from studies.memberships import study_owner_give
from studies.models import (
    DistractorScene,
    LexiconEntry,
    Monologue,
    ProbePoint,
    Recording,
    Scene,
    SceneObject,
    Study,
    Utterance,
    Word,
)
from studies.protection import material_change_record
from studies.steps import probe_offsets

# The texts a researcher edits on the study's page, in the order the form shows them.
TEXT_FIELDS = ("title", "description", "consent_text", "guidelines")
TEXT_NAMES = {
    "title": "title",
    "description": "description",
    "consent_text": "consent text",
    "guidelines": "annotation guidelines",
}

# Other apps' per-study settings (survey settings, annotation settings) are copied by the
# function each registers here in its AppConfig.ready(): studies may not import them.
_copiers: list[Callable[..., None]] = []


def register_duplicate_copier(copier: Callable[..., None]) -> None:
    """Add copier(source=, copy=) to what study_duplicate runs after copying the material."""
    if copier not in _copiers:
        _copiers.append(copier)


@transaction.atomic
def study_create(
    *,
    slug: str,
    title: str,
    description: str = "",
    consent_text: str = "",
    guidelines: str = "",
    owner: AbstractBaseUser | None = None,
) -> Study:
    """Create an empty study (a draft) with its texts, owned by owner."""
    study = Study.objects.create(
        slug=slug,
        title=title,
        description=description,
        consent_text=consent_text,
        guidelines=guidelines,
    )
    study_owner_give(study=study, owner=owner)
    return study


@transaction.atomic
def study_texts_update(*, study: Study, user: Any, **texts: str) -> list[str]:
    """Set the study's title, description, consent text and guidelines; return what changed."""
    unknown = set(texts) - set(TEXT_FIELDS)
    if unknown:
        raise TypeError(f"Not a text of a study: {sorted(unknown)}")
    changed = [name for name, value in texts.items() if getattr(study, name) != value]
    if not changed:
        return []
    for name in changed:
        setattr(study, name, texts[name])
    study.save(update_fields=changed)
    material_change_record(
        study=study, user=user, what="Edited the " + ", ".join(TEXT_NAMES[n] for n in changed)
    )
    return changed


def _copy_file(source: FieldFile, target: FieldFile, saved: list[FieldFile]) -> None:
    """Copy the stored file of source into target through the storage (a new file of its own)."""
    with source.open("rb") as stream:
        data = stream.read()
    target.save(PurePosixPath(source.name).name, ContentFile(data), save=False)
    saved.append(target)


_WORD_FIELDS = (
    "index", "text", "char_start", "char_end", "start_seconds", "end_seconds",
    "start_corrected", "end_corrected",
)  # fmt: skip
# What a copied recording keeps: its file's kind and length, and its alignment's outcome.
_RECORDING_FIELDS = (
    "kind", "duration_seconds", "status", "source", "beam", "score", "error", "problems",
    "aligned_at", "duration_ms",
)  # fmt: skip


def _word_fields(word: Word) -> dict[str, Any]:
    return {name: getattr(word, name) for name in _WORD_FIELDS}


def _recording_copy(monologue: Monologue, copy: Monologue, saved: list[FieldFile]) -> None:
    """Copy a monologue's recording with its alignment (its words are copied with them)."""
    recording = Recording.objects.filter(monologue=monologue).first()
    if recording is None:
        return
    fields = {name: getattr(recording, name) for name in _RECORDING_FIELDS}
    if recording.is_pending:
        # Its worker aligns the original: the copy's alignment is left to Align again.
        fields |= {"status": Recording.Status.FAILED, "error": "Copied before it was aligned."}
    new = Recording(monologue=copy, **fields)
    _copy_file(recording.file, new.file, saved)
    new.save()


@transaction.atomic
def study_duplicate(
    *, study: Study, slug: str, title: str, owner: AbstractBaseUser | None = None
) -> Study:
    """Copy study's material and settings into a new draft owned by owner; no data comes along."""
    saved: list[FieldFile] = []
    try:
        copy = Study.objects.create(
            slug=slug,
            title=title,
            description=study.description,
            consent_text=study.consent_text,
            guidelines=study.guidelines,
        )
        study_owner_give(study=copy, owner=owner)
        scene = getattr(study, "scene", None)
        if scene is not None:
            new_scene = Scene(study=copy, width=scene.width, height=scene.height)
            _copy_file(scene.image, new_scene.image, saved)
            new_scene.save()
        SceneObject.objects.bulk_create(
            SceneObject(
                study=copy,
                slug=o.slug,
                label=o.label,
                colour=o.colour,
                order=o.order,
                aliases=o.aliases,
                polygon=o.polygon,
            )
            for o in study.scene_objects.order_by("order")
        )
        probes = probe_offsets(study=study)
        for monologue in study.monologues.order_by("order").prefetch_related("utterances"):
            new_monologue = Monologue.objects.create(
                study=copy,
                slug=monologue.slug,
                title=monologue.title,
                description=monologue.description,
                order=monologue.order,
            )
            for utterance in sorted(monologue.utterances.all(), key=lambda u: u.order):
                new_utterance = Utterance(
                    monologue=new_monologue, order=utterance.order, text=utterance.text
                )
                if utterance.audio:
                    _copy_file(utterance.audio, new_utterance.audio, saved)
                if utterance.audio_universal:
                    _copy_file(utterance.audio_universal, new_utterance.audio_universal, saved)
                new_utterance.start_seconds = utterance.start_seconds
                new_utterance.end_seconds = utterance.end_seconds
                new_utterance.save()
                Word.objects.bulk_create(
                    Word(utterance=new_utterance, **_word_fields(word))
                    for word in utterance.words.all()
                )
                ProbePoint.objects.bulk_create(
                    ProbePoint(utterance=new_utterance, offset=offset)
                    for offset in probes.get(utterance.id, [])
                )
            _recording_copy(monologue, new_monologue, saved)
        LexiconEntry.objects.bulk_create(
            LexiconEntry(study=copy, word=e.word, pronunciation=e.pronunciation)
            for e in study.lexicon.all()
        )
        for distractor in study.distractors.order_by("order"):
            new_distractor = DistractorScene(
                study=copy, label=distractor.label, order=distractor.order
            )
            _copy_file(distractor.image, new_distractor.image, saved)
            new_distractor.save()
        for copier in _copiers:
            copier(source=study, copy=copy)
    except BaseException:
        # The rows roll back with the transaction; the copied files must be removed by hand.
        for field_file in saved:
            field_file.storage.delete(field_file.name)
        raise
    return copy


def study_files(study: Study) -> list[tuple[Any, str]]:
    """Return (storage, name) of every file stored for study's rows and the rows they cascade to."""
    # The deletion collector finds every row of every app that goes with the study, so this
    # module needs to know none of the other apps' models (cells' cut prefixes, screen sounds).
    collector = Collector(using="default")
    collector.collect([study])
    rows: list[Any] = [row for instances in collector.data.values() for row in instances]
    rows += [row for queryset in collector.fast_deletes for row in queryset]
    files = []
    for row in rows:
        for field in row._meta.fields:
            if isinstance(field, FileField):
                field_file = getattr(row, field.attname)
                if field_file:
                    files.append((field_file.storage, field_file.name))
    return files


@transaction.atomic
def study_delete(*, study: Study) -> int:
    """Delete study with every row that belongs to it, and its stored files once committed."""
    files = study_files(study)
    study.delete()

    def delete_files() -> None:
        for storage, name in files:
            storage.delete(name)

    transaction.on_commit(delete_files)
    return len(files)
