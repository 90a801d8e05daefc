"""A study as arrays: linguistic statuses and crowd status histograms per monologue and prefix."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .inputs import LinguisticTable, ResponseTable
from .statuses import check_q1_only


@dataclass(frozen=True)
class StudyArrays:
    """Everything the protocol needs, indexed [monologue, utterance - 1, object, status].

    ``histograms[m, t, o, s]`` counts included participants who heard prefix t+1 of monologue m
    and were coded s for object o (protocol steps 1-2); ``p_l`` is zero-padded the same way,
    and so is ``p_c``, the cues (p_none, p_gaze, p_gesture) of step 22 where the study has them.
    """

    monologues: tuple[str, ...]
    objects: tuple[str, ...]
    lengths: np.ndarray
    p_l: np.ndarray
    histograms: np.ndarray
    n_participants: int
    n_excluded: int
    n_dropped: int
    p_c: np.ndarray | None = None


def study_arrays(
    linguistic: LinguisticTable,
    responses: ResponseTable,
    *,
    q1_only: str = "in_focus",
    p_c: np.ndarray | None = None,
) -> StudyArrays:
    """Build the status histograms from parsed responses without looping over participants."""
    check_q1_only(q1_only)
    n_monologues, t_max, n_objects, _ = linguistic.p_l.shape
    n_cells = n_monologues * t_max
    included = responses.attention_passed
    cell = responses.monologue * t_max + (responses.prefix - 1)

    size = n_cells * n_objects
    heard = np.bincount(cell[included], minlength=n_cells).astype(np.int64)
    chose_q1 = included & (responses.q1 >= 0)
    q1_counts = np.bincount(cell[chose_q1] * n_objects + responses.q1[chose_q1], minlength=size)
    token_included = included[responses.q2_row]
    token_cell = cell[responses.q2_row][token_included]
    token_object = responses.q2_object[token_included]
    q2_counts = np.bincount(token_cell * n_objects + token_object, minlength=size)
    both = responses.q1[responses.q2_row][token_included] == token_object
    both_counts = np.bincount(token_cell[both] * n_objects + token_object[both], minlength=size)

    shape = (n_monologues, t_max, n_objects)
    q1_counts, q2_counts, both_counts = (
        c.reshape(shape) for c in (q1_counts, q2_counts, both_counts)
    )
    heard = heard.reshape(n_monologues, t_max, 1)
    activated = q2_counts - both_counts
    familiar = heard - q1_counts - activated
    focus = q1_counts if q1_only == "in_focus" else both_counts
    dropped = 0 if q1_only == "in_focus" else int((q1_counts - both_counts).sum())
    histograms = np.stack([focus, activated, familiar], axis=-1).astype(np.int64)
    return StudyArrays(
        monologues=linguistic.monologues,
        objects=linguistic.objects,
        lengths=linguistic.lengths,
        p_l=linguistic.p_l,
        histograms=histograms,
        n_participants=int(included.sum()),
        n_excluded=int((~included).sum()),
        n_dropped=dropped,
        p_c=p_c,
    )
