"""A monologue's steps: the speech between consecutive probe points (protocol 3, step 21)."""

import re
from collections import defaultdict
from dataclasses import dataclass

import pandas as pd

from studies.models import Monologue, ProbePoint, Study, Utterance

_WORD = re.compile(r"\S+")


def word_ends(text: str) -> list[int]:
    """Return the character offsets at which the words of text end (punctuation included)."""
    return [match.end() for match in _WORD.finditer(text)]


def inner_word_ends(text: str) -> list[int]:
    """Return the word ends of text where a probe point may be placed: all but the last."""
    return word_ends(text)[:-1]


@dataclass(frozen=True)
class Step:
    """Step number of a monologue: characters start..end of one utterance, heard as one part."""

    number: int  # 1-based in the monologue: prefix k plays steps 1..k
    utterance: int  # the utterance's order
    utterance_id: int
    start: int
    end: int
    ends_utterance: bool
    text: str  # the utterance's whole text

    @property
    def words(self) -> str:
        """Return the step's own part of the utterance's text."""
        return self.text[self.start : self.end].strip()


def steps_of(utterances: list[Utterance], offsets: dict[int, list[int]]) -> list[Step]:
    """Return the steps of utterances (in order) cut at offsets (per utterance id)."""
    steps: list[Step] = []
    for utterance in utterances:
        length = len(utterance.text)
        cuts = [*sorted({o for o in offsets.get(utterance.id, []) if 0 < o < length}), length]
        start = 0
        for end in cuts:
            steps.append(
                Step(
                    number=len(steps) + 1,
                    utterance=utterance.order,
                    utterance_id=utterance.id,
                    start=start,
                    end=end,
                    ends_utterance=end == length,
                    text=utterance.text,
                )
            )
            start = end
    return steps


def probe_offsets(*, study: Study | None = None, monologue: Monologue | None = None) -> dict:
    """Return the stored probe points' offsets per utterance id, of a study or a monologue."""
    rows = ProbePoint.objects.order_by("utterance_id", "offset")
    rows = (
        rows.filter(utterance__monologue=monologue)
        if monologue is not None
        else rows.filter(utterance__monologue__study=study)
    )
    found: dict[int, list[int]] = defaultdict(list)
    for utterance_id, offset in rows.values_list("utterance_id", "offset"):
        found[utterance_id].append(offset)
    return found


def monologue_steps(*, monologue: Monologue) -> list[Step]:
    """Return the steps of monologue: one per utterance unless probe points cut inside them."""
    # With the monologue's key among the columns: the related manager checks it on every row,
    # and a deferred key would be read back one query per utterance.
    utterances = list(
        monologue.utterances.order_by("order").only("id", "order", "text", "monologue_id")
    )
    return steps_of(utterances, probe_offsets(monologue=monologue))


def study_steps(*, study: Study) -> dict[str, list[Step]]:
    """Return the steps of every monologue of study, by monologue slug, in monologue order."""
    offsets = probe_offsets(study=study)
    utterances: dict[str, list[Utterance]] = {
        slug: [] for slug in study.monologues.order_by("order").values_list("slug", flat=True)
    }
    rows = (
        Utterance.objects.filter(monologue__study=study)
        .order_by("monologue__order", "order")
        .only("id", "order", "text", "monologue__slug")
        .select_related("monologue")
    )
    for utterance in rows:
        utterances[utterance.monologue.slug].append(utterance)
    return {slug: steps_of(rows, offsets) for slug, rows in utterances.items()}


def study_has_inner_probe_points(*, study: Study) -> bool:
    """Return whether any probe point of study lies inside an utterance (not the default)."""
    return ProbePoint.objects.filter(utterance__monologue__study=study).exists()


def step_of_offset(steps: list[Step], utterance: int, end: int) -> int:
    """Return the number of the step of utterance in which a span ending at end ends."""
    candidates = [s for s in steps if s.utterance == utterance]
    for step in candidates:
        if end <= step.end:
            return step.number
    return candidates[-1].number


def step_frame(steps: dict[str, list[Step]]) -> pd.DataFrame:
    """Return the steps as the engine reads them: monologue, utterance, step, end."""
    rows = [
        (slug, step.utterance, step.number, step.end)
        for slug, monologue_steps in steps.items()
        for step in monologue_steps
    ]
    return pd.DataFrame(rows, columns=["monologue", "utterance", "step", "end"])
