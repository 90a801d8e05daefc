"""A run's evaluation as report context, CSV tables, model.json and a self-contained HTML file."""

import re
from typing import Any

import numpy as np
import pandas as pd
from django.contrib.staticfiles import finders
from django.core.cache import cache
from django.template.loader import render_to_string
from django.utils.safestring import mark_safe

from modeling import figures
from modeling.engine import paper
from modeling.engine.cells import frame_csv
from modeling.engine.filter import INFORMED_PRIOR, UNIFORM_PRIOR, CognitiveStatusFilter
from modeling.engine.fsm import fsm_table
from modeling.engine.io import predictions_frame, table_frame
from modeling.engine.report import label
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


def _percent(value: float | None) -> str:
    return "n/a" if value is None else f"{100 * value:.2f}"


def _p(value: float | None) -> str:
    if value is None:
        return "n/a"
    return "<0.0001" if value < 1e-4 else f"{value:.4f}"


def _paper_fsm(*models: str) -> str:
    """Return the note naming the paper's FSM variant, where one of the models is the FSM."""
    return f", FSM {paper.FSM_VARIANT}" if "fsm" in models else ""


def accuracy_rows(evaluation: dict) -> list[dict]:
    """Return one row per model: correct/n, accuracy and both intervals, and the paper's value."""
    bootstrap = evaluation.get("bootstrap", {}).get("accuracy", {})
    rows = []
    for model in evaluation["models"]:
        a = evaluation["accuracy"][model]
        ci = a["ci95"]
        boot = bootstrap.get(model)
        published = paper.CORRECT.get(model)
        rows.append(
            {
                "model": model,
                "label": label(model),
                "correct": a["correct"],
                "n": a["n"],
                "accuracy": _percent(a["accuracy"]),
                "ci": "n/a" if ci is None else f"{_percent(ci[0])} to {_percent(ci[1])}",
                "bootstrap": "n/a" if not boot else f"{_percent(boot[0])} to {_percent(boot[1])}",
                "paper": None
                if published is None
                else f"{paper.accuracy_percent(model):.2f} ({published}/{paper.N_PREDICTIONS})"
                + _paper_fsm(model),
            }
        )
    return rows


def comparison_rows(evaluation: dict) -> list[dict]:
    """Return one row per model pair with counts, McNemar statistics and the paper's values."""
    rows = []
    for c in evaluation["comparisons"]:
        published = paper.COMPARISONS.get((c["a"], c["b"]))
        rows.append(
            {
                "a": label(c["a"]),
                "b": label(c["b"]),
                "n_ss": c["n_ss"],
                "n_sf": c["n_sf"],
                "n_fs": c["n_fs"],
                "n_ff": c["n_ff"],
                "chi2": f"{c['chi2']:.3f}",
                "p": _p(c["p"]),
                "p_exact": _p(c["p_exact"]),
                "p_exact_holm": _p(c["p_exact_holm"]),
                "paper_counts": None if published is None else " / ".join(map(str, published[:4])),
                "paper_test": None
                if published is None
                else f"{published[4]}, p {published[5]}" + _paper_fsm(c["a"], c["b"]),
            }
        )
    return rows


def _shade(value: float) -> int:
    """Return the heat-map class index 0..10 of a probability."""
    return round(10 * min(1.0, max(0.0, value)))


def table_rows(evaluation: dict) -> list[dict]:
    """Return the paper's 9x3 layout of the trained table, its counts and the FSM's table."""
    table = np.asarray(evaluation["table"])
    counts = np.asarray(evaluation["counts"])
    fsm = fsm_table(evaluation["options"]["fsm"])
    rows = []
    for i, previous in enumerate(COGNITIVE_STATUSES):
        for j, linguistic in enumerate(LINGUISTIC_STATUSES):
            rows.append(
                {
                    "label": f"({previous}, {linguistic})",
                    "cells": [
                        {
                            "p": f"{table[i, j, k]:.3f}",
                            "count": f"{counts[i, j, k]:.1f}",
                            "shade": _shade(table[i, j, k]),
                        }
                        for k in range(3)
                    ],
                    "total": f"{counts[i, j].sum():.1f}",
                    "fsm": [
                        {"p": f"{fsm[i, j, k]:.0f}", "shade": _shade(fsm[i, j, k])}
                        for k in range(3)
                    ],
                }
            )
    return rows


