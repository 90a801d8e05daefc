"""The Cognitive Status Filter: a table of p(S_t | S_t-1, L_t) and the Bayes filter that runs it."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.exceptions import NotFittedError

from .counts import as_padded, transition_counts
from .statuses import COGNITIVE_STATUSES, LINGUISTIC_STATUSES, argmax_first

MODEL_SCHEMA = "givenness.csf/1"
UNIFORM_PRIOR = (1 / 3, 1 / 3, 1 / 3)
INFORMED_PRIOR = (0.05, 0.10, 0.85)


def table_from_counts(counts: np.ndarray, alpha: float = 0.0) -> np.ndarray:
    """Normalise counts ``[..., s', l, s]`` over s with additive smoothing (protocol step 5).

    A row whose smoothed total is 0 becomes uniform.
    """
    if alpha < 0:
        raise ValueError("alpha must be >= 0")
    smoothed = np.asarray(counts, dtype=float) + alpha
    totals = smoothed.sum(axis=-1, keepdims=True)
    empty = totals <= 0
    return np.where(empty, 1 / 3, smoothed / np.where(empty, 1.0, totals))


def check_distribution(values: Sequence[float], name: str) -> np.ndarray:
    """Return values as a length-3 probability vector, raising ValueError if it is not one."""
    vector = np.asarray(values, dtype=float)
    if vector.shape != (3,) or not np.all(np.isfinite(vector)) or np.any(vector < 0):
        raise ValueError(f"{name} must be 3 non-negative numbers, got {values!r}")
    if abs(vector.sum() - 1.0) > 1e-6:
        raise ValueError(f"{name} must sum to 1, got {vector.sum()!r}")
    return vector / vector.sum()


def check_distributions(rows: Sequence[Sequence[float]], name: str) -> np.ndarray:
    """Return rows as an (n, 3) array of probability vectors, raising as check_distribution does."""
    try:
        array = np.asarray(rows, dtype=float)
    except (TypeError, ValueError):  # ragged, or not numbers
        array = np.empty(0)
    valid = (
        array.shape == (len(rows), 3)
        and np.isfinite(array).all()
        and not (array < 0).any()
        and not (np.abs(array.sum(axis=1) - 1.0) > 1e-6).any()
    )
    if not valid:
        # Row by row, so that the first row that is not a distribution raises its own message.
        return np.array([check_distribution(row, name) for row in rows]).reshape(-1, 3)
    return array / array.sum(axis=1, keepdims=True)


def filter_beliefs(tables: np.ndarray, p_l: np.ndarray, prior: np.ndarray) -> np.ndarray:
    """Run the filter of protocol step 6 for a batch of sequences.

    Parameters
    ----------
    tables : ndarray, shape (3, 3, 3) or (B, 3, 3, 3)
        One table for all sequences, or one per sequence.
    p_l : ndarray, shape (B, T, 3)
        Linguistic-status distribution of each sequence at each utterance; an all-zero step
        (padding) leaves the belief unchanged.
    prior : ndarray, shape (3,) or (B, 3)

    Returns
    -------
    ndarray, shape (B, T, 3)
        The normalised belief after each utterance.
    """
    p_l = np.asarray(p_l, dtype=float)
    n_batch, n_steps, _ = p_l.shape
    belief = np.broadcast_to(np.asarray(prior, dtype=float), (n_batch, 3)).copy()
    path = "bi,bl,bils->bs" if tables.ndim == 4 else "bi,bl,ils->bs"
    out = np.empty((n_batch, n_steps, 3))
    for t in range(n_steps):
        raw = np.einsum(path, belief, p_l[:, t], tables)
        total = raw.sum(axis=1, keepdims=True)
        belief = np.where(total > 0, raw / np.where(total > 0, total, 1.0), belief)
        out[:, t] = belief
    return out


def linguistic_sequence(p_l_sequence: Any) -> np.ndarray:
    """Return a sequence of statuses (letters, length-3 rows) as a float array (T, ..., 3)."""
    if isinstance(p_l_sequence, str):
        p_l_sequence = list(p_l_sequence)
    if len(p_l_sequence) and all(isinstance(x, str) for x in p_l_sequence):
        eye = np.eye(3)
        try:
            return np.stack([eye[LINGUISTIC_STATUSES.index(x)] for x in p_l_sequence])
        except ValueError:
            raise ValueError(f"linguistic statuses must be in {LINGUISTIC_STATUSES}") from None
    array = np.asarray(p_l_sequence, dtype=float)
    if array.ndim < 2 or array.shape[-1] != 3:
        raise ValueError("p_l_sequence must have shape (T, 3) or (T, B, 3)")
    return array


class CognitiveStatusFilter(BaseEstimator):
    """Estimate and run the Cognitive Status Filter of Pal et al. (CogSci 2020).

    Parameters
    ----------
    alpha : float, default 0.0
        Additive smoothing of the counts (protocol step 5).
    prior : sequence of 3 floats, default uniform
        Belief over (I, A, F) before the first utterance.

    Attributes
    ----------
    counts_ : ndarray, shape (3, 3, 3)
        ``C[s'][l][s]`` of protocol step 4.
    table_ : ndarray, shape (3, 3, 3)
        ``table[s'][l][s]``, each ``table[s'][l]`` a distribution over s.
    classes_ : tuple
        The cognitive statuses, ("I", "A", "F").
    """

    def __init__(self, alpha: float = 0.0, prior: Sequence[float] = UNIFORM_PRIOR):
        self.alpha = alpha
        self.prior = prior

    def fit(self, histograms: Any, p_l: Any) -> CognitiveStatusFilter:
        """Learn the table from status histograms and linguistic statuses.

        Parameters
        ----------
        histograms : array (M, T, O, 3) or list of (T_m, O, 3) arrays
            ``histograms[m][t][o][s]``: participants who heard prefix t+1 of monologue m and
            were coded s for object o.
        p_l : same shape as histograms
            ``p_l[m][t][o]`` = (pN, pM, pT) of object o in utterance t+1.

        Returns
        -------
        self
        """
        check_distribution(self.prior, "prior")
        counts = transition_counts(as_padded(histograms, "histograms"), as_padded(p_l, "p_l"))
        return self._set_counts(counts)

    @classmethod
    def from_table(
        cls,
        table: Any,
        *,
        prior: Sequence[float] = UNIFORM_PRIOR,
        counts: Any = None,
        alpha: float = 0.0,
    ) -> CognitiveStatusFilter:
        """Build a fitted filter from a known table (e.g. an FSM's one-hot table)."""
        estimator = cls(alpha=alpha, prior=prior)
        check_distribution(prior, "prior")
        table = np.asarray(table, dtype=float)
        if table.shape != (3, 3, 3) or np.any(table < 0):
            raise ValueError("table must be a (3, 3, 3) array of probabilities")
        if not np.allclose(table.sum(axis=-1), 1.0, atol=1e-6):
            raise ValueError("every row table[s'][l] must sum to 1")
        estimator.table_ = table
        estimator.counts_ = None if counts is None else np.asarray(counts, dtype=float)
        estimator.classes_ = COGNITIVE_STATUSES
        return estimator

    def _set_counts(self, counts: np.ndarray) -> CognitiveStatusFilter:
        self.counts_ = counts
        self.table_ = table_from_counts(counts, self.alpha)
        self.classes_ = COGNITIVE_STATUSES
        return self

    def predict_proba(self, p_l_sequence: Any) -> np.ndarray:
        """Return the belief over (I, A, F) after each utterance.

        Parameters
        ----------
        p_l_sequence : array (T, 3) or (T, B, 3), or a string/list of letters "N", "M", "T"
            The linguistic status of the object (or of B objects) in utterances 1..T.

        Returns
        -------
        ndarray with the shape of p_l_sequence: row t is the belief after utterance t+1.
        """
        self._check_fitted()
        sequence = linguistic_sequence(p_l_sequence)
        single = sequence.ndim == 2
        batch = sequence[:, None, :] if single else sequence.reshape(sequence.shape[0], -1, 3)
        prior = check_distribution(self.prior, "prior")
        beliefs = filter_beliefs(self.table_, batch.transpose(1, 0, 2), prior).transpose(1, 0, 2)
        return beliefs[:, 0, :] if single else beliefs.reshape(sequence.shape)

    def predict(self, p_l_sequence: Any) -> np.ndarray:
        """Return the most probable status after each utterance (ties to the first in I, A, F)."""
        index = argmax_first(self.predict_proba(p_l_sequence))
        return np.asarray(COGNITIVE_STATUSES)[index]

    def to_dict(self) -> dict:
        """Return the fitted filter as a JSON-safe dict."""
        self._check_fitted()
        return {
            "schema": MODEL_SCHEMA,
            "cognitive_statuses": list(COGNITIVE_STATUSES),
            "linguistic_statuses": list(LINGUISTIC_STATUSES),
            "alpha": float(self.alpha),
            "prior": [float(x) for x in self.prior],
            "table": np.asarray(self.table_, dtype=float).tolist(),
            "counts": None if self.counts_ is None else np.asarray(self.counts_).tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict) -> CognitiveStatusFilter:
        """Rebuild a filter from :meth:`to_dict` output, checking schema and status orders."""
        if data.get("schema") != MODEL_SCHEMA:
            raise ValueError(f"expected schema {MODEL_SCHEMA!r}, got {data.get('schema')!r}")
        if tuple(data.get("cognitive_statuses", COGNITIVE_STATUSES)) != COGNITIVE_STATUSES:
            raise ValueError(f"cognitive_statuses must be {list(COGNITIVE_STATUSES)}")
        if tuple(data.get("linguistic_statuses", LINGUISTIC_STATUSES)) != LINGUISTIC_STATUSES:
            raise ValueError(f"linguistic_statuses must be {list(LINGUISTIC_STATUSES)}")
        return cls.from_table(
            data["table"],
            prior=tuple(data.get("prior", UNIFORM_PRIOR)),
            counts=data.get("counts"),
            alpha=float(data.get("alpha", 0.0)),
        )

    def _check_fitted(self) -> None:
        if not hasattr(self, "table_"):
            raise NotFittedError("this CognitiveStatusFilter is not fitted yet; call fit first")

    def __repr__(self) -> str:
        return f"CognitiveStatusFilter(alpha={self.alpha!r}, prior={tuple(self.prior)!r})"
