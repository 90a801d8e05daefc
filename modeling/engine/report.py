"""Formatting of an evaluation as Markdown (report.md), HTML and the CLI's plain-text table."""

from __future__ import annotations

from typing import TYPE_CHECKING

from markdown_it import MarkdownIt

from .metrics import SCORE_NAMES
from .sample import small_sample_warnings
from .statuses import COGNITIVE_STATUSES, LINGUISTIC_STATUSES, TABLE_ROWS

if TYPE_CHECKING:
    from .results import EvaluationResult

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
    "csf_mm_uniform": "U-model with cues",
    "csf_mm_informed": "I-model with cues",
    "csf_mm_ml": "ML-model with cues",
    "fsm_mm": "FSM with cues",
    "rfs_tree": "Decision tree on the status features",
    "rfs_gh": "Givenness Hierarchy rule (I it, A that, F the N)",
    "rfs_majority": "Most common form",
    "rfs_indefinite": "Always indefinite (a N)",
}


def label(model: str) -> str:
    """Return the display name of a model."""
    return MODEL_LABELS.get(model, model)


def percent(value: float | None, digits: int = 2) -> str:
    """Write a proportion as a percentage without the sign ("n/a" for None)."""
    return "n/a" if value is None else f"{100 * value:.{digits}f}"


def pvalue(value: float | None) -> str:
    """Write a p-value to four places, or as below 0.0001 ("n/a" for None)."""
    if value is None:
        return "n/a"
    # Four places would print a tiny p as 0.0000, which reads as impossible.
    return "<0.0001" if value < 1e-4 else f"{value:.4f}"


def fixed(value: float | None, digits: int = 3) -> str:
    """Write a number to a fixed number of decimal places ("n/a" for None)."""
    return "n/a" if value is None else f"{value:.{digits}f}"


def _table(header: list[str], rows: list[list[str]], align: str | None = None) -> list[str]:
    align = align or "l" + "r" * (len(header) - 1)
    rule = ["---:" if a == "r" else "---" for a in align]
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join(rule) + " |"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return lines


def format_accuracy_table(evaluation: EvaluationResult) -> str:
    """Return the accuracy of each model as an aligned plain-text table."""
    rows = [("model", "correct", "n", "accuracy %", "95% CI (Clopper-Pearson)")]
    for model in evaluation.models:
        a = evaluation.accuracy[model]
        rows.append((model, str(a.correct), str(a.n), percent(a.accuracy), _interval(a.ci95)))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = []
    for row in rows:
        cells = [row[0].ljust(widths[0])] + [
            c.rjust(w) for c, w in zip(row[1:], widths[1:], strict=True)
        ]
        lines.append("  ".join(cells).rstrip())
    return "\n".join(lines)


def _interval(ci: tuple[float, float] | None) -> str:
    return "n/a" if ci is None else f"[{percent(ci[0])}, {percent(ci[1])}]"