def ml_table_rows(evaluation: dict) -> list[dict]:
    """Return the maximum-likelihood CSF's table in the paper's 9x3 layout (empty if none)."""
    if "table_ml" not in evaluation:
        return []
    table = np.asarray(evaluation["table_ml"]).reshape(3, 3, 3)
    return [
        {
            "label": f"({previous}, {linguistic})",
            "cells": [
                {"p": f"{table[i, j, k]:.3f}", "shade": _shade(table[i, j, k])} for k in range(3)
            ],
        }
        for i, previous in enumerate(COGNITIVE_STATUSES)
        for j, linguistic in enumerate(LINGUISTIC_STATUSES)
    ]


MINUS_INFINITY = "\u2212\u221e"
# What each CSF's data term of the log-likelihood is computed with (protocol step 19).
LOG_LIKELIHOOD_ESTIMATORS = {
    "csf_uniform": "the paper's table, uniform prior",
    "csf_informed": "the paper's table, informed prior",
    "csf_ml": "its own table and prior",
}


def estimator_facts(evaluation: dict) -> dict[str, Any]:
    """Return the maximum-likelihood CSF's prior and each CSF's log-likelihood, where recorded."""
    prior = evaluation.get("prior_ml")
    log_likelihood = evaluation.get("log_likelihood") or {}
    # None stands for minus infinity: a status the table cannot reach was reported.
    best = max((v for v in log_likelihood.values() if v is not None), default=None)
    return {
        "prior_ml": None
        if prior is None
        else [
            {"status": s, "p": f"{v:.3f}"} for s, v in zip(COGNITIVE_STATUSES, prior, strict=True)
        ],
        "log_likelihood": [
            {
                "model": m,
                "label": label(m),
                "with": LOG_LIKELIHOOD_ESTIMATORS.get(m, ""),
                "value": MINUS_INFINITY if value is None else f"{value:.3f}",
                "gap": "—"
                if value == best
                else (MINUS_INFINITY if value is None else f"{value - best:.3f}"),
            }
            for m, value in log_likelihood.items()
        ],
        "ml_alpha": evaluation["options"].get("ml_alpha"),
    }


def training_summary(run: ModelRun) -> dict[str, Any]:
    """Return what the run was trained and tested on, for the top of its report."""
    evaluation_train = {}
    if run.is_finished and run.evaluation_json:
        evaluation_train = {
            entry.get("name"): entry for entry in run.evaluation["options"].get("train", [])
        }
    studies = [
        {
            "slug": entry["study"],
            "title": entry.get("title", entry["study"]),
            "fingerprint": entry["fingerprint"],
            "short": entry["fingerprint"][:16],
            "recorded": entry["study"] in evaluation_train,
        }
        for entry in run.trained_on
    ]
    return {"mode": run.train_on, "studies": studies, "transfer": bool(studies)}


