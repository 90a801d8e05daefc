"""A run's downloads: its CSV tables and model.json."""

from typing import Any

import pandas as pd

from modeling.engine import paper
from modeling.engine.cells import frame_csv
from modeling.engine.filter import INFORMED_PRIOR, UNIFORM_PRIOR, CognitiveStatusFilter
from modeling.engine.io import (
    comparisons_frame,
    multimodal_table_frame,
    predictions_frame,
    table_frame,
)
from modeling.engine.metrics import Accuracy
from modeling.engine.results import EvaluationResult
from modeling.engine.robot import with_cues
from modeling.engine.statuses import COGNITIVE_STATUSES, LINGUISTIC_STATUSES
from modeling.models import ModelRun

PRIORS = {"uniform": UNIFORM_PRIOR, "informed": INFORMED_PRIOR}
CSV_TABLES = (
    "accuracy",
    "comparisons",
    "table",
    "predictions",
    "confusion",
    "per_status",
    "by_utterance",
    "by_linguistic",
    "bootstrap",
)
# Tables only a run with cues has (protocol 3, step 23).
CUE_CSV_TABLES = ("table_mm",)


def _accuracy_frame(evaluation: EvaluationResult) -> pd.DataFrame:
    """Return each model's accuracy, both intervals and the paper's counts as a table."""
    no_interval = (None, None)
    rows = []
    for m in evaluation.models:
        a = evaluation.accuracy[m]
        ci = a.ci95 or no_interval
        boot = evaluation.bootstrap.accuracy.get(m, no_interval)
        rows.append(
            {
                "model": m,
                "correct": a.correct,
                "n": a.n,
                "accuracy": a.accuracy,
                "ci95_low": ci[0],
                "ci95_high": ci[1],
                "bootstrap_low": boot[0],
                "bootstrap_high": boot[1],
                "paper_correct": paper.CORRECT.get(m),
                "paper_n": paper.N_PREDICTIONS if m in paper.CORRECT else None,
            }
        )
    return pd.DataFrame(rows).astype({"paper_correct": "Int64", "paper_n": "Int64"})


def _counts(a: Accuracy) -> dict[str, Any]:
    """Return an accuracy's columns of the breakdown tables (their intervals are not shown)."""
    return {"correct": a.correct, "n": a.n, "accuracy": a.accuracy}


def csv_table(evaluation: EvaluationResult, name: str) -> str:
    """Return report table name as CSV text."""
    models = evaluation.models
    if name == "predictions":
        frame = predictions_frame(evaluation)
    elif name == "table":
        frame = table_frame(evaluation)
    elif name == "table_mm" and evaluation.table_mm is not None:
        frame = multimodal_table_frame(evaluation)
    elif name == "comparisons":
        frame = comparisons_frame(evaluation)
    elif name == "accuracy":
        frame = _accuracy_frame(evaluation)
    elif name == "confusion":
        frame = pd.DataFrame(
            [
                {"model": m, "truth": s}
                | dict(zip(COGNITIVE_STATUSES, evaluation.confusion[m][k].tolist(), strict=True))
                for m in models
                for k, s in enumerate(COGNITIVE_STATUSES)
            ]
        )
    elif name == "per_status":
        frame = pd.DataFrame(
            [
                {"model": m, "status": s, **evaluation.per_status[m][s].to_dict()}
                for m in models
                for s in COGNITIVE_STATUSES
            ]
        )
    elif name == "by_utterance":
        frame = pd.DataFrame(
            [
                {"model": m, "utterance": t + 1, **_counts(a)}
                for m in models
                for t, a in enumerate(evaluation.accuracy_by_utterance[m])
            ]
        )
    elif name == "by_linguistic":
        frame = pd.DataFrame(
            [
                {"model": m, "linguistic": s, **_counts(evaluation.accuracy_by_linguistic[m][s])}
                for m in models
                for s in LINGUISTIC_STATUSES
            ]
        )
    elif name == "bootstrap":
        boot = evaluation.bootstrap
        frame = pd.DataFrame(
            [{"a": m, "b": "", "low": v[0], "high": v[1]} for m, v in boot.accuracy.items()]
            + [{"a": d.a, "b": d.b, "low": d.ci95[0], "high": d.ci95[1]} for d in boot.difference],
            columns=["a", "b", "low", "high"],
        )
    else:
        raise LookupError(f"unknown table {name!r}")
    return frame_csv(frame)


def model_dict(run: ModelRun, prior: str = "uniform") -> dict:
    """Return the run's trained filter as the engine's model.json (to_dict), with the given prior.

    A run with forms keeps its form tree beside the filter (``form_tree``), which the filter's
    reader ignores and a robot's form choice reads (form_models.predict_tree); a run with cues
    its table with cues (``table_mm``, robot.with_cues), which the robot engine reads.
    """
    estimator = CognitiveStatusFilter.from_table(
        run.table, prior=PRIORS[prior], counts=run.counts, alpha=run.alpha
    )
    model = estimator.to_dict()
    if run.form_tree is not None:
        model["form_tree"] = run.form_tree
    if run.table_mm is not None:
        model = with_cues(model, run.table_mm)
    return model
