"""Reads of the cue layer: who marks cues, one's own cues, and step 22's input per monologue."""

from collections import defaultdict
from dataclasses import dataclass

from django.contrib.auth.models import AbstractBaseUser
from django.db.models import Exists, OuterRef, Q, QuerySet

from annotator.models import AnnotationSettings, Cue, CueKind, CueSource, Submission
from annotator.selectors import annotation_settings_for, monologue_is_assigned
from modeling.engine.cues import CueInterval, cue_distributions
from studies.models import Monologue, Study, Word
from studies.steps import Step, monologue_steps, study_steps

# The kinds every study has, in this order (name, counts as); a study may add its own.
DEFAULT_CUE_KINDS = (("gaze", "gaze"), ("gesture", "gesture"))

Layers = AnnotationSettings.Layers


def study_has_cue_layer(*, study: Study) -> bool:
    """Return whether the study's annotators mark cues (alone or beside mentions)."""
    return annotation_settings_for(study=study).layers in (Layers.CUES, Layers.BOTH)


def study_has_mention_layer(*, study: Study) -> bool:
    """Return whether the study's annotators mark mentions (alone or beside cues)."""
    return annotation_settings_for(study=study).layers in (Layers.MENTIONS, Layers.BOTH)


def user_annotates_cues(*, annotator: AbstractBaseUser, study: Study) -> bool:
    """Return whether annotator is one of the study's cue annotators (assignments aside)."""
    found = annotation_settings_for(study=study)
    if found.layers not in (Layers.CUES, Layers.BOTH):
        return False
    if found.cue_annotators_mode == AnnotationSettings.CueAnnotators.ASSIGNED:
        return True
    return found.pk is not None and found.cue_annotators.filter(pk=annotator.pk).exists()


def monologue_cues_allowed(*, annotator: AbstractBaseUser, monologue: Monologue) -> bool:
    """Return whether annotator may mark cues on monologue."""
    return monologue_is_assigned(annotator=annotator, monologue=monologue) and user_annotates_cues(
        annotator=annotator, study=monologue.study
    )


def cue_kinds_of(*, study: Study) -> QuerySet[CueKind]:
    """Return the study's cue kinds in their order."""
    return CueKind.objects.filter(study=study).order_by("position", "id")


def cues_for_monologue(*, annotator: AbstractBaseUser, monologue: Monologue) -> QuerySet[Cue]:
    """Return the annotator's own cues of monologue, by start."""
    return Cue.objects.filter(source__monologue=monologue, source__annotator=annotator).order_by(
        "start_seconds", "end_seconds", "id"
    )


def recording_duration(*, monologue: Monologue) -> float | None:
    """Return the duration of the monologue's recording in seconds, or None without one."""
    recording = getattr(monologue, "recording", None)
    if recording is None or not recording.file:
        return None
    return float(recording.duration_seconds)


def source_key(source: CueSource) -> str:
    """Return the name a cue source goes by in step 22 and the exports."""
    if source.annotator_id is not None:
        return source.annotator.get_username()
    # Two imports of one file name into a monologue stay two cue annotators.
    return f"{source.imported_name}#{source.pk}"


def _counting(sources: QuerySet[CueSource]) -> QuerySet[CueSource]:
    """Keep the sources step 22 counts: imports, and annotators' of a submitted monologue."""
    submitted = Submission.objects.filter(
        monologue_id=OuterRef("monologue_id"),
        annotator_id=OuterRef("annotator_id"),
        state=Submission.State.SUBMITTED,
    )
    return sources.filter(Q(annotator__isnull=True) | Exists(submitted))


def counting_sources(*, monologue: Monologue) -> list[CueSource]:
    """Return the monologue's cue sources that step 22 counts: submitted annotators', imports."""
    found = _counting(CueSource.objects.filter(monologue=monologue))
    return list(found.select_related("annotator").order_by("id"))


