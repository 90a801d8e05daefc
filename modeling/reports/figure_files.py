"""The report's figures as files: drawn once per run, cached, and inlined into the HTML file."""

from typing import Any

from django.core.cache import cache
from django.utils.safestring import mark_safe

from modeling import figures
from modeling.engine.results import EvaluationResult
from modeling.models import ModelRun
from modeling.reports.shown import shown_evaluation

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


def _inline_svg(data: bytes) -> str:
    """Return SVG bytes without their XML prolog, ready to sit inside an HTML page."""
    text = data.decode("utf-8")
    return text[text.index("<svg") :]
