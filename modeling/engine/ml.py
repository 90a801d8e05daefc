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

Leave-one-out folds (step 18) start from the full-data fit and take Newton steps with the fold's
exact Hessian at that fit: the fold's objective is the full one minus the terms of monologue m
and object o, so its value, gradient and Hessian at the start are sums of per-sequence terms
computed once (total - monologue - object + cell). Every later iterate is evaluated exactly on
the fold's data (many folds per vectorised pass) over the tree of the sequences' distinct
prefixes of p_l: sequences with the same prefix share its beliefs, so a pass visits each
prefix once, with the fold's counts on it again total - monologue - object + cell (about a
fifth of the work of a pass over every sequence and step in a large study). The fold stops by
the same rule as the full fit: relative change of the objective below ``tol`` between iterates, or gradient max-norm
below ``gtol``. A fold that does not get there in a few steps is finished by L-BFGS-B.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import minimize
from scipy.sparse import csr_matrix
from sklearn.base import BaseEstimator
from sklearn.exceptions import NotFittedError

from .counts import as_padded
from .filter import filter_beliefs, linguistic_sequence
from .statuses import COGNITIVE_STATUSES, argmax_first

__all__ = [
    "LeaveOneOutFits",
    "MaximumLikelihoodFilter",
    "leave_one_out_fits",
    "log_likelihood",
]

Progress = Callable[[int, int, str], None]

_TINY = 1e-300
# Quasi-Newton iterations per fold before L-BFGS-B takes over, and the largest logit step in one.
_QUASI_NEWTON_STEPS = 200
_MAX_STEP = 5.0
# Folds evaluated together: bounded so that one pass holds about this many floats per array
# (small enough for the arrays of one prefix depth to stay in cache).
_BATCH_FLOATS = 1_000_000
_HESSIAN_STEP = 1e-5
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
# Leave-one-out data: the sequences' distinct prefixes


@dataclass(frozen=True)
class _Prefixes:
    """The distinct prefixes of the sequences' p_l, depth by depth, and their counts.

    Sequences that share the prefix up to step t share the belief b_t for every table and
    prior, so a pass over the distinct prefixes (a tree: each node is its parent plus one step)
    gives every fold's objective exactly, with a fold's counts on a node summed over the
    sequences it keeps. Per depth t (N_t nodes): ``p_l[t]`` (3, N_t), ``padding[t]`` (N_t,),
    ``parent[t]`` (N_t,), ``children[t]`` the sparse (N_t, N_t-1) matrix of node to parent
    (None at t = 0); ``total[t]`` (N_t, 3), ``by_monologue[t]`` (M, N_t, 3) and
    ``by_object[t]`` (O, N_t, 3): the counts on each node; ``node[t]`` (S,): each sequence's
    node (-1 after its last counted step).
    """

    p_l: list[np.ndarray]
    padding: list[np.ndarray]
    parent: list[np.ndarray]
    children: list[Any]
    total: list[np.ndarray]
    by_monologue: list[np.ndarray]
    by_object: list[np.ndarray]
    node: list[np.ndarray]
    counts: np.ndarray

    @property
    def n_nodes(self) -> int:
        return sum(p.shape[1] for p in self.p_l)

    def fold_counts(self, monologues: np.ndarray, objects: np.ndarray) -> list[np.ndarray]:
        """Return each fold's counts per depth (F, 3, N_t): total - monologue - object + cell."""
        n_objects = self.by_object[0].shape[0] if self.by_object else 0
        cells = monologues * n_objects + objects
        out = []
        for t, total in enumerate(self.total):
            counts = total[None] - self.by_monologue[t][monologues] - self.by_object[t][objects]
            node = self.node[t][cells]
            kept = np.flatnonzero(node >= 0)
            counts[kept, node[kept]] += self.counts[cells[kept], t]
            out.append(np.ascontiguousarray(counts.transpose(0, 2, 1)))
        return out


