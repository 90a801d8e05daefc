"""The report's section on the form models: status-informed form selection against its baselines."""

from typing import Any

import numpy as np

from modeling.engine.form_models import FORM_MODELS
from modeling.engine.forms import FORMS
from modeling.engine.report import label
from modeling.engine.results import EvaluationResult
from modeling.reports.tables import _shade

# The form models that read the cognitive status, and the naive baselines beside them.
STATUS_FORM_MODELS = ("rfs_tree", "rfs_gh")
NAIVE_FORM_MODELS = ("rfs_majority", "rfs_indefinite")
SIGNIFICANCE = 0.05
# What the follow-up studies of status-informed form selection published, for orientation.
FORM_LITERATURE = (
    {
        "cite": "Pal, Clark & Williams, CogSci 2021",
        "finding": "form selection from situated features and the filter's statuses, among it, "
        "this, that, this N, that N, the N and a N: above 80 % accuracy on their corpus.",
    },
    {
        "cite": "Han & Williams, CogSci 2023",
        "finding": "the first live test with a robot (N = 36): the status-informed model beat "
        "random choice but not the naive “always an indefinite noun phrase” baseline.",
    },
    {
        "cite": "Del Castillo, Clark, Han & Williams, INLG 2023",
        "finding": "model-chosen forms fitted human data but were not rated more natural; human "
        "utterances too were rated very variably.",
    },
)


def _verdict(forms: Any) -> str:
    """Return in plain words whether a status-informed form model beat both naive baselines here."""
    accuracy = {m: forms.accuracy[m].accuracy or 0.0 for m in FORM_MODELS}
    best = max(STATUS_FORM_MODELS, key=lambda m: (accuracy[m], -FORM_MODELS.index(m)))
    baseline = max(NAIVE_FORM_MODELS, key=lambda m: (accuracy[m], -FORM_MODELS.index(m)))
    tests = {(c.a, c.b): c for c in forms.comparisons}
    test = tests[(best, baseline)]
    p = test.p_exact_holm
    numbers = (
        f"{label(best)} {100 * accuracy[best]:.1f} % against {label(baseline)} "
        f"{100 * accuracy[baseline]:.1f} % of {forms.n} expressions (exact McNemar, Holm: "
        f"p = {p:.3g})"
    )
    if accuracy[best] > accuracy[baseline] and p < SIGNIFICANCE:
        return f"Here the status-informed models beat the naive baselines: {numbers}."
    if accuracy[best] > accuracy[baseline]:
        return (
            "Here the status-informed models are ahead of the naive baselines, but not by more "
            f"than chance would give: {numbers}."
        )
    return f"Here the status-informed models do not beat the naive baselines: {numbers}."


def forms_section(evaluation: EvaluationResult) -> dict[str, Any] | None:
    """Return the section "Which form should a robot use?" of a run with forms, else None."""
    forms = evaluation.referring_forms
    if forms is None:
        return None
    order = [f for f in FORMS if any(c[FORMS.index(f)].sum() or c[:, FORMS.index(f)].sum()
                                       for c in forms.confusion.values())]  # fmt: skip
    index = [FORMS.index(f) for f in order]
    confusion = []
    for m in FORM_MODELS:
        matrix = forms.confusion[m][np.ix_(index, index)]
        totals = matrix.sum(axis=1, keepdims=True)
        shares = matrix / np.maximum(totals, 1)
        confusion.append(
            {
                "model": m,
                "label": label(m),
                "rows": [
                    {
                        "human": order[i].replace("_", " "),
                        "cells": [
                            {"count": int(matrix[i, j]), "shade": _shade(shares[i, j])}
                            for j in range(len(order))
                        ],
                    }
                    for i in range(len(order))
                ],
            }
        )
    return {
        "n": forms.n,
        "rows": [
            {
                "model": m,
                "label": label(m),
                "kind": "status" if m in STATUS_FORM_MODELS else "naive",
                "correct": forms.accuracy[m].correct,
                "accuracy": forms.accuracy[m].accuracy,
                "ci": forms.accuracy[m].ci95,
                "macro_f1": forms.macro_f1[m],
            }
            for m in FORM_MODELS
        ],
        "comparisons": [
            {"a": label(c.a), "b": label(c.b), "p_exact": c.p_exact, "p_exact_holm": c.p_exact_holm}
            for c in forms.comparisons
        ],
        "forms": [f.replace("_", " ") for f in order],
        "confusion": confusion,
        "verdict": _verdict(forms),
        "rules": forms.tree_rules,
        "literature": FORM_LITERATURE,
    }
