"""The report's figures, drawn with matplotlib (Agg) as SVG, PNG or PDF bytes."""

import io

import matplotlib

# The web app never opens a window; Agg also avoids any GUI toolkit import in worker processes.
matplotlib.use("Agg")

import numpy as np
from matplotlib.figure import Figure

from modeling.engine import paper
from modeling.engine.fsm import fsm_table
from modeling.engine.multimodal import MULTIMODAL_ROWS, fsm_mm_table
from modeling.engine.report import label
from modeling.engine.results import EvaluationResult
from modeling.engine.statuses import COGNITIVE_STATUSES, TABLE_ROWS

FORMATS = {"svg": "image/svg+xml", "png": "image/png", "pdf": "application/pdf"}
SHORT = {
    "csf_uniform": "U",
    "csf_informed": "I",
    "fsm": "FSM",
    "random": "RB",
    "always_f": "Always F",
    "csf_ml": "ML",
    "csf_uniform_loo": "U (LOO)",
    "csf_informed_loo": "I (LOO)",
    "csf_ml_loo": "ML (LOO)",
    "csf_mm_uniform": "U+cues",
    "csf_mm_informed": "I+cues",
    "csf_mm_ml": "ML+cues",
    "fsm_mm": "FSM+cues",
}
STATUS_COLOURS = {"I": "#d62728", "A": "#ff7f0e", "F": "#1f77b4"}
BOTH, SINGLE = "#4c72b0", "#dd8452"
ROW_LABELS = [row_label for _, _, row_label in TABLE_ROWS]
# Statuses typeset with matplotlib's mathtext, as the paper writes them.
S_T = "$S_t$"
ROW_HEADER = "$(S_{t-1}, L_t)$"
CUE_ROW_HEADER = "$(S_{t-1}, L_t, C_t)$"


class UnknownFigure(LookupError):
    """A figure name the report does not draw."""


FORM_TREE = "form-tree"
# The tables with cues (protocol 3, step 23), where the run used a study's cues.
CUE_TABLE = "table-mm"


def figure_names(evaluation: EvaluationResult) -> list[str]:
    """Return the names of every figure of an evaluation, in report order."""
    names = ["accuracy", "comparisons", "table"] + [
        f"trajectories-{m}" for m in sorted(evaluation.monologues)
    ]
    names += [FORM_TREE] if evaluation.referring_forms is not None else []
    return names + ([CUE_TABLE] if evaluation.table_mm is not None else [])


def render(evaluation: EvaluationResult, name: str, fmt: str) -> bytes:
    """Return figure name of evaluation as fmt ("svg", "png" or "pdf") bytes."""
    if fmt not in FORMATS:
        raise UnknownFigure(f"unknown format {fmt!r}")
    if name == "accuracy":
        figure = accuracy_figure(evaluation)
    elif name == "comparisons":
        figure = comparisons_figure(evaluation)
    elif name == "table":
        figure = table_figure(evaluation)
    elif name == CUE_TABLE and evaluation.table_mm is not None:
        figure = cue_table_figure(evaluation)
    elif name == FORM_TREE and evaluation.referring_forms is not None:
        figure = form_tree_figure(evaluation.referring_forms.tree)
    elif name.startswith("trajectories-") and name[13:] in evaluation.monologues:
        return _save(trajectories_figure(evaluation, name[13:]), fmt, tight=False)
    else:
        raise UnknownFigure(f"unknown figure {name!r}")
    return _save(figure, fmt)


def _save(figure: Figure, fmt: str, *, tight: bool = True) -> bytes:
    """Return the figure's bytes, without dates or random ids so that equal runs give equal files.

    A figure saved without tight keeps its own size, so a page can reserve its room in advance.
    """
    buffer = io.BytesIO()
    metadata = {"svg": {"Date": None}, "pdf": {"CreationDate": None}, "png": {}}[fmt]
    with matplotlib.rc_context({"svg.hashsalt": "givenness", "svg.fonttype": "none"}):
        figure.savefig(
            buffer, format=fmt, metadata=metadata, bbox_inches="tight" if tight else None, dpi=150
        )
    return buffer.getvalue()