def extras(evaluation: dict) -> dict[str, Any]:
    """Return the sections beyond the paper: confusion, F1, scores, breakdowns."""
    models = evaluation["models"]
    confusion = [
        {
            "label": label(m),
            "rows": [
                {"truth": s, "cells": evaluation["confusion"]["matrices"][m][k]}
                for k, s in enumerate(COGNITIVE_STATUSES)
            ],
        }
        for m in models
    ]
    per_status = [
        {
            "label": label(m),
            "cells": [
                {
                    key: f"{evaluation['per_status'][m][s][key]:.2f}"
                    for key in ("precision", "recall", "f1")
                }
                | {"support": evaluation["per_status"][m][s]["support"]}
                for s in COGNITIVE_STATUSES
            ],
            "macro_f1": f"{evaluation['macro_f1'][m]:.3f}",
        }
        for m in models
    ]
    scores = evaluation["probabilistic"]
    probabilistic = [
        {
            "label": label(m),
            "values": [
                f"{scores['scores'][m][key]:.3f}"
                for key in ("log_loss_majority", "log_loss_crowd", "brier_majority", "brier_crowd")
            ],
        }
        for m in models
    ]
    utterances = [row["utterance"] for row in evaluation["accuracy_by_utterance"][models[0]]]
    by_utterance = [
        {
            "label": label(m),
            "cells": [
                f"{_percent(row['accuracy'])} ({row['n']})"
                for row in evaluation["accuracy_by_utterance"][m]
            ],
        }
        for m in models
    ]
    by_linguistic = [
        {
            "label": label(m),
            "cells": [
                f"{_percent(evaluation['accuracy_by_linguistic'][m][s]['accuracy'])} "
                f"({evaluation['accuracy_by_linguistic'][m][s]['n']})"
                for s in LINGUISTIC_STATUSES
            ],
        }
        for m in models
    ]
    boot = evaluation["bootstrap"]
    differences = [
        {
            "a": label(d["a"]),
            "b": label(d["b"]),
            "ci": f"{_percent(d['ci95'][0])} to {_percent(d['ci95'][1])}",
        }
        for d in boot.get("difference", [])
    ]
    return {
        "confusion": confusion,
        "per_status": per_status,
        "probabilistic": probabilistic,
        "epsilon": scores["epsilon"],
        "utterances": utterances,
        "by_utterance": by_utterance,
        "by_linguistic": by_linguistic,
        "bootstrap": boot,
        "differences": differences,
    }


def prediction_rows(evaluation: dict) -> list[dict]:
    """Return the per-prediction table: truth, crowd counts, each model's status and belief."""
    models = evaluation["models"]
    rows = []
    for p in evaluation["predictions"]:
        rows.append(
            {
                "monologue": p["monologue"],
                "object": p["object"],
                "utterance": p["utterance"],
                "truth": p["truth"],
                "crowd": "/".join(str(c) for c in p["crowd"]),
                "linguistic": "/".join(f"{v:.2f}" for v in p["linguistic"]),
                "models": [
                    {
                        "model": m,
                        "predicted": p["predicted"][m],
                        "correct": p["predicted"][m] == p["truth"],
                        "belief": "/".join(f"{v:.2f}" for v in p["beliefs"][m]),
                    }
                    for m in models
                ],
                "wrong": " ".join(m for m in models if p["predicted"][m] != p["truth"]),
            }
        )
    return rows


def shown_evaluation(run: ModelRun) -> dict:
    """Return the run's evaluation as its report shows it.

    A run trained on other studies only shows their models and the baselines; the engine also
    evaluates the leave-one-out models on the test study (protocol step 20), which stay in
    evaluation.json and in the Holm adjustment, and which a run trained on both shows too.
    """
    evaluation = run.evaluation
    if run.train_on != ModelRun.TrainOn.OTHER:
        return evaluation
    models = [m for m in evaluation["models"] if not m.endswith("_loo")]
    kept = set(models)
    shown = {
        **evaluation,
        "models": models,
        "comparisons": [c for c in evaluation["comparisons"] if c["a"] in kept and c["b"] in kept],
    }
    if "bootstrap" in evaluation:
        boot = evaluation["bootstrap"]
        shown["bootstrap"] = {
            **boot,
            "accuracy": {m: v for m, v in boot.get("accuracy", {}).items() if m in kept},
            "difference": [
                d for d in boot.get("difference", []) if d["a"] in kept and d["b"] in kept
            ],
        }
    return shown


def report_context(run: ModelRun) -> dict[str, Any]:
    """Return everything the report templates show for a finished run."""
    evaluation = shown_evaluation(run)
    return {
        "run": run,
        "evaluation": evaluation,
        "models": [{"model": m, "label": label(m)} for m in evaluation["models"]],
        "accuracy": accuracy_rows(evaluation),
        "comparisons": comparison_rows(evaluation),
        "table": table_rows(evaluation),
        "table_ml": ml_table_rows(evaluation),
        "estimators": estimator_facts(evaluation),
        "training": training_summary(run),
        "extras": extras(evaluation),
        "predictions": prediction_rows(evaluation),
        "monologues": sorted(evaluation["monologues"]),
        "objects": evaluation["objects"],
        "statuses": COGNITIVE_STATUSES,
        "linguistic_statuses": LINGUISTIC_STATUSES,
        "figures": _figure_slots(evaluation),
        "csv_tables": CSV_TABLES,
        "paper_kappa": paper.FLEISS_KAPPA,
    }


