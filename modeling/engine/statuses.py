"""Fixed status orders and the coding of crowd answers into cognitive statuses."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

COGNITIVE_STATUSES = ("I", "A", "F")
LINGUISTIC_STATUSES = ("N", "M", "T")
Q1_ONLY_OPTIONS = ("in_focus", "exclude")
# The nine rows (S_t-1, L_t) of the paper's 9x3 layout of a table, in its order: (i, j, label).
TABLE_ROWS = tuple(
    (i, j, f"({previous}, {linguistic})")
    for i, previous in enumerate(COGNITIVE_STATUSES)
    for j, linguistic in enumerate(LINGUISTIC_STATUSES)
)

# Protocol step 6: beliefs this close to the maximum count as a tie.
TIE_TOLERANCE = 1e-9


def code_answers(
    q1: str | None,
    q2: Iterable[str],
    objects: Sequence[str],
    *,
    q1_only: str = "in_focus",
) -> dict[str, str | None]:
    """Code one participant's Q1/Q2 answers into a cognitive status per object.

    Parameters
    ----------
    q1 : str or None
        The object clicked for "look at it", or None/"" when nothing was clicked.
    q2 : iterable of str
        The objects clicked for "look at that".
    objects : sequence of str
        Every object of the study.
    q1_only : {"in_focus", "exclude"}
        What an object chosen for Q1 but not in Q2 becomes: I, or None (datapoint dropped).

    Returns
    -------
    dict
        ``{object: "I" | "A" | "F" | None}`` for every object.
    """
    check_q1_only(q1_only)
    chosen = set(q2)
    codes: dict[str, str | None] = {}
    for obj in objects:
        if q1 == obj:
            codes[obj] = "I" if q1_only == "in_focus" or obj in chosen else None
        elif obj in chosen:
            codes[obj] = "A"
        else:
            codes[obj] = "F"
    return codes


def check_q1_only(q1_only: str) -> None:
    """Raise ValueError unless q1_only names a known option."""
    if q1_only not in Q1_ONLY_OPTIONS:
        raise ValueError(f"q1_only must be one of {Q1_ONLY_OPTIONS}, not {q1_only!r}")


def argmax_first(values: np.ndarray, tolerance: float = TIE_TOLERANCE) -> np.ndarray:
    """Return the index of the maximum along the last axis, ties going to the first index."""
    values = np.asarray(values, dtype=float)
    top = values.max(axis=-1, keepdims=True)
    return np.argmax(values >= top - tolerance, axis=-1)
