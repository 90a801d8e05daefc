"""The report's tables of an evaluation: accuracies, comparisons, the CSF's table, the estimators and predictions."""

from typing import Any

from modeling.engine import paper
from modeling.engine.fsm import fsm_table
from modeling.engine.metrics import SCORE_NAMES
from modeling.engine.report import label, ml_starts_text
from modeling.engine.results import EvaluationResult
from modeling.engine.statuses import COGNITIVE_STATUSES, LINGUISTIC_STATUSES, TABLE_ROWS
from modeling.models import ModelRun


def _paper_fsm(*models: str) -> str:
    """Return the note naming the paper's FSM variant, where one of the models is the FSM."""
    return f", FSM {paper.FSM_VARIANT}" if "fsm" in models else ""


def accuracy_rows(evaluation: EvaluationResult) -> list[dict]:
    """Return one row per model: correct/n, accuracy and both intervals, and the paper's value."""
    rows = []
    for model in evaluation.models:
        a = evaluation.accuracy[model]
        published = paper.CORRECT.get(model)
        rows.append(
            {
                "model": model,
                "label": label(model),
                "correct": a.correct,
                "n": a.n,
                "accuracy": a.accuracy,
                "ci": a.ci95,
                "bootstrap": evaluation.bootstrap.accuracy.get(model),
                "paper": None
                if published is None
                else {
                    "percent": paper.accuracy_percent(model),
                    "correct": published,
                    "n": paper.N_PREDICTIONS,
                    "fsm": _paper_fsm(model),
                },
            }
        )
    return rows


def comparison_rows(evaluation: EvaluationResult) -> list[dict]:
    """Return one row per model pair with counts, McNemar statistics and the paper's values."""
    rows = []
    for c in evaluation.comparisons:
        published = paper.COMPARISONS.get((c.a, c.b))
        rows.append(
            {
                "a": label(c.a),
                "b": label(c.b),
                "n_ss": c.n_ss,
                "n_sf": c.n_sf,
                "n_fs": c.n_fs,
                "n_ff": c.n_ff,
                "chi2": c.chi2,
                "p": c.p,
                "p_exact": c.p_exact,
                "p_exact_holm": c.p_exact_holm,
                "paper_counts": None if published is None else " / ".join(map(str, published[:4])),
                "paper_test": None
                if published is None
                else f"{published[4]}, p {published[5]}" + _paper_fsm(c.a, c.b),
            }
        )
    return rows


def _shade(value: float) -> int:
    """Return the heat-map class index 0..10 of a probability."""
    return round(10 * min(1.0, max(0.0, value)))


def table_rows(evaluation: EvaluationResult) -> list[dict]:
    """Return the paper's 9x3 layout of the trained table, its counts and the FSM's table."""
    table, counts = evaluation.table, evaluation.counts
    fsm = fsm_table(evaluation.options.fsm)
    return [
        {
            "label": row_label,
            "cells": [
                {"p": table[i, j, k], "count": counts[i, j, k], "shade": _shade(table[i, j, k])}
                for k in range(3)
            ],
            "total": counts[i, j].sum(),
            "fsm": [{"p": fsm[i, j, k], "shade": _shade(fsm[i, j, k])} for k in range(3)],
        }
        for i, j, row_label in TABLE_ROWS
    ]


def ml_table_rows(evaluation: EvaluationResult) -> list[dict]:
    """Return the maximum-likelihood CSF's table in the paper's 9x3 layout (empty if none)."""
    table = evaluation.table_ml
    if table is None:
        return []
    return [
        {
            "label": row_label,
            "cells": [{"p": table[i, j, k], "shade": _shade(table[i, j, k])} for k in range(3)],
        }
        for i, j, row_label in TABLE_ROWS
    ]


# What each CSF's data term of the log-likelihood is computed with (protocol step 19).
LOG_LIKELIHOOD_ESTIMATORS = {
    "csf_uniform": "the paper's table, uniform prior",
    "csf_informed": "the paper's table, informed prior",
    "csf_ml": "its own table and prior",
}


