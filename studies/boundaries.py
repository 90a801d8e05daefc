"""Correct a word's or an utterance's boundary in its monologue's recording by hand."""

import math

from django.db import transaction

from studies.alignment import utterance_times_update
from studies.models import Monologue, Study, Word
from studies.protection import material_change_record, material_check

EDGES = ("start", "end")
# Boundaries are kept to the millisecond: finer than anyone drags, coarser than float noise.
DIGITS = 3
# Two edges closer than this are one boundary (static/media/timing.js says the same).
TOUCHING = 0.0005


class BoundaryRefused(ValueError):
    """A boundary that cannot be set there; the message says why."""


def _seconds_checked(seconds: object) -> float:
    try:
        value = float(seconds)
    except (TypeError, ValueError):
        raise BoundaryRefused("A boundary is a number of seconds.") from None
    if not math.isfinite(value):
        raise BoundaryRefused("A boundary is a number of seconds.")
    return round(value, DIGITS)


def _timed_words(monologue: Monologue) -> list[Word]:
    return list(
        Word.objects.filter(utterance__monologue=monologue, start_seconds__isnull=False)
        .select_related("utterance")
        .order_by("utterance__order", "index")
    )


def _touching(a: float, b: float) -> bool:
    return abs(a - b) < TOUCHING


def _moves(words: list[Word], at: int, edge: str, duration: float):
    """Return the edges that move together, the lowest and highest time, and why each is so."""
    word = words[at]
    if edge == "start":
        before = words[at - 1] if at > 0 else None
        moves = [(word, "start")]
        if before is None:
            low, low_why = 0.0, "the recording's start"
        elif _touching(before.end_seconds, word.start_seconds):
            # One boundary between two words: the word before ends where this one starts.
            moves.append((before, "end"))
            low, low_why = before.start_seconds, f"the start of “{before.text}”"
        else:
            low, low_why = before.end_seconds, f"the end of “{before.text}”"
        return moves, low, word.end_seconds, low_why, "its end"
    after = words[at + 1] if at + 1 < len(words) else None
    moves = [(word, "end")]
    if after is None:
        high, high_why = duration, "the end of the recording"
    elif _touching(word.end_seconds, after.start_seconds):
        moves.append((after, "start"))
        high, high_why = after.end_seconds, f"the end of “{after.text}”"
    else:
        high, high_why = after.start_seconds, f"the start of “{after.text}”"
    return moves, word.start_seconds, high, "its start", high_why


@transaction.atomic
def word_boundary_set(*, word: Word, edge: str, seconds: object, user=None) -> Word:
    """Move the word's start or end to seconds, kept between its neighbours; mark it corrected."""
    if edge not in EDGES:
        raise BoundaryRefused("A boundary is a word's start or its end.")
    value = _seconds_checked(seconds)
    utterance = word.utterance
    monologue = utterance.monologue
    study = Study.objects.select_for_update().get(pk=monologue.study_id)
    recording = getattr(monologue, "recording", None)
    if recording is None:
        raise BoundaryRefused(f"{monologue.title} has no recording: upload one first.")
    # What a participant hears ends at an utterance's boundary: once heard, it stays.
    material_check(study=study, change="utterance_audio", target=utterance)
    words = _timed_words(monologue)
    at = next((i for i, w in enumerate(words) if w.pk == word.pk), None)
    if at is None:
        raise BoundaryRefused(f"“{word.text}” has no time yet: align the recording first.")
    moves, low, high, low_why, high_why = _moves(words, at, edge, recording.duration_seconds)
    name = f"The {edge} of “{word.text}”"
    if value < low:
        raise BoundaryRefused(f"{name} cannot come before {low_why} ({low:.3f} s).")
    if value > high:
        raise BoundaryRefused(f"{name} cannot come after {high_why} ({high:.3f} s).")
    touched = {moved.utterance_id: moved.utterance for moved, _ in moves}
    for other in touched.values():
        if other.pk != utterance.pk:  # an utterance boundary moves the next utterance's start
            material_check(study=study, change="utterance_audio", target=other)
    for moved, moved_edge in moves:
        setattr(moved, f"{moved_edge}_seconds", value)
        setattr(moved, f"{moved_edge}_corrected", True)
        moved.save(update_fields=[f"{moved_edge}_seconds", f"{moved_edge}_corrected"])
    utterance_times_update(utterances=list(touched.values()))
    for other in touched.values():
        other.refresh_from_db(fields=["start_seconds", "end_seconds"])
    word = words[at]
    material_change_record(
        study=study,
        user=user,
        what=f"Moved the {edge} of word {word.index} “{word.text}” of {utterance} to {value:.3f} s",
    )
    return word
