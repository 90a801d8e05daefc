"""Formatting of an evaluation dict as Markdown (report.md) and as the CLI's plain-text table."""

from __future__ import annotations

from .statuses import COGNITIVE_STATUSES, LINGUISTIC_STATUSES

MODEL_LABELS = {
    "csf_uniform": "U-model (CSF, uniform prior)",
    "csf_informed": "I-model (CSF, informed prior)",
    "fsm": "FSM",
    "random": "Random baseline",
    "always_f": "Always familiar",
    "csf_ml": "ML-model (CSF, maximum likelihood)",
    "csf_uniform_loo": "U-model, leave-one-out on the test study",
    "csf_informed_loo": "I-model, leave-one-out on the test study",
    "csf_ml_loo": "ML-model, leave-one-out on the test study",
}


def label(model: str) -> str:
    """Return the display name of a model."""
    return MODEL_LABELS.get(model, model)


def _percent(value: float | None, digits: int = 2) -> str:
    return "n/a" if value is None else f"{100 * value:.{digits}f}"


def _p(value: float | None) -> str:
    if value is None:
        return "n/a"
    return "<0.0001" if value < 1e-4 else f"{value:.4f}"


def _number(value: float | None, digits: int = 3) -> str:
    return "n/a" if value is None else f"{value:.{digits}f}"


def _table(header: list[str], rows: list[list[str]], align: str | None = None) -> list[str]:
    align = align or "l" + "r" * (len(header) - 1)
    rule = ["---:" if a == "r" else "---" for a in align]
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join(rule) + " |"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return lines


def format_accuracy_table(evaluation: dict) -> str:
    """Return the accuracy of each model as an aligned plain-text table."""
    rows = [("model", "correct", "n", "accuracy %", "95% CI (Clopper-Pearson)")]
    for model in evaluation["models"]:
        a = evaluation["accuracy"][model]
        ci = a["ci95"]
        interval = "n/a" if ci is None else f"[{_percent(ci[0])}, {_percent(ci[1])}]"
        rows.append((model, str(a["correct"]), str(a["n"]), _percent(a["accuracy"]), interval))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = []
    for row in rows:
        cells = [row[0].ljust(widths[0])] + [
            c.rjust(w) for c, w in zip(row[1:], widths[1:], strict=True)
        ]
        lines.append("  ".join(cells).rstrip())
    return "\n".join(lines)


def render_markdown(evaluation: dict) -> str:
    """Return the evaluation as a Markdown report: the paper's tables, then the extra metrics."""
    models = evaluation["models"]
    options = evaluation["options"]
    out = ["# Cognitive status model evaluation", ""]
    out.append(
        f"Protocol version {options['protocol']}; {evaluation['n_participants']} participants "
        f"included, {evaluation['n_excluded']} excluded by the attention check; "
        f"{len(evaluation['predictions'])} predictions (monologue x object x utterance)."
    )
    out.append("")
    out.append(
        "Options: "
        + ", ".join(f"`{key}={value}`" for key, value in options.items())
        + ". CSF predictions use leave-one-(monologue, object)-out tables."
    )
    out += ["", "## Accuracy", ""]
    rows = []
    for model in models:
        a = evaluation["accuracy"][model]
        ci = a["ci95"]
        interval = "n/a" if ci is None else f"[{_percent(ci[0])}, {_percent(ci[1])}]"
        rows.append([label(model), f"{a['correct']}/{a['n']}", _percent(a["accuracy"]), interval])
    out += _table(["Model", "Correct", "Accuracy %", "95% CI (Clopper-Pearson)"], rows)

    out += ["", "## Contingency counts for model pairs", ""]
    rows = [
        [label(c["a"]), label(c["b"]), *(str(c[k]) for k in ("n_ss", "n_sf", "n_fs", "n_ff"))]
        for c in evaluation["comparisons"]
    ]
    out += _table(["Model a", "Model b", "N_ss", "N_sf", "N_fs", "N_ff"], rows, "llrrrr")
    out += [
        "",
        "N_sf: a right and b wrong; N_fs: a wrong and b right.",
        "",
        "## McNemar tests",
        "",
    ]
    rows = [
        [
            f"{label(c['a'])}, {label(c['b'])}",
            f"{c['chi2']:.3f}",
            _p(c["p"]),
            _p(c["p_exact"]),
            _p(c["p_exact_holm"]),
        ]
        for c in evaluation["comparisons"]
    ]
    out += _table(["Pair", "chi2 (corrected)", "p", "exact p", "exact p (Holm)"], rows)

    out += ["", "## Trained table (all data)", ""]
    rows = []
    for i, previous in enumerate(COGNITIVE_STATUSES):
        for j, linguistic in enumerate(LINGUISTIC_STATUSES):
            probs = evaluation["table"][i][j]
            counts = evaluation["counts"][i][j]
            rows.append(
                [f"({previous}, {linguistic})"]
                + [f"{p:.3f}" for p in probs]
                + [f"{c:.1f}" for c in counts]
            )
    header = ["(S_t-1, L_t)", "I", "A", "F", "count I", "count A", "count F"]
    out += _table(header, rows)
    if "confusion" in evaluation:
        out += _extras(evaluation)
    return "\n".join(out) + "\n"


