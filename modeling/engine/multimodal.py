"""The multimodal models of docs/design.md protocol 3, step 23: linguistic status and cue together.

The observation of object o at step t is the symbol (l, c), nine of them in the order (N, none),
(N, gaze), (N, gesture), (M, none), ..., (T, gesture), with ``p_LC[l][c] = p_L[l] · p_C[c]``.
Every estimator of protocols 1 and 2 takes p_L's width from its last axis, so the multimodal
models are the same computations with ``p_LC`` for ``p_L``: tables of shape (3, 9, 3).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .counts import leave_one_out_counts, sequence_counts
from .cues import CUE_STATUSES
from .filter import INFORMED_PRIOR, UNIFORM_PRIOR, filter_beliefs, table_from_counts
from .fsm import FSM_PRIOR
from .leave_one_out import leave_one_out_fits
from .ml import MaximumLikelihoodFilter, log_likelihood
from .statuses import COGNITIVE_STATUSES, LINGUISTIC_STATUSES

MULTIMODAL_MODELS = ("csf_mm_uniform", "csf_mm_informed", "csf_mm_ml", "fsm_mm")
# The linguistic-only model each multimodal one is compared with ("does adding cues help?").
WITHOUT_CUES = {
    "csf_mm_uniform": "csf_uniform",
    "csf_mm_informed": "csf_informed",
    "csf_mm_ml": "csf_ml",
    "fsm_mm": "fsm",
}
SYMBOLS = tuple((ling, c) for ling in LINGUISTIC_STATUSES for c in CUE_STATUSES)
N_SYMBOLS = len(SYMBOLS)
# Rows of a multimodal table as shown: (previous status, linguistic status, cue), in table order.
MULTIMODAL_ROWS = tuple(
    (i, j, s, ling, c)
    for i, s in enumerate(COGNITIVE_STATUSES)
    for j, (ling, c) in enumerate(SYMBOLS)
)

Progress = Callable[[int, int, str], None]


def joint_observations(p_l: np.ndarray, p_c: np.ndarray) -> np.ndarray:
    """Return ``p_LC`` (..., 9) from p_L (..., 3) and p_C (..., 3): their outer product, l-major."""
    p_l, p_c = np.asarray(p_l, dtype=float), np.asarray(p_c, dtype=float)
    if p_l.shape != p_c.shape or p_l.shape[-1:] != (3,):
        raise ValueError(f"p_l {p_l.shape} and p_c {p_c.shape} must both be (..., 3)")
    return (p_l[..., :, None] * p_c[..., None, :]).reshape(*p_l.shape[:-1], N_SYMBOLS)


def fsm_mm_table() -> np.ndarray:
    """Return fsm_mm as a one-hot (3, 9, 3) table (step 23: T, then a cue, then M, then N)."""
    table = np.zeros((3, N_SYMBOLS, 3))
    for j, (ling, c) in enumerate(SYMBOLS):
        if ling == "T":
            status = "I"
        elif c != "none" or ling == "M":
            status = "A"
        else:
            status = "F"
        table[:, j, COGNITIVE_STATUSES.index(status)] = 1.0
    return table


@dataclass(frozen=True)
class MultimodalFits:
    """The multimodal models' belief grids and their fits on all the data.

    ``beliefs[model]`` is (M * O, T, 3), sequences monologue-major (protocol step 10);
    ``table_mm`` and ``counts_mm`` (3, 9, 3) are step 4-5's with p_LC, ``table_mm_ml`` and
    ``prior_mm_ml`` csf_mm_ml's full-data fit (None without csf_mm_ml), ``log_likelihood``
    step 19's data term of each multimodal CSF (None for -inf).
    """

    beliefs: dict[str, np.ndarray]
    table_mm: np.ndarray
    counts_mm: np.ndarray
    table_mm_ml: np.ndarray | None
    prior_mm_ml: np.ndarray | None
    log_likelihood: dict[str, float | None]

    @property
    def models(self) -> tuple[str, ...]:
        """Return the models fitted, in step 23's order."""
        return tuple(m for m in MULTIMODAL_MODELS if m in self.beliefs)


def multimodal_fits(
    histograms: np.ndarray,
    p_l: np.ndarray,
    p_c: np.ndarray,
    lengths: np.ndarray,
    *,
    alpha: float = 0.0,
    ml_alpha: float = 0.0,
    ml: bool = True,
    progress: Progress | None = None,
) -> MultimodalFits:
    """Run step 23's models leave-one-(monologue, object)-out, on the folds of steps 8 and 18.

    Parameters
    ----------
    histograms : (M, T, O, 3)
        The crowd's coded statuses per cell (step 2).
    p_l, p_c : (M, T, O, 3)
        Linguistic statuses (step 3) and cues (step 22), zero-padded alike.
    lengths : (M,)
    ml : bool
        Include csf_mm_ml (steps 13-18 with p_LC).
    """
    histograms = np.asarray(histograms, dtype=float)
    p_lc = joint_observations(p_l, p_c)
    n_monologues, t_max, n_objects, _ = p_lc.shape
    per_sequence = sequence_counts(histograms, p_lc)
    fold_tables = table_from_counts(leave_one_out_counts(per_sequence), alpha)
    sequences = p_lc.transpose(0, 2, 1, 3).reshape(n_monologues * n_objects, t_max, N_SYMBOLS)
    tables = fold_tables.reshape(n_monologues * n_objects, 3, N_SYMBOLS, 3)
    beliefs = {
        "csf_mm_uniform": filter_beliefs(tables, sequences, np.asarray(UNIFORM_PRIOR)),
        "csf_mm_informed": filter_beliefs(tables, sequences, np.asarray(INFORMED_PRIOR)),
    }
    counts = per_sequence.sum(axis=(0, 1))
    table = table_from_counts(counts, alpha)
    pairs = {"csf_mm_uniform": (table, UNIFORM_PRIOR), "csf_mm_informed": (table, INFORMED_PRIOR)}
    full = None
    if ml:
        full = MaximumLikelihoodFilter(ml_alpha).fit(histograms, p_lc, lengths)
        folds = leave_one_out_fits(
            histograms,
            p_lc,
            lengths,
            ml_alpha=ml_alpha,
            full=full,
            progress=None
            if progress is None
            else lambda done, total, _: progress(done, total, "csf_mm_ml folds"),
        )
        beliefs["csf_mm_ml"] = filter_beliefs(
            folds.tables.reshape(-1, 3, N_SYMBOLS, 3), sequences, folds.priors.reshape(-1, 3)
        )
        pairs["csf_mm_ml"] = (full.table_, full.prior_)
    beliefs["fsm_mm"] = filter_beliefs(fsm_mm_table(), sequences, np.asarray(FSM_PRIOR))
    scores: dict[str, float | None] = {}
    for name, (tab, prior) in pairs.items():
        value = log_likelihood(tab, prior, histograms, p_lc, lengths)
        scores[name] = float(value) if np.isfinite(value) else None
    return MultimodalFits(
        beliefs=beliefs,
        table_mm=table,
        counts_mm=counts,
        table_mm_ml=None if full is None else full.table_,
        prior_mm_ml=None if full is None else full.prior_,
        log_likelihood=scores,
    )
