"""A run's evaluation as report context, CSV tables, model.json and a self-contained HTML file."""

import re
from dataclasses import replace
from typing import Any

import numpy as np
import pandas as pd
from django.contrib.staticfiles import finders
from django.core.cache import cache
from django.template.loader import render_to_string
from django.utils.safestring import mark_safe

from modeling import figures, selectors
from modeling.cue_report import cue_section
from modeling.engine import paper
from modeling.engine.cells import frame_csv
from modeling.engine.filter import INFORMED_PRIOR, UNIFORM_PRIOR, CognitiveStatusFilter
from modeling.engine.form_models import FORM_MODELS
from modeling.engine.forms import FORMS
from modeling.engine.fsm import fsm_table
from modeling.engine.io import (
    comparisons_frame,
    multimodal_table_frame,
    predictions_frame,
    table_frame,
)
from modeling.engine.metrics import SCORE_NAMES, Accuracy
from modeling.engine.report import label
from modeling.engine.results import EvaluationResult
from modeling.engine.robot import with_cues
from modeling.engine.sample import small_sample_warnings
from modeling.engine.statuses import COGNITIVE_STATUSES, LINGUISTIC_STATUSES, TABLE_ROWS
from modeling.models import ModelRun
from modeling.rating_report import rating_section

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


def shown_evaluation(run: ModelRun) -> EvaluationResult:
    """Return the run's evaluation as its report shows it.

    A run trained on other studies only shows their models and the baselines; the engine also
    evaluates the leave-one-out models on the test study (protocol step 20), which stay in
    evaluation.json and in the Holm adjustment, and which a run trained on both shows too.
    """
    evaluation = run.evaluation
    if run.train_on != ModelRun.TrainOn.OTHER:
        return evaluation
    models = tuple(m for m in evaluation.models if not m.endswith("_loo"))
    kept = set(models)

    def shown(pair) -> bool:
        return pair.a in kept and pair.b in kept

    boot = evaluation.bootstrap
    return replace(
        evaluation,
        models=models,
        comparisons=tuple(c for c in evaluation.comparisons if shown(c)),
        bootstrap=replace(
            boot,
            accuracy={m: v for m, v in boot.accuracy.items() if m in kept},
            difference=tuple(d for d in boot.difference if shown(d)),
        ),
    )


def sample_warnings(run: ModelRun, evaluation: EvaluationResult | None = None) -> list[str]:
    """Return why the run's accuracies cannot be read beside the paper's, against its study's target."""
    return small_sample_warnings(
        evaluation or run.evaluation, selectors.target_per_cell(study=run.study)
    )


def report_context(run: ModelRun) -> dict[str, Any]:
    """Return everything the report templates show for a finished run."""
    evaluation = shown_evaluation(run)
    return {
        "run": run,
        "evaluation": evaluation,
        "sample_warnings": sample_warnings(run, evaluation),
        "models": [{"model": m, "label": label(m)} for m in evaluation.models],
        "accuracy": accuracy_rows(evaluation),
        "comparisons": comparison_rows(evaluation),
        "table": table_rows(evaluation),
        "table_ml": ml_table_rows(evaluation),
        "estimators": estimator_facts(evaluation),
        "training": training_summary(run),
        "extras": extras(evaluation),
        "predictions": prediction_rows(evaluation),
        "monologues": sorted(evaluation.monologues),
        "objects": evaluation.objects,
        "statuses": COGNITIVE_STATUSES,
        "linguistic_statuses": LINGUISTIC_STATUSES,
        "figures": _figure_slots(evaluation),
        "csv_tables": CSV_TABLES,
        "paper_kappa": paper.FLEISS_KAPPA,
        "forms": forms_section(evaluation),
        "cues": cue_section(evaluation),
        "ratings": rating_section(study=run.study),
    }


# Bump when the figures' drawing changes, so that no run keeps showing the old drawing.
FIGURES_VERSION = 1


