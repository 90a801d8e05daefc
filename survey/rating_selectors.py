"""Reads of the rating item: continuations and their forms per cell, loads, counts, ratings."""

from collections import defaultdict
from dataclasses import dataclass
from datetime import datetime
from typing import Any

from django.db.models import Count, Q

from modeling.engine.wording import continuation_text
from studies.models import Monologue, Study
from survey.models import (
    FINISHED_STATES,
    Cell,
    Continuation,
    Event,
    Participant,
    Rating,
    RatingSource,
    SourceForm,
    State,
    SurveyItems,
)
from survey.selectors.participants import participant_label
from survey.selectors.settings import survey_settings_for

RATINGS_COLUMNS = ["participant", "monologue", "prefix", "object", "model", "form", "rating"]
SOURCE_LABELS = dict(RatingSource.choices)


def rating_on(*, study: Study) -> bool:
    """Return whether the study's participants rate a continuation."""
    return survey_settings_for(study=study).items != SurveyItems.STATUS


def status_on(*, study: Study) -> bool:
    """Return whether the study's participants answer the two status questions."""
    return survey_settings_for(study=study).items != SurveyItems.RATING


@dataclass(frozen=True)
class Offer:
    """What one source says in a cell's continuation: the form and the sentence, or why not."""

    source: str
    label: str
    form: str
    sentence: str


def _forms_by_cell(study: Study) -> dict[tuple[int, int, int], dict[str, str]]:
    """Return the forms of the study per (monologue id, prefix, object id): {source: form}."""
    forms: dict[tuple[int, int, int], dict[str, str]] = defaultdict(dict)
    rows = SourceForm.objects.filter(study=study).values_list(
        "monologue_id", "prefix", "target_id", "source", "form"
    )
    for monologue, prefix, target, source, form in rows:
        forms[(monologue, prefix, target)][source] = form
    return forms


def _offers(continuation: Continuation, forms: dict[str, str], sources: list[str]) -> list[Offer]:
    """Return an Offer per chosen source of a continuation, with an empty form where it has none."""
    offers = []
    for source in sources:
        form = forms.get(source, "")
        sentence = continuation_text(continuation.template, form, continuation.noun) if form else ""
        offers.append(Offer(source, SOURCE_LABELS[source], form, sentence))
    return offers


def rating_cells(*, study: Study) -> list[dict[str, Any]]:
    """Return per cell (monologue x prefix) its continuation and every source's offer."""
    settings = survey_settings_for(study=study)
    continuations = {
        (c.monologue_id, c.prefix): c
        for c in Continuation.objects.filter(study=study).select_related("target")
    }
    forms = _forms_by_cell(study)
    rows = []
    # The cells as cells_sync makes them (every prefix of every monologue), before any exists.
    monologues = Monologue.objects.filter(study=study).annotate(n=Count("utterances"))
    for monologue in monologues.order_by("order"):
        for prefix in range(1, monologue.n + 1):
            key = (monologue.pk, prefix)
            continuation = continuations.get(key)
            offers = (
                _offers(
                    continuation,
                    forms.get((*key, continuation.target_id), {}),
                    settings.rating_sources,
                )
                if continuation
                else []
            )
            rows.append(
                {
                    "monologue": monologue,
                    "prefix": prefix,
                    "continuation": continuation,
                    "offers": offers,
                    "available": [o.source for o in offers if o.form],
                }
            )
    return rows


def cell_offers(*, cell: Cell) -> list[Offer]:
    """Return the offers of the cell's continuation that have a form (none without one)."""
    continuation = (
        Continuation.objects.filter(monologue_id=cell.monologue_id, prefix=cell.prefix)
        .select_related("target")
        .first()
    )
    if continuation is None:
        return []
    forms = dict(
        SourceForm.objects.filter(
            monologue_id=cell.monologue_id, prefix=cell.prefix, target=continuation.target
        ).values_list("source", "form")
    )
    sources = survey_settings_for(study=cell.study).rating_sources
    return [o for o in _offers(continuation, forms, sources) if o.form]