def render_markdown(evaluation: EvaluationResult, target_per_cell: int | None = None) -> str:
    """Return the evaluation as a Markdown report: the paper's tables, then the extra metrics.

    A sample too small to read beside the paper (modeling.engine.sample) is said first.
    """
    models = evaluation.models
    options = evaluation.options.to_dict()
    out = ["# Cognitive status model evaluation", ""]
    out.append(
        f"Protocol version {evaluation.options.protocol}; {evaluation.n_participants} "
        f"participants included, {evaluation.n_excluded} excluded by the attention check; "
        f"{len(evaluation.predictions)} predictions (monologue x object x utterance)."
    )
    out.append("")
    for warning in small_sample_warnings(evaluation, target_per_cell):
        out += [f"> **Small sample.** {warning}", ""]
    train = evaluation.options.train or ()
    if train:
        out.append(
            "Trained on "
            + "; ".join(f"`{t.name}` (data fingerprint `{t.fingerprint[:16]}`)" for t in train)
            + ". The CSF models were trained on these studies and predict this one without "
            "folds; the `*_loo` models are the same trained leave-one-out on this study."
        )
        out.append("")
    shown = {k: v for k, v in options.items() if k != "train"}
    out.append(
        "Options: "
        + ", ".join(f"`{key}={value}`" for key, value in shown.items())
        + ". CSF predictions use leave-one-(monologue, object)-out tables."
    )
    out += ["", "## Accuracy", ""]
    rows = []
    for model in models:
        a = evaluation.accuracy[model]
        rows.append([label(model), f"{a.correct}/{a.n}", percent(a.accuracy), _interval(a.ci95)])
    out += _table(["Model", "Correct", "Accuracy %", "95% CI (Clopper-Pearson)"], rows)

    out += ["", "## Contingency counts for model pairs", ""]
    rows = [
        [label(c.a), label(c.b), *(str(n) for n in (c.n_ss, c.n_sf, c.n_fs, c.n_ff))]
        for c in evaluation.comparisons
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
            f"{label(c.a)}, {label(c.b)}",
            f"{c.chi2:.3f}",
            pvalue(c.p),
            pvalue(c.p_exact),
            pvalue(c.p_exact_holm),
        ]
        for c in evaluation.comparisons
    ]
    out += _table(["Pair", "chi2 (corrected)", "p", "exact p", "exact p (Holm)"], rows)

    out += ["", "## Trained table (all data)", ""]
    rows = [
        [row_label]
        + [f"{p:.3f}" for p in evaluation.table[i, j]]
        + [f"{c:.1f}" for c in evaluation.counts[i, j]]
        for i, j, row_label in TABLE_ROWS
    ]
    header = ["(S_t-1, L_t)", "I", "A", "F", "count I", "count A", "count F"]
    out += _table(header, rows)
    if evaluation.table_ml is not None:
        out += _maximum_likelihood(evaluation)
    if evaluation.table_mm is not None:
        out += _cues(evaluation)
    out += _extras(evaluation)
    if evaluation.referring_forms is not None:
        out += _referring_forms(evaluation.referring_forms)
    return "\n".join(out) + "\n"


def _referring_forms(forms) -> list[str]:
    """Return the section on the form models (protocol 3): scores, tests and the tree's rules."""
    out = [
        "",
        "## Which form should a speaker use? (form models, leave-one-monologue-out)",
        "",
        f"{forms.n} counted referring expressions.",
        "",
    ]
    rows = [
        [
            label(m),
            f"{a.correct}/{a.n}",
            percent(a.accuracy),
            "n/a" if a.ci95 is None else f"[{percent(a.ci95[0])}, {percent(a.ci95[1])}]",
            fixed(forms.macro_f1[m]),
        ]
        for m, a in forms.accuracy.items()
    ]
    out += _table(["Form model", "correct", "accuracy %", "95% CI", "macro-F1"], rows)
    out += ["", "Exact McNemar tests, Holm-adjusted over the form models' pairs:", ""]
    rows = [
        [label(c.a), label(c.b), pvalue(c.p_exact), pvalue(c.p_exact_holm)]
        for c in forms.comparisons
    ]
    out += _table(["a", "b", "exact p", "exact p (Holm)"], rows)
    out += ["", "The tree fitted on all expressions:", "", "```", forms.tree_rules.rstrip(), "```"]
    return out


def _maximum_likelihood(evaluation: EvaluationResult) -> list[str]:
    """Return the section on csf_ml: its table beside the paper's, the likelihoods, a note."""
    out = ["", "## Maximum-likelihood table (csf_ml) beside the paper's", ""]
    rows = [
        [row_label]
        + [f"{p:.3f}" for p in evaluation.table[i, j]]
        + [f"{p:.3f}" for p in evaluation.table_ml[i, j]]
        for i, j, row_label in TABLE_ROWS
    ]
    header = ["(S_t-1, L_t)", "paper I", "paper A", "paper F", "ML I", "ML A", "ML F"]
    out += _table(header, rows)
    prior = evaluation.prior_ml
    out += [
        "",
        f"ML prior: I {prior[0]:.3f}, A {prior[1]:.3f}, F {prior[2]:.3f}.",
        "",
        "Log-likelihood of the crowd's answers (higher is better):",
        "",
    ]
    names = {"csf_uniform": "paper's table, uniform prior", "csf_informed": "paper's table, "
             "informed prior", "csf_ml": "ML table and prior",
             "csf_mm_uniform": "paper's table with cues, uniform prior",
             "csf_mm_informed": "paper's table with cues, informed prior",
             "csf_mm_ml": "ML table and prior with cues"}  # fmt: skip
    rows = [
        [names.get(k, k), "-inf" if v is None else f"{v:.3f}"]
        for k, v in (evaluation.log_likelihood or {}).items()
    ]
    out += _table(["Estimator", "log-likelihood"], rows)
    out += [
        "",
        "What differs: the paper's estimator counts pairs of answers from adjacent prefixes, "
        "and those come from different participants (each heard one prefix), so its table "
        "reflects how often each status follows another across the crowd, not how one "
        "listener's status changes; it cannot learn that the next status depends on the "
        "previous one. The ML estimator chooses the table and one prior so that the filter's "
        "belief after each prefix matches the share of participants reporting each status, "
        "which is the filter's own assumption; rows the data never reach stay uniform.",
    ]
    return out


