"""A run's report: the page's context and the self-contained HTML file."""

import re
from typing import Any

from django.contrib.staticfiles import finders
from django.template.loader import render_to_string
from django.utils.safestring import mark_safe

from modeling.cue_report import cue_section
from modeling.engine import paper
from modeling.engine.report import label
from modeling.engine.statuses import COGNITIVE_STATUSES, LINGUISTIC_STATUSES
from modeling.models import ModelRun
from modeling.rating_report import rating_section
from modeling.reports.downloads import CSV_TABLES
from modeling.reports.figure_files import _figure_slots
from modeling.reports.referring_forms import forms_section
from modeling.reports.shown import sample_warnings, shown_evaluation
from modeling.reports.tables import (
    accuracy_rows,
    comparison_rows,
    estimator_facts,
    extras,
    ml_table_rows,
    prediction_rows,
    table_rows,
    training_summary,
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