def estimator_facts(evaluation: EvaluationResult) -> dict[str, Any]:
    """Return the maximum-likelihood CSF's prior and each CSF's log-likelihood, where recorded.

    A log-likelihood of None stands for minus infinity: a status the table cannot reach was
    reported; its gap to the best is None too.
    """
    prior = evaluation.prior_ml
    log_likelihood = evaluation.log_likelihood or {}
    best = max((v for v in log_likelihood.values() if v is not None), default=None)
    return {
        "prior_ml": None
        if prior is None
        else [{"status": s, "p": v} for s, v in zip(COGNITIVE_STATUSES, prior, strict=True)],
        "log_likelihood": [
            {
                "model": m,
                "label": label(m),
                "with": LOG_LIKELIHOOD_ESTIMATORS.get(m, ""),
                "value": value,
                "best": value == best,
                "gap": None if value is None else value - best,
            }
            for m, value in log_likelihood.items()
        ],
        "ml_alpha": evaluation.options.ml_alpha,
        "starts": None if evaluation.ml_starts is None else ml_starts_text(evaluation.ml_starts),
    }


def training_summary(run: ModelRun) -> dict[str, Any]:
    """Return what the run was trained and tested on, for the top of its report."""
    recorded = set()
    if run.is_finished and run.evaluation_json:
        recorded = {t.name for t in run.evaluation.options.train or ()}
    studies = [
        {
            "slug": entry["study"],
            "title": entry.get("title", entry["study"]),
            "fingerprint": entry["fingerprint"],
            "short": entry["fingerprint"][:16],
            "recorded": entry["study"] in recorded,
        }
        for entry in run.trained_on
    ]
    return {"mode": run.train_on, "studies": studies, "transfer": bool(studies)}


def extras(evaluation: EvaluationResult) -> dict[str, Any]:
    """Return the sections beyond the paper: confusion, F1, scores, breakdowns."""
    models = evaluation.models
    confusion = [
        {
            "label": label(m),
            "rows": [
                {"truth": s, "cells": evaluation.confusion[m][k].tolist()}
                for k, s in enumerate(COGNITIVE_STATUSES)
            ],
        }
        for m in models
    ]
    per_status = [
        {
            "label": label(m),
            "cells": [evaluation.per_status[m][s] for s in COGNITIVE_STATUSES],
            "macro_f1": evaluation.macro_f1[m],
        }
        for m in models
    ]
    scores = evaluation.probabilistic
    probabilistic = [
        {"label": label(m), "values": [getattr(scores.scores[m], name) for name in SCORE_NAMES]}
        for m in models
    ]
    by_utterance = [
        {"label": label(m), "cells": evaluation.accuracy_by_utterance[m]} for m in models
    ]
    by_linguistic = [
        {
            "label": label(m),
            "cells": [evaluation.accuracy_by_linguistic[m][s] for s in LINGUISTIC_STATUSES],
        }
        for m in models
    ]
    boot = evaluation.bootstrap
    differences = [{"a": label(d.a), "b": label(d.b), "ci": d.ci95} for d in boot.difference]
    return {
        "confusion": confusion,
        "per_status": per_status,
        "probabilistic": probabilistic,
        "epsilon": scores.epsilon,
        "utterances": range(1, len(evaluation.accuracy_by_utterance[models[0]]) + 1),
        "by_utterance": by_utterance,
        "by_linguistic": by_linguistic,
        "bootstrap": boot,
        "differences": differences,
    }


def prediction_rows(evaluation: EvaluationResult) -> list[dict]:
    """Return the per-prediction table: truth, crowd counts, each model's status and belief."""
    models = evaluation.models
    return [
        {
            "monologue": p.monologue,
            "object": p.object,
            "utterance": p.utterance,
            "truth": p.truth,
            "crowd": p.crowd,
            "linguistic": p.linguistic,
            "models": [
                {
                    "model": m,
                    "predicted": p.predicted[m],
                    "correct": p.is_correct(m),
                    "belief": p.beliefs[m],
                }
                for m in models
            ],
            "wrong": " ".join(m for m in models if not p.is_correct(m)),
        }
        for p in evaluation.predictions
    ]