def _prefixes(data: _Sequences, n_monologues: int, n_objects: int) -> _Prefixes:
    """Return the prefix tree of the sequences (monologue-major, as _sequences orders them)."""
    counts = data.counts
    n_seq, n_steps = counts.shape[:2]
    observed = counts.sum(axis=-1) > 0
    last = np.where(observed.any(axis=1), n_steps - np.argmax(observed[:, ::-1], axis=1), 0)
    monologue = np.arange(n_seq) // max(n_objects, 1)
    obj = np.arange(n_seq) % max(n_objects, 1)
    depths = []
    previous, n_before = np.zeros(n_seq, dtype=int), 1
    for t in range(n_steps):
        seqs = np.flatnonzero(last > t)
        key = np.concatenate([previous[seqs, None].astype(float), data.p_l[seqs, t]], axis=1)
        unique, inverse = np.unique(key, axis=0, return_inverse=True)
        inverse = inverse.ravel()
        node = np.full(n_seq, -1)
        node[seqs] = inverse
        parent = unique[:, 0].astype(int)
        n_t, n_counts = len(unique), counts[seqs, t]
        children = (
            csr_matrix((np.ones(n_t), (np.arange(n_t), parent)), shape=(n_t, n_before))
            if t
            else None
        )
        total = np.zeros((n_t, 3))
        by_monologue = np.zeros((n_monologues, n_t, 3))
        by_object = np.zeros((n_objects, n_t, 3))
        np.add.at(total, inverse, n_counts)
        np.add.at(by_monologue, (monologue[seqs], inverse), n_counts)
        np.add.at(by_object, (obj[seqs], inverse), n_counts)
        p_t = np.ascontiguousarray(unique[:, 1:].T)
        # An all-zero p_l (a step before a later counted one without linguistic data) is the
        # identity, as in _forward_backward.
        padding = np.where(p_t.sum(axis=0) > 0.5, 0.0, 1.0)
        depths.append((p_t, padding, parent, children, total, by_monologue, by_object, node))
        previous, n_before = node, n_t
    fields = [list(column) for column in zip(*depths, strict=True)] if depths else [[]] * 8
    return _Prefixes(*fields, counts=counts)


