"""The report's section on the naturalness ratings: the survey's ratings, analysed by the engine."""

from typing import Any

import pandas as pd

from modeling.engine.ratings import RATING_COLUMNS, RatingAnalysis, analyse_ratings
from studies.models import Study
from survey.rating_selectors import ratings_rows
from survey.selectors.settings import survey_settings_for


def ratings_table(*, study: Study) -> pd.DataFrame:
    """Return the study's valid ratings as ratings.csv holds them."""
    return pd.DataFrame(ratings_rows(study=study), columns=list(RATING_COLUMNS))


def rating_verdict(analysis: RatingAnalysis, *, alpha: float = 0.05) -> str:
    """Return in plain words which sources were rated more natural than which (Holm, alpha)."""
    tested = [pair for pair in analysis.pairs if pair.p_holm is not None]
    if not tested:
        return "No two sources were rated in the same cells yet: nothing to compare."
    found = [pair for pair in tested if pair.p_holm <= alpha]
    if not found:
        return (
            f"No source was rated more natural than another (Wilcoxon signed-rank over cells, "
            f"Holm-adjusted p > {alpha:g} for "
            f"{'the one pair' if len(tested) == 1 else f'all {len(tested)} pairs'})."
        )
    lines = []
    for pair in found:
        better, worse = (pair.a, pair.b) if pair.mean_difference > 0 else (pair.b, pair.a)
        lines.append(
            f"{better} was rated more natural than {worse} "
            f"(by {abs(pair.mean_difference):.2f} points over {pair.n_cells} cells, "
            f"Holm-adjusted p = {pair.p_holm:.3g})"
        )
    return "; ".join(lines) + "."


def rating_section(*, study: Study) -> dict[str, Any] | None:
    """Return what the report's rating section shows, or None when the study has no ratings."""
    # A study that never chose sources to compare has no ratings: no need to read them.
    chosen = survey_settings_for(study=study).rating_sources
    if not chosen:
        return None
    table = ratings_table(study=study)
    models = list(dict.fromkeys([*chosen, *table["model"]]))
    analysis = analyse_ratings(table, models=models)
    return {"analysis": analysis, "verdict": rating_verdict(analysis)}
