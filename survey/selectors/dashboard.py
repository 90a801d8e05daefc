"""Reads of the researcher's dashboard: the cells, their loads and the study's numbers."""

from datetime import datetime
from typing import Any

from django.db.models import Count, Q
from django.utils import timezone

from studies.models import Study
from studies.steps import Step, study_steps
from survey.models import (
    FINISHED_STATES,
    SCREEN_STATES,
    SCREENS_OF,
    Cell,
    DeclineCount,
    Participant,
    Screen,
    State,
)
from survey.screens import screen_outcomes
from survey.selectors.settings import prolific_warnings, survey_settings_for


def cell_loads(*, study: Study, now: datetime) -> dict[int, int]:
    """Return per cell id the valid completions plus live reservations that balance counts."""
    counted = Participant.objects.filter(study=study, is_test=False, cell__isnull=False).filter(
        Q(state=State.COMPLETED, attention_passed=True)
        | (~Q(state__in=FINISHED_STATES) & Q(reserved_until__gt=now))
    )
    return dict(counted.values("cell").annotate(n=Count("pk")).values_list("cell", "n"))


def cell_table(*, study: Study, now: datetime | None = None) -> list[dict[str, Any]]:
    """Return per active cell: target, valid, excluded, in progress, expired, technical problems.

    Test runs are never counted; a technical problem is neither in progress nor expired.
    """
    now = now or timezone.now()
    settings = survey_settings_for(study=study)
    counted = Q(participants__is_test=False)
    completed = counted & Q(participants__state=State.COMPLETED)
    open_ = counted & ~Q(participants__state__in=FINISHED_STATES)
    cells = (
        Cell.objects.filter(study=study, active=True)
        .select_related("monologue")
        .annotate(
            valid=Count("participants", filter=completed & Q(participants__attention_passed=True)),
            excluded=Count(
                "participants", filter=completed & Q(participants__attention_passed=False)
            ),
            in_progress=Count(
                "participants", filter=open_ & Q(participants__reserved_until__gt=now)
            ),
            expired=Count("participants", filter=open_ & Q(participants__reserved_until__lte=now)),
            technical=Count(
                "participants", filter=counted & Q(participants__state=State.TECHNICAL_PROBLEM)
            ),
        )
    )
    # Where a prefix ends inside an utterance, the dashboard says after which words.
    inner = {
        (slug, step.number): step
        for slug, steps in study_steps(study=study).items()
        if not all(s.ends_utterance for s in steps)
        for step in steps
    }
    return [
        {
            "cell": cell,
            "label": str(cell),
            "ends": _step_end_words(inner.get((cell.monologue.slug, cell.prefix))),
            "target": settings.target_per_cell,
            "valid": cell.valid,
            "excluded": cell.excluded,
            "in_progress": cell.in_progress,
            "expired": cell.expired,
            "technical": cell.technical,
            "missing": max(0, settings.target_per_cell - cell.valid),
        }
        for cell in cells
    ]


def _step_end_words(step: Step | None, words: int = 3) -> str:
    """Return the last words of the prefix ending with step ("…fill it"), or "" for none."""
    if step is None:
        return ""
    before = step.text[: step.end].split()
    more = len(before) > words or step.number > 1  # earlier words or steps come before
    return ("…" if more else "") + " ".join(before[-words:])


def dashboard(*, study: Study, now: datetime | None = None) -> dict[str, Any]:
    """Return everything the researcher's live dashboard shows for study."""
    now = now or timezone.now()
    cells = cell_table(study=study, now=now)
    totals = {
        key: sum(row[key] for row in cells)
        for key in ("target", "valid", "excluded", "in_progress", "expired", "technical", "missing")
    }
    people = Participant.objects.filter(study=study)
    declines = DeclineCount.objects.filter(study=study).values_list("count", flat=True).first()
    recent = list(people.select_related("cell__monologue").order_by("-last_seen_at", "-pk")[:15])
    exclusion_reasons = []
    failed_attention = people.filter(
        is_test=False, state=State.COMPLETED, attention_passed=False
    ).count()
    if failed_attention:
        exclusion_reasons.append(
            ("Failed the attention check (scene not recognised)", failed_attention)
        )
    technical = people.filter(is_test=False, state=State.TECHNICAL_PROBLEM).count()
    if technical:
        exclusion_reasons.append(
            ("Technical problem (the recording could not be played)", technical)
        )
    screened_out = people.filter(is_test=False, state=State.SCREENED_OUT).count()
    if screened_out:
        exclusion_reasons.append(
            ("Failed the headphone test (left before the study, never counted)", screened_out)
        )
    test_runs = people.filter(is_test=True).count()
    if test_runs:
        exclusion_reasons.append(("Researcher test runs (never counted)", test_runs))
    return {
        "cells": cells,
        "totals": totals,
        "at_consent": people.filter(is_test=False, state=State.CONSENT).count(),
        "audio_check": people.filter(is_test=False, state=State.AUDIO_CHECK).count(),
        "screening": people.filter(
            is_test=False, state__in=[State.CALIBRATION, *SCREEN_STATES.values()]
        ).count(),
        "screens": [
            {"screen": Screen(screen).label, "key": screen, **counts}
            for screen, counts in screen_outcomes(study=study).items()
            if screen in SCREENS_OF[survey_settings_for(study=study).headphone_screen]
            or counts["passed"]
            or counts["failed"]
        ],
        "declines": declines or 0,
        "simulated": people.filter(is_simulated=True).count(),
        "imported": people.filter(is_imported=True).count(),
        "recent": recent,
        "exclusion_reasons": exclusion_reasons,
        "warnings": prolific_warnings(settings=survey_settings_for(study=study)),
        "now": now,
    }
