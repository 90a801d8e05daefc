"""Writes of a study's condition cells (monologue x prefix [x order]) and of who fills them."""

import random
from datetime import timedelta
from typing import Any

from django.db import transaction
from django.utils import timezone

from studies.models import Study
from survey.audio import audio_duration
from survey.errors import StepError
from survey.models import Cell, Participant, QuestionOrder, State, SurveySettings
from survey.selectors import cell_loads, participant_seed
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
    """Create the study's condition cells (monologue x prefix [x order]) and return the active ones."""
    settings = survey_settings_ensure(study=study)
    orders = [o.value for o in QuestionOrder] if settings.counterbalance_order else [""]
    wanted: set[int] = set()
    for monologue in study.monologues.prefetch_related("utterances"):
        utterances = sorted(monologue.utterances.all(), key=lambda u: u.order)
        seconds = 0.0
        for prefix, utterance in enumerate(utterances, start=1):
            seconds += audio_duration(utterance.audio) or 0.0
            for order in orders:
                cell, _ = Cell.objects.update_or_create(
                    study=study,
                    monologue=monologue,
                    prefix=prefix,
                    question_order=order,
                    defaults={"active": True, "audio_seconds": round(seconds, 3)},
                )
                wanted.add(cell.pk)
    Cell.objects.filter(study=study).exclude(pk__in=wanted).update(active=False)
    return list(Cell.objects.filter(study=study, active=True))


@transaction.atomic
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