def _cues(evaluation: EvaluationResult) -> list[str]:
    """Return the section on the multimodal models (protocol 3, step 23) beside their twins."""
    from .multimodal import MULTIMODAL_ROWS, WITHOUT_CUES

    out = [
        "",
        "## Does adding cues help?",
        "",
        "Each model with cues sees, at every step, the object's cue (none, gaze or gesture) "
        "together with its linguistic status: nine observations instead of three "
        "(protocol 3, step 23). Each is scored on the same predictions and folds as its twin "
        "without cues.",
        "",
    ]
    comparisons = {(c.a, c.b): c for c in evaluation.comparisons}
    scores = evaluation.probabilistic.scores
    # With training studies the multimodal models are leave-one-out on this study, as the
    # *_loo models are: those are their twins.
    models = evaluation.models
    pairs = [
        (f"{w}_loo" if f"{w}_loo" in models else w, m)
        for m, w in WITHOUT_CUES.items()
        if m in models
    ]
    rows = []
    for without, with_cues in pairs:
        a, b = evaluation.accuracy[without], evaluation.accuracy[with_cues]
        rows.append(
            [
                label(without),
                percent(a.accuracy),
                percent(b.accuracy),
                fixed(scores[without].log_loss_majority),
                fixed(scores[with_cues].log_loss_majority),
            ]
        )
    header = ["Model", "accuracy % without", "with cues", "log-loss without", "with cues"]
    out += _table(header, rows)
    out += ["", "Log-loss against the majority status (lower is better).", ""]
    for without, with_cues in pairs:
        c = comparisons.get((without, with_cues))
        if c is None:
            continue
        verdict = (
            "a significant difference at the 5 % level"
            if c.p_exact_holm is not None and c.p_exact_holm <= 0.05
            else "not a significant difference at the 5 % level"
        )
        out.append(
            f"- {label(without)}: with cues it was right in {c.n_fs} predictions it got wrong "
            f"without them, and wrong in {c.n_sf} it got right (exact McNemar p "
            f"{pvalue(c.p_exact)}, {pvalue(c.p_exact_holm)} after Holm's adjustment over all "
            f"pairs): {verdict}."
        )
    out += ["", "The table with cues (all data):", ""]
    with_ml = evaluation.table_mm_ml is not None
    rows = []
    for i, j, previous, linguistic, cue in MULTIMODAL_ROWS:
        row = [f"({previous}, {linguistic}, {cue})"]
        row += [f"{p:.3f}" for p in evaluation.table_mm[i, j]]
        row += [f"{c:.1f}" for c in evaluation.counts_mm[i, j]]
        if with_ml:
            row += [f"{p:.3f}" for p in evaluation.table_mm_ml[i, j]]
        rows.append(row)
    header = ["(S_t-1, L_t, C_t)", "I", "A", "F", "count I", "count A", "count F"]
    if with_ml:
        header += ["ML I", "ML A", "ML F"]
    out += _table(header, rows)
    out += ["", "Rows without counts are uniform."]
    if with_ml:
        prior = evaluation.prior_mm_ml
        out.append(f"ML prior with cues: I {prior[0]:.3f}, A {prior[1]:.3f}, F {prior[2]:.3f}.")
    return out


