"""The report's section "Does adding cues help?": each model with cues beside its twin without."""

from typing import Any

from modeling.engine.multimodal import MULTIMODAL_ROWS, WITHOUT_CUES, fsm_mm_table
from modeling.engine.report import label, pvalue
from modeling.engine.results import EvaluationResult

SIGNIFICANCE = 0.05
# The pair the section's answer is about: the best estimator with cues against its twin.
HEADLINE_PAIRS = (("csf_ml", "csf_mm_ml"), ("csf_uniform", "csf_mm_uniform"))


def _shade(value: float) -> int:
    """Return the heat-map class index 0..10 of a probability, as the 9-row table's cells use."""
    return round(10 * min(1.0, max(0.0, float(value))))


def cue_table_rows(evaluation: EvaluationResult) -> list[dict]:
    """Return the 27 rows (S_t-1, L_t, C_t) of the tables with cues, fsm_mm's beside them."""
    table, counts, ml = evaluation.table_mm, evaluation.counts_mm, evaluation.table_mm_ml
    fsm = fsm_mm_table()
    rows = []
    for i, j, previous, linguistic, cue in MULTIMODAL_ROWS:
        rows.append(
            {
                "previous": previous,
                "linguistic": linguistic,
                "cue": cue,
                "label": f"({previous}, {linguistic}, {cue})",
                "cells": [
                    {"p": table[i, j, k], "count": counts[i, j, k], "shade": _shade(table[i, j, k])}
                    for k in range(3)
                ],
                "total": counts[i, j].sum(),
                "ml": None
                if ml is None
                else [{"p": ml[i, j, k], "shade": _shade(ml[i, j, k])} for k in range(3)],
                "fsm": [{"p": fsm[i, j, k], "shade": _shade(fsm[i, j, k])} for k in range(3)],
            }
        )
    return rows


def _plain(without: str, with_cues: str, comparison: Any, n: int) -> str:
    """Return what one McNemar test of a model with and without cues says, in plain words."""
    name = label(without)
    if comparison is None:
        return f"{name}: no paired test was made."
    gained, lost = comparison.n_fs, comparison.n_sf
    holm = comparison.p_exact_holm
    significant = holm is not None and holm <= SIGNIFICANCE
    changed = (
        f"of the {n} predictions, with cues it got {gained} right that it got wrong without "
        f"them, and {lost} wrong that it got right"
    )
    if gained == lost == 0:
        return f"{name}: with cues it made exactly the same right and wrong predictions."
    verdict = (
        "a difference this large is unlikely to be chance"
        if significant
        else "a difference this small could well be chance"
    )
    return (
        f"{name}: {changed}; {verdict} (exact McNemar p {pvalue(comparison.p_exact)}, "
        f"{pvalue(holm)} after Holm's adjustment over all pairs of models)."
    )


def _answer(pair: dict | None) -> str:
    """Return the section's one-sentence answer from its headline pair."""
    if pair is None:
        return "No model with cues has a twin without cues in this run."
    name, better = pair["label"], pair["with_accuracy"] > pair["without_accuracy"]
    counts = (
        f"with cues the {name} was right in {pair['with_correct']} of {pair['n']} predictions, "
        f"without them in {pair['without_correct']}"
    )
    loss = (
        f"its log-loss is {pair['with_log_loss']:.3f} with cues and "
        f"{pair['without_log_loss']:.3f} without (lower is better)"
    )
    if pair["significant"]:
        start = "Yes" if better else "No, the contrary"
        return f"{start}: {counts}, a significant difference at the 5 % level; {loss}."
    return (
        f"Not shown by this data: {counts}, not a significant difference at the 5 % level; {loss}."
    )


def cue_section(evaluation: EvaluationResult) -> dict[str, Any] | None:
    """Return the section on the multimodal models (protocol 3, step 23), or None without cues."""
    if evaluation.table_mm is None:
        return None
    comparisons = {(c.a, c.b): c for c in evaluation.comparisons}
    scores = evaluation.probabilistic.scores
    pairs = []
    for with_cues, base in WITHOUT_CUES.items():
        # With training studies the models with cues are leave-one-out on this study, as the
        # *_loo models are: those are their twins.
        without = f"{base}_loo" if f"{base}_loo" in evaluation.models else base
        if with_cues not in evaluation.models or without not in evaluation.models:
            continue
        a, b = evaluation.accuracy[without], evaluation.accuracy[with_cues]
        comparison = comparisons.get((without, with_cues))
        holm = None if comparison is None else comparison.p_exact_holm
        pairs.append(
            {
                "base": base,
                "without": without,
                "with": with_cues,
                "label": label(without),
                "n": a.n,
                "without_correct": a.correct,
                "with_correct": b.correct,
                "without_accuracy": a.accuracy,
                "with_accuracy": b.accuracy,
                "without_log_loss": scores[without].log_loss_majority,
                "with_log_loss": scores[with_cues].log_loss_majority,
                "without_log_loss_crowd": scores[without].log_loss_crowd,
                "with_log_loss_crowd": scores[with_cues].log_loss_crowd,
                "comparison": comparison,
                "significant": holm is not None and holm <= SIGNIFICANCE,
                "plain": _plain(without, with_cues, comparison, a.n),
            }
        )
    by_model = {p["base"]: p for p in pairs}
    headline = next((by_model[w] for w, _ in HEADLINE_PAIRS if w in by_model), None)
    cued = sum(1 for row in evaluation.predictions if row.cues is not None and row.cues[0] < 1)
    log_likelihood = evaluation.log_likelihood or {}
    return {
        "answer": _answer(headline),
        "headline": headline,
        "pairs": pairs,
        "n_predictions": len(evaluation.predictions),
        "n_cued": cued,
        "rows": cue_table_rows(evaluation),
        "has_ml": evaluation.table_mm_ml is not None,
        "prior_ml": None
        if evaluation.prior_mm_ml is None
        else [float(p) for p in evaluation.prior_mm_ml],
        "log_likelihood": [
            {"model": m, "label": label(m), "value": log_likelihood[m]}
            for m in ("csf_ml", "csf_mm_ml")
            if m in log_likelihood
        ],
    }