# Bump when the figures' drawing changes, so that no run keeps showing the old drawing.
FIGURES_VERSION = 1


def _figure_key(run: ModelRun, name: str, fmt: str) -> str:
    """Return the cache key of a run's figure: the run's identity, its data and the drawing's version."""
    stamp = run.created_at.timestamp() if run.created_at else 0
    return f"modeling:figure:{FIGURES_VERSION}:{run.pk}:{stamp}:{run.fingerprint}:{name}.{fmt}"


def figure_bytes(run: ModelRun, name: str, fmt: str, evaluation: dict | None = None) -> bytes:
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


def _figure_slots(evaluation: dict, inline_from: ModelRun | None = None) -> dict[str, Any]:
    """Return the report's figures by section; inline_from a run, each carries its SVG markup."""

    def slot(name: str, title: str) -> dict[str, Any]:
        svg = (
            None
            if inline_from is None
            else _inline_svg(figure_bytes(inline_from, name, "svg", evaluation))
        )
        return {
            "name": name,
            "title": title,
            "svg": None if svg is None else mark_safe(svg),
            "size": figures.fixed_size(evaluation, name),
        }

    return {
        "accuracy": slot("accuracy", "Accuracy with 95% intervals"),
        "comparisons": slot("comparisons", "Both-correct and single-correct counts per pair"),
        "table": slot("table", "Trained table and FSM table"),
        "trajectories": [
            slot(f"trajectories-{m}", f"Belief trajectories, monologue {m}")
            for m in sorted(evaluation["monologues"])
        ],
    }


def csv_table(evaluation: dict, name: str) -> str:
    """Return report table name as CSV text."""
    models = evaluation["models"]
    if name == "predictions":
        frame = predictions_frame(evaluation)
    elif name == "table":
        frame = table_frame(evaluation)
    elif name == "comparisons":
        frame = pd.DataFrame(evaluation["comparisons"])
    elif name == "accuracy":
        boot = evaluation["bootstrap"].get("accuracy", {})
        frame = pd.DataFrame(
            [
                {
                    "model": m,
                    "correct": evaluation["accuracy"][m]["correct"],
                    "n": evaluation["accuracy"][m]["n"],
                    "accuracy": evaluation["accuracy"][m]["accuracy"],
                    "ci95_low": (evaluation["accuracy"][m]["ci95"] or [None, None])[0],
                    "ci95_high": (evaluation["accuracy"][m]["ci95"] or [None, None])[1],
                    "bootstrap_low": boot.get(m, [None, None])[0],
                    "bootstrap_high": boot.get(m, [None, None])[1],
                    "paper_correct": paper.CORRECT.get(m),
                    "paper_n": paper.N_PREDICTIONS if m in paper.CORRECT else None,
                }
                for m in models
            ]
        ).astype({"paper_correct": "Int64", "paper_n": "Int64"})
    elif name == "confusion":
        frame = pd.DataFrame(
            [
                {"model": m, "truth": s}
                | dict(
                    zip(COGNITIVE_STATUSES, evaluation["confusion"]["matrices"][m][k], strict=True)
                )
                for m in models
                for k, s in enumerate(COGNITIVE_STATUSES)
            ]
        )
    elif name == "per_status":
        frame = pd.DataFrame(
            [
                {"model": m, "status": s, **evaluation["per_status"][m][s]}
                for m in models
                for s in COGNITIVE_STATUSES
            ]
        )
    elif name == "by_utterance":
        frame = pd.DataFrame(
            [{"model": m, **row} for m in models for row in evaluation["accuracy_by_utterance"][m]]
        ).drop(columns=["ci95"])
    elif name == "by_linguistic":
        frame = pd.DataFrame(
            [
                {"model": m, "linguistic": s, **evaluation["accuracy_by_linguistic"][m][s]}
                for m in models
                for s in LINGUISTIC_STATUSES
            ]
        ).drop(columns=["ci95"])
    elif name == "bootstrap":
        boot = evaluation["bootstrap"]
        frame = pd.DataFrame(
            [{"a": m, "b": "", "low": v[0], "high": v[1]} for m, v in boot["accuracy"].items()]
            + [
                {"a": d["a"], "b": d["b"], "low": d["ci95"][0], "high": d["ci95"][1]}
                for d in boot["difference"]
            ],
            columns=["a", "b", "low", "high"],
        )
    else:
        raise LookupError(f"unknown table {name!r}")
    return frame_csv(frame)


