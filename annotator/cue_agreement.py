"""Reads of agreement on cues: step 22's statuses per cue annotator, kappas, overlap, decisions."""

from collections import Counter
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import pandas as pd
from django.db.models import QuerySet

from annotator import cue_selectors
from annotator.models import Cue, CueAdjudication, CueSource
from modeling.engine.cue_agreement import (
    LABEL_COLUMNS,
    KindInterval,
    cue_agreement,
    cue_labels,
    interval_overlap,
    kind_agreement,
    kind_presence_labels,
)
from modeling.engine.cues import CUE_STATUSES, CueInterval
from studies.models import Study
from studies.steps import study_steps


@dataclass(frozen=True)
class MonologueCues:
    """One monologue's counting cue sources, their intervals and its steps in seconds."""

    slug: str
    title: str
    annotators: tuple[str, ...]
    intervals: tuple[KindInterval, ...]
    counts_as: dict[str, str]
    steps: tuple[tuple[float, float], ...]

    def engine_intervals(self) -> list[CueInterval]:
        """Return the intervals as step 22 sees them: the kind each counts as."""
        return [
            CueInterval(i.annotator, i.object, self.counts_as[i.kind], i.start, i.end)
            for i in self.intervals
        ]


class StudyCues:
    """A study's counting cue sources per monologue, each table read or computed at most once."""

    def __init__(self, study: Study) -> None:
        self.study = study

    @cached_property
    def objects(self) -> list[str]:
        """Return the study's object slugs in order."""
        return list(self.study.scene_objects.order_by("order").values_list("slug", flat=True))

    @cached_property
    def kinds(self) -> list[tuple[str, str]]:
        """Return the study's cue kinds as (name, counts as), in order."""
        return list(cue_selectors.cue_kinds_of(study=self.study).values_list("name", "counts_as"))

    @cached_property
    def monologues(self) -> list[MonologueCues]:
        """Return every monologue with at least one counting cue source."""
        # One read of the study's counting sources and one of their cues, whatever the number
        # of monologues: the agreement page reads this beside the mentions' tables.
        sources = list(
            cue_selectors._counting(CueSource.objects.filter(monologue__study=self.study))
            .select_related("annotator", "monologue")
            .order_by("monologue__order", "id")
        )
        if not sources:
            return []
        keys = {source.pk: cue_selectors.source_key(source) for source in sources}
        intervals: dict[int, list[KindInterval]] = {}
        rows = (
            Cue.objects.filter(source_id__in=keys)
            .order_by("source_id", "start_seconds", "end_seconds", "id")
            .values_list(
                "source__monologue_id",
                "source_id",
                "kind__name",
                "scene_object__slug",
                "start_seconds",
                "end_seconds",
            )
        )
        slugs = {source.monologue_id: source.monologue.slug for source in sources}
        for monologue_id, source_id, kind, obj, start, end in rows:
            intervals.setdefault(monologue_id, []).append(
                KindInterval(slugs[monologue_id], keys[source_id], kind, obj, start, end)
            )
        steps = study_steps(study=self.study)
        counts_as = dict(self.kinds)
        by_monologue: dict[int, list[CueSource]] = {}
        for source in sources:
            by_monologue.setdefault(source.monologue_id, []).append(source)
        found = []
        for monologue_id, own in by_monologue.items():
            monologue = own[0].monologue
            bounds = cue_selectors.step_bounds(monologue=monologue, steps=steps[monologue.slug])
            found.append(
                MonologueCues(
                    slug=monologue.slug,
                    title=monologue.title,
                    annotators=tuple(keys[source.pk] for source in own),
                    intervals=tuple(intervals.get(monologue_id, [])),
                    counts_as=counts_as,
                    steps=tuple(bounds),
                )
            )
        return found

    @cached_property
    def compared(self) -> list[MonologueCues]:
        """Return the monologues that two or more cue sources annotated."""
        return [m for m in self.monologues if len(m.annotators) >= 2]

    @cached_property
    def labels(self) -> pd.DataFrame:
        """Return each cue source's status per step x object of the compared monologues."""
        frames = [
            cue_labels(
                m.engine_intervals(),
                monologue=m.slug,
                annotators=m.annotators,
                objects=self.objects,
                steps=m.steps,
            )
            for m in self.compared
        ]
        if not frames:
            return pd.DataFrame(columns=list(LABEL_COLUMNS))
        return pd.concat(frames, ignore_index=True)