def participant_offer(*, participant: Participant) -> tuple[Continuation, Offer] | None:
    """Return the continuation and the offer of the participant's source, or None."""
    cell = participant.cell
    if cell is None or not participant.rating_source:
        return None
    continuation = (
        Continuation.objects.filter(monologue_id=cell.monologue_id, prefix=cell.prefix)
        .select_related("target")
        .first()
    )
    if continuation is None:
        return None
    form = (
        SourceForm.objects.filter(
            monologue_id=cell.monologue_id,
            prefix=cell.prefix,
            target=continuation.target,
            source=participant.rating_source,
        )
        .values_list("form", flat=True)
        .first()
    )
    if form is None:
        return None
    return continuation, _offers(
        continuation, {participant.rating_source: form}, [participant.rating_source]
    )[0]


def source_loads(*, cell: Cell, now: datetime) -> dict[str, int]:
    """Return per source the cell's valid completions plus live reservations that rate it."""
    counted = Participant.objects.filter(cell=cell, is_test=False).filter(
        Q(state=State.COMPLETED, attention_passed=True)
        | (~Q(state__in=FINISHED_STATES) & Q(reserved_until__gt=now))
    )
    return dict(
        counted.exclude(rating_source="")
        .values("rating_source")
        .annotate(n=Count("pk"))
        .values_list("rating_source", "n")
    )


def rating_counts(*, study: Study) -> dict[str, Any]:
    """Return the dashboard's valid ratings per cell (monologue x prefix) and source."""
    sources = survey_settings_for(study=study).rating_sources
    counts: dict[tuple[str, int], dict[str, int]] = defaultdict(dict)
    rows = (
        Rating.objects.filter(
            participant__study=study,
            participant__is_test=False,
            participant__state=State.COMPLETED,
            participant__attention_passed=True,
        )
        .values("participant__cell__monologue__slug", "participant__cell__prefix", "source")
        .annotate(n=Count("pk"))
    )
    for row in rows:
        key = (row["participant__cell__monologue__slug"], row["participant__cell__prefix"])
        counts[key][row["source"]] = row["n"]
    cells = [
        {"cell": f"{m} prefix {p}", "counts": [counts.get((m, p), {}).get(s, 0) for s in sources]}
        for m, p in sorted({(c["monologue"].slug, c["prefix"]) for c in rating_cells(study=study)})
    ]
    return {"sources": sources, "cells": cells}


def ratings_rows(*, study: Study) -> list[dict[str, Any]]:
    """Return the ratings.csv rows: one per valid completed participant who rated (no tests)."""
    ratings = (
        Rating.objects.filter(
            participant__study=study,
            participant__is_test=False,
            participant__state=State.COMPLETED,
            participant__attention_passed=True,
        )
        .select_related("participant__cell__monologue")
        .order_by("participant_id")
    )
    return [
        {
            "participant": participant_label(r.participant),
            "monologue": r.participant.cell.monologue.slug,
            "prefix": r.participant.cell.prefix,
            "object": r.target_slug,
            "model": r.source,
            "form": r.form,
            "rating": r.value,
        }
        for r in ratings
    ]


def rating_readiness(*, study: Study) -> list[str]:
    """Return what keeps the study's rating item from being shown in every active cell."""
    if not rating_on(study=study):
        return []
    settings = survey_settings_for(study=study)
    if len(settings.rating_sources) < 2:
        return ["The rating item compares fewer than two form sources: choose them."]
    problems = []
    without, short = [], []
    for row in rating_cells(study=study):
        name = f"{row['monologue'].slug} prefix {row['prefix']}"
        if row["continuation"] is None:
            without.append(name)
        elif not row["available"]:
            short.append(name)
    if without:
        problems.append(
            f"{len(without)} cells have no continuation to rate ({', '.join(without[:5])}"
            f"{', …' if len(without) > 5 else ''})."
        )
    if short:
        problems.append(
            f"{len(short)} cells have no form of a chosen source for their object "
            f"({', '.join(short[:5])}{', …' if len(short) > 5 else ''}): take the forms from "
            "a model run."
        )
    return problems


def forms_taken_from(*, study: Study) -> str:
    """Return where the study's rating forms were taken from ('' before any were taken)."""
    return SourceForm.objects.filter(study=study).values_list("taken_from", flat=True).first() or ""


def current_point(*, participant: Participant) -> int | None:
    """Return the rating point chosen on the page so far: each choice is logged as it is given."""
    value = (
        Event.objects.filter(participant=participant, step=State.RATING, kind=Event.Kind.RATE)
        .order_by("-server_at", "-pk")
        .values_list("value", flat=True)
        .first()
    )
    return int(value) if value is not None else None
