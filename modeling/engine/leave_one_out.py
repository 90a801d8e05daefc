"""The leave-one-(monologue, object)-out folds of ``csf_ml``: docs/design.md version 2, step 18.

The folds start from the full-data fit (``modeling.engine.ml``) and take Newton steps with the
fold's exact Hessian at that fit: the fold's objective is the full one minus the terms of monologue
m and object o, so its value, gradient and Hessian at the start are sums of per-sequence terms
computed once (total - monologue - object + cell). Every later iterate is evaluated exactly on the
fold's data (many folds per vectorised pass) over the tree of the sequences' distinct prefixes of
p_l: sequences with the same prefix share its beliefs, so a pass visits each prefix once, with the
fold's counts on it again total - monologue - object + cell (about a fifth of the work of a pass
over every sequence and step in a large study). The fold stops by the same rule as the full fit:
relative change of the objective below ``tol`` between iterates, or gradient max-norm below
``gtol``. A fold that does not get there in a few steps is finished by L-BFGS-B.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.sparse import csr_matrix

from .counts import as_padded
from .ml import (
    _TINY,
    MaximumLikelihoodFilter,
    Progress,
    _fit_logits,
    _over_logits,
    _pack,
    _per_sequence,
    _Sequences,
    _sequences,
    _smoothing,
    _unpack,
)

__all__ = ["LeaveOneOutFits", "leave_one_out_fits"]

# Quasi-Newton iterations per fold before L-BFGS-B takes over, and the largest logit step in one.
_QUASI_NEWTON_STEPS = 200
_MAX_STEP = 5.0
# Folds evaluated together: bounded so that one pass holds about this many floats per array
# (small enough for the arrays of one prefix depth to stay in cache).
_BATCH_FLOATS = 1_000_000
_HESSIAN_STEP = 1e-5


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
