"""Cue statuses from annotators' gaze and gesture intervals (docs/design.md, protocol 3, step 22)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

# The cue statuses in their fixed order: the columns of cues.csv and of p_C.
CUE_STATUSES = ("none", "gaze", "gesture")
# The kinds an interval may have; a study's own kinds ("holds up") count as one of these.
CUE_KINDS = ("gaze", "gesture")
# The columns of cues.csv: one row per monologue x step x object, complete like linguistic.csv.
CUES_COLUMNS = ("monologue", "utterance", "object", *CUE_STATUSES)


@dataclass(frozen=True)
class CueInterval:
    """One marked interval [start, end) in seconds: who marked it, its kind and its target."""

    annotator: str
    object: str
    kind: str
    start: float
    end: float

    def __post_init__(self) -> None:
        if self.kind not in CUE_KINDS:
            raise ValueError(f"kind must be one of {', '.join(CUE_KINDS)}, not {self.kind!r}")
        if not self.start < self.end:
            raise ValueError(f"an interval must end after it starts ({self.start}, {self.end})")


def overlaps(interval: CueInterval, start: float, end: float) -> bool:
    """Return whether interval overlaps [start, end) by more than 0 s."""
    return min(interval.end, end) - max(interval.start, start) > 0


def cue_status(intervals: Iterable[CueInterval], obj: str, start: float, end: float) -> str:
    """Return one annotator's cue for obj in the step [start, end): gesture, else gaze, else none."""
    kinds = {i.kind for i in intervals if i.object == obj and overlaps(i, start, end)}
    if "gesture" in kinds:
        return "gesture"
    return "gaze" if "gaze" in kinds else "none"


def cue_distributions(
    intervals: Iterable[CueInterval],
    *,
    annotators: Sequence[str],
    objects: Sequence[str],
    steps: Sequence[tuple[float, float]],
) -> dict[tuple[int, str], tuple[float, float, float]]:
    """Return p_C per (step, object) of one monologue: the mean of its cue annotators' cues.

    ``steps`` are the monologue's steps as (start, end) in seconds, step 1 first; every listed
    annotator counts, one who marked nothing as "none" everywhere. With no annotator, every
    cue is "none".
    """
    by_annotator: dict[str, list[CueInterval]] = {a: [] for a in annotators}
    for interval in intervals:
        if interval.annotator not in by_annotator:
            raise ValueError(f"interval of {interval.annotator!r}, who is not a cue annotator")
        by_annotator[interval.annotator].append(interval)
    result = {}
    for t, (start, end) in enumerate(steps, start=1):
        for obj in objects:
            counts = dict.fromkeys(CUE_STATUSES, 0)
            for marked in by_annotator.values():
                counts[cue_status(marked, obj, start, end)] += 1
            n = len(by_annotator)
            result[(t, obj)] = tuple(counts[c] / n for c in CUE_STATUSES) if n else (1.0, 0.0, 0.0)
    return result