@dataclass(frozen=True)
class CueRow:
    """One stored interval with its source's key and its kind's name, for the raw export."""

    monologue: str
    source: str
    kind: str
    counts_as: str
    object: str
    start: float
    end: float


def cue_intervals(*, monologue: Monologue) -> tuple[list[CueInterval], list[str]]:
    """Return step 22's intervals of monologue and its cue annotators' keys (counting ones)."""
    sources = counting_sources(monologue=monologue)
    keys = {source.pk: source_key(source) for source in sources}
    rows = (
        Cue.objects.filter(source_id__in=keys)
        .order_by("source_id", "start_seconds", "end_seconds", "id")
        .values_list(
            "source_id", "scene_object__slug", "kind__counts_as", "start_seconds", "end_seconds"
        )
    )
    intervals = [
        CueInterval(annotator=keys[source_id], object=slug, kind=kind, start=start, end=end)
        for source_id, slug, kind, start, end in rows
    ]
    return intervals, [keys[source.pk] for source in sources]


def step_bounds(
    *, monologue: Monologue, steps: list[Step] | None = None
) -> list[tuple[float, float]]:
    """Return each step's [start, end) in the recording's seconds, step 1 first.

    A step ends where its last word ends (as its prefix does) and starts where the step before
    ends, the first at 0 s; a step whose last word has no time yet is empty at the previous end.
    """
    if steps is None:
        steps = monologue_steps(monologue=monologue)
    words: dict[int, list[tuple[int, float | None]]] = defaultdict(list)
    rows = (
        Word.objects.filter(utterance__monologue=monologue)
        .order_by("utterance_id", "index")
        .values_list("utterance_id", "char_start", "end_seconds")
    )
    for utterance_id, char_start, end_seconds in rows:
        words[utterance_id].append((char_start, end_seconds))
    bounds: list[tuple[float, float]] = []
    previous = 0.0
    for step in steps:
        inside = [end for start, end in words.get(step.utterance_id, []) if start < step.end]
        last = inside[-1] if inside else None
        end = previous if last is None else max(previous, float(last))
        bounds.append((previous, end))
        previous = end
    return bounds


def monologue_has_word_timing(*, monologue: Monologue) -> bool:
    """Return whether monologue has a recording and every one of its words has a time."""
    if recording_duration(monologue=monologue) is None:
        return False
    words = Word.objects.filter(utterance__monologue=monologue)
    return words.exists() and not words.filter(end_seconds__isnull=True).exists()


def cue_table(*, study: Study) -> list[tuple]:
    """Return cues.csv's rows: p_C per monologue x step x object, complete like linguistic.csv."""
    objects = list(study.scene_objects.order_by("order").values_list("slug", flat=True))
    rows: list[tuple] = []
    steps_by_slug = study_steps(study=study)
    for monologue in study.monologues.order_by("order").select_related("recording"):
        steps = steps_by_slug[monologue.slug]
        intervals, annotators = cue_intervals(monologue=monologue)
        distributions = cue_distributions(
            intervals,
            annotators=annotators,
            objects=objects,
            steps=step_bounds(monologue=monologue, steps=steps),
        )
        for step in steps:
            for slug in objects:
                rows.append(
                    (monologue.slug, step.number, slug, *distributions[(step.number, slug)])
                )
    return rows


def cue_rows(*, study: Study) -> list[CueRow]:
    """Return every interval of study's counting cue sources, for the raw export."""
    sources = _counting(CueSource.objects.filter(monologue__study=study)).values("id")
    found = (
        Cue.objects.filter(source_id__in=sources)
        .select_related("source__annotator", "source__monologue", "kind", "scene_object")
        .order_by("source__monologue__order", "source_id", "start_seconds", "end_seconds", "id")
    )
    return [
        CueRow(
            monologue=cue.source.monologue.slug,
            source=source_key(cue.source),
            kind=cue.kind.name,
            counts_as=cue.kind.counts_as,
            object=cue.scene_object.slug,
            start=cue.start_seconds,
            end=cue.end_seconds,
        )
        for cue in found
    ]