def model_dict(run: ModelRun, prior: str = "uniform") -> dict:
    """Return the run's trained filter as the engine's model.json (to_dict), with the given prior."""
    estimator = CognitiveStatusFilter.from_table(
        run.table, prior=PRIORS[prior], counts=run.counts, alpha=run.alpha
    )
    return estimator.to_dict()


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
    facts = [f"{a['n_participants']} vs {b['n_participants']} participants"]
    if a["n_predictions"] != b["n_predictions"]:
        facts.append(f"{a['n_predictions']} vs {b['n_predictions']} predictions")
    return [
        f"Run A #{run_a.pk} and run B #{run_b.pk} were made on different data "
        f"({', '.join(facts)}; data fingerprints {run_a.fingerprint[:12]} vs "
        f"{run_b.fingerprint[:12]}): a difference between them is not the parameters' alone."
    ]


def compare_context(run_a: ModelRun, run_b: ModelRun) -> dict[str, Any]:
    """Return two runs' accuracy, comparisons and tables side by side, aligned by model."""
    a, b = run_a.evaluation, run_b.evaluation
    rows_a = {row["model"]: row for row in accuracy_rows(a)}
    rows_b = {row["model"]: row for row in accuracy_rows(b)}
    models = list(a["models"]) + [m for m in b["models"] if m not in rows_a]
    missing = {"correct": "—", "n": "—", "accuracy": "—", "ci": "—"}
    accuracy = []
    for model in models:
        row_a, row_b = rows_a.get(model), rows_b.get(model)
        difference = None
        if row_a and row_b:
            value_a, value_b = a["accuracy"][model]["accuracy"], b["accuracy"][model]["accuracy"]
            if value_a is not None and value_b is not None:
                difference = 100 * (value_b - value_a)
        accuracy.append(
            {
                "a": row_a or {**missing, "label": label(model)},
                "b": row_b or {**missing, "label": label(model)},
                "difference": None if difference is None else f"{difference:+.2f}",
            }
        )
    options = [
        {"name": key, "a": a["options"].get(key), "b": b["options"].get(key)}
        for key in sorted(set(a["options"]) | set(b["options"]))
        if key != "train"
    ] + [
        {"name": "linguistic source", "a": run_a.source, "b": run_b.source},
        {"name": "data fingerprint", "a": run_a.fingerprint[:12], "b": run_b.fingerprint[:12]},
        {"name": "trained on", "a": _trained_on_label(run_a), "b": _trained_on_label(run_b)},
        {"name": "annotators' Fleiss κ", "a": _kappa(run_a), "b": _kappa(run_b)},
    ]
    pairs_a = {
        (c["a"], c["b"]): row for c, row in zip(a["comparisons"], comparison_rows(a), strict=True)
    }
    pairs_b = {
        (c["a"], c["b"]): row for c, row in zip(b["comparisons"], comparison_rows(b), strict=True)
    }
    absent = {"n_ss": "—", "n_sf": "—", "n_fs": "—", "n_ff": "—", "chi2": "—", "p": "—"}
    comparisons = [
        (
            pairs_a.get(key) or {**absent, "a": label(key[0]), "b": label(key[1])},
            pairs_b.get(key, absent),
        )
        for key in list(pairs_a) + [k for k in pairs_b if k not in pairs_a]
    ]
    tables_ml = (
        list(zip(ml_table_rows(a), ml_table_rows(b), strict=True))
        if "table_ml" in a and "table_ml" in b
        else []
    )
    return {
        "run_a": run_a,
        "run_b": run_b,
        "warnings": compare_warnings(run_a, run_b),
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
