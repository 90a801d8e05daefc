"""The report's figures: typeset labels and a legend that hides no bar."""

import json
from dataclasses import replace

import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.patches import Rectangle

from modeling import figures
from modeling.engine.evaluation import evaluate
from modeling.engine.results import EvaluationResult
from modeling.engine.simulate import simulate_study


@pytest.fixture(scope="module")
def evaluation():
    """Evaluate a small simulated study as the engine writes evaluation.json."""
    study = simulate_study(n_annotators=1, annotator_noise=0.0, n_participants=96, seed=4)
    result = evaluate(study.linguistic, study.responses, bootstrap=0)
    return EvaluationResult.from_dict(json.loads(json.dumps(result.to_dict())))


def _texts(figure):
    return [t.get_text() for t in figure.findobj(lambda a: hasattr(a, "get_text"))]


def test_table_figure_typesets_statuses(evaluation):
    figure = figures.table_figure(evaluation)
    texts = _texts(figure)
    first = figure.axes[0]
    assert first.get_ylabel() == "$(S_{t-1}, L_t)$" and first.get_xlabel() == "$S_t$"
    assert [t.get_text() for t in first.get_yticklabels()] == list(figures.ROW_LABELS)
    assert figures.ROW_LABELS[0] == "(I, N)"
    assert any("S_{t-1}, L_t)$" in t and t.startswith("$p(") for t in texts)
    # No raw "S_t-1" left for a reader to decode.
    assert not any("S_t-1" in t or "alpha =" in t for t in texts)
    svg = figures.render(evaluation, "table", "svg").decode()
    assert "S_t-1" not in svg and "S_t =" not in svg


def test_accuracy_legend_covers_no_bar(evaluation):
    figure = figures.accuracy_figure(evaluation)
    FigureCanvasAgg(figure).draw()
    axes = figure.axes[0]
    legend = axes.get_legend().get_window_extent()
    bars = [p for p in axes.patches if isinstance(p, Rectangle)]
    assert len(bars) == len(evaluation.models)
    for bar in bars:
        assert not legend.overlaps(bar.get_window_extent()), bar


def test_accuracy_figure_names_both_fsm_variants(evaluation):
    """The run's FSM is named with its variant; the paper's value with the paper's (W)."""
    variant_d = replace(evaluation, options=replace(evaluation.options, fsm="D"))
    axes = figures.accuracy_figure(variant_d).axes[0]
    assert "FSM D" in [t.get_text() for t in axes.get_xticklabels()]
    assert "Pal et al. (2020), FSM W" in [t.get_text() for t in axes.get_legend().get_texts()]
