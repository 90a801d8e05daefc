"""The planner's rating comparison: its pilot from the study's ratings, its power curve."""

from typing import Any

from modeling.engine.plan import RatingPlan, plan_rating_power
from modeling.rating_report import rating_section
from modeling.services.errors import ModelingError
from studies.models import Study
from survey.rating_selectors import rating_cells
from survey.selectors.settings import survey_settings_for

# Without ratings yet, the pilot is a guess: every source alike, with a typical spread.
DEFAULT_MEAN, DEFAULT_SD = 4.0, 1.5
# The sources a plan compares before the study has chosen its own.
DEFAULT_SOURCES = ("rfs_tree", "rfs_indefinite", "human")


def rating_pilot(*, study: Study) -> dict[str, Any]:
    """Return the rating plan's pilot: each chosen source's mean so far, the pooled spread."""
    section = rating_section(study=study)
    chosen = survey_settings_for(study=study).rating_sources or list(DEFAULT_SOURCES)
    analysis = section["analysis"] if section else None
    rated = {s.model: s for s in analysis.sources} if analysis else {}
    means = {
        source: rated[source].mean if source in rated and rated[source].n else DEFAULT_MEAN
        for source in chosen
    }
    spreads = [(s.n - 1, s.sd) for s in rated.values() if s.sd is not None]
    dof = sum(d for d, _ in spreads)
    sd = (sum(d * sd**2 for d, sd in spreads) / dof) ** 0.5 if dof else DEFAULT_SD
    return {
        "means": means,
        "sd": sd if sd > 0 else DEFAULT_SD,
        "n_cells": len(rating_cells(study=study)),
        "from_ratings": bool(analysis and analysis.n_participants),
    }


def rating_plan_make(*, study: Study, means: dict[str, float], **options: Any) -> RatingPlan:
    """Return the rating comparison's power curve for the study's cells, or raise ModelingError."""
    n_cells = len(rating_cells(study=study))
    try:
        return plan_rating_power(means, n_cells=n_cells, **options)
    except ValueError as error:
        raise ModelingError(str(error).splitlines()) from error