def _prefix_pass(
    tables: np.ndarray, priors: np.ndarray, prefixes: _Prefixes, counts: list[np.ndarray]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return each fold's data term (F,) and its gradient over tables (F, 9, 3) and priors (F, 3).

    As _forward_backward, with per-fold counts (F, 3, N_t) on the prefix tree's nodes: a node's
    belief is its parent's times the node's M_t, and in the backward pass each node's adjoint
    is its own score plus the sum of what its children pass back. With
    ``x[f, (s', l), node] = b_parent[f, s'] · p_l[l]`` a step is the batched matrix product
    ``b = tableᵀ x`` and the table's gradient ``x · adjointᵀ``, so nothing of size 27 per node
    is formed.
    """
    n_batch, n_rows, _ = tables.shape
    belief = priors[:, :, None]
    ll = np.zeros(n_batch)
    inputs, scores = [], []
    for t, p_t in enumerate(prefixes.p_l):
        before = belief[:, :, prefixes.parent[t]]
        x = (before[:, :, None, :] * p_t[None, None]).reshape(n_batch, n_rows, -1)
        belief = tables.transpose(0, 2, 1) @ x + prefixes.padding[t] * before
        safe = np.maximum(belief, _TINY)
        ll += np.einsum("fks,fks->f", counts[t], np.log(safe))
        inputs.append(x)
        scores.append(counts[t] / safe)
    grad_table = np.zeros((n_batch, n_rows, 3))
    grad_prior = np.zeros((n_batch, 3))
    carry = None
    for t in range(len(prefixes.p_l) - 1, -1, -1):
        adjoint = scores[t] if carry is None else scores[t] + carry
        grad_table += inputs[t] @ adjoint.transpose(0, 2, 1)
        spread = (tables @ adjoint).reshape(n_batch, 3, n_rows // 3, -1)
        back = np.einsum("fils,ls->fis", spread, prefixes.p_l[t])
        back += prefixes.padding[t] * adjoint
        if t == 0:
            grad_prior = back.sum(axis=2)
        else:
            carry = (back.reshape(n_batch * 3, -1) @ prefixes.children[t]).reshape(n_batch, 3, -1)
    return ll, grad_table, grad_prior


def _fold_objective(
    theta: np.ndarray,
    rows: np.ndarray,
    prefixes: _Prefixes,
    counts: list[np.ndarray],
    beta: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Return the step-16 objective (F,) and its gradient over logits (F, P) of a batch of folds."""
    tables, priors = _unpack(theta, rows)
    ll, g_table, g_prior = _prefix_pass(tables, priors, prefixes, counts)
    return _over_logits(theta, rows, tables, priors, ll, g_table, g_prior, beta)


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


# --------------------------------------------------------------------------------------------
# Leave-one-out folds


@dataclass(frozen=True)
class LeaveOneOutFits:
    """The fit of every leave-one-(monologue, object)-out fold of step 18.

    ``tables[m, o]`` (3, 3, 3) and ``priors[m, o]`` (3,) were fitted without monologue m and
    object o; ``objective[m, o]`` is the fold's step-16 objective there, ``iterations`` the
    exact evaluations each fold took and ``fallback`` the folds finished by L-BFGS-B.
    """

    tables: np.ndarray
    priors: np.ndarray
    objective: np.ndarray
    iterations: np.ndarray
    fallback: int


def _hessians(theta: np.ndarray, rows: np.ndarray, data: _Sequences) -> np.ndarray:
    """Return each sequence's Hessian (S, P, P) of the data term by central differences."""
    n_params = theta.size
    hessians = np.empty((data.n_sequences, n_params, n_params))
    for k in range(n_params):
        step = np.zeros(n_params)
        step[k] = _HESSIAN_STEP
        _, up = _per_sequence(theta + step, rows, data)
        _, down = _per_sequence(theta - step, rows, data)
        hessians[:, :, k] = (up - down) / (2 * _HESSIAN_STEP)
    return 0.5 * (hessians + hessians.transpose(0, 2, 1))


def _smoothing_hessian(theta: np.ndarray, rows: np.ndarray, beta: float) -> np.ndarray:
    """Return the Hessian (P, P) of the smoothing term over logits (block-diagonal, 2x2)."""
    n_params = theta.size
    hessian = np.zeros((n_params, n_params))
    if beta == 0:
        return hessian
    tables, priors = _unpack(theta[None], rows)
    probs = np.concatenate([tables[0, rows], priors], axis=0)
    for r, p in enumerate(probs):
        # d/dθ_j of β (1 - 3 p_k) = -3β p_k (δ_kj - p_j)
        block = -3 * beta * (np.diag(p) - np.outer(p, p))
        hessian[3 * r : 3 * r + 3, 3 * r : 3 * r + 3] = block
    return hessian


def leave_one_out_fits(
    histograms: Any,
    p_l: Any,
    lengths: Any = None,
    *,
    ml_alpha: float = 0.0,
    tol: float = 1e-10,
    gtol: float = 1e-8,
    full: MaximumLikelihoodFilter | None = None,
    progress: Progress | None = None,
) -> LeaveOneOutFits:
    """Fit every leave-one-(monologue, object)-out fold of step 18, warm-started from the full fit.

    Parameters
    ----------
    histograms, p_l : (M, T, O, 3)
    lengths : (M,), optional
    ml_alpha, tol, gtol : as for MaximumLikelihoodFilter
    full : MaximumLikelihoodFilter, optional
        The full-data fit on the same data (fitted here otherwise).
    progress : callable(done, total, stage), optional
        Called after each batch of folds.
    """
    histograms = as_padded(histograms, "histograms")
    n_monologues, _, n_objects, _ = histograms.shape
    data = _sequences(histograms, p_l, lengths)
    n_folds = n_monologues * n_objects
    if full is None:
        full = MaximumLikelihoodFilter(ml_alpha, tol, gtol)._fit_data(data)
    beta = float(ml_alpha)
    monologue = np.repeat(np.arange(n_monologues), n_objects)
    obj = np.tile(np.arange(n_objects), n_monologues)
    has_data = data.counts.sum(axis=(1, 2)) > 0

    n_symbols = data.p_l.shape[-1]
    tables = np.full((n_folds, 3 * n_symbols, 3), 1 / 3)
    priors = np.full((n_folds, 3), 1 / 3)
    objective = np.zeros(n_folds)
    iterations = np.zeros(n_folds, dtype=int)
    fallback = 0

    rows_full = full.active_rows_.ravel()
    theta_full = full.theta_
    # A fold's rows: the linguistic statuses present in the sequences with data it keeps.
    present = ((data.p_l > 0).any(axis=1) & has_data[:, None]).astype(float)
    present = present.reshape(n_monologues, n_objects, n_symbols)
    fold_present = _fold_sums(present) > 0.5
    fold_rows = np.tile(fold_present.reshape(n_folds, n_symbols), (1, 3))
    with_data = has_data.reshape(n_monologues, n_objects).astype(float)
    trained = _fold_sums(with_data).ravel() > 0.5
    if theta_full.size and trained.any():
        ll_seq, grad_seq = _per_sequence(theta_full, rows_full, data)
        hess_seq = _hessians(theta_full, rows_full, data)
        smooth_value, smooth_grad = _smoothing(theta_full[None], rows_full, beta)
        smooth_hess = _smoothing_hessian(theta_full, rows_full, beta)
        n_params = theta_full.size
        shape = (n_monologues, n_objects)
        start_value = _fold_sums(ll_seq.reshape(shape)).ravel() + smooth_value[0]
        start_grad = _fold_sums(grad_seq.reshape(*shape, n_params)).reshape(n_folds, -1)
        start_grad += smooth_grad[0]
        start_hess = _fold_sums(hess_seq.reshape(*shape, n_params, n_params))
        start_hess = start_hess.reshape(n_folds, n_params, n_params) + smooth_hess
        # Rows without data in a fold stay uniform: zero their logits and freeze them.
        params_of_row = np.repeat(rows_full.nonzero()[0], 3)
        frozen = np.concatenate(
            [~fold_rows[:, params_of_row], np.zeros((n_folds, 3), dtype=bool)], axis=1
        )
        theta = np.where(frozen, 0.0, theta_full[None, :])
        start_grad = np.where(frozen, 0.0, start_grad)
        eye = np.eye(n_params)
        start_hess = np.where(frozen[:, :, None] | frozen[:, None, :], 0.0, start_hess)
        start_hess -= frozen[:, :, None] * eye[None]

        prefixes = _prefixes(data, n_monologues, n_objects)
        per_batch = max(1, _BATCH_FLOATS // max(1, prefixes.n_nodes * 3 * n_symbols))
        pending = np.flatnonzero(trained)
        done_count = n_folds - len(pending)
        for begin in range(0, len(pending), per_batch):
            batch = pending[begin : begin + per_batch]
            counts = prefixes.fold_counts(monologue[batch], obj[batch])

            def evaluate(
                trial: np.ndarray, idx: np.ndarray, counts: list[np.ndarray] = counts
            ) -> tuple[np.ndarray, np.ndarray]:
                return _fold_objective(trial, rows_full, prefixes, [c[idx] for c in counts], beta)

            fits = _quasi_newton_folds(
                theta[batch],
                start_value[batch],
                start_grad[batch],
                start_hess[batch],
                frozen[batch],
                evaluate,
                tol,
                gtol,
            )
            theta_b, value_b, iters_b, ok_b = fits
            for k in np.flatnonzero(~ok_b):
                f = batch[k]
                rows_f = fold_rows[f]
                weight = ((monologue != monologue[f]) & (obj != obj[f])).astype(float)
                start_tables, start_priors = _unpack(theta_b[k : k + 1], rows_full)
                start_f = _pack(start_tables[0], start_priors[0], rows_f)
                t_f, v_f, n_f, _ = _fit_logits(start_f, rows_f, data, weight, beta, tol, gtol)
                tab, pri = _unpack(t_f[None], rows_f)
                theta_b[k] = _pack(tab[0], pri[0], rows_full)
                value_b[k], iters_b[k] = v_f, iters_b[k] + n_f
                fallback += 1
            tab_b, pri_b = _unpack(theta_b, rows_full)
            # Rows of the full fit that were frozen are uniform through their zero logits;
            # rows without data in the full fit are uniform already.
            tables[batch], priors[batch] = tab_b, pri_b
            objective[batch], iterations[batch] = value_b, iters_b
            done_count += len(batch)
            if progress is not None:
                progress(done_count, n_folds, "csf_ml folds")
    elif progress is not None:
        progress(n_folds, n_folds, "csf_ml folds")
    return LeaveOneOutFits(
        tables=tables.reshape(n_monologues, n_objects, 3, n_symbols, 3),
        priors=priors.reshape(n_monologues, n_objects, 3),
        objective=objective.reshape(n_monologues, n_objects),
        iterations=iterations.reshape(n_monologues, n_objects),
        fallback=fallback,
    )


def _fold_sums(values: np.ndarray) -> np.ndarray:
    """Return, for per-sequence values (M, O, ...), each fold's sum without row m and column o."""
    total = values.sum(axis=(0, 1))
    return total - values.sum(axis=1)[:, None] - values.sum(axis=0)[None, :] + values


def _quasi_newton_folds(
    theta: np.ndarray,
    value: np.ndarray,
    grad: np.ndarray,
    hessian: np.ndarray,
    frozen: np.ndarray,
    evaluate: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]],
    tol: float,
    gtol: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Run BFGS on a batch of folds; return (θ, objective, evaluations, converged).

    ``evaluate(θ, idx)`` returns the objective and its gradient of the folds idx of the batch.

    The inverse-Hessian estimate starts from the fold's exact Hessian at the full fit, so the
    first step is Newton's; BFGS updates then track the curvature, which matters where the
    optimum lies on the simplex's boundary and logits keep moving. Each iterate is evaluated
    exactly; a step that fails Armijo's test is halved. The stopping rule is step 17's, tested
    after each accepted step (after a step halved many times only the gradient test counts).
    """
    n_batch = theta.shape[0]
    theta, value, grad = theta.copy(), value.copy(), grad.copy()
    inverse = _inverse_curvature(hessian)
    inverse[frozen] = 0.0
    inverse.transpose(0, 2, 1)[frozen] = 0.0
    evaluations = np.zeros(n_batch, dtype=int)
    done = np.abs(grad).max(axis=1, initial=0.0) <= gtol
    scale = np.ones(n_batch)
    for _ in range(_QUASI_NEWTON_STEPS):
        active = np.flatnonzero(~done)
        if active.size == 0:
            break
        direction = np.einsum("fpq,fq->fp", inverse[active], grad[active])
        # No motion along the softmax's flat directions (a constant added to a row's logits).
        grouped = direction.reshape(active.size, -1, 3)
        direction = (grouped - grouped.mean(axis=-1, keepdims=True)).reshape(active.size, -1)
        size = np.abs(direction).max(axis=1)
        direction *= np.minimum(1.0, _MAX_STEP / np.maximum(size, 1e-300))[:, None]
        slope = np.einsum("fp,fp->f", direction, grad[active])
        scale[active] = 1.0
        pending = np.arange(active.size)
        while pending.size:
            idx = active[pending]
            trial = theta[idx] + scale[idx, None] * direction[pending]
            new_value, new_grad = evaluate(trial, idx)
            new_grad[frozen[idx]] = 0.0
            evaluations[idx] += 1
            armijo = new_value >= value[idx] + 1e-4 * scale[idx] * slope[pending]
            give_up = scale[idx] < 1e-6
            ok = armijo | give_up
            chosen, fold = pending[ok], idx[ok]
            if fold.size:
                step = trial[ok] - theta[fold]
                change = -(new_grad[ok] - grad[fold])  # of the minimised -objective
                inverse[fold] = _bfgs_update(inverse[fold], step, change)
                relative = np.abs(new_value[ok] - value[fold]) / np.maximum(
                    np.maximum(np.abs(value[fold]), np.abs(new_value[ok])), 1.0
                )
                small_gradient = np.abs(new_grad[ok]).max(axis=1, initial=0.0) <= gtol
                trusted = scale[fold] >= 1 / 16
                improved = new_value[ok] >= value[fold]
                theta[fold] = np.where(improved[:, None], trial[ok], theta[fold])
                value[fold] = np.where(improved, new_value[ok], value[fold])
                grad[fold] = np.where(improved[:, None], new_grad[ok], grad[fold])
                done[fold] = small_gradient | ((relative <= tol) & trusted)
                del chosen
            scale[idx[~ok]] *= 0.5
            pending = pending[~ok]
    return theta, value, evaluations, done


def _inverse_curvature(hessian: np.ndarray) -> np.ndarray:
    """Return positive-definite inverses (F, P, P) of the minimised objective's Hessians.

    Eigenvalues are mirrored and floored, so that the first step ascends even where the
    Hessian at the full fit is not negative definite for the fold.
    """
    values, vectors = np.linalg.eigh(-hessian)
    scale = np.maximum(np.abs(values).max(axis=1, keepdims=True), 1.0)
    values = np.maximum(np.abs(values), 1e-9 * scale)
    return np.einsum("fpk,fk,fqk->fpq", vectors, 1 / values, vectors)


def _bfgs_update(inverse: np.ndarray, step: np.ndarray, change: np.ndarray) -> np.ndarray:
    """Return the BFGS update of inverse Hessians (F, P, P); skipped where curvature ≤ 0."""
    curvature = np.einsum("fp,fp->f", step, change)
    good = curvature > 1e-12 * np.linalg.norm(step, axis=1) * np.linalg.norm(change, axis=1)
    if not good.any():
        return inverse
    out = inverse.copy()
    h, s, y = inverse[good], step[good], change[good]
    rho = 1 / curvature[good]
    hy = np.einsum("fpq,fq->fp", h, y)
    yhy = np.einsum("fp,fp->f", y, hy)
    out[good] = (
        h
        - rho[:, None, None] * (hy[:, :, None] * s[:, None, :] + s[:, :, None] * hy[:, None, :])
        + (rho**2 * yhy + rho)[:, None, None] * s[:, :, None] * s[:, None, :]
    )
    return out
