"""The leave-one-(monologue, object)-out evaluation of DESIGN.md's protocol version 1."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from .bootstrap import sequence_bootstrap
from .comparison import compare_all
from .counts import leave_one_out_counts, sequence_counts
from .filter import INFORMED_PRIOR, UNIFORM_PRIOR, filter_beliefs, table_from_counts
from .fsm import FSM_PRIOR, fsm_table
from .inputs import parse_inputs
from .metrics import (
    accuracies,
    accuracy,
    confusion_matrix,
    macro_f1,
    probabilistic_scores,
    status_scores,
)
from .statuses import COGNITIVE_STATUSES, LINGUISTIC_STATUSES, argmax_first, check_q1_only
from .study import StudyArrays, study_arrays

SCHEMA = "givenness.evaluation/1"
PROTOCOL_VERSION = 1
MODELS = ("csf_uniform", "csf_informed", "fsm", "random", "always_f")
DEFAULT_EPSILON = 0.01


@dataclass(frozen=True)
class Predictions:
    """Every evaluated (monologue, object, utterance), in protocol order, with each model's output.

    ``beliefs[model]`` is (n, 3) over (I, A, F) and ``predicted[model]`` (n,) indices into it.
    """

    monologue: np.ndarray
    object: np.ndarray
    utterance: np.ndarray
    sequence: np.ndarray
    truth: np.ndarray
    crowd_counts: np.ndarray
    p_l: np.ndarray
    beliefs: dict[str, np.ndarray]
    predicted: dict[str, np.ndarray]


def predict_study(
    study: StudyArrays, *, seed: int = 0, alpha: float = 0.0, fsm: str = "W"
) -> tuple[Predictions, np.ndarray]:
    """Run the five models over a study by protocol steps 4-10.

    Returns
    -------
    (predictions, per_sequence_counts)
        ``per_sequence_counts`` has shape (M, O, 3, 3, 3); its sum is the full-data counts.
    """
    n_monologues, t_max, n_objects, _ = study.p_l.shape
    histograms = study.histograms.astype(float)
    per_sequence = sequence_counts(histograms, study.p_l)
    fold_tables = table_from_counts(leave_one_out_counts(per_sequence), alpha)

    # One sequence per (monologue, object), monologue-major: the order of protocol step 10.
    sequences = study.p_l.transpose(0, 2, 1, 3).reshape(n_monologues * n_objects, t_max, 3)
    tables = fold_tables.reshape(n_monologues * n_objects, 3, 3, 3)
    beliefs_grid = {
        "csf_uniform": filter_beliefs(tables, sequences, np.asarray(UNIFORM_PRIOR)),
        "csf_informed": filter_beliefs(tables, sequences, np.asarray(INFORMED_PRIOR)),
        "fsm": filter_beliefs(fsm_table(fsm), sequences, np.asarray(FSM_PRIOR)),
    }

    counts = study.histograms.transpose(0, 2, 1, 3).reshape(n_monologues * n_objects, t_max, 3)
    size = counts.sum(axis=-1)
    step = np.arange(t_max)[None, :]
    length = np.repeat(study.lengths, n_objects)[:, None]
    evaluated = (size > 0) & (step < length)
    seq_index, t_index = np.nonzero(evaluated)
    n = len(seq_index)

    crowd_counts = counts[seq_index, t_index]
    truth = argmax_first(crowd_counts)
    beliefs = {name: grid[seq_index, t_index] for name, grid in beliefs_grid.items()}
    predicted = {name: argmax_first(b) for name, b in beliefs.items()}
    predicted["random"] = np.random.default_rng(seed).integers(0, 3, size=n)
    beliefs["random"] = np.full((n, 3), 1 / 3)
    predicted["always_f"] = np.full(n, 2)
    beliefs["always_f"] = np.tile(np.eye(3)[2], (n, 1))
    predictions = Predictions(
        monologue=seq_index // n_objects,
        object=seq_index % n_objects,
        utterance=t_index + 1,
        sequence=seq_index,
        truth=truth,
        crowd_counts=crowd_counts,
        p_l=study.p_l.transpose(0, 2, 1, 3).reshape(-1, t_max, 3)[seq_index, t_index],
        beliefs={m: beliefs[m] for m in MODELS},
        predicted={m: predicted[m] for m in MODELS},
    )
    return predictions, per_sequence


def evaluate(
    linguistic: pd.DataFrame,
    responses: pd.DataFrame,
    *,
    seed: int = 0,
    alpha: float = 0.0,
    fsm: str = "W",
    q1_only: str = "in_focus",
    bootstrap: int = 1000,
    epsilon: float = DEFAULT_EPSILON,
    linguistic_source: str = "linguistic.csv",
    responses_source: str = "responses.csv",
) -> dict:
    """Evaluate the models on a study and return the content of ``evaluation.json``.

    Parameters
    ----------
    linguistic, responses : DataFrame
        The two input tables of DESIGN.md "File formats"; q2 may hold lists or ";"-joined text.
    seed : int
        Seeds the random baseline (protocol step 9) and, through ``[seed, 1]``, the bootstrap.
    alpha : float
        Additive smoothing of the CSF table.
    fsm : {"W", "D"}
        FSM variant.
    q1_only : {"in_focus", "exclude"}
        Coding of an object chosen for Q1 but not in Q2.
    bootstrap : int
        Replicates of the sequence bootstrap (0 to skip).
    epsilon : float
        Smoothing towards uniform of the beliefs scored by log-loss.

    Returns
    -------
    dict
        JSON-serialisable, schema ``givenness.evaluation/1``; identical for any row order.

    Raises
    ------
    InputError
        If either table is invalid.
    """
    check_q1_only(q1_only)
    fsm_table(fsm)
    if not 0 <= epsilon < 1:
        raise ValueError("epsilon must be in [0, 1)")
    table, parsed = parse_inputs(
        linguistic,
        responses,
        linguistic_source=linguistic_source,
        responses_source=responses_source,
    )
    study = study_arrays(table, parsed, q1_only=q1_only)
    return evaluate_study(
        study,
        seed=seed,
        alpha=alpha,
        fsm=fsm,
        q1_only=q1_only,
        bootstrap=bootstrap,
        epsilon=epsilon,
    )


def evaluate_study(
    study: StudyArrays,
    *,
    seed: int = 0,
    alpha: float = 0.0,
    fsm: str = "W",
    q1_only: str = "in_focus",
    bootstrap: int = 1000,
    epsilon: float = DEFAULT_EPSILON,
) -> dict:
    """Evaluate already-built study arrays; see :func:`evaluate`."""
    predictions, per_sequence = predict_study(study, seed=seed, alpha=alpha, fsm=fsm)
    counts = per_sequence.sum(axis=(0, 1))
    hits = {m: predictions.predicted[m] == predictions.truth for m in MODELS}
    options = {
        "protocol": PROTOCOL_VERSION,
        "seed": int(seed),
        "alpha": float(alpha),
        "fsm": fsm,
        "q1_only": q1_only,
        "bootstrap": int(bootstrap),
        "epsilon": float(epsilon),
    }
    result = {
        "schema": SCHEMA,
        "models": list(MODELS),
        "predictions": _prediction_records(study, predictions),
        "accuracy": {m: accuracy(hits[m]).to_dict() for m in MODELS},
        "comparisons": [c.to_dict() for c in compare_all(hits)],
        "table": table_from_counts(counts, alpha).tolist(),
        "counts": counts.tolist(),
        "n_participants": study.n_participants,
        "n_excluded": study.n_excluded,
        "options": options,
    }
    result.update(_beyond_the_paper(study, predictions, hits, seed, bootstrap, epsilon))
    return result


def _prediction_records(study: StudyArrays, predictions: Predictions) -> list[dict]:
    """Return the predictions as the list of dicts evaluation.json holds."""
    statuses = np.asarray(COGNITIVE_STATUSES, dtype=object)
    monologue = np.asarray(study.monologues, dtype=object)[predictions.monologue]
    obj = np.asarray(study.objects, dtype=object)[predictions.object]
    truth = statuses[predictions.truth]
    n_responses = predictions.crowd_counts.sum(axis=1).tolist()
    crowd_counts = predictions.crowd_counts.tolist()
    predicted = {m: statuses[predictions.predicted[m]].tolist() for m in MODELS}
    beliefs = {m: predictions.beliefs[m].tolist() for m in MODELS}
    p_l = predictions.p_l.tolist()
    utterance = predictions.utterance.tolist()
    return [
        {
            "monologue": monologue[i],
            "object": obj[i],
            "utterance": utterance[i],
            "truth": truth[i],
            "n_responses": n_responses[i],
            "predicted": {m: predicted[m][i] for m in MODELS},
            "beliefs": {m: beliefs[m][i] for m in MODELS},
            "crowd": crowd_counts[i],
            "linguistic": p_l[i],
        }
        for i in range(len(utterance))
    ]


def _beyond_the_paper(
    study: StudyArrays,
    predictions: Predictions,
    hits: dict[str, np.ndarray],
    seed: int,
    resamples: int,
    epsilon: float,
) -> dict:
    """Return the metrics added to the paper's: baselines, F1, scores, breakdowns, bootstrap."""
    confusion = {m: confusion_matrix(predictions.truth, predictions.predicted[m]) for m in MODELS}
    scores = {m: status_scores(confusion[m]) for m in MODELS}
    linguistic = argmax_first(predictions.p_l)
    t_max = int(study.lengths.max())
    by_utterance, by_linguistic = {}, {}
    for m in MODELS:
        groups = np.concatenate([predictions.utterance - 1, t_max + linguistic])
        right = np.bincount(groups, weights=np.tile(hits[m], 2), minlength=t_max + 3)
        size = np.bincount(groups, minlength=t_max + 3)
        grouped = accuracies(np.rint(right), size)
        by_utterance[m] = [{"utterance": t + 1, **grouped[t].to_dict()} for t in range(t_max)]
        by_linguistic[m] = {
            status: grouped[t_max + k].to_dict() for k, status in enumerate(LINGUISTIC_STATUSES)
        }
    sequences, position = np.unique(predictions.sequence, return_inverse=True)
    size = np.bincount(position, minlength=len(sequences))
    correct = {m: np.bincount(position, weights=hits[m], minlength=len(sequences)) for m in MODELS}
    crowd = predictions.crowd_counts / predictions.crowd_counts.sum(axis=1, keepdims=True)
    rng = np.random.default_rng([seed, 1])
    intervals = sequence_bootstrap(correct, size, resamples=resamples, rng=rng)
    return {
        "n_predictions": len(predictions.truth),
        "n_datapoints_dropped": study.n_dropped,
        "monologues": {m: int(t) for m, t in zip(study.monologues, study.lengths, strict=True)},
        "objects": list(study.objects),
        "confusion": {
            "rows": "truth",
            "columns": "predicted",
            "order": list(COGNITIVE_STATUSES),
            "matrices": {m: confusion[m].tolist() for m in MODELS},
        },
        "per_status": {
            m: {
                s: {
                    "precision": v.precision,
                    "recall": v.recall,
                    "f1": v.f1,
                    "support": v.support,
                }
                for s, v in scores[m].items()
            }
            for m in MODELS
        },
        "macro_f1": {m: macro_f1(scores[m]) for m in MODELS},
        "probabilistic": {
            "epsilon": float(epsilon),
            "note": "log-loss scores (1 - epsilon) * belief + epsilon / 3; Brier the raw belief",
            "scores": {
                m: probabilistic_scores(
                    predictions.beliefs[m], predictions.truth, crowd, epsilon=epsilon
                ).to_dict()
                for m in MODELS
            },
        },
        "accuracy_by_utterance": by_utterance,
        "accuracy_by_linguistic": by_linguistic,
        "bootstrap": intervals.to_dict(),
    }
