"""Importing cue tiers from ELAN or TextGrid: the upload kept as a draft, then its mapping confirmed."""

from collections.abc import Mapping
from dataclasses import dataclass
from datetime import timedelta
from pathlib import PurePosixPath

from django.contrib.auth.models import AbstractBaseUser
from django.core.exceptions import ValidationError
from django.db import transaction
from django.utils import timezone

from annotator import cue_selectors
from annotator.cues import cue_kinds_ensure
from annotator.models import Cue, CueImportDraft, CueKind, CueSource
from studies.models import Monologue, SceneObject
from studies.timing_files import END_SLACK_SECONDS, Tier, TimingRefused, tiers_read

FILE_NAME_MAX_LENGTH = CueSource._meta.get_field("imported_name").max_length
# A tier with more different values than this is no cue tier (a words tier): it can only be
# ignored, which keeps the mapping page one a person can fill in.
MAX_CUE_TIER_VALUES = 60
# More cues than this from one file is no annotation of one monologue by hand.
MAX_IMPORTED_CUES = 10_000
# A draft nobody confirmed is removed when the next upload comes, after this long.
DRAFT_LIFETIME = timedelta(days=1)

NO_RECORDING = "The monologue has no recording: cues are intervals of its recording."
NO_FILE_NAME = "The file has no name."


@dataclass(frozen=True)
class TierPlan:
    """One tier of a draft as its mapping shows it: its values and the kind its name suggests."""

    index: int
    name: str
    n_intervals: int
    values: tuple[str, ...]
    suggested_kind: int | None
    mappable: bool


@dataclass(frozen=True)
class ValuePlan:
    """One distinct value of a draft's mappable tiers: where it occurs, the object it names."""

    index: int
    value: str
    tiers: tuple[str, ...]
    tier_indexes: tuple[int, ...]
    n_intervals: int
    suggested_object: int | None


@dataclass(frozen=True)
class ImportPlan:
    """What the mapping page of a draft asks: a kind per tier, an object per value."""

    draft: CueImportDraft
    tiers: tuple[TierPlan, ...]
    values: tuple[ValuePlan, ...]
    kinds: tuple[CueKind, ...]
    objects: tuple[SceneObject, ...]
    replaces: CueSource | None

    @property
    def unmatched(self) -> list[ValuePlan]:
        """Return the values that name no object: the ones a person must map by hand."""
        return [v for v in self.values if v.suggested_object is None]


@dataclass(frozen=True)
class ImportResult:
    """A confirmed import: its cue source and how many of its intervals became cues."""

    source: CueSource
    n_cues: int
    n_ignored: int
    replaced: bool


def _file_name(name: str) -> str:
    # The name only: a browser may send a path, and the name is shown and stored as the source.
    base = PurePosixPath(str(name).replace("\\", "/")).name.strip()
    base = "".join(ch for ch in base if ch.isprintable())
    if not base:
        raise ValidationError(NO_FILE_NAME)
    if len(base) > FILE_NAME_MAX_LENGTH:
        raise ValidationError(f"The file's name is longer than {FILE_NAME_MAX_LENGTH} characters.")
    return base


def _tiers(data: bytes, name: str) -> list[Tier]:
    try:
        return tiers_read(data=data, name=name)
    except TimingRefused as error:
        raise ValidationError(f"{name}: {error}.") from None


@transaction.atomic
def cue_import_upload(
    *, monologue: Monologue, user: AbstractBaseUser, file_name: str, data: bytes
) -> CueImportDraft:
    """Keep an ELAN or TextGrid file of cue tiers for its mapping, after reading it through."""
    name = _file_name(file_name)
    if cue_selectors.recording_duration(monologue=monologue) is None:
        raise ValidationError(NO_RECORDING)
    _tiers(data, name)
    cue_kinds_ensure(study=monologue.study)
    CueImportDraft.objects.filter(
        created_at__lt=timezone.now() - DRAFT_LIFETIME
    ).delete()  # nobody came back to map them
    CueImportDraft.objects.filter(monologue=monologue, uploaded_by=user).delete()
    return CueImportDraft.objects.create(
        monologue=monologue, uploaded_by=user, file_name=name, content=bytes(data)
    )


