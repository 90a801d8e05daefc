"""Agreement on cues: kappa on step 22's cue statuses and the overlap of annotators' intervals."""

from __future__ import annotations

from bisect import bisect_left
from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from itertools import combinations

import pandas as pd

from .agreement import Agreement, agreement
from .cues import CUE_STATUSES, CueInterval, cue_status

LABEL_COLUMNS = ("monologue", "utterance", "object", "annotator", "status")
# A study's own kind ("holds up") per item: marked there or not.
PRESENCE = ("absent", "present")


@dataclass(frozen=True)
class KindInterval:
    """One interval of a cue annotator under the study's own kind name, for overlap statistics."""

    monologue: str
    annotator: str
    kind: str
    object: str
    start: float
    end: float


def cue_labels(
    intervals: Iterable[CueInterval],
    *,
    monologue: str,
    annotators: Sequence[str],
    objects: Sequence[str],
    steps: Sequence[tuple[float, float]],
) -> pd.DataFrame:
    """Return each cue annotator's status (none/gaze/gesture) per step x object of one monologue.

    The rows of :func:`modeling.engine.agreement.agreement`'s labels, the step in ``utterance``.
    """
    by_annotator: dict[str, list[CueInterval]] = {a: [] for a in annotators}
    for interval in intervals:
        if interval.annotator not in by_annotator:
            raise ValueError(f"interval of {interval.annotator!r}, who is not a cue annotator")
        by_annotator[interval.annotator].append(interval)
    rows = [
        (monologue, t, obj, annotator, cue_status(marked, obj, start, end))
        for t, (start, end) in enumerate(steps, start=1)
        for obj in objects
        for annotator, marked in by_annotator.items()
    ]
    return pd.DataFrame(rows, columns=list(LABEL_COLUMNS))


def cue_agreement(labels: pd.DataFrame) -> Agreement:
    """Return Fleiss' kappa (overall, per cue status, per object) and pairwise Cohen's kappa."""
    return agreement(labels, categories=CUE_STATUSES)


def kind_presence_labels(
    intervals: Iterable[KindInterval],
    *,
    kind: str,
    monologue: str,
    annotators: Sequence[str],
    objects: Sequence[str],
    steps: Sequence[tuple[float, float]],
) -> pd.DataFrame:
    """Return per step x object and annotator whether an interval of kind overlaps the step."""
    marked: dict[tuple[str, str], list[tuple[float, float]]] = defaultdict(list)
    for i in intervals:
        if i.kind == kind and i.monologue == monologue:
            marked[(i.annotator, i.object)].append((i.start, i.end))
    rows = []
    for t, (start, end) in enumerate(steps, start=1):
        for obj in objects:
            for annotator in annotators:
                hit = any(min(e, end) - max(s, start) > 0 for s, e in marked[(annotator, obj)])
                rows.append((monologue, t, obj, annotator, PRESENCE[hit]))
    return pd.DataFrame(rows, columns=list(LABEL_COLUMNS))


def kind_agreement(labels: pd.DataFrame) -> float | None:
    """Return Fleiss' kappa of one kind's presence labels (None where undefined)."""
    return agreement(labels, categories=PRESENCE).fleiss_kappa


def iou(a: tuple[float, float], b: tuple[float, float]) -> float:
    """Return the intersection over union of two intervals [start, end)."""
    inter = min(a[1], b[1]) - max(a[0], b[0])
    if inter <= 0:
        return 0.0
    return inter / (max(a[1], b[1]) - min(a[0], b[0]))


def _matched(
    left: list[tuple[float, float]], right: list[tuple[float, float]]
) -> list[tuple[int, int, float]]:
    """Return the one-to-one matches (i, j, IoU) of two lists of intervals, each sorted."""
    # Greedy one-to-one matching, the most overlapping pair first (ties by position), so an
    # interval split in two by one annotator matches the larger part.
    # Only the pairs that overlap are candidates: right is sorted by start, so those of a lie
    # between the starts from a.start - the longest right interval up to a.end.
    starts = [b[0] for b in right]
    longest = max((b[1] - b[0] for b in right), default=0.0)
    overlapping = (
        (iou(a, right[j]), i, j)
        for i, a in enumerate(left)
        for j in range(bisect_left(starts, a[0] - longest), bisect_left(starts, a[1]))
    )
    candidates = sorted(overlapping, key=lambda c: (-c[0], c[1], c[2]))
    used_left, used_right, pairs = set(), set(), []
    for value, i, j in candidates:
        if value <= 0:
            break
        if i in used_left or j in used_right:
            continue
        used_left.add(i)
        used_right.add(j)
        pairs.append((i, j, value))
    return pairs


def interval_overlap(
    intervals: Iterable[KindInterval], *, annotators: dict[str, Sequence[str]]
) -> list[dict]:
    """Return per pair of annotators the overlap of their intervals of the same kind and object.

    ``annotators`` names each monologue's cue annotators; a pair counts the monologues both
    annotated. Intervals of a, b with the same (monologue, kind, object) are matched one to one
    when they overlap (the largest intersection over union first); per pair: the matched
    count, their mean IoU (None with none matched) and the intervals each left unmatched.
    """
    grouped: dict[tuple[str, str, str, str], list[tuple[float, float]]] = defaultdict(list)
    for i in intervals:
        grouped[(i.monologue, i.annotator, i.kind, i.object)].append((i.start, i.end))
    everyone = sorted({a for names in annotators.values() for a in names})
    result = []
    for a, b in combinations(everyone, 2):
        shared = [m for m, names in annotators.items() if a in names and b in names]
        if not shared:
            continue
        values: list[float] = []
        unmatched_a = unmatched_b = 0
        for m in shared:
            targets = {(k, o) for (mm, who, k, o) in grouped if mm == m and who in (a, b)}
            for kind, obj in sorted(targets):
                left = sorted(grouped.get((m, a, kind, obj), []))
                right = sorted(grouped.get((m, b, kind, obj), []))
                pairs = _matched(left, right)
                values.extend(v for _, _, v in pairs)
                unmatched_a += len(left) - len(pairs)
                unmatched_b += len(right) - len(pairs)
        result.append(
            {
                "a": a,
                "b": b,
                "n_monologues": len(shared),
                "matched": len(values),
                "mean_iou": sum(values) / len(values) if values else None,
                "unmatched_a": unmatched_a,
                "unmatched_b": unmatched_b,
            }
        )
    return result
