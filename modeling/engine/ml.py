"""The maximum-likelihood CSF (``csf_ml``) of docs/design.md protocol version 2, steps 13-18.

The filter is linear, ``b_t = b_{t-1} M_t`` with ``M_t = Σ_l p_L[t][l] · table[·][l][·]``, so the
log-likelihood of the crowd's answers and its exact gradient come from one forward and one
backward pass over all (monologue, object) sequences at once (a loop over utterances only).

Parametrisation: each included row ``table[s'][l]`` and the prior are a softmax of three
logits ``(θ_I, θ_A, θ_F)``, all 0 at the uniform start. The softmax is symmetric in its three
logits, so an independent implementation with the same parametrisation follows the same path
from the same start, which matters where the likelihood has several optima (small studies).
Its flat direction (adding a constant to a row's logits) is projected out of every fold step.
Rows whose linguistic status never occurs in a step that enters the likelihood have no data and
stay uniform: they are not parameters at all.

Stopping rule (step 17): the full-data fit is scipy's L-BFGS-B with ``ftol = tol`` (its test is
exactly the relative change of the objective between iterates, ``(f_k - f_k+1) / max(|f_k|,
|f_k+1|, 1) <= tol``) and ``gtol`` (the max-norm of the gradient over the logits).

The leave-one-out folds of step 18 are ``modeling.engine.leave_one_out``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import minimize
from sklearn.base import BaseEstimator
from sklearn.exceptions import NotFittedError

from .counts import as_padded
from .filter import filter_beliefs, linguistic_sequence
from .statuses import COGNITIVE_STATUSES, argmax_first

__all__ = ["MaximumLikelihoodFilter", "log_likelihood"]

Progress = Callable[[int, int, str], None]

_TINY = 1e-300
_EYE4 = np.eye(3)[None, :, :, None]


# --------------------------------------------------------------------------------------------
# Data


@dataclass(frozen=True)
class _Sequences:
    """Every (monologue, object) sequence as counts ``n[s, t, k]`` and ``p_l[s, t, l]``.

    Steps after the last one with a participant are cut (they do not enter the likelihood);
    padded steps have an all-zero ``p_l``, which the forward pass treats as the identity.
    """

    counts: np.ndarray
    p_l: np.ndarray

    @property
    def n_sequences(self) -> int:
        return self.counts.shape[0]

    def layout(self) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Return p_l and counts as (T, 3, S) and the padding (T, S), or None without any."""
        cached = self.__dict__.get("_layout")
        if cached is None:
            p_steps = np.ascontiguousarray(self.p_l.transpose(1, 2, 0))
            counts = np.ascontiguousarray(self.counts.transpose(1, 2, 0))
            padding = 1.0 - p_steps.sum(axis=1)
            padding = padding if np.any(padding > 0.5) else None
            cached = (p_steps, counts, padding)
            object.__setattr__(self, "_layout", cached)
        return cached


def _sequences(histograms: Any, p_l: Any, lengths: Any = None) -> _Sequences:
    """Return the sequences of a study in protocol order (monologue-major), see _Sequences."""
    counts = as_padded(histograms, "histograms")
    p_l = as_padded(p_l, "p_l", width=None)
    if counts.shape[:3] != p_l.shape[:3]:
        raise ValueError(f"histograms {counts.shape} and p_l {p_l.shape} differ in shape")
    n_monologues, t_max, n_objects, n_symbols = p_l.shape
    if lengths is not None:
        lengths = np.asarray(lengths, dtype=int)
        if lengths.shape != (n_monologues,):
            raise ValueError("lengths must give one length per monologue")
        beyond = np.arange(t_max)[None, :] >= lengths[:, None]
        counts = np.where(beyond[:, :, None, None], 0.0, counts)
        p_l = np.where(beyond[:, :, None, None], 0.0, p_l)
    if np.any(counts < 0) or not np.all(np.isfinite(counts)):
        raise ValueError("histograms must hold non-negative counts")
    counts = counts.transpose(0, 2, 1, 3).reshape(n_monologues * n_objects, t_max, 3)
    p_l = p_l.transpose(0, 2, 1, 3).reshape(n_monologues * n_objects, t_max, n_symbols)
    return _trimmed(counts, p_l)