def _figure_key(run: ModelRun, name: str, fmt: str) -> str:
    """Return the cache key of a run's figure: the run's identity, its data and the drawing's version."""
    stamp = run.created_at.timestamp() if run.created_at else 0
    return f"modeling:figure:{FIGURES_VERSION}:{run.pk}:{stamp}:{run.fingerprint}:{name}.{fmt}"


def figure_bytes(
    run: ModelRun, name: str, fmt: str, evaluation: EvaluationResult | None = None
) -> bytes:
    """Return a finished run's figure, drawn once and then served from the cache.

    A run never changes, and its figures take seconds to draw; the cache is shared by every
    app process (the database cache), so no process keeps figures in memory. A caller that
    already holds the run's shown evaluation passes it, to spare parsing it again.
    """
    key = _figure_key(run, name, fmt)
    data = cache.get(key)
    if data is None:
        data = figures.render(evaluation or shown_evaluation(run), name, fmt)
        cache.set(key, data, timeout=None)
    return data


def figures_draw(run: ModelRun) -> None:
    """Draw a finished run's report figures into the cache, as its page and download show them."""
    _figure_slots(shown_evaluation(run), inline_from=run)


def _figure_slots(
    evaluation: EvaluationResult, inline_from: ModelRun | None = None
) -> dict[str, Any]:
    """Return the report's figures by section; inline_from a run, each carries its SVG markup."""
    monologues = sorted(evaluation.monologues)
    titles = {
        "accuracy": "Accuracy with 95% intervals",
        "comparisons": "Both-correct and single-correct counts per pair",
        "table": "Trained table and FSM table",
        **{f"trajectories-{m}": f"Belief trajectories, monologue {m}" for m in monologues},
    }
    if evaluation.referring_forms is not None:
        titles[figures.FORM_TREE] = "The form tree, fitted on all counted expressions"
    if evaluation.table_mm is not None:
        titles[figures.CUE_TABLE] = "The tables with cues: trained, maximum-likelihood and FSM"
    # The drawn figures are read from the cache together, in one query instead of one each.
    keys = {} if inline_from is None else {n: _figure_key(inline_from, n, "svg") for n in titles}
    cached = cache.get_many(keys.values())

    def slot(name: str) -> dict[str, Any]:
        svg = (
            None
            if inline_from is None
            else _inline_svg(
                cached.get(keys[name]) or figure_bytes(inline_from, name, "svg", evaluation)
            )
        )
        return {
            "name": name,
            "title": titles[name],
            "svg": None if svg is None else mark_safe(svg),
            "size": figures.fixed_size(evaluation, name),
        }

    return {
        "accuracy": slot("accuracy"),
        "comparisons": slot("comparisons"),
        "table": slot("table"),
        "trajectories": [slot(f"trajectories-{m}") for m in monologues],
        "form_tree": slot(figures.FORM_TREE) if figures.FORM_TREE in titles else None,
        "cue_table": slot(figures.CUE_TABLE) if figures.CUE_TABLE in titles else None,
    }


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


def _inline_svg(data: bytes) -> str:
    """Return SVG bytes without their XML prolog, ready to sit inside an HTML page."""
    text = data.decode("utf-8")
    return text[text.index("<svg") :]


def _static_text(path: str) -> str:
    found = finders.find(path)
    with open(found, encoding="utf-8") as handle:
        return handle.read()


def standalone_html(run: ModelRun) -> str:
    """Return the whole report as one HTML file: styles, script and figures inlined."""
    context = report_context(run)
    context["figures"] = _figure_slots(context["evaluation"], inline_from=run)
    context["standalone"] = True
    context["inline_css"] = mark_safe(
        _static_text("site.css") + "\n" + _static_text("modeling/modeling.css")
    )
    script = _static_text("modeling/predictions.js")
    # The module ends with its own start-up call; a closing tag inside it would end the script.
    context["inline_js"] = mark_safe(re.sub(r"</(script)", r"<\\/\1", script, flags=re.I))
    return render_to_string("modeling/report_standalone.html", context)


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
