"""Two runs side by side: the comparison page's context and its warnings."""

from typing import Any

from modeling.engine.report import label
from modeling.engine.statuses import COGNITIVE_STATUSES
from modeling.models import ModelRun
from modeling.reports.shown import sample_warnings
from modeling.reports.tables import accuracy_rows, comparison_rows, ml_table_rows, table_rows


def _kappa(run: ModelRun) -> str:
    """Return the run's recorded Fleiss' kappa to two places, or a dash if there is none."""
    kappa = (run.agreement or {}).get("fleiss_kappa")
    return "—" if kappa is None else f"{kappa:.2f}"


def compare_warnings(run_a: ModelRun, run_b: ModelRun) -> list[str]:
    """Return what a reader must know before reading two runs' differences, if anything."""
    if run_a.pk == run_b.pk:
        return [f"Run #{run_a.pk} is compared with itself: every difference below is zero."]
    if run_a.fingerprint == run_b.fingerprint:
        return []
    a, b = run_a.evaluation, run_b.evaluation
    facts = [f"{a.n_participants} vs {b.n_participants} participants"]
    if a.n_predictions != b.n_predictions:
        facts.append(f"{a.n_predictions} vs {b.n_predictions} predictions")
    return [
        f"Run A #{run_a.pk} and run B #{run_b.pk} were made on different data "
        f"({', '.join(facts)}; data fingerprints {run_a.fingerprint[:12]} vs "
        f"{run_b.fingerprint[:12]}): a difference between them is not the parameters' alone."
    ]


def _aligned(keys_a: list, keys_b: list) -> list:
    """Return the keys of run A in its order, then those only run B has."""
    return list(keys_a) + [k for k in keys_b if k not in keys_a]


def compare_context(run_a: ModelRun, run_b: ModelRun) -> dict[str, Any]:
    """Return two runs' accuracy, comparisons and tables side by side, aligned by model.

    A model or pair that only one run has is None on the other's side.
    """
    a, b = run_a.evaluation, run_b.evaluation
    rows_a = {row["model"]: row for row in accuracy_rows(a)}
    rows_b = {row["model"]: row for row in accuracy_rows(b)}
    accuracy = []
    for model in _aligned(a.models, b.models):
        row_a, row_b = rows_a.get(model), rows_b.get(model)
        difference = None
        if row_a and row_b and row_a["accuracy"] is not None and row_b["accuracy"] is not None:
            difference = 100 * (row_b["accuracy"] - row_a["accuracy"])
        accuracy.append({"label": label(model), "runs": (row_a, row_b), "difference": difference})
    options_a, options_b = a.options.to_dict(), b.options.to_dict()
    options = [
        {"name": key, "a": options_a.get(key), "b": options_b.get(key)}
        for key in sorted(set(options_a) | set(options_b))
        if key != "train"
    ] + [
        {"name": "linguistic source", "a": run_a.source, "b": run_b.source},
        {"name": "data fingerprint", "a": run_a.fingerprint[:12], "b": run_b.fingerprint[:12]},
        {"name": "trained on", "a": _trained_on_label(run_a), "b": _trained_on_label(run_b)},
        {"name": "annotators' Fleiss κ", "a": _kappa(run_a), "b": _kappa(run_b)},
    ]
    pairs_a = {(c.a, c.b): row for c, row in zip(a.comparisons, comparison_rows(a), strict=True)}
    pairs_b = {(c.a, c.b): row for c, row in zip(b.comparisons, comparison_rows(b), strict=True)}
    comparisons = [
        {"a": label(key[0]), "b": label(key[1]), "runs": (pairs_a.get(key), pairs_b.get(key))}
        for key in _aligned(list(pairs_a), list(pairs_b))
    ]
    tables_ml = (
        list(zip(ml_table_rows(a), ml_table_rows(b), strict=True))
        if a.table_ml is not None and b.table_ml is not None
        else []
    )
    return {
        "run_a": run_a,
        "run_b": run_b,
        "warnings": compare_warnings(run_a, run_b),
        "sample_warnings": [
            {"label": f"run {name} #{run.pk}", "warnings": warnings}
            for name, run, evaluation in (("A", run_a, a), ("B", run_b, b))
            if (warnings := sample_warnings(run, evaluation))
        ],
        "options": options,
        "accuracy": accuracy,
        "comparisons": comparisons,
        "tables": list(zip(table_rows(a), table_rows(b), strict=True)),
        "tables_ml": tables_ml,
        "statuses": COGNITIVE_STATUSES,
    }


def _trained_on_label(run: ModelRun) -> str:
    """Return the studies a run was trained on in a few words."""
    if not run.trained_on:
        return "this study (leave-one-out)"
    studies = ", ".join(f"{e['study']} ({e['fingerprint'][:12]})" for e in run.trained_on)
    return studies + (" and this study (leave-one-out)" if run.train_on == "both" else "")