@transaction.atomic
def cue_import_discard(*, draft: CueImportDraft) -> None:
    """Remove a draft without importing it."""
    draft.delete()


def _names(obj: SceneObject) -> set[str]:
    return {" ".join(name.split()).casefold() for name in (obj.slug, obj.label) if name.strip()}


def _suggested_objects(values: list[str], objects: list[SceneObject]) -> dict[str, int | None]:
    by_name: dict[str, set[int]] = {}
    for obj in objects:
        for name in _names(obj):
            by_name.setdefault(name, set()).add(obj.id)
    result = {}
    for value in values:
        found = by_name.get(" ".join(value.split()).casefold(), set())
        # A name two objects share suggests neither: the person decides.
        result[value] = next(iter(found)) if len(found) == 1 else None
    return result


def cue_import_plan(*, draft: CueImportDraft) -> ImportPlan:
    """Return the draft's tiers and values with the kinds and objects their names suggest."""
    study = draft.monologue.study
    kinds = tuple(cue_selectors.cue_kinds_of(study=study))
    objects = list(study.scene_objects.order_by("order"))
    tiers = _tiers(bytes(draft.content), draft.file_name)
    kind_by_name = {kind.name.casefold(): kind.id for kind in kinds}
    tier_plans = []
    occurrences: dict[str, list[str]] = {}
    counts: dict[str, int] = {}
    for index, tier in enumerate(tiers):
        values = tier.values
        mappable = bool(values) and len(values) <= MAX_CUE_TIER_VALUES
        tier_plans.append(
            TierPlan(
                index=index,
                name=tier.name,
                n_intervals=len(tier.intervals),
                values=tuple(values),
                suggested_kind=kind_by_name.get(" ".join(tier.name.split()).casefold())
                if mappable
                else None,
                mappable=mappable,
            )
        )
        if not mappable:
            continue
        for interval in tier.intervals:
            counts[interval.text] = counts.get(interval.text, 0) + 1
            names = occurrences.setdefault(interval.text, [])
            if tier.name not in names:
                names.append(tier.name)
    suggested = _suggested_objects(list(occurrences), objects)
    index_of = {tier.name: tier.index for tier in tier_plans}
    value_plans = tuple(
        ValuePlan(
            index=index,
            value=value,
            tiers=tuple(names),
            tier_indexes=tuple(index_of[name] for name in names),
            n_intervals=counts[value],
            suggested_object=suggested[value],
        )
        for index, (value, names) in enumerate(occurrences.items())
    )
    replaces = CueSource.objects.filter(
        monologue=draft.monologue, annotator__isnull=True, imported_name=draft.file_name
    ).first()
    return ImportPlan(
        draft=draft,
        tiers=tuple(tier_plans),
        values=value_plans,
        kinds=kinds,
        objects=tuple(objects),
        replaces=replaces,
    )


IGNORE = None  # a tier or a value mapped to nothing