def cue_agreement_summary(*, study: Study, cues: StudyCues | None = None) -> dict[str, Any]:
    """Return the kappas of the cue statuses, per kind of the study, and the interval overlap."""
    cues = cues or StudyCues(study)
    labels = cues.labels
    if labels.empty or labels["annotator"].nunique() < 2:
        return {
            "available": False,
            "reason": "Cue agreement needs a monologue with two cue sources (annotators who "
            "submitted it, or imports).",
        }
    per_kind = []
    for name, counts_as in cues.kinds:
        frames = [
            kind_presence_labels(
                m.intervals,
                kind=name,
                monologue=m.slug,
                annotators=m.annotators,
                objects=cues.objects,
                steps=m.steps,
            )
            for m in cues.compared
        ]
        per_kind.append(
            {
                "kind": name,
                "counts_as": counts_as,
                "fleiss_kappa": kind_agreement(pd.concat(frames, ignore_index=True)),
            }
        )
    overlap = interval_overlap(
        [i for m in cues.compared for i in m.intervals],
        annotators={m.slug: m.annotators for m in cues.compared},
    )
    return {
        "available": True,
        **cue_agreement(labels).to_dict(),
        "per_kind": per_kind,
        "overlap": overlap,
    }


def cue_adjudications(*, study: Study) -> dict[tuple[str, int, str], str]:
    """Return the current decided cue status per (monologue slug, step, object slug)."""
    rows = (
        CueAdjudication.objects.filter(monologue__study=study, is_current=True)
        .exclude(status="")
        .values_list("monologue__slug", "step", "scene_object__slug", "status")
    )
    return {(m, t, o): s for m, t, o, s in rows}


def cue_rows_decided(rows: list[tuple], decisions: dict[tuple[str, int, str], str]) -> list[tuple]:
    """Return cues.csv's rows with each decided (monologue, step, object) one-hot at its status."""
    decided = []
    for row in rows:
        status = decisions.get((row[0], int(row[1]), row[2]))
        if status:
            row = (*row[:3], *(float(status == c) for c in CUE_STATUSES))
        decided.append(row)
    return decided


def cue_disagreements(
    *,
    study: Study,
    cues: StudyCues | None = None,
    monologue: str | None = None,
    scene_object: str | None = None,
) -> list[dict[str, Any]]:
    """Return every step x object the cue sources label differently, or that has a decision.

    Each with its step's time span, every source's status and intervals there, the majority
    (more than half) and the decision.
    """
    cues = cues or StudyCues(study)
    if not cues.compared:
        return []
    decisions = cue_adjudications(study=study)
    by_slug = {m.slug: m for m in cues.compared}
    grouped: dict[tuple[str, int, str], list[tuple[str, str]]] = {}
    labels = cues.labels
    for m, t, o, annotator, status in zip(*(labels[c] for c in LABEL_COLUMNS), strict=True):
        grouped.setdefault((m, int(t), o), []).append((annotator, status))
    items = []
    for (m, t, o), group in grouped.items():
        if (monologue and m != monologue) or (scene_object and o != scene_object):
            continue
        counts = Counter(status for _, status in group)
        decided = decisions.get((m, t, o), "")
        if len(counts) == 1 and not decided:
            continue
        start, end = by_slug[m].steps[t - 1]
        marks: dict[str, list[str]] = {}
        for i in by_slug[m].intervals:
            if i.object == o and min(i.end, end) - max(i.start, start) > 0:
                marks.setdefault(i.annotator, []).append(
                    f"{i.kind} {i.start:.2f}\u2013{i.end:.2f} s"
                )
        top, n_top = counts.most_common(1)[0]
        items.append(
            {
                "monologue": m,
                "step": t,
                "object": o,
                "start": start,
                "end": end,
                "columns": [
                    {"annotator": a, "status": s, "marks": marks.get(a, [])} for a, s in group
                ],
                "majority": top if n_top * 2 > len(group) else "",
                "decision": decided,
                "unanimous": len(counts) == 1,
            }
        )
    return items


def cue_adjudication_history(*, study: Study) -> QuerySet[CueAdjudication]:
    """Return every cue decision of study, newest first, with who decided."""
    return CueAdjudication.objects.filter(monologue__study=study).select_related(
        "monologue", "scene_object", "decided_by"
    )
