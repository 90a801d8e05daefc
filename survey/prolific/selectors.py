"""Reads of a study's Prolific link: its state, its submissions by status, what the app did."""

from collections import Counter
from typing import Any

from django.db.models import Count, Q
from django.utils import timezone

from studies.models import Computation, Study
from survey.models import Cell, Participant, State
from survey.prolific.models import ProlificAction, ProlificLink, ProlificTask
from survey.selectors.dashboard import cell_loads
from survey.selectors.settings import survey_settings_for

# Submissions that hold one of the Prolific study's places; returned, timed-out and rejected
# ones gave theirs back.
HOLDING = ("ACTIVE", "AWAITING REVIEW", "APPROVED")
# Prolific statuses of a published study whose places may still grow.
RECRUITING = ("ACTIVE", "AWAITING REVIEW", "PAUSED")
VALID, EXCLUDED, TECHNICAL, UNFINISHED = "valid", "excluded", "technical", "unfinished"


def prolific_link_for(*, study: Study) -> ProlificLink:
    """Return the study's Prolific link (an unsaved one, without a token, when none is stored)."""
    try:
        return study.prolific_link
    except ProlificLink.DoesNotExist:
        return ProlificLink(study=study, name=study.title[:120])


def prolific_token_set(link: ProlificLink) -> bool:
    """Return whether the study has a Prolific token: the app then recruits on Prolific itself."""
    return bool(link.pk and link.token_encrypted)


def cells_shortfall(*, study: Study) -> tuple[int, int]:
    """Return (places still to fill so every cell reaches its target, active cells)."""
    target = survey_settings_for(study=study).target_per_cell
    loads = cell_loads(study=study, now=timezone.now())
    cells = list(Cell.objects.filter(study=study, active=True).values_list("pk", flat=True))
    return sum(max(0, target - loads.get(pk, 0)) for pk in cells), len(cells)


def prolific_outcomes(*, study: Study, participant_ids: list[str]) -> dict[str, str]:
    """Return per Prolific participant id what their participation came to in the app."""
    rows = Participant.objects.filter(
        study=study, platform=Participant.Platform.PROLIFIC, worker_id__in=participant_ids
    ).values_list("worker_id", "state", "attention_passed", "is_test")
    outcomes = {}
    for worker_id, state, passed, is_test in rows:
        if state == State.COMPLETED and passed and not is_test:
            outcomes[worker_id] = VALID
        elif state == State.COMPLETED:
            outcomes[worker_id] = EXCLUDED
        elif state == State.TECHNICAL_PROBLEM:
            outcomes[worker_id] = TECHNICAL
        else:
            outcomes[worker_id] = UNFINISHED
    return outcomes


def prolific_dashboard(*, study: Study) -> dict[str, Any]:
    """Return what the Prolific page shows: state, places, submissions, the app's actions."""
    link = prolific_link_for(study=study)
    shortfall, cells = cells_shortfall(study=study)
    target = survey_settings_for(study=study).target_per_cell
    data: dict[str, Any] = {
        "link": link,
        "token_set": prolific_token_set(link),
        "shortfall": shortfall,
        "cells": cells,
        "places_wanted": cells * target,
        "target": target,
        "by_status": [],
        "decisions": {},
        "actions": [],
        "task": None,
        "next_review": None,
        "pending": False,
        "needs_review": 0,
    }
    if not link.pk:
        return data
    submissions = link.submissions.all()
    data["by_status"] = sorted(
        submissions.values_list("status").annotate(n=Count("pk")).values_list("status", "n")
    )
    data["decisions"] = Counter(
        dict(
            submissions.exclude(decision="")
            .values_list("decision")
            .annotate(n=Count("pk"))
            .values_list("decision", "n")
        )
    )
    data["needs_review"] = submissions.filter(status="AWAITING REVIEW", decision="").count()
    data["actions"] = list(ProlificAction.objects.filter(link=link).select_related("user")[:40])
    tasks = ProlificTask.objects.filter(link=link)
    upcoming = Q(status=Computation.Status.QUEUED, scheduled_for__isnull=False)
    task = tasks.exclude(upcoming).first()
    data["task"] = task
    data["next_review"] = tasks.filter(upcoming).values_list("scheduled_for", flat=True).first()
    data["pending"] = bool(
        task and task.status in (Computation.Status.QUEUED, Computation.Status.RUNNING)
    )
    return data
