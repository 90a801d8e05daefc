"""Training counts of protocol step 4 from status histograms, and their leave-one-out folds."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def as_padded(
    arrays: np.ndarray | Sequence[np.ndarray], name: str, width: int | None = 3
) -> np.ndarray:
    """Return per-monologue (T_m, O, W) arrays as one zero-padded (M, T_max, O, W) array.

    ``width`` is the last axis's length (3 statuses); None takes any (a table's symbols).
    """
    if isinstance(arrays, np.ndarray) and arrays.ndim == 4:
        padded = arrays.astype(float, copy=False)
    else:
        parts = [np.asarray(a, dtype=float) for a in arrays]
        size = parts[0].shape[-1] if width is None and parts and parts[0].ndim == 3 else width
        if not parts or any(p.ndim != 3 or p.shape[-1] != size for p in parts):
            raise ValueError(f"{name} must be a (M, T, O, 3) array or a list of (T_m, O, 3) arrays")
        n_objects = parts[0].shape[1]
        if any(p.shape[1] != n_objects for p in parts):
            raise ValueError(f"every monologue of {name} must have the same objects")
        t_max = max(p.shape[0] for p in parts)
        padded = np.zeros((len(parts), t_max, n_objects, size))
        for i, part in enumerate(parts):
            padded[i, : part.shape[0]] = part
    if width is not None and padded.shape[-1] != width:
        raise ValueError(f"the last axis of {name} must hold 3 statuses")
    return padded


def sequence_counts(histograms: np.ndarray, p_l: np.ndarray) -> np.ndarray:
    """Return step-4 counts per (monologue, object) sequence, shape (M, O, 3, 3, 3).

    ``histograms[m, t, o, s]`` is the number of participants who heard prefix t+1 of m and were
    coded s for o; ``p_l[m, t, o, l]`` the linguistic status of o in utterance t+1 (or any
    observed symbol, e.g. the nine of protocol step 23, which gives (M, O, 3, L, 3)). Both are
    zero-padded beyond a monologue's last utterance, which makes padded steps contribute nothing.
    """
    if histograms.shape[:3] != p_l.shape[:3] or histograms.shape[-1] != 3:
        raise ValueError(f"histograms {histograms.shape} and p_l {p_l.shape} differ in shape")
    previous, observed, following = histograms[:, :-1], p_l[:, 1:], histograms[:, 1:]
    return np.einsum("mtoa,mtol,mtos->moals", previous, observed, following, optimize=True)


def transition_counts(histograms: np.ndarray, p_l: np.ndarray) -> np.ndarray:
    """Return the step-4 count array ``C[s'][l][s]`` over every monologue and object."""
    return sequence_counts(histograms, p_l).sum(axis=(0, 1))


def leave_one_out_counts(per_sequence: np.ndarray) -> np.ndarray:
    """Return, for each (m, o), the counts without any term of monologue m or object o.

    This is total - monologue - object + both, computed as sums over the other monologues and
    then the other objects with prefix and suffix sums: the same two passes as subtracting, but
    only ever adding non-negative terms, so a row with no data stays exactly 0 (and uniform in the
    table) instead of becoming a rounding residue.
    """
    return _sum_excluding(_sum_excluding(per_sequence, axis=0), axis=1)


def _sum_excluding(values: np.ndarray, axis: int) -> np.ndarray:
    """Return, at each index i along axis, the sum of all the other entries along that axis."""
    moved = np.moveaxis(values, axis, 0)
    before = np.zeros_like(moved)
    after = np.zeros_like(moved)
    np.cumsum(moved[:-1], axis=0, out=before[1:])
    np.cumsum(moved[:0:-1], axis=0, out=after[-2::-1])
    return np.moveaxis(before + after, 0, axis)
