"""Whether a study's sample is large enough to read its accuracies beside the paper's.

One rule and one wording for every place that shows a run's accuracies: the report page, the
compare page, the standalone report and report.md.
"""

from __future__ import annotations

from statistics import median_low
from typing import TYPE_CHECKING

import numpy as np

from . import paper
from .metrics import accuracy

if TYPE_CHECKING:
    from .results import EvaluationResult

# Beyond this width (20 points, i.e. about ±10) a 95% interval leaves most differences between
# the models, and from the paper, within chance. The paper's 128 predictions give 14 to 17 points.
MAX_INTERVAL_WIDTH = 0.20


def cell_sizes(evaluation: EvaluationResult) -> list[int]:
    """Return the included participants of every monologue x prefix cell (0 where none)."""
    # Every included participant of a cell is coded for every object of its prefix.
    heard = {}
    for p in evaluation.predictions:
        key = (p.monologue, p.utterance)
        heard[key] = max(heard.get(key, 0), p.n_responses)
    return [
        heard.get((monologue, t), 0)
        for monologue, n_utterances in evaluation.monologues.items()
        for t in range(1, n_utterances + 1)
    ]


def widest_interval(evaluation: EvaluationResult) -> float | None:
    """Return the width of the widest 95% Clopper-Pearson interval of the models' accuracies."""
    widths = [a.ci95[1] - a.ci95[0] for a in evaluation.accuracy.values() if a.ci95 is not None]
    return max(widths, default=None)


def paper_widest_interval() -> float:
    """Return the width of the widest 95% Clopper-Pearson interval of the paper's accuracies."""
    n = paper.N_PREDICTIONS
    intervals = [accuracy(np.arange(n) < k).ci95 for k in paper.CORRECT.values()]
    return max(high - low for low, high in intervals)


def _participants(n: int) -> str:
    return f"{n} participant" + ("" if n == 1 else "s")


def small_sample_warnings(
    evaluation: EvaluationResult, target_per_cell: int | None = None
) -> list[str]:
    """Return why the run's accuracies cannot be read beside the paper's, if they cannot.

    The data are below the study's target when the median monologue x prefix cell has fewer
    included participants than target_per_cell (the survey's setting; None: not checked), and
    too few to compare when an accuracy's 95% Clopper-Pearson interval is wider than
    MAX_INTERVAL_WIDTH.
    """
    warnings = []
    cells = cell_sizes(evaluation)
    typical = median_low(cells) if cells else 0
    if target_per_cell is not None and typical < target_per_cell:
        warnings.append(
            f"Below the study's target of {target_per_cell} participants per cell: the median "
            f"monologue x prefix cell has {_participants(typical)} "
            f"({_participants(evaluation.n_participants)} over {len(cells)} cells)."
        )
    width = widest_interval(evaluation)
    if width is None or width > MAX_INTERVAL_WIDTH:
        spread = "no interval" if width is None else f"up to {100 * width:.0f} points wide"
        warnings.append(
            f"Too few predictions to compare with the paper: with {evaluation.n_predictions} "
            f"predictions the accuracies' 95% Clopper-Pearson intervals are {spread} (the "
            f"paper's {paper.N_PREDICTIONS} give at most {100 * paper_widest_interval():.0f}); "
            "a difference within them, between the models or from the paper, may be chance."
        )
    return warnings