# CSS pixels per inch: the size a browser gives an SVG of so many inches.
CSS_PX_PER_INCH = 96


def fixed_size(evaluation: EvaluationResult, name: str) -> tuple[int, int] | None:
    """Return the width and height in CSS px of a figure drawn at a size known in advance."""
    if name.startswith("trajectories-"):
        width, height = _trajectories_size(evaluation)
        return round(width * CSS_PX_PER_INCH), round(height * CSS_PX_PER_INCH)
    return None


TRAJECTORY_COLUMNS = 4


def _trajectories_size(evaluation: EvaluationResult) -> tuple[float, float]:
    """Return a trajectories figure's size in inches: one panel per object, four to a row."""
    rows = -(-len(evaluation.objects) // TRAJECTORY_COLUMNS)
    return 2.6 * TRAJECTORY_COLUMNS, 2.1 * rows + 0.6


def accuracy_figure(evaluation: EvaluationResult) -> Figure:
    """Draw each model's accuracy with its 95% Clopper-Pearson interval, and the paper's value."""
    models = evaluation.models
    figure = Figure(figsize=(6.4, 3.4))
    axes = figure.add_subplot()
    values, low, high = [], [], []
    for model in models:
        a = evaluation.accuracy[model]
        value = 100 * (a.accuracy or 0.0)
        ci = a.ci95 or (0.0, 0.0)
        values.append(value)
        low.append(value - 100 * ci[0])
        high.append(100 * ci[1] - value)
    x = np.arange(len(models))
    axes.bar(x, values, color=BOTH, width=0.6, label="this study")
    axes.errorbar(x, values, yerr=[low, high], fmt="none", ecolor="#222", capsize=4, lw=1)
    paper_points = [
        (k, paper.accuracy_percent(m)) for k, m in enumerate(models) if m in paper.CORRECT
    ]
    if paper_points:
        axes.scatter(
            [k for k, _ in paper_points],
            [v for _, v in paper_points],
            marker="D",
            color="#c44e52",
            zorder=3,
            label="Pal et al. (2020)" + (f", FSM {paper.FSM_VARIANT}" if "fsm" in models else ""),
        )
    variant = evaluation.options.fsm
    ticks = [f"FSM {variant}" if m == "fsm" else SHORT.get(m, m) for m in models]
    axes.set_xticks(x, ticks)
    axes.set_ylim(0, 100)
    axes.set_ylabel("accuracy (%)")
    axes.set_title(f"Accuracy of {evaluation.n_predictions} predictions (95% CI)")
    # Beside the axes, not inside: over the plot it would hide a bar, whatever corner it took.
    axes.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    axes.grid(axis="y", alpha=0.3)
    return figure


def comparisons_figure(evaluation: EvaluationResult) -> Figure:
    """Draw the paper's Figure 3: per model pair, both-correct and single-correct stacked bars."""
    pairs = evaluation.comparisons
    figure = Figure(figsize=(max(6.4, 0.75 * len(pairs) + 2), 3.8))
    axes = figure.add_subplot()
    x = np.arange(len(pairs))
    width = 0.36
    both = np.array([c.n_ss for c in pairs])
    only_a = np.array([c.n_sf for c in pairs])
    only_b = np.array([c.n_fs for c in pairs])
    axes.bar(x - width / 2, both, width, color=BOTH, label="both correct")
    axes.bar(x - width / 2, only_a, width, bottom=both, color=SINGLE, label="single correct")
    axes.bar(x + width / 2, both, width, color=BOTH)
    axes.bar(x + width / 2, only_b, width, bottom=both, color=SINGLE)
    names = [f"{SHORT.get(c.a, c.a)} vs {SHORT.get(c.b, c.b)}" for c in pairs]
    axes.set_xticks(x, names, rotation=45, ha="right")
    axes.set_ylabel("# data points")
    axes.set_title("Model pairs: left bar model a, right bar model b (cf. paper's Figure 3)")
    axes.legend(loc="upper center", bbox_to_anchor=(0.5, -0.32), ncol=2, frameon=False)
    axes.grid(axis="y", alpha=0.3)
    return figure


def _heat(axes, table: np.ndarray, counts: np.ndarray | None, title: str) -> None:
    """Draw a 9x3 table as a heat map, each cell labelled with its probability (and count)."""
    rows = table.reshape(9, 3)
    image = axes.imshow(rows, cmap="Blues", vmin=0, vmax=1, aspect="auto")
    for i in range(9):
        for j in range(3):
            text = f"{rows[i, j]:.2f}"
            if counts is not None:
                text += f"\n({counts.reshape(9, 3)[i, j]:.4g})"
            colour = "white" if rows[i, j] > 0.6 else "#222"
            axes.text(j, i, text, ha="center", va="center", fontsize=7, color=colour)
    # The statuses are typeset once per axis, not in every tick: mathtext is slow to lay out.
    axes.set_xticks(range(3), COGNITIVE_STATUSES)
    axes.set_xlabel(S_T)
    axes.set_yticks(range(9), ROW_LABELS)
    axes.set_ylabel(ROW_HEADER)
    axes.set_title(title, fontsize=10)
    return image


def table_figure(evaluation: EvaluationResult) -> Figure:
    """Draw the trained 9x3 table with its raw counts, the ML table where fitted, and the FSM's."""
    has_ml = evaluation.table_ml is not None
    panels = 3 if has_ml else 2
    figure = Figure(figsize=(8.6 if not has_ml else 12.4, 4.8))
    axes = figure.subplots(1, panels, gridspec_kw={"width_ratios": [1] * panels})
    alpha = evaluation.options.alpha
    _heat(
        axes[0],
        evaluation.table,
        evaluation.counts,
        rf"Trained CSF table ($\alpha$ = {alpha:g}); counts in brackets",
    )
    if has_ml:
        ml_alpha = evaluation.options.ml_alpha or 0.0
        prior_ml = () if evaluation.prior_ml is None else evaluation.prior_ml
        prior = ", ".join(
            f"{s} {p:.2f}" for s, p in zip(COGNITIVE_STATUSES, prior_ml, strict=False)
        )
        _heat(
            axes[1],
            evaluation.table_ml,
            None,
            f"Maximum-likelihood CSF (smoothing {ml_alpha:g})\nprior {prior}",
        )
        axes[1].set_yticklabels([])
        axes[1].set_ylabel("")
    variant = evaluation.options.fsm
    image = _heat(axes[-1], fsm_table(variant), None, f"FSM {variant} table")
    axes[-1].set_yticklabels([])
    axes[-1].set_ylabel("")
    figure.colorbar(image, ax=list(axes), shrink=0.8, label=r"$p(S_t \mid S_{t-1}, L_t)$")
    return figure


def _heat_27(axes, table: np.ndarray, counts: np.ndarray | None, title: str):
    """Draw a (3, 9, 3) table with cues as a 27-row heat map, labelled as _heat labels its cells."""
    rows = table.reshape(27, 3)
    image = axes.imshow(rows, cmap="Blues", vmin=0, vmax=1, aspect="auto")
    for i in range(27):
        for j in range(3):
            text = f"{rows[i, j]:.2f}"
            if counts is not None:
                text += f" ({counts.reshape(27, 3)[i, j]:.3g})"
            colour = "white" if rows[i, j] > 0.6 else "#222"
            axes.text(j, i, text, ha="center", va="center", fontsize=6, color=colour)
    axes.set_xticks(range(3), COGNITIVE_STATUSES)
    axes.set_xlabel(S_T)
    axes.set_yticks(range(27), [f"({s}, {ling}, {c})" for _, _, s, ling, c in MULTIMODAL_ROWS])
    axes.tick_params(axis="y", labelsize=7)
    axes.set_ylabel(CUE_ROW_HEADER)
    axes.set_title(title, fontsize=10)
    return image


def cue_table_figure(evaluation: EvaluationResult) -> Figure:
    """Draw the 27-row tables with cues: trained with counts, maximum-likelihood, and fsm_mm's."""
    panels = [(evaluation.table_mm, evaluation.counts_mm, "Trained CSF with cues; counts")]
    if evaluation.table_mm_ml is not None:
        prior = ", ".join(
            f"{s} {p:.2f}" for s, p in zip(COGNITIVE_STATUSES, evaluation.prior_mm_ml, strict=False)
        )
        panels.append(
            (evaluation.table_mm_ml, None, f"Maximum-likelihood CSF with cues\nprior {prior}")
        )
    panels.append((fsm_mm_table(), None, "FSM with cues"))
    figure = Figure(figsize=(4.2 * len(panels) + 1.4, 9.0))
    axes = figure.subplots(1, len(panels))
    for index, (table, counts, title) in enumerate(panels):
        image = _heat_27(axes[index], table, counts, title)
        if index:
            axes[index].set_yticklabels([])
            axes[index].set_ylabel("")
    figure.colorbar(image, ax=list(axes), shrink=0.6, label=r"$p(S_t \mid S_{t-1}, L_t, C_t)$")
    return figure


def trajectories_figure(
    evaluation: EvaluationResult, monologue: str, model: str = "csf_uniform"
) -> Figure:
    """Draw, per object of a monologue, the model's beliefs by utterance against the crowd's shares."""
    objects = evaluation.objects
    length = evaluation.monologues[monologue]
    records = {
        (p.object, p.utterance): p for p in evaluation.predictions if p.monologue == monologue
    }
    columns = TRAJECTORY_COLUMNS
    rows = -(-len(objects) // columns)
    figure = Figure(figsize=_trajectories_size(evaluation))
    grid = figure.subplots(rows, columns, squeeze=False, sharex=True, sharey=True)
    steps = np.arange(1, length + 1)
    for k, obj in enumerate(objects):
        axes = grid[k // columns][k % columns]
        for s, status in enumerate(COGNITIVE_STATUSES):
            belief = [
                records[(obj, t)].beliefs[model][s] if (obj, t) in records else np.nan
                for t in steps
            ]
            crowd = [
                records[(obj, t)].crowd[s] / max(1, records[(obj, t)].n_responses)
                if (obj, t) in records
                else np.nan
                for t in steps
            ]
            colour = STATUS_COLOURS[status]
            axes.plot(steps, belief, "-", color=colour, lw=1.6, label=f"belief {status}")
            axes.plot(steps, crowd, "o", color=colour, ms=4, mfc="none", label=f"crowd {status}")
        axes.set_title(obj, fontsize=9)
        axes.set_ylim(-0.05, 1.05)
        axes.set_xticks(steps)
        axes.grid(alpha=0.3)
    for k in range(len(objects), rows * columns):
        grid[k // columns][k % columns].set_visible(False)
    handles, labels = grid[0][0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="lower center", ncol=6, fontsize=8, frameon=False)
    figure.suptitle(
        f"Monologue {monologue}: {label(model)} beliefs (lines) vs crowd answer shares (circles)",
        fontsize=10,
    )
    figure.supxlabel("utterance", fontsize=9, y=0.06)
    figure.subplots_adjust(bottom=0.2)
    return figure


# How the tree's feature names read in its drawing.
FEATURE_TEXT = {
    "belief_I": "belief in focus",
    "belief_A": "belief activated",
    "belief_F": "belief familiar",
    "L_N": "last step: not mentioned",
    "L_M": "last step: mentioned",
    "L_T": "last step: topic",
    "steps_since_mention": "steps since mention",
    "others_I_or_A": "other objects I or A",
}


def form_tree_figure(tree: dict) -> Figure:
    """Draw the form tree (fitted on all data) top-down: a test in each inner box, a form in each leaf.

    Leaves are spread evenly in their left-to-right order and each test sits above the middle
    of its two branches; the left branch is the test's "yes".
    """
    left, right = tree["left"], tree["right"]
    x: dict[int, float] = {}
    depth: dict[int, int] = {}
    leaves = 0

    def place(node: int, level: int) -> None:
        nonlocal leaves
        depth[node] = level
        if left[node] == -1:
            x[node] = leaves
            leaves += 1
            return
        place(left[node], level + 1)
        place(right[node], level + 1)
        x[node] = (x[left[node]] + x[right[node]]) / 2

    place(0, 0)
    levels = max(depth.values()) + 1
    figure = Figure(figsize=(max(4.0, 1.25 * leaves), 1.1 * levels + 0.6))
    axes = figure.add_subplot()
    axes.set_axis_off()
    axes.set_xlim(-0.7, leaves - 0.3)
    axes.set_ylim(-levels + 0.4, 0.6)
    for node in x:
        y = -depth[node]
        if left[node] != -1:
            for child, answer in ((left[node], "yes"), (right[node], "no")):
                axes.plot([x[node], x[child]], [y, y + (-1)], color="#888", lw=1, zorder=1)
                axes.text(
                    (x[node] + x[child]) / 2, y - 0.5, answer, fontsize=7, color="#555",
                    ha="center", va="center", backgroundcolor="white", zorder=2,
                )  # fmt: skip
            feature = tree["features"][tree["feature"][node]]
            text = f"{FEATURE_TEXT.get(feature, feature)}\n≤ {tree['threshold'][node]:.3g}?"
            colour, weight = "#eef2f8", "normal"
        else:
            text = f"{tree['form'][node].replace('_', ' ')}\n({tree['samples'][node]})"
            colour, weight = "#fdf0e2", "bold"
        axes.text(
            x[node], y, text, ha="center", va="center", fontsize=7.5, fontweight=weight,
            bbox={"boxstyle": "round,pad=0.3", "fc": colour, "ec": "#666", "lw": 0.8}, zorder=3,
        )  # fmt: skip
    axes.set_title(
        "Form tree on all counted expressions (leaf: the form chosen, expressions in it)",
        fontsize=9,
    )
    return figure


def plan_figure(plan: dict) -> Figure:
    """Draw a plan's power curve with its 95% intervals and the target power."""
    points = plan["points"]
    designs = int(plan.get("designs", 1))
    n = np.array([p["participants_per_cell"] for p in points])
    power = np.array([p["power"] for p in points])
    low = np.array([p["ci95"][0] for p in points])
    high = np.array([p["ci95"][1] for p in points])
    figure = Figure(figsize=(6.4, 3.6))
    axes = figure.add_subplot()
    band = "95% MC interval" if designs == 1 else f"95% interval over {designs} designs"
    axes.fill_between(n, low, high, color=BOTH, alpha=0.2, lw=0, label=band)
    axes.errorbar(
        n, power, yerr=[power - low, high - power], fmt="o-", color=BOTH, capsize=3, lw=1.4
    )
    axes.axhline(plan["target_power"], color="#c44e52", ls="--", lw=1, label="target power")
    axes.axhline(plan["significance"], color="#888", ls=":", lw=1, label="significance level")
    a, b = (SHORT.get(m, m) for m in plan["pair"])
    axes.set_xlabel("participants per monologue x prefix cell")
    axes.set_ylabel("power")
    axes.set_ylim(-0.02, 1.02)
    axes.set_xticks(n)
    axes.set_title(
        f"Exact McNemar test, {a} vs {b}, alpha = {plan['significance']:g}: "
        f"{plan['replicates']} simulated studies per size"
        + (f" and design, {designs} designs" if designs > 1 else ""),
        fontsize=9,
    )
    axes.legend(loc="best", fontsize=8, framealpha=0.9)
    axes.grid(alpha=0.3)
    return figure


def render_plan(plan: dict, fmt: str) -> bytes:
    """Return a plan's power curve as fmt ("svg", "png" or "pdf") bytes."""
    if fmt not in FORMATS:
        raise UnknownFigure(f"unknown format {fmt!r}")
    return _save(plan_figure(plan), fmt)
