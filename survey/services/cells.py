"""Writes of a study's condition cells (monologue x prefix [x order]) and of who fills them."""

import random
from datetime import timedelta
from pathlib import PurePosixPath
from typing import Any

from django.db import transaction
from django.utils import timezone

from studies.audio import stored_audio_duration
from studies.models import Study
from studies.prefixes import cuts_prefixes, prefix_cut, prefix_source, step_end_seconds
from studies.steps import Step, monologue_steps, study_steps
from survey.errors import StepError
from survey.models import Cell, Participant, QuestionOrder, State, SurveyItems, SurveySettings
from survey.selectors.dashboard import cell_loads
from survey.selectors.participants import participant_seed
from survey.services.ratings import rating_source_pick
from survey.services.settings import survey_settings_ensure
from survey.services.steps import step_advance


# Beside the cells it rebuilds rather than in settings.py, which cells_sync imports.
@transaction.atomic
def survey_settings_update(*, study: Study, **fields: Any) -> SurveySettings:
    """Store the study's survey settings, then rebuild its condition cells from them."""
    settings = SurveySettings.objects.select_for_update().filter(study=study).first()
    if settings is None:
        settings = SurveySettings(study=study)
    unknown = set(fields) - {f.name for f in SurveySettings._meta.concrete_fields}
    if unknown or "study" in fields:
        raise TypeError(f"Not a survey setting: {sorted(unknown | ({'study'} & set(fields)))}")
    for name, value in fields.items():
        setattr(settings, name, value)
    settings.save()
    cells_sync(study=study)
    # Imported here: the screening assigns cells, so it imports this module.
    from survey.services.screening import screen_stimuli_ensure

    # Switching a headphone test on (or adding trials) makes its sounds at once.
    screen_stimuli_ensure(study=study)
    return settings


@transaction.atomic
def cells_sync(*, study: Study) -> list[Cell]:
    """Create the study's condition cells (monologue x step [x order]) and return the active ones."""
    settings = survey_settings_ensure(study=study)
    orders = [o.value for o in QuestionOrder] if settings.counterbalance_order else [""]
    wanted: set[int] = set()
    steps = study_steps(study=study)
    for monologue in study.monologues.prefetch_related("utterances"):
        utterances = {u.id: u for u in monologue.utterances.all()}
        cut = cuts_prefixes(monologue, steps[monologue.slug])
        seconds = 0.0
        for step in steps[monologue.slug]:
            if step.ends_utterance:
                seconds += stored_audio_duration(utterances[step.utterance_id].audio) or 0.0
            # A prefix cut from the monologue's recording lasts until its last word ends (0
            # while that is not known); utterance files last as long as they do.
            end = step_end_seconds(monologue, step) if cut else None
            played = end if end is not None else (0.0 if cut else seconds)
            prefix = step.number
            for order in orders:
                cell, _ = Cell.objects.update_or_create(
                    study=study,
                    monologue=monologue,
                    prefix=prefix,
                    question_order=order,
                    defaults={"active": True, "audio_seconds": round(played, 3)},
                )
                wanted.add(cell.pk)
    Cell.objects.filter(study=study).exclude(pk__in=wanted).update(active=False)
    return list(Cell.objects.filter(study=study, active=True))


# Without a savepoint of its own inside a caller's transaction: a refusal here is never caught
# to carry on in that transaction, so the savepoint's two statements would buy nothing.
@transaction.atomic(savepoint=False)
def cell_assign(
    *, participant: Participant, settings: SurveySettings, expected: str, **fields: Any
) -> None:
    """Give participant the least-filled cell (valid completions plus live reservations)."""
    study = participant.study
    # Locking the study's cell rows serialises concurrent assignments on PostgreSQL; SQLite
    # serialises every writer anyway, and the guarded update below keeps each step single.
    cells = list(Cell.objects.select_for_update().filter(study=study, active=True).order_by("pk"))
    if not cells:
        cells = cells_sync(study=study)
        cells = list(
            Cell.objects.select_for_update().filter(study=study, active=True).order_by("pk")
        )
    if not cells:
        raise StepError("This study has no monologues yet; please try again later.")
    now = timezone.now()
    loads = cell_loads(study=study, now=now)
    fewest = min(loads.get(cell.pk, 0) for cell in cells)
    candidates = [cell for cell in cells if loads.get(cell.pk, 0) == fewest]
    rng = random.Random(participant_seed(participant, "cell"))
    cell = rng.choice(candidates)
    order = cell.question_order or rng.choice([o.value for o in QuestionOrder])
    if settings.items != SurveyItems.STATUS:
        fields["rating_source"] = rating_source_pick(participant=participant, cell=cell, now=now)
    step_advance(
        participant,
        expected=expected,
        to=State.MEMORISE,
        cell=cell,
        question_order=order,
        reserved_until=now + timedelta(minutes=settings.reservation_minutes),
        now=now,
        **fields,
    )


def cell_rendition_ensure(*, cell: Cell, steps: list[Step] | None = None) -> Cell:
    """Return cell with its prefix's own rendition, cut once from the recording and kept.

    A cell whose monologue has no timed recording has none (its utterance files are played);
    a rendition cut from an older recording or boundary is made again. steps are the cell's
    monologue's, when the caller has read them already.
    """
    if steps is None:
        steps = monologue_steps(monologue=cell.monologue)
    source = prefix_source(cell.monologue, steps, cell.prefix)
    key = source.key if source is not None else ""
    # Every listening participant passes here: a rendition that is up to date costs no
    # transaction, only the reads that tell so.
    if cell.media_key == key and (not key or cell.media):
        return cell
    with transaction.atomic():
        return _rendition_cut(cell, source, key)


def _rendition_cut(cell: Cell, source, key: str) -> Cell:
    """Cut and store the cell's rendition under its row lock, unless another request just did."""
    # The row lock makes two first participants of a cell cut it once between them.
    locked = Cell.objects.select_for_update().select_related("study", "monologue").get(pk=cell.pk)
    if locked.media_key == key and (not key or locked.media):
        return locked
    old = locked.media.name if locked.media else ""
    locked.media, locked.media_key = "", ""
    if source is not None:
        rendition, info = prefix_cut(source)
        with rendition:
            locked.media.save(
                f"{locked.monologue.slug}-prefix-{locked.prefix}{PurePosixPath(rendition.name).suffix}",
                rendition,
                save=False,
            )
        locked.media_key = key
        locked.audio_seconds = round(info.duration, 3)
    locked.save(update_fields=["media", "media_key", "audio_seconds"])
    if old and old != locked.media.name:
        storage = locked.media.storage
        transaction.on_commit(lambda: storage.delete(old))
    return locked