def _extras(evaluation: dict) -> list[str]:
    """Return the report sections beyond the paper."""
    models = evaluation["models"]
    out = [
        "",
        "## Beyond the paper",
        "",
        "### Confusion matrices (rows: truth, columns: predicted)",
    ]
    for model in models:
        matrix = evaluation["confusion"]["matrices"][model]
        out += ["", f"{label(model)}:", ""]
        rows = [[s] + [str(v) for v in matrix[k]] for k, s in enumerate(COGNITIVE_STATUSES)]
        out += _table(["truth \\ predicted", *COGNITIVE_STATUSES], rows)

    out += ["", "### Per-status precision, recall and F1", ""]
    rows = []
    for model in models:
        per = evaluation["per_status"][model]
        cells = [
            f"{_number(per[s]['precision'], 2)}/{_number(per[s]['recall'], 2)}/"
            f"{_number(per[s]['f1'], 2)}"
            for s in COGNITIVE_STATUSES
        ]
        rows.append([label(model), *cells, _number(evaluation["macro_f1"][model])])
    out += _table(["Model", "I (P/R/F1)", "A (P/R/F1)", "F (P/R/F1)", "macro-F1"], rows)
    out += ["", "Undefined precision or recall (no such prediction or truth) counts as 0."]

    scores = evaluation["probabilistic"]
    out += ["", "### Probabilistic scores (lower is better)", ""]
    rows = [
        [label(model)]
        + [
            _number(scores["scores"][model][key])
            for key in ("log_loss_majority", "log_loss_crowd", "brier_majority", "brier_crowd")
        ]
        for model in models
    ]
    out += _table(
        ["Model", "log-loss (majority)", "log-loss (crowd)", "Brier (majority)", "Brier (crowd)"],
        rows,
    )
    out += [
        "",
        f"Log-loss uses each belief smoothed towards uniform with epsilon = {scores['epsilon']:g} "
        "(the FSM's one-hot beliefs would otherwise score infinity); Brier uses raw beliefs. "
        "The random baseline's belief is uniform; always-familiar's is one-hot F. "
        '"crowd" scores against the distribution of participants\' answers.',
    ]

    out += ["", "### Accuracy by utterance index", ""]
    utterances = [row["utterance"] for row in evaluation["accuracy_by_utterance"][models[0]]]
    rows = [
        [label(model)]
        + [
            f"{_percent(row['accuracy'], 1)} ({row['n']})"
            for row in evaluation["accuracy_by_utterance"][model]
        ]
        for model in models
    ]
    out += _table(["Model", *(f"utterance {t}" for t in utterances)], rows)

    out += ["", "### Accuracy by linguistic status (argmax of p_L)", ""]
    rows = [
        [label(model)]
        + [
            f"{_percent(evaluation['accuracy_by_linguistic'][model][s]['accuracy'], 1)} "
            f"({evaluation['accuracy_by_linguistic'][model][s]['n']})"
            for s in LINGUISTIC_STATUSES
        ]
        for model in models
    ]
    out += _table(["Model", *LINGUISTIC_STATUSES], rows)
    out += ["", "Cells show accuracy % (number of predictions)."]

    boot = evaluation["bootstrap"]
    out += ["", "### Sequence bootstrap", ""]
    if boot["accuracy"]:
        out.append(
            f"{boot['resamples']} resamples of the {boot['units']} (monologue, object) sequences "
            "(the predictions within a sequence are not independent); percentile 95% intervals."
        )
        out.append("")
        rows = [
            [label(m), f"[{_percent(lo)}, {_percent(hi)}]"]
            for m, (lo, hi) in boot["accuracy"].items()
        ]
        out += _table(["Model", "accuracy 95% CI"], rows)
        out.append("")
        rows = [
            [
                f"{label(d['a'])} - {label(d['b'])}",
                f"[{_percent(d['ci95'][0])}, {_percent(d['ci95'][1])}]",
            ]
            for d in boot["difference"]
        ]
        out += _table(["Accuracy difference", "95% CI (points)"], rows)
    else:
        out.append("Not computed (bootstrap = 0).")
    return out