@transaction.atomic
def cue_import_confirm(
    *,
    draft: CueImportDraft,
    tier_kinds: Mapping[str, int | None],
    value_objects: Mapping[str, int | None],
    user: AbstractBaseUser,
) -> ImportResult:
    """Store the draft's mapped intervals as one imported cue source, replacing one of its name.

    tier_kinds: per tier name a kind's id or None (ignore); value_objects: per value an
    object's id or None (ignore). Every tier needs a choice and every value of a used tier one
    too; raise ValidationError naming each that lacks it, and store nothing.
    """
    # The monologue's row is locked so that two confirmations of one file name cannot both
    # find no source to replace.
    monologue = Monologue.objects.select_for_update().get(pk=draft.monologue_id)
    draft = CueImportDraft.objects.filter(pk=draft.pk).first()
    if draft is None:
        raise ValidationError("This upload has been imported or discarded already.")
    plan = cue_import_plan(draft=draft)
    kinds = {kind.id: kind for kind in plan.kinds}
    objects = {obj.id: obj for obj in plan.objects}
    problems = []
    used: dict[str, CueKind] = {}
    for tier in plan.tiers:
        if not tier.mappable:
            if tier_kinds.get(tier.name) is not None:
                problems.append(
                    f"The tier “{tier.name}” has {len(tier.values)} different values: it is no "
                    "cue tier and can only be ignored."
                )
            continue
        if tier.name not in tier_kinds:
            problems.append(f"Choose a cue kind or “ignore” for the tier “{tier.name}”.")
            continue
        chosen = tier_kinds[tier.name]
        if chosen is IGNORE:
            continue
        if chosen not in kinds:
            problems.append(f"The tier “{tier.name}” is mapped to a kind this study does not have.")
            continue
        used[tier.name] = kinds[chosen]
    if not used and not problems:
        problems.append("Map at least one tier to a cue kind: every tier is ignored.")
    unmapped = []
    for value in plan.values:
        if not any(name in used for name in value.tiers):
            continue
        if value.value not in value_objects:
            unmapped.append(value.value)
        elif value_objects[value.value] is not IGNORE and value_objects[value.value] not in objects:
            problems.append(f"The value “{value.value}” is mapped to an object of another study.")
    if unmapped:
        listed = ", ".join(f"“{v}”" for v in unmapped)
        problems.append(
            f"Choose an object or “ignore” for every value of the tiers used; not yet: {listed}."
        )
    if problems:
        raise ValidationError(problems)

    duration = cue_selectors.recording_duration(monologue=monologue)
    if duration is None:
        raise ValidationError(NO_RECORDING)
    cues = []
    ignored = 0
    for tier in _tiers(bytes(draft.content), draft.file_name):
        kind = used.get(tier.name)
        if kind is None:
            continue
        for interval in tier.intervals:
            object_id = value_objects[interval.text]
            if object_id is IGNORE:
                ignored += 1
                continue
            if interval.end > duration + END_SLACK_SECONDS:
                problems.append(
                    f"The interval “{interval.text}” of the tier “{tier.name}” "
                    f"({interval.start:.3f}\u2013{interval.end:.3f} s) ends after the recording "
                    f"({duration:.3f} s)."
                )
                continue
            end = min(interval.end, duration)
            if interval.start >= end:
                problems.append(
                    f"The interval “{interval.text}” of the tier “{tier.name}” starts at the "
                    f"recording's end ({duration:.3f} s)."
                )
                continue
            cues.append((kind, objects[object_id], interval.start, end))
    if problems:
        raise ValidationError(problems[:10])
    if not cues:
        raise ValidationError("Nothing to import: every value of the tiers used is ignored.")
    if len(cues) > MAX_IMPORTED_CUES:
        raise ValidationError(
            f"The tiers used hold {len(cues)} intervals to import; at most {MAX_IMPORTED_CUES}."
        )
    replaced = plan.replaces is not None
    if replaced:
        plan.replaces.delete()
    source = CueSource.objects.create(
        monologue=monologue,
        imported_name=draft.file_name,
        imported_by=user,
        imported_at=timezone.now(),
    )
    Cue.objects.bulk_create(
        Cue(source=source, kind=kind, scene_object=obj, start_seconds=start, end_seconds=end)
        for kind, obj, start, end in cues
    )
    draft.delete()
    return ImportResult(source=source, n_cues=len(cues), n_ignored=ignored, replaced=replaced)


@transaction.atomic
def cue_import_remove(*, source: CueSource) -> None:
    """Remove an imported cue source with its cues."""
    if source.annotator_id is not None:
        raise ValidationError("Only an imported cue source can be removed here.")
    source.delete()