def _trimmed(counts: np.ndarray, p_l: np.ndarray) -> _Sequences:
    """Return sequences with p_l zeroed after each one's last counted step, cut to the last."""
    observed = counts.sum(axis=-1) > 0
    any_step = observed.any(axis=0)
    t_used = int(np.flatnonzero(any_step)[-1]) + 1 if any_step.any() else 0
    last = np.where(observed.any(axis=1), observed.shape[1] - np.argmax(observed[:, ::-1], 1), 0)
    entering = np.arange(counts.shape[1])[None, :] < last[:, None]
    p_l = np.where(entering[:, :, None], p_l, 0.0)
    return _Sequences(
        np.ascontiguousarray(counts[:, :t_used]), np.ascontiguousarray(p_l[:, :t_used])
    )


def _active_rows(p_l: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    """Return the (9,) mask of rows (s', l) whose l occurs in a step that enters the likelihood."""
    if weights is None:
        present = p_l.reshape(-1, p_l.shape[-1]).max(axis=0, initial=0.0) > 0
    else:
        present = np.einsum("s,stl->l", weights, (p_l > 0).astype(float)) > 0
    return np.tile(present, 3)


# --------------------------------------------------------------------------------------------
# Parameters: logits (θ_I, θ_A, θ_F) per active row, then three for the prior.


def _softmax(logits: np.ndarray) -> np.ndarray:
    """Return the softmax over the last axis (3 logits)."""
    full = logits - logits.max(axis=-1, keepdims=True)
    e = np.exp(full)
    return e / e.sum(axis=-1, keepdims=True)


def _logits(probabilities: np.ndarray) -> np.ndarray:
    """Return centred logits of distributions (..., 3); zeros are clipped to 1e-12."""
    log_p = np.log(np.maximum(np.asarray(probabilities, dtype=float), 1e-12))
    return log_p - log_p.mean(axis=-1, keepdims=True)


def _unpack(theta: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (tables (F, R, 3), priors (F, 3)) from logits (F, P); inactive rows uniform."""
    n_batch = theta.shape[0]
    n_active = int(rows.sum())
    tables = np.full((n_batch, rows.size, 3), 1 / 3)
    tables[:, rows] = _softmax(theta[:, : 3 * n_active].reshape(n_batch, n_active, 3))
    return tables, _softmax(theta[:, 3 * n_active :])


def _pack(table: np.ndarray, prior: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Return the logits (P,) of a table (3, L, 3) and a prior (3,)."""
    return np.concatenate([_logits(np.asarray(table).reshape(-1, 3)[rows]).ravel(), _logits(prior)])


def _to_logits(grad: np.ndarray, probabilities: np.ndarray) -> np.ndarray:
    """Chain a gradient over probabilities (..., 3) through the softmax to its logits."""
    inner = (grad * probabilities).sum(axis=-1, keepdims=True)
    return probabilities * (grad - inner)


# --------------------------------------------------------------------------------------------
# Forward and backward passes


def _forward_backward(
    tables: np.ndarray,
    priors: np.ndarray,
    data: _Sequences,
    weights: np.ndarray | None,
    *,
    gradient: bool = True,
    per_sequence: bool = False,
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """Return the data term of step 16 and its gradient over table and prior probabilities.

    Parameters
    ----------
    tables : (F, 9, 3)
        One table per batch entry, rows (s', l) in the order of ``table.reshape(9, 3)``.
    priors : (F, 3)
    data : _Sequences
        S sequences of T steps.
    weights : (F, S) or None
        Weight of each sequence in each batch entry's likelihood (1 for all when None).
    per_sequence : bool
        Return per-sequence terms (F must be 1): ll (S,), gradients (S, 9, 3) and (S, 3).

    Returns
    -------
    (ll (F,), grad_table (F, 9, 3), grad_prior (F, 3))

    Arrays are laid out (F, status, S) so that every operation runs over long contiguous rows
    of sequences: ``M_t`` for all sequences is one matrix product of the table with p_L.
    """
    p_steps, n_steps_counts, padding = data.layout()
    n_steps, n_symbols, n_seq = p_steps.shape
    n_batch = tables.shape[0]
    # by_l[f, (s', s), l] = table[f][s'][l][s]
    by_l = (
        tables.reshape(n_batch, 3, n_symbols, 3)
        .transpose(0, 1, 3, 2)
        .reshape(n_batch * 9, n_symbols)
    )
    belief = np.repeat(priors[:, :, None], n_seq, axis=2)
    transitions, beliefs = [], [belief]
    for t in range(n_steps):
        m_t = (by_l @ p_steps[t]).reshape(n_batch, 3, 3, n_seq)
        if padding is not None:
            m_t += padding[t] * _EYE4
        belief = np.einsum("fis,fijs->fjs", belief, m_t)
        transitions.append(m_t)
        beliefs.append(belief)
    stacked = np.stack(beliefs[1:], axis=1)  # (F, T, 3, S)
    log_b = np.log(np.maximum(stacked, _TINY))
    per_seq_ll = np.einsum("tks,ftks->fs", n_steps_counts, log_b)
    if per_sequence:
        ll = per_seq_ll[0]
    elif weights is None:
        ll = per_seq_ll.sum(axis=1)
    else:
        ll = np.einsum("fs,fs->f", weights, per_seq_ll)
    if not gradient:
        return ll, None, None
    scores = n_steps_counts[None] / np.maximum(stacked, _TINY)
    if weights is not None:
        scores *= weights[:, None, None, :]
    adjoint = np.zeros((n_batch, 3, n_seq))
    grad_shape = (n_seq if per_sequence else n_batch, 3, n_symbols, 3)
    grad_table = np.zeros(grad_shape)
    for t in range(n_steps - 1, -1, -1):
        adjoint += scores[:, t]
        outer = beliefs[t][:, :, None, :] * adjoint[:, None, :, :]  # (F, s', s, S)
        if per_sequence:
            grad_table += np.einsum("ijs,sl->silj", outer[0], p_steps[t].T)
        else:
            grad_table += (
                (outer.reshape(n_batch * 9, n_seq) @ p_steps[t].T)
                .reshape(n_batch, 3, 3, n_symbols)
                .transpose(0, 1, 3, 2)
            )
        adjoint = np.einsum("fijs,fjs->fis", transitions[t], adjoint)
    grad_table = grad_table.reshape(-1, 3 * n_symbols, 3)
    grad_prior = adjoint[0].T if per_sequence else adjoint.sum(axis=2)
    return ll, grad_table, grad_prior


def _smoothing(theta: np.ndarray, rows: np.ndarray, beta: float) -> tuple[np.ndarray, np.ndarray]:
    """Return β (Σ log table + Σ log π) over the active rows and its gradient over logits."""
    if beta == 0:
        return np.zeros(theta.shape[0]), np.zeros_like(theta)
    tables, priors = _unpack(theta, rows)
    probs = np.concatenate([tables[:, rows], priors[:, None, :]], axis=1)
    value = beta * np.log(np.maximum(probs, _TINY)).sum(axis=(1, 2))
    grad = beta * (1 - 3 * probs)
    return value, grad.reshape(theta.shape[0], -1)


def _over_logits(theta, rows, tables, priors, ll, g_table, g_prior, beta):
    """Return objective (F,) and gradient over logits (F, P) from the data term and its gradient."""
    grad = np.concatenate(
        [
            _to_logits(g_table[:, rows], tables[:, rows]).reshape(theta.shape[0], -1),
            _to_logits(g_prior, priors),
        ],
        axis=1,
    )
    value, smooth = _smoothing(theta, rows, beta)
    return ll + value, grad + smooth


def _objective(
    theta: np.ndarray,
    rows: np.ndarray,
    data: _Sequences,
    weights: np.ndarray | None,
    beta: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Return the step-16 objective (F,) and its gradient over logits (F, P)."""
    tables, priors = _unpack(theta, rows)
    ll, g_table, g_prior = _forward_backward(tables, priors, data, weights)
    return _over_logits(theta, rows, tables, priors, ll, g_table, g_prior, beta)


def _per_sequence(
    theta: np.ndarray, rows: np.ndarray, data: _Sequences
) -> tuple[np.ndarray, np.ndarray]:
    """Return each sequence's data term (S,) and its gradient over logits (S, P)."""
    tables, priors = _unpack(theta[None], rows)
    ll, g_table, g_prior = _forward_backward(tables, priors, data, None, per_sequence=True)
    grad = np.concatenate(
        [
            _to_logits(g_table[:, rows], tables[:, rows]).reshape(len(ll), -1),
            _to_logits(g_prior, priors),
        ],
        axis=1,
    )
    return ll, grad


# --------------------------------------------------------------------------------------------
# Public functions and the estimator


def log_likelihood(table: Any, prior: Any, histograms: Any, p_l: Any, lengths: Any = None) -> float:
    """Return the data term of protocol step 16 for a table and a prior (-inf if impossible).

    Parameters
    ----------
    table : (3, 3, 3)
    prior : (3,)
    histograms, p_l : (M, T, O, 3) arrays or lists of (T_m, O, 3) arrays, as for fit.
    lengths : (M,), optional
        Utterances per monologue; steps beyond are ignored.
    """
    data = _sequences(histograms, p_l, lengths)
    if data.n_sequences == 0 or data.counts.shape[1] == 0:
        return 0.0
    tables = np.asarray(table, dtype=float).reshape(1, -1, 3)
    priors = np.asarray(prior, dtype=float).reshape(1, 3)
    with np.errstate(divide="ignore"):
        return _exact_log_likelihood(tables, priors, data)


def _exact_log_likelihood(tables: np.ndarray, priors: np.ndarray, data: _Sequences) -> float:
    """Return the data term with log 0 = -inf where a count is positive (one table)."""
    belief = np.broadcast_to(priors[0], (data.n_sequences, 3)).copy()
    total = 0.0
    padding = 1.0 - data.p_l.sum(axis=-1)
    for t in range(data.counts.shape[1]):
        x = (belief[:, :, None] * data.p_l[:, t, None, :]).reshape(len(belief), -1)
        belief = x @ tables[0] + padding[:, t, None] * belief
        n_t = data.counts[:, t]
        positive = n_t > 0
        if np.any(belief[positive] <= 0):
            return float("-inf")
        total += float((n_t[positive] * np.log(belief[positive])).sum())
    return total


def _fit_logits(
    start: np.ndarray,
    rows: np.ndarray,
    data: _Sequences,
    weights: np.ndarray | None,
    beta: float,
    tol: float,
    gtol: float,
) -> tuple[np.ndarray, float, int, bool]:
    """Maximise the objective with L-BFGS-B from start; return (θ, objective, iterations, ok)."""
    if start.size == 0:
        value, _ = _objective(start[None], rows, data, weights, beta)
        return start, float(value[0]), 0, True
    w = None if weights is None else weights[None]

    def negative(theta: np.ndarray) -> tuple[float, np.ndarray]:
        value, grad = _objective(theta[None], rows, data, w, beta)
        return -float(value[0]), -grad[0]

    result = minimize(
        negative,
        start,
        jac=True,
        method="L-BFGS-B",
        options={"ftol": tol, "gtol": gtol, "maxiter": 20_000, "maxfun": 40_000},
    )
    # scipy ends with "ABNORMAL" when the line search cannot improve at machine precision:
    # the iterate is then as converged as floating point allows.
    ok = bool(result.success) or "ABNORMAL" in str(result.message)
    return result.x, -float(result.fun), int(result.nit), ok


class MaximumLikelihoodFilter(BaseEstimator):
    """Estimate the CSF table and prior by maximum likelihood of the crowd's reported statuses.

    Parameters
    ----------
    ml_alpha : float, default 0.0
        β of protocol step 16: 0 is maximum likelihood, β > 0 the MAP under Dirichlet(β + 1).
    tol : float, default 1e-10
        Stop when the relative change of the objective between iterates is below tol.
    gtol : float, default 1e-8
        Or when the max-norm of the gradient over the logits is below gtol.

    Attributes
    ----------
    table_ : ndarray (3, 3, 3)
        ``table_ml[s'][l][s]``.
    prior_ : ndarray (3,)
        π over (I, A, F).
    log_likelihood_ : float
        The data term of step 16 at the fit.
    objective_ : float
        The data term plus the smoothing term.
    active_rows_ : ndarray (3, 3) of bool
        Rows that had data (the others are uniform).
    n_iter_ : int
    converged_ : bool
    classes_ : tuple
    """

    def __init__(self, ml_alpha: float = 0.0, tol: float = 1e-10, gtol: float = 1e-8):
        self.ml_alpha = ml_alpha
        self.tol = tol
        self.gtol = gtol

    def _check_params(self) -> None:
        if not self.ml_alpha >= 0:
            raise ValueError("ml_alpha must be >= 0")
        if not (self.tol > 0 and self.gtol > 0):
            raise ValueError("tol and gtol must be > 0")

    def fit(
        self, histograms: Any, p_l: Any, lengths: Any = None, *, start: Any = None
    ) -> MaximumLikelihoodFilter:
        """Fit table and prior to status histograms and linguistic statuses.

        Parameters
        ----------
        histograms, p_l : (M, T, O, 3) arrays or lists of (T_m, O, 3) arrays
            As for :meth:`CognitiveStatusFilter.fit`.
        lengths : (M,), optional
        start : (table, prior) or a fitted MaximumLikelihoodFilter, optional
            Warm start; uniform otherwise (protocol step 17).

        Returns
        -------
        self
        """
        self._check_params()
        data = _sequences(histograms, p_l, lengths)
        return self._fit_data(data, start)

    def _fit_data(self, data: _Sequences, start: Any = None) -> MaximumLikelihoodFilter:
        rows = _active_rows(data.p_l)
        if start is None:
            theta0 = np.zeros(3 * int(rows.sum()) + 3)
        else:
            table, prior = (
                (start.table_, start.prior_)
                if isinstance(start, MaximumLikelihoodFilter)
                else start
            )
            theta0 = _pack(np.asarray(table, dtype=float), np.asarray(prior, dtype=float), rows)
        theta, objective, n_iter, ok = _fit_logits(
            theta0, rows, data, None, float(self.ml_alpha), self.tol, self.gtol
        )
        tables, priors = _unpack(theta[None], rows)
        self.theta_ = theta
        self.table_ = tables[0].reshape(3, -1, 3)
        self.prior_ = priors[0]
        self.active_rows_ = rows.reshape(3, -1)
        self.objective_ = objective
        self.log_likelihood_ = objective - float(_smoothing(theta[None], rows, self.ml_alpha)[0][0])
        self.n_iter_ = n_iter
        self.converged_ = ok
        self.classes_ = COGNITIVE_STATUSES
        self._data = data
        return self

    def predict_proba(self, p_l_sequence: Any) -> np.ndarray:
        """Return the belief over (I, A, F) after each utterance, as CognitiveStatusFilter does."""
        if not hasattr(self, "table_"):
            raise NotFittedError("this MaximumLikelihoodFilter is not fitted yet; call fit first")
        sequence = linguistic_sequence(p_l_sequence)
        single = sequence.ndim == 2
        batch = sequence[:, None, :] if single else sequence.reshape(sequence.shape[0], -1, 3)
        beliefs = filter_beliefs(self.table_, batch.transpose(1, 0, 2), self.prior_)
        beliefs = beliefs.transpose(1, 0, 2)
        return beliefs[:, 0, :] if single else beliefs.reshape(sequence.shape)

    def predict(self, p_l_sequence: Any) -> np.ndarray:
        """Return the most probable status after each utterance (ties to the first in I, A, F)."""
        return np.asarray(COGNITIVE_STATUSES)[argmax_first(self.predict_proba(p_l_sequence))]

    def __repr__(self) -> str:
        return (
            f"MaximumLikelihoodFilter(ml_alpha={self.ml_alpha!r}, tol={self.tol!r}, "
            f"gtol={self.gtol!r})"
        )