def _extras(evaluation: EvaluationResult) -> list[str]:
    """Return the report sections beyond the paper."""
    models = evaluation.models
    out = [
        "",
        "## Beyond the paper",
        "",
        "### Confusion matrices (rows: truth, columns: predicted)",
    ]
    for model in models:
        matrix = evaluation.confusion[model]
        out += ["", f"{label(model)}:", ""]
        rows = [[s] + [str(v) for v in matrix[k]] for k, s in enumerate(COGNITIVE_STATUSES)]
        out += _table(["truth \\ predicted", *COGNITIVE_STATUSES], rows)

    out += ["", "### Per-status precision, recall and F1", ""]
    rows = []
    for model in models:
        per = evaluation.per_status[model]
        cells = [
            f"{fixed(per[s].precision, 2)}/{fixed(per[s].recall, 2)}/{fixed(per[s].f1, 2)}"
            for s in COGNITIVE_STATUSES
        ]
        rows.append([label(model), *cells, fixed(evaluation.macro_f1[model])])
    out += _table(["Model", "I (P/R/F1)", "A (P/R/F1)", "F (P/R/F1)", "macro-F1"], rows)
    out += ["", "Undefined precision or recall (no such prediction or truth) counts as 0."]

    scores = evaluation.probabilistic
    out += ["", "### Probabilistic scores (lower is better)", ""]
    rows = [
        [label(model)] + [fixed(getattr(scores.scores[model], name)) for name in SCORE_NAMES]
        for model in models
    ]
    out += _table(
        ["Model", "log-loss (majority)", "log-loss (crowd)", "Brier (majority)", "Brier (crowd)"],
        rows,
    )
    out += [
        "",
        f"Log-loss uses each belief smoothed towards uniform with epsilon = {scores.epsilon:g} "
        "(the FSM's one-hot beliefs would otherwise score infinity); Brier uses raw beliefs. "
        "The random baseline's belief is uniform; always-familiar's is one-hot F. "
        '"crowd" scores against the distribution of participants\' answers.',
    ]

    out += ["", "### Accuracy by utterance index", ""]
    n_utterances = len(evaluation.accuracy_by_utterance[models[0]])
    rows = [
        [label(model)]
        + [f"{percent(a.accuracy, 1)} ({a.n})" for a in evaluation.accuracy_by_utterance[model]]
        for model in models
    ]
    out += _table(["Model", *(f"utterance {t + 1}" for t in range(n_utterances))], rows)

    out += ["", "### Accuracy by linguistic status (argmax of p_L)", ""]
    rows = [
        [label(model)]
        + [
            f"{percent((a := evaluation.accuracy_by_linguistic[model][s]).accuracy, 1)} ({a.n})"
            for s in LINGUISTIC_STATUSES
        ]
        for model in models
    ]
    out += _table(["Model", *LINGUISTIC_STATUSES], rows)
    out += ["", "Cells show accuracy % (number of predictions)."]

    boot = evaluation.bootstrap
    out += ["", "### Sequence bootstrap", ""]
    if boot.accuracy:
        out.append(
            f"{boot.resamples} resamples of the {boot.units} (monologue, object) sequences "
            "(the predictions within a sequence are not independent); percentile 95% intervals."
        )
        out.append("")
        rows = [
            [label(m), f"[{percent(lo)}, {percent(hi)}]"] for m, (lo, hi) in boot.accuracy.items()
        ]
        out += _table(["Model", "accuracy 95% CI"], rows)
        out.append("")
        rows = [[f"{label(d.a)} - {label(d.b)}", _interval(d.ci95)] for d in boot.difference]
        out += _table(["Accuracy difference", "95% CI (points)"], rows)
    else:
        out.append("Not computed (bootstrap = 0).")
    return out


class Summary:
    """An evaluation's summary in three renderings, as statsmodels' results give one.

    ``as_text()`` is the accuracy table the CLI prints, ``as_markdown()`` is report.md and
    ``as_html()`` the same report as an HTML fragment (raw HTML in the Markdown is not passed on).
    """

    def __init__(self, evaluation: EvaluationResult, target_per_cell: int | None = None):
        self.evaluation = evaluation
        self.target_per_cell = target_per_cell

    def as_text(self) -> str:
        """Return the accuracy of each model as an aligned plain-text table."""
        return format_accuracy_table(self.evaluation)

    def as_markdown(self) -> str:
        """Return the Markdown report (report.md)."""
        return render_markdown(self.evaluation, self.target_per_cell)

    def as_html(self) -> str:
        """Return the Markdown report rendered as an HTML fragment."""
        renderer = MarkdownIt("commonmark", {"html": False}).enable("table")
        return renderer.render(self.as_markdown())

    def __str__(self) -> str:
        return self.as_text()

    def _repr_html_(self) -> str:
        return self.as_html()
